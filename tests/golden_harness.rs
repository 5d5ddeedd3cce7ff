//! The golden harness: its metrics on images made here, its workflow on suites written here,
//! its report, and `halfway compare`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::gltf_files::{quad_doc, temp_dir, write};

use glam::Vec3;
use halfway::golden::{
    Bless, Budget, CompareError, FlipTolerance, Mask, Outcome, Status, Tolerance, compare, read_golden, write_golden,
};
use halfway::harness::{Check, Goldens, HarnessError, SuiteOptions, load_manifest, run_suite};
use halfway::{Color, ColorFormat, CpuRenderer, Frame, ImportOptions, View, load_gltf};
use serde_json::json;

fn frame(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Frame {
    let f = &f;
    Frame {
        width: w,
        height: h,
        color: Color::Srgb8((0..h).flat_map(|y| (0..w).flat_map(move |x| f(x, y))).collect()),
        depth: None,
    }
}

/// The raster-aware default of `halfway compare`: 1 level, a neighborhood of 1 at edges.
fn raster() -> Tolerance {
    Tolerance { threshold: 1.0, neighborhood: 1, edge_contrast: 16.0, mean: f32::INFINITY, ..Tolerance::EXACT }
}

#[test]
fn identical_images_pass_every_metric() {
    let a = frame(16, 16, |x, y| [x as u8 * 10, y as u8 * 10, 128, 255]);
    let mut c = Tolerance::EXACT;
    c.psnr = Some(60.0);
    c.flip = Some(FlipTolerance { mean: Some(0.0), percentile: Some((0.99, 0.0)), ..FlipTolerance::default() });
    let o = compare(&a, &a, &c).unwrap();
    assert!(o.passed(), "{o}");
    assert_eq!(o.psnr, f64::INFINITY);
    assert_eq!(o.flip_mean, Some(0.0));
}

#[test]
fn an_edge_shifted_by_one_pixel_passes_the_raster_aware_compare_only() {
    let a = frame(16, 16, |x, _| if x < 8 { [200, 40, 40, 255] } else { [0, 0, 0, 255] });
    let b = frame(16, 16, |x, _| if x < 9 { [200, 40, 40, 255] } else { [0, 0, 0, 255] });
    assert!(compare(&a, &b, &raster()).unwrap().passed());
    assert!(!compare(&a, &b, &Tolerance::EXACT).unwrap().passed());
}

#[test]
fn one_interior_pixel_ten_levels_off_fails_the_threshold_but_passes_a_budget_of_one() {
    let expected = frame(16, 16, |_, _| [100, 100, 100, 255]);
    let actual = frame(16, 16, |x, y| if (x, y) == (8, 8) { [110, 100, 100, 255] } else { [100, 100, 100, 255] });
    let o = compare(&actual, &expected, &raster()).unwrap();
    assert!(!o.passed() && o.failing == 1, "{o}");
    let mut budget = raster();
    budget.budget = Budget::Pixels(1);
    assert!(compare(&actual, &expected, &budget).unwrap().passed());
    // A fraction budget of one pixel in 256 does the same.
    let mut fraction = raster();
    fraction.budget = Budget::Fraction(1.0 / 256.0);
    assert!(compare(&actual, &expected, &fraction).unwrap().passed());
}

#[test]
fn masks_hide_what_they_cover_and_nothing_more() {
    let expected = frame(16, 16, |_, _| [100, 100, 100, 255]);
    let spot =
        |px: u32| frame(16, 16, move |x, y| if (x, y) == (px, 4) { [255, 0, 0, 255] } else { [100, 100, 100, 255] });
    let mut masked = Tolerance::EXACT;
    masked.masks = vec![Mask { x0: 2, y0: 2, x1: 6, y1: 6 }];
    masked.flip = Some(FlipTolerance { mean: Some(0.0), ..FlipTolerance::default() });
    // Inside the mask (x = 5): hidden from every metric, FLIP included.
    let o = compare(&spot(5), &expected, &masked).unwrap();
    assert!(o.passed() && o.psnr.is_infinite(), "{o}");
    // Just outside it (x = 6): seen.
    assert!(!compare(&spot(6), &expected, &masked).unwrap().passed());
}

fn highlights(with_specular: bool) -> Frame {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/highlights.gltf");
    let mut scene = load_gltf(&path, &ImportOptions::default()).unwrap().scene;
    if !with_specular {
        scene.materials.iter_mut().for_each(|m| m.k_s = Vec3::ZERO);
    }
    let cpu = CpuRenderer::new();
    cpu.render(&cpu.prepare(&scene).unwrap(), &View::new(scene.cameras[0].clone(), 256, 128)).unwrap()
}

#[test]
fn a_removed_specular_highlight_fails_flip() {
    let (with, without) = (highlights(true), highlights(false));
    // Only FLIP judges here (the per-pixel threshold is wide open). A small highlight moves
    // FLIP's mean little (measured: 0.018, less than the 0.027 of a one-level change over the
    // whole image), but its 99th percentile a lot (0.66 against 0.04): percentiles catch local
    // changes that means average away.
    let flip = Tolerance {
        threshold: 255.0,
        mean: f32::INFINITY,
        flip: Some(FlipTolerance { mean: Some(0.05), percentile: Some((0.99, 0.3)), ..FlipTolerance::default() }),
        ..Tolerance::EXACT
    };
    let o = compare(&without, &with, &flip).unwrap();
    assert!(!o.passed(), "{o}");
    let (p, v) = o.flip_percentile.unwrap();
    assert!(p == 0.99 && v > 0.3, "{o}");
    // The highlight against itself passes, and so does a change of one level everywhere.
    assert!(compare(&with, &with, &flip).unwrap().passed());
    let Color::Srgb8(bytes) = &with.color else { panic!() };
    let nudged = Frame { color: Color::Srgb8(bytes.iter().map(|b| b.saturating_add(1)).collect()), ..with.clone() };
    let o = compare(&nudged, &with, &flip).unwrap();
    assert!(o.passed(), "a one-level change is not a visible one: {o}");
}

/// A suite in a fresh folder: three cases of the test quad (lit differently), goldens beside it.
fn suite_folder(name: &str) -> (PathBuf, PathBuf) {
    let dir = temp_dir(name);
    let mut doc = quad_doc();
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 0.8}]}});
    doc["nodes"] = json!([{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}]);
    doc["scenes"] = json!([{"nodes": [0, 1]}]);
    write(&dir, "quad.gltf", &doc);
    let manifest = json!({
        "defaults": {"scene": "quad.gltf", "size": [24, 24], "backend": "cpu", "tolerance": "gpu-vs-reference"},
        "cases": [
            {"name": "plain"},
            {"name": "bright", "ambient": [0.5, 0.5, 0.5]},
            {"name": "dim", "ambient": [0.0, 0.0, 0.0]},
        ]
    });
    let path = write(&dir, "suite.json", &manifest);
    (dir, path)
}

