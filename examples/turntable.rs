//! Renders a turntable of one uploaded scene and prints the time per frame:
//! `cargo run --release --example turntable -- [SCENE] [VIEWS] [SIZE] [gpu|cpu]`
//! (defaults: assets/spheres.gltf, 100 views, 1024, gpu).
//!
//! The renderer (device and pipelines, for the GPU) and the prepared scene are made once; each
//! view moves the camera around the scene's bounds and reads the frame back to host memory.

use std::time::Instant;

use glam::{Mat4, Vec3};
use halfway::{
    Camera, CpuRenderer, GpuOptions, GpuRenderer, ImportOptions, Renderer, Scene, View, defaults, load_gltf,
};

fn turntable<R: Renderer>(renderer: &R, scene: &Scene, views: usize, size: u32) -> Result<Vec<f64>, halfway::Error> {
    let t = Instant::now();
    let prepared = renderer.prepare(scene)?;
    println!("prepare (upload) {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let base = defaults::framing_camera(scene, 1.0);
    let center = scene.bounds().map_or(Vec3::ZERO, |b| b.center());
    let mut times = Vec::with_capacity(views);
    for i in 0..views {
        let angle = i as f32 / views as f32 * std::f32::consts::TAU;
        let orbit = Mat4::from_translation(center) * Mat4::from_rotation_y(angle) * Mat4::from_translation(-center);
        let camera = Camera { world_from_view: orbit * base.world_from_view, ..base.clone() };
        let t = Instant::now();
        let frame = renderer.render(&prepared, &View::new(camera, size, size))?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(frame);
    }
    Ok(times)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "assets/spheres.gltf".into());
    let views: usize = args.next().map_or(Ok(100), |s| s.parse())?;
    let size: u32 = args.next().map_or(Ok(1024), |s| s.parse())?;
    let backend = args.next().unwrap_or_else(|| "gpu".into());

    let t = Instant::now();
    let mut scene = load_gltf(&path, &ImportOptions::default())?.scene;
    println!("scene: {path}, import {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    if scene.lights.is_empty() {
        scene.lights.push(defaults::headlight(&defaults::framing_camera(&scene, 1.0)));
    }
    println!("{} triangles, {} lights", scene.triangle_count(), scene.lights.len());
    let times = match backend.as_str() {
        "gpu" => {
            let t = Instant::now();
            let renderer = GpuRenderer::new(&GpuOptions::default())?;
            let adapter = renderer.context().adapter_summary().map_or("borrowed device".into(), |a| a.to_string());
            println!("renderer: {adapter}, device {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
            turntable(&renderer, &scene, views, size)?
        }
        "cpu" => {
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
            println!("renderer: CPU reference, {threads} threads");
            turntable(&CpuRenderer::new(), &scene, views, size)?
        }
        other => return Err(format!("unknown backend '{other}' (gpu or cpu)").into()),
    };
    let first = times[0];
    let mut steady = times[1..].to_vec();
    steady.sort_by(f64::total_cmp);
    let median = steady.get(steady.len() / 2).copied().unwrap_or(first);
    let mean = steady.iter().sum::<f64>() / steady.len().max(1) as f64;
    println!(
        "{views} views at {size}x{size} with readback: first {first:.1} ms, then median {median:.2} ms, mean {mean:.2} ms per frame"
    );
    Ok(())
}
