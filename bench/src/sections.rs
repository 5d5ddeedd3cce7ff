//! The sections measured in this process or in `halfway render` child processes: cold start,
//! steady state against its floors, light scaling, the CPU reference, import and upload, and
//! memory per mesh size; and the plan of what each measures (the full run or `--smoke`).

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{Result, bail};
use halfway::{CpuRenderer, GpuRenderer, ImportOptions, Scene, defaults, load_gltf, write_gltf};
use serde_json::{Value, json};

use crate::args::{adapter_flags, measured_command};
use crate::floors;
use crate::measure::{median, per_frame, scene, turntable_view};
use crate::paths::{largest_sample, spheres};

/// The cases of each section.
pub struct Plan {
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

/// The full run's cases, or `--smoke`'s (the smallest of each); `frames` overrides the
/// steady state's count.
pub fn plan(smoke: bool, frames: Option<usize>) -> Plan {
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

/// What the sections share: the plan, the renderer, the `halfway` command they time, this
/// executable (for its own child processes) and a scratch folder.
pub struct Bench {
    pub plan: Plan,
    pub renderer: GpuRenderer,
    pub halfway: PathBuf,
    pub this: PathBuf,
    pub tmp: PathBuf,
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

impl Bench {
    /// Cold start: `halfway render` of a bundled asset, process start to PNG written.
    pub fn cold_start(&self) -> Result<Value> {
        let (plan, exe, tmp) = (&self.plan, &self.halfway, &self.tmp);
        let asset = spheres();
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
                let run = measured_command(exe)
                    .args([
                        "render",
                        asset.to_str().unwrap(),
                        "-o",
                        png.to_str().unwrap(),
                        "--size",
                        &format!("{side}x{side}"),
                        "-q",
                    ])
                    .args(adapter_flags())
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

    /// Steady state on the GPU against its floors (`floors.rs`): the same frames unlit, and a
    /// clear with readback alone.
    pub fn steady_state(&self) -> Result<Vec<Value>> {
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
                // The floors of the one-light scene, from its views, on baked pipelines as
                // the frames below are.
                let lit = scene(tris, 1);
                let floor = |s: &Scene| -> Result<f64> {
                    let uploaded = renderer.prepare(s)?;
                    renderer.bake(&uploaded, &turntable_view(&lit, 0, w, h))?;
                    uploaded.wait_for_bake();
                    per_frame(plan.frames, 2, |i| {
                        std::hint::black_box(renderer.render(&uploaded, &turntable_view(&lit, i, w, h))?);
                        Ok(())
                    })
                };
                let (flat, clear) = (floor(&floors::flat(&lit))?, floor(&floors::clear(&lit))?);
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
    pub fn light_scaling(&self, steady: &[Value]) -> Option<Value> {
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
    pub fn cpu_reference(&self, steady: &[Value]) -> Result<Value> {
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
    pub fn import_and_upload(&self) -> Result<Value> {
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
    pub fn memory(&self) -> Result<Value> {
        let (plan, exe) = (&self.plan, &self.this);
        let (early, late) = (plan.memory_frames / 10, plan.memory_frames);
        println!("\nmemory: a process per mesh size, 8 lights, {late} frames at 1024²");
        let mut memory = Vec::new();
        for &tris in &plan.meshes {
            let mut cmd = Command::new(exe);
            cmd.args(["--worker", &format!("{tris}:{late}")]).args(adapter_flags());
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