fn options(dir: &Path, bless: bool) -> SuiteOptions {
    SuiteOptions::new(dir.join("report")).with_bless(if bless { Bless::WhereWrong } else { Bless::Never })
}

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

#[test]
fn the_workflow_writes_goldens_only_when_blessing_and_only_those_that_need_it() {
    let (dir, manifest_path) = suite_folder("workflow");
    let manifest = load_manifest(&manifest_path).unwrap();
    // No goldens yet: every case is missing, and a run writes none.
    let first = run_suite(&manifest, &options(&dir, false)).unwrap();
    assert!(first.cases.iter().all(|c| c.status == Status::Missing), "{:?}", first.cases);
    assert_eq!(first.exit_code(), 1);
    assert!(!dir.join("plain.png").exists(), "a run without --bless wrote a golden");
    // Each missing case has its candidate in the report folder.
    assert!(dir.join("report/plain/actual.png").exists());
    // The report says what each case rendered, sample count included.
    assert_eq!(first.cases[0].settings, "cpu reference · 24×24 · 1 sample · Srgb8");
    let html = std::fs::read_to_string(dir.join("report/index.html")).unwrap();
    assert!(html.contains("cpu reference · 24×24 · 1 sample · Srgb8"), "{html}");
    // Bless: all three are written; then a run passes.
    let blessed = run_suite(&manifest, &options(&dir, true)).unwrap();
    assert_eq!(blessed.exit_code(), 0, "{:?}", blessed.cases);
    assert!(run_suite(&manifest, &options(&dir, false)).unwrap().exit_code() == 0);
    let (plain, bright) = (bytes(&dir.join("plain.png")), bytes(&dir.join("bright.png")));
    // Break one golden: a failing run leaves it as it is.
    let dim = dir.join("dim.png");
    let mut wrong = read_golden(&dim, ColorFormat::Srgb8).unwrap();
    if let Color::Srgb8(d) = &mut wrong.color {
        d.iter_mut().step_by(4).for_each(|r| *r = 255 - *r);
    }
    write_golden(&dim, &wrong).unwrap();
    let wrong_bytes = bytes(&dim);
    let failed = run_suite(&manifest, &options(&dir, false)).unwrap();
    assert_eq!(failed.exit_code(), 1);
    assert_eq!(failed.cases.iter().find(|c| c.name == "dim").unwrap().status, Status::Fail);
    assert_eq!(bytes(&dim), wrong_bytes, "a run modified a golden");
    // Blessing rewrites exactly the failing one.
    run_suite(&manifest, &options(&dir, true)).unwrap();
    assert_ne!(bytes(&dim), wrong_bytes);
    assert_eq!(
        (bytes(&dir.join("plain.png")), bytes(&dir.join("bright.png"))),
        (plain, bright),
        "passing goldens were rewritten"
    );
    // No temporary file is left beside the goldens, and a stale one from an interrupted bless
    // is cleared by the next bless.
    std::fs::write(dir.join(".dim.png.99999.tmp"), b"half").unwrap();
    std::fs::write(&dim, b"not a png").unwrap();
    run_suite(&manifest, &options(&dir, true)).unwrap();
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    assert!(read_golden(&dim, ColorFormat::Srgb8).is_ok());
}

