//! The benchmark's smoke run (`halfway-bench --smoke`): every section runs and yields its
//! figures.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The `halfway` command the benchmark times, beside `halfway-bench`. `cargo test` at the top
/// builds it (halfway's own tests run it); `cargo test -p halfway-bench` alone does not, so it
/// is built here where it is missing.
fn halfway_beside(bench: &Path) -> PathBuf {
    let halfway = bench.with_file_name(format!("halfway{}", std::env::consts::EXE_SUFFIX));
    if !halfway.is_file() {
        let folder = bench.parent().and_then(Path::file_name).and_then(|f| f.to_str()).unwrap_or("debug");
        let profile = if folder == "debug" { "dev" } else { folder };
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
        let build = Command::new(env!("CARGO"))
            .args(["build", "-p", "halfway", "--bin", "halfway", "--profile", profile, "--manifest-path"])
            .arg(&manifest)
            .output()
            .expect("run cargo build");
        assert!(build.status.success(), "cargo build --bin halfway: {}", String::from_utf8_lossy(&build.stderr));
    }
    assert!(halfway.is_file(), "{} is missing", halfway.display());
    halfway
}

/// Whether this is CI, where a skipped check is not a passed one.
fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && !v.eq_ignore_ascii_case("false"))
}

/// Runs `halfway-bench` with `args` and `--json` into a fresh folder named for `name`: the JSON
/// it wrote (the folder is removed after).
fn bench_json(name: &str, args: &[&str]) -> serde_json::Value {
    let bench = Path::new(env!("CARGO_BIN_EXE_halfway-bench"));
    halfway_beside(bench);
    let dir = std::env::temp_dir().join(format!("halfway-bench-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let json_path = dir.join("bench.json");
    let run = Command::new(bench).args(args).arg("--json").arg(&json_path).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let json = serde_json::from_slice(&std::fs::read(&json_path).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    json
}

#[test]
fn the_benchmark_smoke_run_produces_every_figure() {
    // The smallest case of each section; the full run is `halfway-bench` from a release build.
    let json = bench_json("smoke", &["--smoke"]);
    let finite = |v: &serde_json::Value, key: &str| v[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0);
    assert!(json["adapter"].is_string() && json["cores"].as_u64().is_some_and(|c| c >= 1));
    // The posed section measures Fox and CesiumMan from the Khronos samples, the imports
    // section DamagedHelmet.
    // (From HALFWAY_GLTF_SAMPLES's copy of Sample-Assets where it is set, as the bench reads them.)
    let samples = match std::env::var_os("HALFWAY_GLTF_SAMPLES").filter(|v| !v.is_empty()) {
        Some(root) if Path::new(&root).join("Models").is_dir() => Path::new(&root).join("Models"),
        Some(root) => Path::new(&root).to_path_buf(),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/gltf-samples"),
    };
    let fox = samples.join("Fox/glTF/Fox.gltf").is_file();
    assert!(fox || !in_ci(), "{} is missing, and CI must not skip the posed section", samples.display());
    for (section, keys) in [
        ("cold_start", &["median_ms", "min_ms", "max_ms"][..]),
        ("steady_state", &["frame_ms", "flat_ms", "clear_ms", "ratio_flat", "ratio_clear"][..]),
        ("cpu_reference", &["frame_ms", "ratio_gpu"][..]),
        ("import", &["import_ms", "ms_per_mb", "upload_ms"][..]),
        ("imports", &["median_ms", "min_ms", "max_ms", "busy_ms", "importer_wall_ms"][..]),
        ("memory", &["peak_kib", "rss_early_kib", "rss_late_kib"][..]),
        ("posed", &["rest_ms", "posed_ms", "pose_ms", "ratio"][..]),
        ("tiers", &["generic_ms", "baked_ms", "ratio", "bake_ms", "first_baked_ms"][..]),
    ] {
        let rows = json[section].as_array().unwrap_or_else(|| panic!("no {section}"));
        if (section == "posed" || section == "imports") && !fox {
            // Past the test harness's capture, so that the skip is said in a passing run too.
            let note = format!("note: {} is missing; skipped: the {section} section's figures", samples.display());
            let _ = writeln!(std::io::stderr(), "{note}");
            continue;
        }
        assert!(!rows.is_empty(), "{section} is empty");
        for row in rows {
            for key in keys {
                assert!(finite(row, key), "{section}: {key} missing or not a positive number in {row}");
            }
        }
    }
    for (section, keys) in [
        ("first_picture", &["new_ms", "seen_ms", "cpu_ms", "new_over_seen", "new_over_cpu"][..]),
        ("cold_breakdown", &["wall_warm_ms", "wall_cache_empty_ms"][..]),
        ("new_scenes_batch", &["distinct_s", "distinct_peak_kib", "one_scene_s", "one_scene_peak_kib"][..]),
    ] {
        for key in keys {
            assert!(finite(&json[section], key), "{section}: {key} missing or not a positive number");
        }
    }
    let phases = json["cold_breakdown"]["phases"].as_array().expect("the cold start's phases");
    assert!(phases.len() >= 10, "{phases:?}");
    // Differences of small times may come out negative in a smoke run; they must exist.
    let scaling = json["light_scaling"].as_array().expect("no light_scaling");
    assert!(!scaling.is_empty());
    for key in ["ms_per_light_1_to_8", "ms_per_light_8_to_64", "growth"] {
        assert!(scaling.iter().all(|row| row[key].as_f64().is_some_and(f64::is_finite)), "light_scaling: {key}");
    }
}

/// The `--help` entry of each of `flags` in `help`: its line and the description under it.
fn entries(help: &str, flags: &[&str]) -> Vec<String> {
    let lines: Vec<&str> = help.lines().collect();
    flags
        .iter()
        .map(|flag| {
            let at = lines
                .iter()
                .position(|l| l.trim_start().starts_with(&format!("{flag} ")) || l.trim() == *flag)
                .unwrap_or_else(|| panic!("{flag} is not in:\n{help}"));
            let rest = lines[at + 1..].iter().take_while(|l| !l.trim().is_empty() && !l.trim_start().starts_with('-'));
            let text = std::iter::once(lines[at].trim()).chain(rest.map(|l| l.trim())).collect::<Vec<_>>().join(" ");
            // Short help and long help lay the same words out differently, the short one with
            // the possible values inline.
            let text = text.split(" [possible values:").next().unwrap_or_default().to_string();
            text.split_whitespace().collect::<Vec<_>>().join(" ")
        })
        .collect()
}

#[test]
fn the_bench_takes_the_command_lines_adapter_flags_word_for_word() {
    // Declared twice (the bench is a program of its own on the public API): held equal here.
    let bench = Path::new(env!("CARGO_BIN_EXE_halfway-bench"));
    let halfway = halfway_beside(bench);
    let help = |exe: &Path, args: &[&str]| {
        let out = Command::new(exe).args(args).output().expect("run --help");
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let flags = ["--adapter <NAME>", "--adapter-index <N>", "--api <API>", "--no-cache"];
    let render = entries(&help(&halfway, &["render", "--help"]), &flags);
    assert_eq!(entries(&help(bench, &["--help"]), &flags), render);
}

#[test]
fn the_golden_section_times_the_suite_one_case_at_a_time_and_by_the_default() {
    let json = bench_json("golden", &["--golden", "--rounds", "1"]);
    let suite = &json["golden_suite"];
    let ways = suite["ways"].as_array().expect("the two ways");
    let jobs: Vec<u64> = ways.iter().map(|w| w["jobs"].as_u64().unwrap()).collect();
    let default = halfway::harness::SuiteOptions::new("unused").render_workers;
    assert_eq!(jobs, [1, default as u64]);
    for way in ways {
        for key in ["cold_s", "warm_s"] {
            assert!(way[key].as_f64().is_some_and(|s| s.is_finite() && s > 0.0), "{key} in {way}");
        }
        assert!(way["peak_kib"].as_u64().is_some_and(|k| k > 0), "{way}");
    }
    assert!(suite["cold_ratio"].as_f64().is_some_and(f64::is_finite));
}
