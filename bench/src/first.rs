//! The first picture of a new scene, as users meet it: `halfway render` of a scene never
//! rendered before against the same command on a scene it has rendered and on the CPU
//! reference; where a cold start's time goes, phase by phase; and the golden suite, cold and
//! warm. Each in child processes, alternating, the figure a median.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use halfway::wgpu;
use halfway::{GpuContext, GpuOptions, GpuRenderer, ImportOptions, View, ViewSpec, defaults, load_gltf, write_png};
use serde_json::{Value, json};

use crate::args::{adapter_flags, measured_command};
use crate::batch::run_with_peak;
use crate::measure::median;
use crate::paths::{repository, spheres};
use crate::variants::{gltf_variant, salt};

/// Runs `exe` with `args` (and `env`), the wall time in ms; an error with its stderr if it fails.
fn timed(exe: &Path, args: &[&str], env: &[(&str, &Path)]) -> Result<f64> {
    let mut cmd = measured_command(exe);
    cmd.args(args).args(adapter_flags());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let t = Instant::now();
    let out = cmd.output()?;
    let ms = t.elapsed().as_secs_f64() * 1e3;
    if !out.status.success() {
        bail!("halfway {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(ms)
}

/// `halfway render` at `side`², of a scene with fresh material values each run, against the
/// same file rendered again, against `--backend cpu` on it, and against `--shadows all` on
/// another file of fresh values (every light casting: spheres.gltf's sun, point and spot, five
/// 2048² maps: the point light's cube draws three faces).
pub fn first_picture(exe: &Path, tmp: &Path, side: u32, runs: usize) -> Result<Value> {
    println!(
        "\nfirst picture: halfway render of assets/spheres.gltf with material colors never rendered before, \
         {side}x{side}, process start to PNG written ({runs} runs, alternating)"
    );
    let size = format!("{side}x{side}");
    let png = tmp.join("first.png");
    let png = png.to_str().context("a temporary path")?;
    let (mut new, mut seen, mut cpu, mut shadowed) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let salt = salt();
    for run in 0..runs {
        let file = tmp.join(format!("fresh-{run}.gltf"));
        gltf_variant(&spheres(), &file, salt, 2 * run as u64)?;
        let other = tmp.join(format!("fresh-shadowed-{run}.gltf"));
        gltf_variant(&spheres(), &other, salt, 2 * run as u64 + 1)?;
        let (file, other) = (file.to_str().context("a temporary path")?, other.to_str().context("a temporary path")?);
        let args = |file, backend| ["render", file, "-o", png, "--size", &size, "-q", "--backend", backend];
        // Alternating which of the two never-rendered files goes first.
        let shadowed_args = [&args(other, "gpu")[..], &["--shadows", "all"]].concat();
        if run % 2 == 1 {
            shadowed.push(timed(exe, &shadowed_args, &[])?);
        }
        new.push(timed(exe, &args(file, "gpu"), &[])?);
        if run % 2 == 0 {
            shadowed.push(timed(exe, &shadowed_args, &[])?);
        }
        seen.push(timed(exe, &args(file, "gpu"), &[])?);
        cpu.push(timed(exe, &args(file, "cpu"), &[])?);
    }
    let (new, seen, cpu, shadowed) = (median(new), median(seen), median(cpu), median(shadowed));
    println!("  never rendered:    {new:7.0} ms");
    println!("  rendered before:   {seen:7.0} ms   never ÷ before {:.2}", new / seen);
    println!("  --backend cpu:     {cpu:7.0} ms   gpu ÷ cpu {:.2}", new / cpu);
    println!("  --shadows all:     {shadowed:7.0} ms   shadowed ÷ never rendered {:.2}", shadowed / new);
    Ok(json!({"size": side, "runs": runs, "new_ms": new, "seen_ms": seen, "cpu_ms": cpu, "shadowed_ms": shadowed,
              "new_over_seen": new / seen, "new_over_cpu": new / cpu, "shadowed_over_new": shadowed / new}))
}

/// The child process of the cold-start breakdown: `SCENE:SIDE[:shadows]`; prints one JSON line
/// of the phases' milliseconds, from this function's start.
pub fn cold_worker(spec: &str) -> Result<()> {
    let start = Instant::now();
    let (spec, shadows) = match spec.strip_suffix(":shadows") {
        Some(rest) => (rest, true),
        None => (spec, false),
    };
    let (file, side) = spec.rsplit_once(':').context("--cold-worker takes SCENE:SIDE[:shadows]")?;
    let side: u32 = side.parse().context("--cold-worker: a size")?;
    let mut phases = Vec::new();
    let mut mark = |name: &str, t: &mut Instant| {
        phases.push((name.to_string(), t.elapsed().as_secs_f64() * 1e3));
        *t = Instant::now();
    };
    let mut t = Instant::now();
    let desc = wgpu::InstanceDescriptor::new_without_display_handle();
    let instance = wgpu::Instance::new(desc);
    mark("instance", &mut t);
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let best = halfway::list_adapters(None).into_iter().next().context("no adapter")?;
    let adapter = adapters.into_iter().find(|a| a.get_info().name == best.name).context("the adapter is gone")?;
    mark("adapter", &mut t);
    let desc = wgpu::DeviceDescriptor {
        label: Some("halfway"),
        required_features: adapter.features() & wgpu::Features::PIPELINE_CACHE,
        required_limits: adapter.limits(),
        ..Default::default()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc))?;
    mark("device", &mut t);
    let renderer = GpuRenderer::with_options(
        GpuContext::from_device(device, queue, Some(adapter.get_info())),
        &GpuOptions::default(),
    )?;
    mark("renderer (layouts, pipeline cache)", &mut t);
    let imported = load_gltf(file, &ImportOptions::default())?;
    let mut scene = imported.scene;
    let mut view = View::resolve(&scene, &ViewSpec::default().with_size(Some((side, side))))?;
    defaults::light_if_unlit(&mut scene, &view.camera);
    view.samples = 4;
    mark("import", &mut t);
    let prepared = renderer.prepare(&scene)?;
    mark("upload", &mut t);
    if shadows {
        // The maps' passes and the shadowed pipelines on their own: a view of one pixel, whose
        // own drawing costs nothing, draws every map (kept for the picture's view).
        let mut tiny = view.clone();
        (tiny.width, tiny.height, tiny.samples) = (1, 1, 1);
        tiny.shadows = halfway::Shadows::of(halfway::ShadowLights::All);
        std::hint::black_box(renderer.render(&prepared, &tiny)?);
        mark("shadow maps (their pipelines, compile, passes), 1×1", &mut t);
        view.shadows = tiny.shadows;
    }
    let frame = renderer.render(&prepared, &view)?;
    mark("first frame (pipelines, compile, draw, readback)", &mut t);
    std::hint::black_box(renderer.render(&prepared, &view)?);
    mark("a second frame (draw, readback)", &mut t);
    let png = std::env::temp_dir().join(format!("halfway-cold-{}.png", std::process::id()));
    write_png(&frame, &png, frame.color.format())?;
    mark("PNG encode and write", &mut t);
    let _ = std::fs::remove_file(&png);
    drop(prepared);
    drop(renderer);
    mark("drop (the pipeline cache written)", &mut t);
    let total = start.elapsed().as_secs_f64() * 1e3;
    println!("{}", json!({"phases": phases, "total_ms": total}));
    Ok(())
}

/// Where a cold start's time goes: `cold_worker` in a fresh process, `runs` times with the
/// driver's shader cache as a user's machine has it, and once with an empty one.
pub fn cold_breakdown(exe: &Path, tmp: &Path, side: u32, runs: usize, shadows: bool) -> Result<Value> {
    println!(
        "\ncold start, phase by phase: assets/spheres.gltf at {side}x{side}, 4 samples{}, in a fresh process \
         (median of {runs}; and once with the driver's shader cache empty)",
        if shadows { ", every light casting" } else { "" }
    );
    let spec = format!("{}:{side}{}", spheres().display(), if shadows { ":shadows" } else { "" });
    let run = |cache_home: Option<&Path>| -> Result<(f64, Value)> {
        let mut cmd = Command::new(exe);
        cmd.args(["--cold-worker", &spec]).args(adapter_flags());
        if std::env::var_os("GALLIVM_PERF").is_none() {
            // What `halfway render` of one such view sets (this worker makes its instance
            // itself): the exact sampling path, compiled without LLVM's optimization passes.
            cmd.env("GALLIVM_PERF", "no_aos_sampling,nopt");
        }
        if let Some(home) = cache_home {
            cmd.env("XDG_CACHE_HOME", home);
        }
        let t = Instant::now();
        let out = cmd.output()?;
        let wall = t.elapsed().as_secs_f64() * 1e3;
        if !out.status.success() {
            bail!("the cold-start worker failed: {}", String::from_utf8_lossy(&out.stderr));
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text.lines().rev().find(|l| l.starts_with('{')).context("the worker printed no JSON")?;
        Ok((wall, serde_json::from_str(line)?))
    };
    run(None)?; // the driver's cache as it will be for the runs below
    let mut warm = Vec::new();
    for _ in 0..runs {
        warm.push(run(None)?);
    }
    let empty = tmp.join("cold-cache");
    let _ = std::fs::remove_dir_all(&empty);
    let cold = run(Some(&empty))?;
    let phase_names: Vec<String> = cold.1["phases"]
        .as_array()
        .map(|p| p.iter().filter_map(|x| x[0].as_str().map(String::from)).collect())
        .unwrap_or_default();
    let phase = |v: &Value, i: usize| v["phases"][i][1].as_f64().unwrap_or(f64::NAN);
    let mut rows = Vec::new();
    println!("  {:<50} {:>10} {:>12}", "phase", "warm ms", "cache empty");
    for (i, name) in phase_names.iter().enumerate() {
        let w = median(warm.iter().map(|(_, v)| phase(v, i)).collect());
        println!("  {name:<50} {w:>10.1} {:>12.1}", phase(&cold.1, i));
        rows.push(json!({"phase": name, "warm_ms": w, "cache_empty_ms": phase(&cold.1, i)}));
    }
    let total = |(wall, v): &(f64, Value)| (*wall, v["total_ms"].as_f64().unwrap_or(f64::NAN));
    let (w_wall, w_in): (Vec<f64>, Vec<f64>) = warm.iter().map(total).unzip();
    let (w_wall, w_in) = (median(w_wall), median(w_in));
    let (c_wall, c_in) = total(&cold);
    println!(
        "  {:<50} {:>10.1} {:>12.1}",
        "process start and exit (the rest of the wall time)",
        w_wall - w_in,
        c_wall - c_in
    );
    println!("  {:<50} {w_wall:>10.1} {c_wall:>12.1}", "wall time");
    rows.push(json!({"phase": "process start and exit", "warm_ms": w_wall - w_in, "cache_empty_ms": c_wall - c_in}));
    Ok(json!({"size": side, "runs": runs, "phases": rows, "wall_warm_ms": w_wall, "wall_cache_empty_ms": c_wall}))
}

/// One round of the golden suite: caches empty (s), warm (s), the peak of the two (KiB).
type SuiteRun = (f64, f64, u64);

/// The golden suite, caches empty then warm, rendered one case at a time (`--jobs 1`) and by
/// the default number of render workers, alternating, `rounds` times: the medians, their ratio
/// and each way's peak resident memory.
pub fn golden_suite(exe: &Path, tmp: &Path, rounds: usize) -> Result<Value> {
    let manifest = repository().join("tests/golden/manifest.json");
    let default = halfway::harness::SuiteOptions::new(tmp).render_workers;
    println!(
        "\ngolden suite: halfway golden tests/golden/manifest.json, caches empty then warm, --jobs 1 \
         alternating with the default ({default} render workers), {rounds} rounds (medians)"
    );
    let report = tmp.join("golden-report");
    let (manifest, report) = (manifest.to_str().context("a path")?, report.to_str().context("a path")?);
    let mut ways: Vec<(usize, Vec<SuiteRun>)> = vec![(1, Vec::new()), (default, Vec::new())];
    for _ in 0..rounds {
        for (jobs, runs) in &mut ways {
            let home = tmp.join(format!("golden-cache-{jobs}"));
            let _ = std::fs::remove_dir_all(&home);
            let args: Vec<String> =
                ["golden", manifest, "--report", report, "-q", "--jobs", &jobs.to_string()].map(String::from).into();
            let (cold, cold_peak) = run_with_peak(exe, &args, &[("XDG_CACHE_HOME", &home)])?;
            let (warm, warm_peak) = run_with_peak(exe, &args, &[("XDG_CACHE_HOME", &home)])?;
            runs.push((cold, warm, cold_peak.max(warm_peak)));
        }
    }
    let mut rows = Vec::new();
    for (jobs, runs) in &ways {
        let cold = median(runs.iter().map(|r| r.0).collect());
        let warm = median(runs.iter().map(|r| r.1).collect());
        let peak = runs.iter().map(|r| r.2).max().unwrap_or(0);
        println!("  --jobs {jobs}: caches empty {cold:.2} s, warm {warm:.2} s, peak {:.0} MiB", peak as f64 / 1024.0);
        rows.push((*jobs, cold, warm, peak));
    }
    let (one, many) = (rows[0], rows[1]);
    println!("  {default} workers ÷ 1: caches empty {:.2}, warm {:.2}", many.1 / one.1, many.2 / one.2);
    let row = |(jobs, cold, warm, peak): (usize, f64, f64, u64)| json!({"jobs": jobs, "cold_s": cold, "warm_s": warm, "peak_kib": peak});
    Ok(json!({"rounds": rounds, "ways": [row(one), row(many)],
              "cold_ratio": many.1 / one.1, "warm_ratio": many.2 / one.2}))
}