#[test]
fn a_suite_of_cpu_cases_makes_no_gpu_renderer() {
    // An adapter no machine has: a GPU renderer made for these CPU cases would fail each one.
    let (dir, manifest_path) = suite_folder("cpu-only");
    let manifest = load_manifest(&manifest_path).unwrap();
    let gpu = halfway::GpuOptions::default().with_adapter(Some("no adapter is named this".into()));
    let summary = run_suite(&manifest, &options(&dir, true).with_gpu(gpu)).unwrap();
    assert_eq!(summary.exit_code(), 0, "{:?}", summary.cases);
    assert_eq!(summary.llvmpipe_sampling, None, "a GPU renderer was made");
}

#[test]
fn cases_rendered_side_by_side_are_judged_each_with_its_own_frame_in_manifest_order() {
    // A slow case first: the quick ones after it finish on the other render worker before it
    // does, and each must still meet its own golden, in its own place in the report.
    let (dir, _) = suite_folder("side-by-side");
    let sizes = [[640, 480], [8, 8], [9, 7], [7, 9], [10, 6], [6, 10]];
    let cases: Vec<_> =
        sizes.iter().enumerate().map(|(i, size)| json!({"name": format!("c{i}"), "size": size})).collect();
    let manifest = json!({
        "defaults": {"scene": "quad.gltf", "backend": "cpu", "samples": 4, "tolerance": "exact"},
        "cases": cases,
    });
    let path = write(&dir, "sizes.json", &manifest);
    let manifest = load_manifest(&path).unwrap();
    // Blessed with as many at once as cases, checked one case at a time, then with as many
    // again: a frame judged as another case's would be blessed or compared at the wrong size.
    assert_eq!(run_suite(&manifest, &options(&dir, true).with_render_workers(sizes.len())).unwrap().exit_code(), 0);
    let serial = run_suite(&manifest, &options(&dir, false).with_render_workers(1)).unwrap();
    assert_eq!(serial.exit_code(), 0, "{:?}", serial.cases);
    let summary = run_suite(&manifest, &options(&dir, false).with_render_workers(sizes.len())).unwrap();
    assert_eq!(summary.exit_code(), 0, "{:?}", summary.cases);
    let reported: Vec<(String, String)> =
        summary.cases.iter().map(|c| (c.name.clone(), c.settings.split(" · ").nth(1).unwrap().to_string())).collect();
    let expected: Vec<(String, String)> =
        sizes.iter().enumerate().map(|(i, [w, h])| (format!("c{i}"), format!("{w}×{h}"))).collect();
    assert_eq!(reported, expected);
    for (i, [w, h]) in sizes.iter().enumerate() {
        let golden = read_golden(&dir.join(format!("c{i}.png")), ColorFormat::Srgb8).unwrap();
        assert_eq!((golden.width, golden.height), (*w, *h), "case c{i} was blessed with another case's frame");
    }
}

#[test]
fn a_gpu_renderer_that_cannot_be_made_fails_every_gpu_case_and_no_other() {
    let (dir, _) = suite_folder("no-gpu");
    let cases: Vec<_> =
        (0..6).map(|i| json!({"name": format!("c{i}"), "backend": if i % 2 == 0 { "gpu" } else { "cpu" }})).collect();
    let manifest = json!({
        "defaults": {"scene": "quad.gltf", "size": [16, 16], "tolerance": "gpu-vs-reference"},
        "cases": cases,
    });
    let path = write(&dir, "mixed.json", &manifest);
    let manifest = load_manifest(&path).unwrap();
    let gpu = halfway::GpuOptions::default().with_adapter(Some("no adapter is named this".into()));
    let summary = run_suite(&manifest, &options(&dir, false).with_gpu(gpu).with_render_workers(3)).unwrap();
    assert_eq!(summary.exit_code(), 2);
    for (i, case) in summary.cases.iter().enumerate() {
        assert_eq!(case.name, format!("c{i}"));
        if i % 2 == 0 {
            assert_eq!(case.status, Status::Error, "{case:?}");
            assert!(case.verdict.contains("no adapter is named this"), "{}", case.verdict);
        } else {
            assert_eq!(case.status, Status::Missing, "{case:?}");
        }
    }
}

