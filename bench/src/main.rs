//! `halfway-bench`: the figures we steer by, measured the same way every time, side by side in
//! one run, so that a change is judged by a ratio. A program of its own on halfway's public API
//! (the product holds no benchmark machinery), which times the `halfway` command beside it.
//!
//! Sections: cold start of `halfway render` (child processes), the first picture of a new scene
//! and a cold start phase by phase, the golden suite cold and warm, the two tiers of pipelines,
//! steady state of a turntable with readback on generated meshes (2 k, 100 k, 1 M triangles) ×
//! lights (1, 8, 64) × sizes (512², 1024², 1920×1080) against its floors (`floors.rs`: the same
//! scene unlit; a clear and readback alone), the CPU reference on the smaller cases, import and
//! upload, the import of the largest textured samples by phase, animated models posed at a
//! changing time against the same at rest, peak memory per mesh size (child processes), and
//! batches of views and of new scenes. `--smoke` runs the smallest of each in seconds, for CI;
//! `--peer-turntable`, `--peer-new-objects`, `--imports`, `--real-models`, `--vtk`, `--shadows`, `--golden`
//! and `--soak` run instead of the sections.
//!
//! Exit codes: 0 success, 2 error (with one line on stderr saying what is wrong).

mod args;
mod batch;
mod first;
mod floors;
mod imports;
mod instances;
mod measure;
mod memory;
mod paths;
mod peer;
mod posed;
mod real;
mod sections;
mod tiers;
mod variants;
mod views;

use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use halfway::GpuRenderer;
use serde_json::{Value, json};

use args::BenchArgs;
use sections::{Bench, plan};

fn main() -> ExitCode {
    args::record_start_environment();
    let args = BenchArgs::parse();
    // SAFETY: first thing in main, before any thread exists. A quiet Vulkan loader, and with
    // --no-cache nothing compiled on disk, the driver's cache included; undone when dropped.
    let _driver = unsafe { halfway::DriverEnvironment::prepare(&args.adapter.options()) };
    args::set_adapter_flags(&args.adapter);
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("halfway-bench: error: {}", message(&e));
            ExitCode::from(2)
        }
    }
}

