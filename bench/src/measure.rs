//! What the sections share: the generated scenes, the turntable's views, and how a time is
//! taken (the median of frames after unmeasured ones) and memory read.

use std::time::Instant;

use anyhow::Result;
use glam::{Mat4, Vec3};
use halfway::{Attenuation, Camera, Light, Material, Scene, View, defaults, shapes};

/// A sphere of about `triangles` triangles with `lights` point lights around it.
pub fn scene(triangles: usize, lights: usize) -> Scene {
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

/// The `i`-th view of the turntable around `scene`.
pub fn turntable_view(scene: &Scene, i: usize, width: u32, height: u32) -> View {
    let base = defaults::framing_camera(scene, width as f32 / height as f32);
    let orbit = Mat4::from_rotation_y(i as f32 * 0.05);
    View::new(Camera { world_from_view: orbit * base.world_from_view, ..base }, width, height)
}

/// The median of `v` (the upper one of an even count; NaN if empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
}

/// Median milliseconds per frame of `frames` turntable views after `warm` unmeasured ones.
pub fn per_frame(frames: usize, warm: usize, mut render: impl FnMut(usize) -> Result<()>) -> Result<f64> {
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
pub fn memory_kib() -> (u64, u64) {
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