#[test]
fn broken_goldens_are_errors_not_crashes() {
    let (dir, manifest_path) = suite_folder("broken");
    let manifest = load_manifest(&manifest_path).unwrap();
    run_suite(&manifest, &options(&dir, true)).unwrap();
    std::fs::write(dir.join("plain.png"), b"garbage").unwrap();
    write_golden(&dir.join("bright.png"), &frame(7, 5, |_, _| [0, 0, 0, 255])).unwrap();
    let summary = run_suite(&manifest, &options(&dir, false)).unwrap();
    assert_eq!(summary.exit_code(), 2);
    let verdict = |n: &str| summary.cases.iter().find(|c| c.name == n).unwrap().verdict.clone();
    assert!(verdict("plain").contains("the golden cannot be read"), "{}", verdict("plain"));
    assert!(verdict("bright").contains("the golden is 7x5, the frame 24x24"), "{}", verdict("bright"));
}

#[test]
fn a_suite_whose_report_cannot_be_written_fails_with_the_lower_stages_error() {
    let (dir, manifest_path) = suite_folder("unwritable");
    let manifest = load_manifest(&manifest_path).unwrap();
    // The report's folder would be inside a file.
    let err = run_suite(&manifest, &SuiteOptions::new(manifest_path.join("report"))).unwrap_err();
    assert!(matches!(err, HarnessError::Stage(halfway::Error::Output(_))), "{err:?}");
    assert!(err.to_string().contains("suite.json/report"), "{err}");
    assert!(!dir.join("report").exists());
}