fn run(args: &BenchArgs) -> Result<()> {
    let gpu_options = args.adapter.options();
    if let Some(spec) = &args.worker {
        return memory::worker(spec, &gpu_options);
    }
    if let Some(spec) = &args.cold_worker {
        return first::cold_worker(spec);
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let profile = if cfg!(debug_assertions) { "dev (debug assertions on)" } else { "release" };
    if let Some(files) = &args.imports {
        // The importer alone: no adapter is made.
        println!("halfway-bench --imports: {profile} build; {cores} cores; {}", std::env::consts::OS);
        let files = if files.is_empty() { imports::default_files(false) } else { files.clone() };
        let out =
            json!({"profile": profile, "cores": cores, "imports": imports::imports(&files, args.rounds as usize)?});
        return write_json(args, &out);
    }
    let renderer = GpuRenderer::new(&gpu_options)?;
    if let Some(frames) = args.soak {
        return memory::soak(&renderer, frames);
    }
    let adapter = renderer.context().adapter_summary().map_or_else(|| "unknown".into(), |a| a.to_string());
    println!(
        "halfway-bench{}: {adapter}; {profile} build; {cores} cores; {}",
        if args.smoke { " --smoke" } else { "" },
        std::env::consts::OS
    );
    let mut out = json!({"adapter": adapter, "profile": profile, "cores": cores, "smoke": args.smoke, "samples": 1});
    if let Some(dir) = &args.peer_turntable {
        let size = args.size.unwrap_or((1024, 1024));
        let (three, rounds) = (args.three.as_deref(), args.rounds);
        out["peer_turntable"] = if args.shadows {
            peer::peer_turntable_shadowed(&renderer, dir, three, size, rounds)?
        } else {
            peer::peer_turntable(&renderer, dir, three, size, rounds)?
        };
        return write_json(args, &out);
    }
    if args.shadows {
        let halfway = paths::halfway_exe()?;
        let tmp = std::env::temp_dir().join(format!("halfway-bench-{}", std::process::id()));
        std::fs::create_dir_all(&tmp)?;
        let (side, runs) = if args.smoke { (64, 1) } else { (1024, 5) };
        out["first_picture"] = first::first_picture(&halfway, &tmp, side, runs)?;
        out["cold_breakdown_shadowed"] = first::cold_breakdown(&paths::this_exe()?, &tmp, side, runs, true)?;
        let _ = std::fs::remove_dir_all(&tmp);
        return write_json(args, &out);
    }
    if let Some(dir) = &args.peer_new_objects {
        let sizes = args.size.map_or_else(|| vec![(256, 256), (1024, 1024)], |s| vec![s]);
        let tmp = std::env::temp_dir().join(format!("halfway-bench-{}", std::process::id()));
        let (three, objects) = (args.three.as_deref(), args.objects as usize);
        out["peer_new_objects"] = peer::new_objects(&gpu_options, dir, three, &sizes, objects, args.rounds, &tmp)?;
        let _ = std::fs::remove_dir_all(&tmp);
        return write_json(args, &out);
    }
    if args.instances {
        let size = args.size.unwrap_or((512, 512));
        out["instances"] = instances::instances(&renderer, &[1_000, 10_000], size, 20)?;
        out["views"] = views::views(&renderer, 100, args.size.unwrap_or((256, 256)), 5)?;
        return write_json(args, &out);
    }
    // Found before the first section, so that a missing `halfway` fails at once.
    let halfway = paths::halfway_exe()?;
    if args.golden {
        let tmp = std::env::temp_dir().join(format!("halfway-bench-{}", std::process::id()));
        std::fs::create_dir_all(&tmp)?;
        out["golden_suite"] = first::golden_suite(&halfway, &tmp, args.rounds as usize)?;
        let _ = std::fs::remove_dir_all(&tmp);
        return write_json(args, &out);
    }
    if args.real_models.is_some() || args.vtk.is_some() {
        let tmp = std::env::temp_dir().join(format!("halfway-bench-{}", std::process::id()));
        std::fs::create_dir_all(&tmp)?;
        if let Some(root) = &args.real_models {
            let size = args.size.unwrap_or((512, 512));
            out["real_models"] = real::real_models(&halfway, root, args.three.as_deref(), size, args.rounds, &tmp)?;
        }
        if let Some(python) = &args.vtk {
            let size = args.size.unwrap_or((1024, 1024));
            out["vtk_cold"] = real::vtk_cold(&halfway, python, size, args.rounds, &tmp)?;
        }
        let _ = std::fs::remove_dir_all(&tmp);
        return write_json(args, &out);
    }
    println!("frames: 1 sample per pixel, sRGB 8-bit; cold starts: `halfway render` as it defaults (4 samples)");
    let tmp = std::env::temp_dir().join(format!("halfway-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp)?;
    let b = Bench { plan: plan(args.smoke, args.frames), renderer, halfway, this: paths::this_exe()?, tmp };

    out["cold_start"] = b.cold_start()?;
    let (side, runs) = if args.smoke { (64, 1) } else { (1024, 5) };
    out["first_picture"] = first::first_picture(&b.halfway, &b.tmp, side, runs)?;
    out["cold_breakdown"] = first::cold_breakdown(&b.this, &b.tmp, side, runs, false)?;
    if !args.smoke {
        out["golden_suite"] = first::golden_suite(&b.halfway, &b.tmp, 1)?;
    }
    let (meshes, size, frames) =
        if args.smoke { (vec![2_000], (64, 64), 2) } else { (vec![2_000, 100_000, 1_000_000], (1024, 1024), 20) };
    out["tiers"] = tiers::tiers(&b.renderer, &meshes, &[1, 8], size, frames)?;
    let steady = b.steady_state()?;
    if let Some(scaling) = b.light_scaling(&steady) {
        out["light_scaling"] = scaling;
    }
    out["cpu_reference"] = b.cpu_reference(&steady)?;
    out["steady_state"] = Value::Array(steady);
    out["import"] = b.import_and_upload()?;
    out["imports"] = imports::imports(&imports::default_files(args.smoke), if args.smoke { 1 } else { 7 })?;
    let posed_size = if args.smoke { (64, 64) } else { (1024, 1024) };
    out["posed"] = posed::posed(&b.renderer, posed_size, if args.smoke { 2 } else { 30 })?;
    let (counts, frames) = if args.smoke { (vec![100], 2) } else { (vec![1_000, 10_000], 20) };
    out["instances"] = instances::instances(&b.renderer, &counts, posed_size, frames)?;
    let (count, side, rounds) = if args.smoke { (3, 64, 1) } else { (100, 256, 5) };
    out["views"] = views::views(&b.renderer, count, (side, side), rounds)?;
    out["memory"] = b.memory()?;
    let (views, side) = if args.smoke { (3, 64) } else { (100, 512) };
    out["batch"] = batch::batch(&b.halfway, &b.tmp, views, side)?;
    let (scenes, side) = if args.smoke { (3, 64) } else { (600, 512) };
    out["new_scenes_batch"] = batch::distinct(&b.halfway, &b.tmp, scenes, side)?;
    let _ = std::fs::remove_dir_all(&b.tmp);
    write_json(args, &out)
}

/// `--json FILE`: the figures, written to a temporary file renamed into place, so an earlier
/// file is never left half-overwritten.
fn write_json(args: &BenchArgs, out: &Value) -> Result<()> {
    if let Some(path) = &args.json {
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, format!("{out:#}\n")).with_context(|| format!("{}", tmp.display()))?;
        std::fs::rename(&tmp, path).with_context(|| format!("{}", path.display()))?;
        println!("\nwrote {}", path.display());
    }
    Ok(())
}

/// The message of `error` and its causes, each said once: `a: b: c` (library errors already
/// name their cause in their own text, and anyhow's `{:#}` would repeat it after them).
fn message(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
    }
    text
}
