//! `halfway golden` and `halfway compare`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use halfway::golden::{
    Bless, Budget, FlipTolerance, Status, Tolerance, compare as compare_frames, heatmap, read_golden,
};
use halfway::harness::{SuiteOptions, load_manifest, run_suite};
use halfway::{Color, ColorFormat, Frame, write_png};

use super::args::{CompareArgs, GoldenArgs, ToleranceArgs};

/// The tolerance the options state.
pub fn tolerance(args: &ToleranceArgs) -> Tolerance {
    Tolerance {
        threshold: args.threshold,
        relative: 0.0,
        neighborhood: args.neighborhood,
        edge_contrast: args.edge_contrast,
        depth: 0.0,
        mean: args.mean.unwrap_or(f32::INFINITY),
        budget: args.budget_pixels.map_or(Budget::Fraction(args.budget), Budget::Pixels),
        psnr: args.psnr,
        flip: (args.flip_mean.is_some() || args.flip_percentile.is_some()).then(|| FlipTolerance {
            mean: args.flip_mean,
            percentile: args.flip_percentile,
            ..FlipTolerance::default()
        }),
        masks: args.masks.clone(),
    }
}

pub fn compare(args: CompareArgs) -> Result<ExitCode> {
    let actual = read_golden(&args.actual, ColorFormat::Srgb8)?;
    let expected = read_golden(&args.expected, ColorFormat::Srgb8)?;
    let report = compare_frames(&actual, &expected, &tolerance(&args.tolerance))?;
    if let Some(path) = &args.diff {
        let heat = Frame { color: Color::Srgb8(heatmap(&actual, &expected)), depth: None, ..expected.clone() };
        write_png(&heat, path, ColorFormat::Srgb8)?;
    }
    println!("{report}");
    Ok(ExitCode::from(if report.passed() { 0 } else { 1 }))
}

pub fn golden(args: GoldenArgs) -> Result<ExitCode> {
    let manifest = load_manifest(&args.manifest)?;
    let stem = args.manifest.file_stem().map_or_else(|| "suite".into(), |s| s.to_string_lossy().into_owned());
    let report_dir = args.report.unwrap_or_else(|| PathBuf::from("target/halfway-golden").join(stem));
    let mut options = SuiteOptions::new(report_dir)
        .with_bless(Bless::requested(args.bless))
        .with_progress(!args.quiet)
        .with_gpu(args.adapter.options());
    if let Some(jobs) = args.jobs {
        options = options.with_render_workers(jobs as usize);
    }
    let summary = run_suite(&manifest, &options).context("the suite could not run")?;
    if !args.quiet {
        for c in &summary.cases {
            if c.status != Status::Pass {
                println!("{:8} {}: {}", format!("{:?}", c.status).to_lowercase(), c.name, c.verdict);
            }
        }
    }
    if summary.failed() > 0 && summary.llvmpipe_sampling == Some(halfway::LlvmpipeSampling::Fast) {
        eprintln!(
            "halfway: note: llvmpipe rendered with its fast texture sampling (GALLIVM_PERF is set without \
             no_aos_sampling); goldens rendered on its exact path differ where textures are minified"
        );
    }
    let passed = summary.cases.iter().filter(|c| c.status == Status::Pass).count();
    println!(
        "{} cases: {passed} passed, {} failed or missing, {} errors; report: {}",
        summary.cases.len(),
        summary.failed(),
        summary.errors(),
        summary.report.display()
    );
    Ok(ExitCode::from(summary.exit_code()))
}