#[test]
fn manifests_with_mistakes_say_which_case_and_key() {
    let dir = temp_dir("manifest-errors");
    let cases = [
        (json!({"cases": [{"name": "a"}]}), "case \"a\": no \"scene\""),
        (json!({"cases": [{"name": "a", "scene": "x", "size": [0, 4]}]}), "\"size\" must be two whole numbers"),
        (
            json!({"cases": [{"name": "a", "scene": "x", "backend": "vulkan"}]}),
            "case \"a\": unknown variant `vulkan`, expected `gpu` or `cpu`",
        ),
        (json!({"cases": [{"name": "a", "scene": "x", "tolerance": "loose"}]}), "unknown tolerance preset \"loose\""),
        (
            json!({"cases": [{"name": "a", "scene": "x", "tolerance": {"treshold": 1}}]}),
            "case \"a\": tolerance: unknown field `treshold`",
        ),
        (json!({"cases": [{"name": "a", "scene": "x", "color": 1}]}), "case \"a\": unknown field `color`"),
        // The intrinsics' keys are flattened into the entry; a key neither knows is still refused.
        (
            json!({"cases": [{"name": "a", "scene": "x", "intrinsics": {"fx": 5, "fy": 5, "cx": 8, "cy": 8, "k5": 0.1}}]}),
            "case \"a\": unknown field `k5`",
        ),
        (
            json!({"cases": [{"name": "a", "scene": "x", "intrinsics": {"fx": 5, "fy": 5, "cx": 8, "cy": 8, "camera_model": "OPENCV_FISHEYE", "p1": 0.1}}]}),
            "case \"a\": \"intrinsics\": p1 is not a coefficient of camera_model \"OPENCV_FISHEYE\"",
        ),
        (
            json!({"cases": [{"name": "a", "scene": "x", "tolerance": {"neighbourhood": 4000000000u32}}]}),
            "\"neighborhood\" 4000000000 is more than the largest allowed, 16",
        ),
        (
            json!({"cases": [{"name": "a", "scene": "x", "tolerance": {"budget": 0.01, "budget_pixels": 2}}]}),
            "case \"a\": tolerance: give \"budget\" (a fraction) or \"budget_pixels\" (a count), not both",
        ),
        (json!({"defaults": {"golden": "g.png"}, "cases": []}), "\"defaults\" cannot hold"),
        // A case's name names its golden and its report folder: `..` would put them a folder up.
        (json!({"cases": [{"name": "..", "scene": "x"}]}), "case \"..\": \"name\": \"..\" cannot be a file name"),
        (json!({"cases": [{"name": ".", "scene": "x"}]}), "\"name\": \".\" cannot be a file name: '.' and '..'"),
        (json!({"cases": [{"name": "../up", "scene": "x"}]}), "it holds '/', a path separator"),
        (json!({"cases": [{"name": ".hidden", "scene": "x"}]}), "it starts with '.'"),
        (json!({"cases": [{"name": "", "scene": "x"}]}), "\"name\": \"\" cannot be a file name: it is empty"),
        (json!({"cases": [{"name": "C:golden", "scene": "x"}]}), "it holds ':', a drive prefix"),
        (json!({"cases": [{"name": "a*b", "scene": "x"}]}), "it holds '*' (U+002A), outside the safe set"),
        (json!({"cases": [{"name": "a", "scene": "x"}, {"name": "a", "scene": "y"}]}), "two cases are named \"a\""),
        (json!({"cases": 3}), "no \"cases\" list"),
        (
            json!({"cases": [{"name": "a", "scene": "x", "point_size": 0}]}),
            "case \"a\": \"point_size\" must be more than 0 and at most 1024 pixels, got 0",
        ),
        (
            json!({"defaults": {"line_width": 2000}, "cases": [{"name": "a", "scene": "x"}]}),
            "\"line_width\" must be more than 0 and at most 1024 pixels, got 2000",
        ),
        (
            json!({"cases": [{"name": "a", "scene": "x", "intrinsics": {"K": [[0, 0, 8], [0, 5, 8], [0, 0, 1]]}}]}),
            "case \"a\": \"intrinsics\": fx 0 and fy 5 must be finite and > 0",
        ),
        (
            json!({"cases": [{"name": "a", "scene": "x", "intrinsics": {"fx": 5, "fy": 5, "cx": 8}}]}),
            "case \"a\": \"intrinsics\": intrinsics need all four of fx, fy, cx, cy",
        ),
    ];
    for (i, (manifest, problem)) in cases.into_iter().enumerate() {
        let path = write(&dir, &format!("m{i}.json"), &manifest);
        let err = load_manifest(&path).unwrap_err().to_string();
        assert!(err.contains(&format!("m{i}.json")) && err.contains(problem), "{err}");
    }
    // Sizes given, from the case or the defaults; 1 px where absent.
    let sized = json!({"defaults": {"line_width": 2.5}, "cases": [{"name": "a", "scene": "x", "point_size": 4}, {"name": "b", "scene": "x"}]});
    let manifest = load_manifest(&write(&dir, "sized.json", &sized)).unwrap();
    let sizes: Vec<(f32, f32)> = manifest.cases.iter().map(|c| (c.point_size, c.line_width)).collect();
    assert_eq!(sizes, vec![(4.0, 2.5), (1.0, 2.5)]);
    std::fs::write(dir.join("bad.json"), b"{").unwrap();
    assert!(load_manifest(&dir.join("bad.json")).unwrap_err().to_string().contains("not valid JSON"));
}

