//! `halfway bench`: the figures we steer by, measured the same way every time, side by side in
//! one run, so that a change is judged by a ratio.
//!
//! Sections: cold start of `halfway render` (child processes), steady state of a turntable with
//! readback on generated meshes (2 k, 100 k, 1 M triangles) × lights (1, 8, 64) × sizes (512²,
//! 1024², 1920×1080), its floors (the same with one flat color; a clear and readback alone), the
//! CPU reference on the smaller cases, import and upload, animated models posed at a changing
//! time against the same at rest, and peak memory per mesh size (child processes). `--smoke` runs the smallest of each in seconds, for CI.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use glam::{Mat4, Vec3};
use halfway::{
    Attenuation, Camera, CpuRenderer, Floor, GpuOptions, GpuRenderer, ImportOptions, Light, Material, Scene, View,
    defaults, load_gltf, shapes, write_gltf,
};
use serde_json::{Value, json};

use super::args::BenchArgs;

mod batch;
mod first;
mod peer;
mod posed;
mod tiers;
mod variants;

/// A sphere of about `triangles` triangles with `lights` point lights around it.
fn scene(triangles: usize, lights: usize) -> Scene {
    // uv_sphere(s, s) has 2 s (s − 1) triangles.
    let s = ((triangles as f64 / 2.0).sqrt().round() as u32).max(4);
    let mut scene = Scene::new();
    scene.ambient = Vec3::splat(0.05);
    let m = scene.add_material(Material::plastic(Vec3::new(0.8, 0.3, 0.2)));
    let mesh = scene.add_mesh(shapes::uv_sphere(1.0, s, s, m));
    scene.add_instance(mesh, Mat4::IDENTITY);
    for i in 0..lights {
        let a = i as f32 / lights as f32 * std::f32::consts::TAU;
        let color = Vec3::new(0.6 + 0.4 * a.cos(), 0.6 + 0.4 * (a + 2.0).cos(), 0.6 + 0.4 * (a + 4.0).cos());
        scene.lights.push(Light::point(
            Vec3::new(3.0 * a.cos(), 1.5, 3.0 * a.sin() + 1.0),
            color * (4.0 / lights as f32),
            Attenuation::new(1.0, 0.1, 0.05),
        ));
    }
    scene
}

fn turntable_view(scene: &Scene, i: usize, width: u32, height: u32) -> View {
    let base = defaults::framing_camera(scene, width as f32 / height as f32);
    let orbit = Mat4::from_rotation_y(i as f32 * 0.05);
    View::new(Camera { world_from_view: orbit * base.world_from_view, ..base }, width, height)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
}

/// Median milliseconds per frame of `frames` turntable views after `warm` unmeasured ones.
fn per_frame(frames: usize, warm: usize, mut render: impl FnMut(usize) -> Result<()>) -> Result<f64> {
    for i in 0..warm {
        render(i)?;
    }
    let mut times = Vec::with_capacity(frames);
    for i in 0..frames {
        let t = Instant::now();
        render(warm + i)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(median(times))
}

/// Resident and peak memory of this process, in KiB (Linux /proc; 0 elsewhere).
fn memory_kib() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// The child process of the memory section: one mesh size, `TRIANGLES:FRAMES`, frames at
/// 1024²; prints the peak and the resident memory after a tenth of the frames and after all.
fn worker(spec: &str, gpu: &GpuOptions) -> Result<()> {
    let (triangles, frames) = spec.split_once(':').context("--worker takes TRIANGLES:FRAMES")?;
    let triangles: usize = triangles.parse().context("--worker: a triangle count")?;
    let frames: usize = frames.parse().context("--worker: a frame count")?;
    let renderer = GpuRenderer::new(gpu)?;
    let scene = scene(triangles, 8);
    let uploaded = renderer.prepare(&scene)?;
    let mut after = Vec::new();
    for i in 0..frames.max(10) {
        std::hint::black_box(renderer.render(&uploaded, &turntable_view(&scene, i, 1024, 1024))?);
        if i + 1 == frames.max(10) / 10 || i + 1 == frames.max(10) {
            after.push(memory_kib().0);
        }
    }
    println!("{} {} {}", memory_kib().1, after[0], after[1]);
    Ok(())
}

struct Plan {
    cold_sizes: Vec<u32>,
    cold_runs: usize,
    meshes: Vec<usize>,
    lights: Vec<usize>,
    sizes: Vec<(u32, u32)>,
    frames: usize,
    cpu_meshes: Vec<usize>,
    cpu_sizes: Vec<(u32, u32)>,
    cpu_frames: usize,
    generated: usize,
    memory_frames: usize,
}

fn plan(smoke: bool, frames: Option<usize>) -> Plan {
    if smoke {
        Plan {
            cold_sizes: vec![64],
            cold_runs: 1,
            meshes: vec![2_000],
            lights: vec![1, 8, 64],
            sizes: vec![(64, 64)],
            frames: frames.unwrap_or(2),
            cpu_meshes: vec![2_000],
            cpu_sizes: vec![(64, 64)],
            cpu_frames: 1,
            generated: 2_000,
            memory_frames: 10,
        }
    } else {
        Plan {
            cold_sizes: vec![512, 1024],
            cold_runs: 7,
            meshes: vec![2_000, 100_000, 1_000_000],
            lights: vec![1, 8, 64],
            sizes: vec![(512, 512), (1024, 1024), (1920, 1080)],
            frames: frames.unwrap_or(10),
            cpu_meshes: vec![2_000, 100_000],
            cpu_sizes: vec![(512, 512), (1024, 1024)],
            cpu_frames: 3,
            generated: 1_000_000,
            memory_frames: 100,
        }
    }
}

fn largest_sample() -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/gltf-samples");
    let mut best: Option<(u64, PathBuf)> = None;
    let mut stack = vec![root];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(dir).ok()?.flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "glb") {
                // A .glb holds everything it needs, so its size is the import's whole input.
                let size = entry.metadata().map(|m| m.len()).unwrap_or(0);
                if best.as_ref().is_none_or(|(s, _)| size > *s) {
                    best = Some((size, p));
                }
            }
        }
    }
    best.map(|(_, p)| p)
}

