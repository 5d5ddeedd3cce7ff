//! Memory over time: the memory section's child process (one mesh size, its peak and resident
//! memory) and the soak (`--soak`: many frames in one process, memory must grow with the
//! scenes, not with the frames).

use std::time::Instant;

use anyhow::{Context, Result};
use halfway::{GpuOptions, GpuRenderer, ImportOptions, View, load_gltf};

use crate::measure::{memory_kib, scene, turntable_view};
use crate::paths::largest_sample;

/// The child process of the memory section: one mesh size, `TRIANGLES:FRAMES`, frames at
/// 1024²; prints the peak and the resident memory after a tenth of the frames and after all.
pub fn worker(spec: &str, gpu: &GpuOptions) -> Result<()> {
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

/// The soak: `frames` frames in one process, cycling through scenes (2 k and 100 k triangles
/// with 8 lights, and a textured Khronos sample where present) and sizes (256², 640×480,
/// 1024², 97×61), each scene uploaded once; prints resident memory at frames 100, 1,000, 10,000
/// and the last. Memory must grow with the scenes, not with the frames.
pub fn soak(renderer: &GpuRenderer, frames: usize) -> Result<()> {
    let mut scenes = vec![scene(2_000, 8), scene(100_000, 8)];
    if let Some(path) = largest_sample() {
        let mut s = load_gltf(&path, &ImportOptions::default())?.scene;
        let view = View::resolve(&s, &halfway::ViewSpec::default())?;
        halfway::defaults::light_if_unlit(&mut s, &view.camera);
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