#[test]
fn case_names_follow_the_one_file_name_rule_and_the_report_links_to_them() {
    // The names halfway refused before the rule was shared (a space, a letter outside ASCII,
    // parentheses) are file names like any other now; their golden and report folder are theirs.
    let (dir, _) = suite_folder("case-names");
    let names = ["Kamera ü (1)", "R&D's", "Camera.001"];
    let cases: Vec<serde_json::Value> = names.iter().map(|n| json!({"name": n})).collect();
    let suite = json!({"defaults": {"scene": "quad.gltf", "size": [8, 8], "backend": "cpu"}, "cases": cases});
    let manifest = load_manifest(&write(&dir, "names.json", &suite)).unwrap();
    let summary = run_suite(&manifest, &options(&dir, true)).unwrap();
    assert_eq!(summary.exit_code(), 0, "{:?}", summary.cases);
    for name in names {
        assert!(dir.join(format!("{name}.png")).is_file(), "no golden for {name:?}");
        assert!(dir.join("report").join(name).join("actual.png").is_file(), "no report folder for {name:?}");
    }
    // Each link, percent-decoded, is a file of the report.
    let html = std::fs::read_to_string(&summary.report).unwrap();
    let mut links = 0;
    for part in html.split("src=\"").skip(1) {
        let target = &part[..part.find('"').unwrap()];
        assert!(target.bytes().all(|b| b.is_ascii_alphanumeric() || b"-._~/%".contains(&b)), "{target}");
        let mut bytes = Vec::new();
        let mut rest = target.as_bytes();
        while let Some((&b, tail)) = rest.split_first() {
            if b == b'%' {
                bytes.push(u8::from_str_radix(std::str::from_utf8(&tail[..2]).unwrap(), 16).unwrap());
                rest = &tail[2..];
            } else {
                bytes.push(b);
                rest = tail;
            }
        }
        let decoded = String::from_utf8(bytes).unwrap();
        assert!(dir.join("report").join(&decoded).is_file(), "broken link {target} ({decoded})");
        links += 1;
    }
    assert_eq!(links, names.len(), "a freshly blessed case shows its actual frame");
    // The API holds a golden's name to the same rule, before anything is read or written.
    let goldens = Goldens::with(dir.join("api"), dir.join("api-out"), Bless::WhereWrong);
    let f = frame(4, 4, |_, _| [1, 2, 3, 255]);
    for bad in ["../escaped", "..", "", "a\\b"] {
        match goldens.check(bad, &f, &raster()) {
            Err(HarnessError::Name(e)) => assert_eq!(e.name, bad),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    let e = goldens.check("../escaped", &f, &raster()).unwrap_err().to_string();
    assert!(e.starts_with("golden \"../escaped\" cannot be a file name: it holds '/'"), "{e}");
    assert!(!dir.join("api").exists() && !dir.join("api-out").exists() && !dir.join("escaped.png").exists());
    assert!(matches!(goldens.check("Kamera ü", &f, &raster()), Ok(Check { outcome: Outcome::Blessed { .. }, .. })));
    assert!(dir.join("api/Kamera ü.png").is_file());
}

#[test]
fn the_report_lists_every_case_with_working_links() {
    let (dir, manifest_path) = suite_folder("report");
    let manifest = load_manifest(&manifest_path).unwrap();
    run_suite(&manifest, &options(&dir, true)).unwrap();
    std::fs::remove_file(dir.join("bright.png")).unwrap();
    let summary = run_suite(&manifest, &options(&dir, false)).unwrap();
    let html = std::fs::read_to_string(&summary.report).unwrap();
    for case in &manifest.cases {
        assert!(html.contains(&format!("id=\"{}\"", case.name)), "{} is not in the report", case.name);
    }
    // Worst first: the missing case comes before the passing ones.
    assert!(html.find("id=\"bright\"").unwrap() < html.find("id=\"plain\"").unwrap());
    let mut links = 0;
    for part in html.split("src=\"").skip(1) {
        let target = &part[..part.find('"').unwrap()];
        assert!(dir.join("report").join(target).exists(), "broken link {target}");
        links += 1;
    }
    // plain and dim: expected, actual, difference; bright: the candidate.
    assert_eq!(links, 3 + 3 + 1);
    chromium_shows_the_report(&summary.report);
}

/// Opens the report in Debian's Chromium, headless, and checks that the screenshot shows the
/// images (the quad's lit gray, not only page white and text). Without Chromium: a note, or a
/// failure where CI is set.
fn chromium_shows_the_report(report: &Path) {
    let chromium = Path::new("/usr/bin/chromium");
    if !chromium.exists() {
        // .ci/run installs it, so CI always opens the report.
        common::skip("/usr/bin/chromium is not installed: the report is not opened in a browser");
        return;
    }
    let dir = temp_dir("chromium");
    let shot = dir.join("shot.png");
    let status = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
        ])
        .args(["--disable-component-update", "--disable-sync", "--window-size=1000,1200"])
        .arg(format!("--user-data-dir={}", dir.join("profile").display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", report.canonicalize().unwrap().display()))
        .output()
        .expect("run chromium");
    assert!(shot.exists(), "no screenshot: {}", String::from_utf8_lossy(&status.stderr));
    let img = image::open(&shot).unwrap().to_rgb8();
    // The quad's pixels: a mid gray (the lit white quad, sRGB) in a block, which the page's own
    // white, black text and colored badges do not have in such numbers.
    let gray = img.pixels().filter(|p| p[0] > 150 && p[0] < 235 && p[0] == p[1] && p[1] == p[2]).count();
    assert!(gray > 2000, "the screenshot shows no images ({gray} image-gray pixels)");
}

#[test]
fn the_api_fails_with_the_verdict_and_the_artifacts() {
    let dir = temp_dir("api");
    let goldens = Goldens::with(dir.join("goldens"), dir.join("out"), Bless::Never);
    let a = frame(8, 8, |_, _| [10, 20, 30, 255]);
    // Missing: the candidate is written where the suite's report puts a case's frame, the golden
    // is not.
    match goldens.check("case", &a, &raster()).unwrap() {
        Check { outcome: Outcome::Missing, artifacts, .. } => assert_eq!(artifacts, [dir.join("out/case/actual.png")]),
        other => panic!("{other:?}"),
    }
    assert!(dir.join("out/case/actual.png").is_file());
    assert!(!goldens.path("case").exists());
    // A policy for missing goldens writes it; a different frame then fails, with its three
    // artifacts named as the suite names them, and that policy leaves the failing golden alone.
    let where_missing = Goldens::with(dir.join("goldens"), dir.join("out"), Bless::WhereMissing);
    assert!(matches!(where_missing.check("case", &a, &raster()).unwrap().outcome, Outcome::Blessed { .. }));
    assert!(goldens.path("case").exists());
    let b = frame(8, 8, |_, _| [200, 20, 30, 255]);
    for goldens in [&goldens, &where_missing] {
        match goldens.check("case", &b, &raster()).unwrap() {
            Check { outcome: Outcome::Failed(report), artifacts, .. } => {
                assert!(!report.passed());
                let names: Vec<_> = artifacts.iter().map(|p| p.strip_prefix(dir.join("out/case")).unwrap()).collect();
                assert_eq!(names, [Path::new("actual.png"), Path::new("expected.png"), Path::new("diff.png")]);
                assert!(artifacts.iter().all(|p| p.exists()));
            }
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(read_golden(&goldens.path("case"), ColorFormat::Srgb8).unwrap(), a, "a failing golden was rewritten");
    let panic = std::panic::catch_unwind(|| goldens.assert("case", &b, &raster())).unwrap_err();
    let message = panic.downcast_ref::<String>().unwrap();
    let diff = dir.join("out/case/diff.png").display().to_string();
    assert!(message.contains("FAIL") && message.contains(&diff) && message.contains("HALFWAY_BLESS=1"), "{message}");
    // An unreadable golden is an outcome the assertion names, not a crash.
    std::fs::write(dir.join("goldens/broken.png"), b"garbage").unwrap();
    let panic = std::panic::catch_unwind(|| goldens.assert("broken", &b, &raster())).unwrap_err();
    let message = panic.downcast_ref::<String>().unwrap();
    assert!(message.contains("the golden cannot be read"), "{message}");
    goldens.assert("case", &a, &raster());
}

fn halfway_cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_halfway")).args(args).output().unwrap()
}

#[test]
fn compare_exits_0_1_or_2_and_writes_the_diff() {
    let dir = temp_dir("compare");
    let (a, b, c) = (dir.join("a.png"), dir.join("b.png"), dir.join("c.png"));
    write_golden(&a, &frame(8, 8, |_, _| [100, 100, 100, 255])).unwrap();
    write_golden(&b, &frame(8, 8, |x, y| if (x, y) == (4, 4) { [110, 100, 100, 255] } else { [100, 100, 100, 255] }))
        .unwrap();
    write_golden(&c, &frame(9, 8, |_, _| [0, 0, 0, 255])).unwrap();
    let run = halfway_cli(&["compare", a.to_str().unwrap(), a.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stdout));
    let diff = dir.join("diff.png");
    let run = halfway_cli(&["compare", b.to_str().unwrap(), a.to_str().unwrap(), "--diff", diff.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stdout).starts_with("FAIL"));
    let heat = image::open(&diff).unwrap().to_rgba8();
    assert_ne!(heat.get_pixel(4, 4), heat.get_pixel(0, 0), "the changed pixel shows in the heatmap");
    assert_eq!(
        halfway_cli(&["compare", b.to_str().unwrap(), a.to_str().unwrap(), "--budget-pixels", "1"]).status.code(),
        Some(0)
    );
    assert_eq!(
        halfway_cli(&["compare", b.to_str().unwrap(), a.to_str().unwrap(), "--mask", "3,3,6,6"]).status.code(),
        Some(0)
    );
    let run = halfway_cli(&["compare", c.to_str().unwrap(), a.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("sizes differ"), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(halfway_cli(&["compare", "/nope.png", a.to_str().unwrap()]).status.code(), Some(2));
    // A neighborhood of four billion pixels once never returned. Now it is refused before any
    // work, which needs no clock to show: the command line refuses it while parsing its options,
    // before it opens a file (these do not exist), and the library before it reads a sample
    // (these frames hold none). Any radius it accepts is at most MAX_NEIGHBORHOOD.
    let absent = dir.join("absent.png");
    let absent = absent.to_str().unwrap();
    let run = halfway_cli(&["compare", absent, absent, "--neighbourhood", "4000000000"]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("--neighborhood") && !err.contains("absent.png"), "refused after opening a file: {err}");
    let too_wide = (Tolerance::MAX_NEIGHBORHOOD + 1).to_string();
    assert_eq!(halfway_cli(&["compare", absent, absent, "--neighborhood", &too_wide]).status.code(), Some(2));
    let hollow = Frame { color: Color::Srgb8(Vec::new()), ..frame(8, 8, |_, _| [0; 4]) };
    let wide = Tolerance { neighborhood: 4_000_000_000, ..Tolerance::EXACT };
    assert_eq!(compare(&hollow, &hollow, &wide).unwrap_err(), CompareError::Neighborhood(4_000_000_000));
    // The widest allowed is a comparison like any other.
    let golden = read_golden(&a, ColorFormat::Srgb8).unwrap();
    let widest = Tolerance { neighborhood: Tolerance::MAX_NEIGHBORHOOD, ..Tolerance::EXACT };
    assert!(compare(&golden, &golden, &widest).unwrap().passed());
}

#[test]
fn halfway_golden_exits_1_on_failures_and_blesses_on_request() {
    let (dir, manifest) = suite_folder("cli-golden");
    let report = dir.join("cli-report");
    let m = manifest.to_str().unwrap();
    let r = report.to_str().unwrap();
    let run = halfway_cli(&["golden", m, "--report", r, "-q"]);
    assert_eq!(run.status.code(), Some(1), "{}", String::from_utf8_lossy(&run.stdout));
    assert!(String::from_utf8_lossy(&run.stdout).contains("3 failed or missing"));
    assert!(report.join("index.html").exists());
    assert_eq!(halfway_cli(&["golden", m, "--report", r, "--bless", "-q"]).status.code(), Some(0));
    assert_eq!(halfway_cli(&["golden", m, "--report", r, "-q"]).status.code(), Some(0));
    // One case at a time, or more than there are cases: the same verdicts.
    for jobs in ["1", "5"] {
        let run = halfway_cli(&["golden", m, "--report", r, "--jobs", jobs]);
        assert_eq!(run.status.code(), Some(0), "--jobs {jobs}: {}", String::from_utf8_lossy(&run.stderr));
        assert!(String::from_utf8_lossy(&run.stdout).contains("3 cases: 3 passed"));
    }
    let run = halfway_cli(&["golden", m, "--report", r, "--jobs", "0"]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("--jobs"), "{}", String::from_utf8_lossy(&run.stderr));
    let missing = dir.join("nope.json");
    let run = halfway_cli(&["golden", missing.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("nope.json: cannot read the file"));
}

#[test]
fn goldens_are_held_tightly() {
    // A frame against its own golden: the same frame passes; a golden 1 or 2 levels off
    // everywhere, or 8 levels off in a 4×4 block, fails. (The GPU-versus-CPU tolerance, 8 levels
    // for textures, would let all of these through; it is for the second opinion only.)
    let scene = load_gltf(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/spheres.gltf"), &ImportOptions::default())
        .unwrap()
        .scene;
    let view = View::new(scene.cameras[0].clone(), 128, 72);
    let cpu = CpuRenderer::new();
    let frame = cpu.render(&cpu.prepare(&scene).unwrap(), &view).unwrap();
    let tight = halfway::golden::SAME_RENDERER_8BIT;
    assert!(compare(&frame, &frame, &tight).unwrap().passed());
    let shifted = |f: &dyn Fn(u32, u32) -> i32| {
        let Color::Srgb8(bytes) = &frame.color else { panic!() };
        let mut out = bytes.clone();
        for (i, b) in out.iter_mut().enumerate() {
            let (p, c) = (i / 4, i % 4);
            if c < 3 {
                *b = (*b as i32 + f(p as u32 % 128, p as u32 / 128)).clamp(0, 255) as u8;
            }
        }
        Frame { color: Color::Srgb8(out), ..frame.clone() }
    };
    for (what, golden) in [
        ("1 level everywhere", shifted(&|_, _| 1)),
        ("2 levels everywhere", shifted(&|_, _| 2)),
        (
            "8 levels in a 4x4 block",
            shifted(&|x, y| if (60..64).contains(&x) && (30..34).contains(&y) { 8 } else { 0 }),
        ),
    ] {
        let report = compare(&frame, &golden, &tight).unwrap();
        assert!(!report.passed(), "{what} passed: {report}");
        let loose = halfway::golden::GPU_VS_REFERENCE_TEXTURED_8BIT;
        if what != "2 levels everywhere" {
            assert!(
                compare(&frame, &golden, &loose).unwrap().passed(),
                "{what}: the loose tolerance would let it pass"
            );
        }
    }
    // halfway's own suite holds every case to it.
    let manifest = load_manifest(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/manifest.json")).unwrap();
    for case in &manifest.cases {
        assert_eq!(case.tolerance, tight, "{}", case.name);
    }
}