/// The soak: `frames` frames in one process, cycling through scenes (2 k and 100 k triangles
/// with 8 lights, and a textured Khronos sample where present) and sizes (256², 640×480,
/// 1024², 97×61), each scene uploaded once; prints resident memory at frames 100, 1,000, 10,000
/// and the last. Memory must grow with the scenes, not with the frames.
fn soak(renderer: &GpuRenderer, frames: usize) -> Result<()> {
    let mut scenes = vec![scene(2_000, 8), scene(100_000, 8)];
    if let Some(path) = largest_sample() {
        let mut s = load_gltf(&path, &ImportOptions::default())?.scene;
        let view = View::resolve(&s, &halfway::ViewSpec::default())?;
        defaults::light_if_unlit(&mut s, &view.camera);
        scenes.push(s);
    }
    let prepared = scenes.iter().map(|s| renderer.prepare(s)).collect::<Result<Vec<_>, _>>()?;
    let sizes = [(256, 256), (640, 480), (1024, 1024), (97, 61)];
    println!(
        "soak: {frames} frames on {}, cycling {} scenes and {} sizes; resident memory (VmRSS)",
        renderer.context().adapter_summary().map_or_else(|| "unknown".into(), |a| a.to_string()),
        scenes.len(),
        sizes.len()
    );
    let start = Instant::now();
    let mut marks = vec![100, 1_000, 10_000, frames];
    marks.retain(|&m| m <= frames);
    marks.dedup();
    for i in 0..frames {
        let k = i % scenes.len();
        let (w, h) = sizes[(i / scenes.len()) % sizes.len()];
        std::hint::black_box(renderer.render(&prepared[k], &turntable_view(&scenes[k], i, w, h))?);
        if marks.contains(&(i + 1)) {
            let (rss, peak) = memory_kib();
            println!(
                "  after frame {:>6}: resident {:>6.1} MiB (peak {:>6.1} MiB), {:.1} s",
                i + 1,
                rss as f64 / 1024.0,
                peak as f64 / 1024.0,
                start.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}

/// What the sections share: the plan, the renderer, this executable (for child processes) and
/// a scratch folder.
struct Bench<'a> {
    plan: Plan,
    renderer: GpuRenderer,
    args: &'a BenchArgs,
    exe: PathBuf,
    tmp: PathBuf,
}

pub fn bench(args: BenchArgs) -> Result<()> {
    let gpu_options = args.adapter.options();
    if let Some(spec) = &args.worker {
        return worker(spec, &gpu_options);
    }
    if let Some(spec) = &args.cold_worker {
        return first::cold_worker(spec);
    }
    let renderer = GpuRenderer::new(&gpu_options)?;
    if let Some(frames) = args.soak {
        return soak(&renderer, frames);
    }
    let adapter = renderer.context().adapter_summary().map_or_else(|| "unknown".into(), |a| a.to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let profile = if cfg!(debug_assertions) { "dev (debug assertions on)" } else { "release" };
    println!(
        "halfway bench{}: {adapter}; {profile} build; {cores} cores; {}",
        if args.smoke { " --smoke" } else { "" },
        std::env::consts::OS
    );
    let mut out = json!({"adapter": adapter, "profile": profile, "cores": cores, "smoke": args.smoke, "samples": 1});
    if let Some(dir) = &args.peer_turntable {
        let size = args.size.unwrap_or((1024, 1024));
        out["peer_turntable"] = peer::peer_turntable(&renderer, dir, args.three.as_deref(), size, args.rounds)?;
        return write_json(&args, &out);
    }
    if let Some(dir) = &args.peer_new_objects {
        let sizes = args.size.map_or_else(|| vec![(256, 256), (1024, 1024)], |s| vec![s]);
        let tmp = std::env::temp_dir().join(format!("halfway-bench-{}", std::process::id()));
        let (three, objects) = (args.three.as_deref(), args.objects as usize);
        out["peer_new_objects"] = peer::new_objects(&gpu_options, dir, three, &sizes, objects, args.rounds, &tmp)?;
        let _ = std::fs::remove_dir_all(&tmp);
        return write_json(&args, &out);
    }
    println!("frames: 1 sample per pixel, sRGB 8-bit; cold starts: `halfway render` as it defaults (4 samples)");
    let tmp = std::env::temp_dir().join(format!("halfway-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp)?;
    let b = Bench { plan: plan(args.smoke, args.frames), renderer, args: &args, exe: std::env::current_exe()?, tmp };

    out["cold_start"] = b.cold_start()?;
    let (side, runs) = if args.smoke { (64, 1) } else { (1024, 5) };
    out["first_picture"] = first::first_picture(&b.exe, &b.tmp, side, runs)?;
    out["cold_breakdown"] = first::cold_breakdown(&b.exe, &b.tmp, side, runs)?;
    if !args.smoke {
        out["golden_suite"] = first::golden_suite(&b.exe, &b.tmp)?;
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
    let posed_size = if args.smoke { (64, 64) } else { (1024, 1024) };
    out["posed"] = posed::posed(&b.renderer, posed_size, if args.smoke { 2 } else { 30 })?;
    out["memory"] = b.memory()?;
    let (views, side) = if args.smoke { (3, 64) } else { (100, 512) };
    out["batch"] = batch::batch(&b.exe, &b.tmp, views, side)?;
    let (scenes, side) = if args.smoke { (3, 64) } else { (600, 512) };
    out["new_scenes_batch"] = batch::distinct(&b.exe, &b.tmp, scenes, side)?;
    let _ = std::fs::remove_dir_all(&b.tmp);
    write_json(&args, &out)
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

/// The row of `rows` for this case, if measured.
fn find_row<'r>(
    rows: &'r [Value],
    triangles: &Value,
    lights: usize,
    width: &Value,
    height: &Value,
) -> Option<&'r Value> {
    rows.iter().find(|r| {
        r["lights"] == lights && r["width"] == *width && r["height"] == *height && r["triangles"] == *triangles
    })
}

impl Bench<'_> {
    /// Cold start: `halfway render` of a bundled asset, process start to PNG written.
    fn cold_start(&self) -> Result<Value> {
        let (plan, exe, tmp) = (&self.plan, &self.exe, &self.tmp);
        let asset = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/spheres.gltf");
        println!(
            "\ncold start: halfway render assets/spheres.gltf, process start to PNG written ({} runs)",
            plan.cold_runs
        );
        let mut cold = Vec::new();
        for &side in &plan.cold_sizes {
            let mut times = Vec::new();
            for _ in 0..plan.cold_runs {
                let png = tmp.join("cold.png");
                let t = Instant::now();
                let run = Command::new(exe)
                    .args([
                        "render",
                        asset.to_str().unwrap(),
                        "-o",
                        png.to_str().unwrap(),
                        "--size",
                        &format!("{side}x{side}"),
                        "-q",
                    ])
                    .output()?;
                times.push(t.elapsed().as_secs_f64() * 1e3);
                if !run.status.success() {
                    bail!("the cold-start render failed: {}", String::from_utf8_lossy(&run.stderr));
                }
            }
            let (lo, hi) = times.iter().fold((f64::MAX, 0f64), |(a, b), &t| (a.min(t), b.max(t)));
            let m = median(times);
            println!("  {side}x{side}: median {m:.0} ms (min {lo:.0}, max {hi:.0})");
            cold.push(json!({"size": side, "median_ms": m, "min_ms": lo, "max_ms": hi}));
        }
        Ok(Value::Array(cold))
    }

    /// Steady state on the GPU against its floors: the same frames flat-shaded, and a clear with
    /// readback alone.
    fn steady_state(&self) -> Result<Vec<Value>> {
        let (plan, renderer) = (&self.plan, &self.renderer);
        println!(
            "\nsteady state on the GPU (baked pipelines), ms per frame with readback (median of {} after 2 warm-up frames)",
            plan.frames
        );
        println!(
            "  {:>9} {:>6} {:>10} {:>9} {:>9} {:>9} {:>8} {:>8}",
            "triangles", "lights", "size", "frame", "flat", "clear", "÷flat", "÷clear"
        );
        let mut steady = Vec::new();
        for &tris in &plan.meshes {
            for &(w, h) in &plan.sizes {
                let floor_scene = scene(tris, 1);
                let uploaded = renderer.prepare(&floor_scene)?;
                let floor = |floor| {
                    per_frame(plan.frames, 2, |i| {
                        let view = turntable_view(&floor_scene, i, w, h);
                        std::hint::black_box(renderer.render_floor(&uploaded, &view, floor)?);
                        Ok(())
                    })
                };
                let (flat, clear) = (floor(Floor::FlatColor)?, floor(Floor::ClearOnly)?);
                drop(uploaded);
                for &lights in &plan.lights {
                    let s = scene(tris, lights);
                    let uploaded = renderer.prepare(&s)?;
                    // The steady state of a scene rendered on and on: its baked pipelines.
                    renderer.bake(&uploaded, &turntable_view(&s, 0, w, h))?;
                    uploaded.wait_for_bake();
                    let frame = per_frame(plan.frames, 2, |i| {
                        std::hint::black_box(renderer.render(&uploaded, &turntable_view(&s, i, w, h))?);
                        Ok(())
                    })?;
                    println!(
                        "  {:>9} {:>6} {:>10} {:>9.2} {:>9.2} {:>9.2} {:>8.2} {:>8.2}",
                        s.triangle_count(),
                        lights,
                        format!("{w}x{h}"),
                        frame,
                        flat,
                        clear,
                        frame / flat,
                        frame / clear
                    );
                    steady.push(json!({"triangles": s.triangle_count(), "lights": lights, "width": w, "height": h,
                        "frame_ms": frame, "flat_ms": flat, "clear_ms": clear, "ratio_flat": frame / flat, "ratio_clear": frame / clear}));
                }
            }
        }
        Ok(steady)
    }

    /// How the cost grows with the lights: the price of one more light from 1 to 8 lights, and
    /// from 8 to 64; a ratio of 1 is exactly linear, above 1 faster than linear.
    fn light_scaling(&self, steady: &[Value]) -> Option<Value> {
        if ![1, 8, 64].iter().all(|l| self.plan.lights.contains(l)) {
            return None;
        }
        println!("\ncost per added light, ms (1→8 lights, 8→64 lights; growth ratio 1 = linear)");
        let mut scaling = Vec::new();
        for row in steady.iter().filter(|r| r["lights"] == 1) {
            let at = |lights: usize| {
                find_row(steady, &row["triangles"], lights, &row["width"], &row["height"])
                    .and_then(|r| r["frame_ms"].as_f64())
                    .unwrap_or(f64::NAN)
            };
            let (first, second) = ((at(8) - at(1)) / 7.0, (at(64) - at(8)) / 56.0);
            let size = format!("{}x{}", row["width"], row["height"]);
            let triangles = row["triangles"].as_u64().unwrap_or(0);
            println!("  {triangles:>9} {size:>10} {first:>9.2} {second:>9.2}   growth {:.2}", second / first);
            scaling.push(json!({"triangles": row["triangles"], "width": row["width"], "height": row["height"],
                "ms_per_light_1_to_8": first, "ms_per_light_8_to_64": second, "growth": second / first}));
        }
        Some(Value::Array(scaling))
    }

    /// The CPU reference on the smaller cases, and its ratio to the GPU's frame.
    fn cpu_reference(&self, steady: &[Value]) -> Result<Value> {
        let plan = &self.plan;
        println!("\nthe CPU reference, ms per frame (median of {}), and its ratio to the GPU", plan.cpu_frames);
        let cpu = CpuRenderer::new();
        let mut cpu_rows = Vec::new();
        for &tris in &plan.cpu_meshes {
            for &(w, h) in &plan.cpu_sizes {
                for &lights in &plan.lights {
                    let s = scene(tris, lights);
                    let prepared = cpu.prepare(&s)?;
                    let ms = per_frame(plan.cpu_frames, 1, |i| {
                        std::hint::black_box(cpu.render(&prepared, &turntable_view(&s, i, w, h))?);
                        Ok(())
                    })?;
                    let gpu_ms = find_row(steady, &json!(s.triangle_count()), lights, &json!(w), &json!(h))
                        .and_then(|r| r["frame_ms"].as_f64())
                        .unwrap_or(f64::NAN);
                    println!(
                        "  {:>9} {:>6} {:>10} {:>9.2} ms  {:>6.2}× the GPU",
                        s.triangle_count(),
                        lights,
                        format!("{w}x{h}"),
                        ms,
                        ms / gpu_ms
                    );
                    cpu_rows.push(json!({"triangles": s.triangle_count(), "lights": lights, "width": w, "height": h, "frame_ms": ms, "ratio_gpu": ms / gpu_ms}));
                }
            }
        }
        Ok(Value::Array(cpu_rows))
    }

    /// Import (parse and convert) and upload of the largest Khronos .glb and a generated file.
    fn import_and_upload(&self) -> Result<Value> {
        let (plan, renderer, tmp) = (&self.plan, &self.renderer, &self.tmp);
        println!("\nimport (parse and convert) and upload");
        let generated = tmp.join("generated.gltf");
        let mut g = scene(plan.generated, 1);
        g.cameras.push(defaults::framing_camera(&g, 1.0));
        write_gltf(&g, &generated)?;
        let mut imports = Vec::new();
        for path in largest_sample().into_iter().chain([generated]) {
            let mb = std::fs::metadata(&path)?.len() as f64 / 1e6;
            let t = Instant::now();
            let imported = load_gltf(&path, &ImportOptions::default())?;
            let import_ms = t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            let uploaded = renderer.prepare(&imported.scene)?;
            let upload_ms = t.elapsed().as_secs_f64() * 1e3;
            drop(uploaded);
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            println!(
                "  {name}: {mb:.2} MB, {} triangles: import {import_ms:.1} ms ({:.1} ms per MB), upload {upload_ms:.1} ms",
                imported.scene.triangle_count(),
                import_ms / mb
            );
            imports.push(json!({"file": name, "mb": mb, "triangles": imported.scene.triangle_count(), "import_ms": import_ms, "ms_per_mb": import_ms / mb, "upload_ms": upload_ms}));
        }
        Ok(Value::Array(imports))
    }

    /// Peak memory per mesh size, each in a process of its own.
    fn memory(&self) -> Result<Value> {
        let (plan, exe, args) = (&self.plan, &self.exe, self.args);
        let (early, late) = (plan.memory_frames / 10, plan.memory_frames);
        println!("\nmemory: a process per mesh size, 8 lights, {late} frames at 1024²");
        let mut memory = Vec::new();
        for &tris in &plan.meshes {
            let mut cmd = Command::new(exe);
            cmd.args(["bench", "--worker", &format!("{tris}:{late}")]);
            if let Some(a) = &args.adapter.adapter {
                cmd.args(["--adapter", a]);
            }
            let run = cmd.output()?;
            let text = String::from_utf8_lossy(&run.stdout);
            let v: Vec<u64> = text.split_whitespace().filter_map(|x| x.parse().ok()).collect();
            if !run.status.success() || v.len() != 3 {
                bail!("the memory worker failed: {}", String::from_utf8_lossy(&run.stderr));
            }
            let mib = |kib: u64| kib as f64 / 1024.0;
            println!(
                "  {tris:>9} triangles: peak {:.0} MiB; resident after frame {early}: {:.0} MiB, after frame {late}: {:.0} MiB",
                mib(v[0]),
                mib(v[1]),
                mib(v[2])
            );
            memory.push(json!({"triangles": tris, "frames": late, "peak_kib": v[0], "rss_early_kib": v[1], "rss_early_frames": early, "rss_late_kib": v[2]}));
        }
        Ok(Value::Array(memory))
    }
}
