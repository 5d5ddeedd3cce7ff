//! halfway's own golden suite (`tests/golden/manifest.json`): the bundled assets and the Khronos
//! samples on the GPU renderer, with the CPU reference as a second opinion on each. Bless with
//! `HALFWAY_BLESS=1 cargo test --test golden_suite` or `halfway golden tests/golden/manifest.json --bless`.

use std::path::Path;

use halfway::golden::{Status, bless_requested};
use halfway::harness::{SuiteOptions, load_manifest, run_suite};

#[test]
fn the_golden_suite_passes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = load_manifest(&root.join("tests/golden/manifest.json")).unwrap();
    let options = SuiteOptions::new(root.join("target/halfway-golden/suite")).with_bless(bless_requested(false));
    let summary = run_suite(&manifest, &options).unwrap();
    let bad: Vec<String> = summary
        .cases
        .iter()
        .filter(|c| !matches!(c.status, Status::Pass | Status::Blessed | Status::Skipped))
        .map(|c| format!("{}: {}", c.name, c.verdict))
        .collect();
    assert!(bad.is_empty(), "{} cases fail (report: {}):\n{}", bad.len(), summary.report.display(), bad.join("\n"));
    let skipped: Vec<&str> =
        summary.cases.iter().filter(|c| c.status == Status::Skipped).map(|c| c.name.as_str()).collect();
    let in_ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && !v.eq_ignore_ascii_case("false"));
    assert!(
        skipped.is_empty() || !in_ci,
        "CI must not skip golden cases; {} were skipped (their scenes are absent): {}",
        skipped.len(),
        skipped.join(", ")
    );
    if !skipped.is_empty() {
        eprintln!(
            "note: {} cases skipped (their scenes are absent on this machine): {}",
            skipped.len(),
            skipped.join(", ")
        );
    }
}
