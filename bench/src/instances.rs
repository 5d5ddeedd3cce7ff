//! What many instances of one mesh cost: a grid of cubes, each instance one of the scene's,
//! drawn as runs (every cube the same mesh, instances in a row: one instanced draw) against the
//! same grid where consecutive instances alternate between two copies of the mesh (no run: one
//! draw each). Same triangles, same pixels; the ratio is what a draw call costs.

use anyhow::Result;
use glam::{Mat4, Vec3};
use halfway::{GpuRenderer, Material, Scene, View, defaults, shapes};
use serde_json::{Value, json};

use crate::measure::per_frame;

/// `n` unit cubes on a square grid, 1.5 apart; `alternate` gives odd instances a second copy of
/// the mesh.
fn grid(n: usize, alternate: bool) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::plastic(Vec3::new(0.8, 0.3, 0.2)));
    let cube = shapes::cuboid(Vec3::ZERO, Vec3::splat(0.5), m);
    let meshes = [scene.add_mesh(cube.clone()), scene.add_mesh(cube)];
    let side = (n as f64).sqrt().ceil() as usize;
    for i in 0..n {
        let at = Vec3::new((i % side) as f32 * 1.5, 0.0, (i / side) as f32 * 1.5);
        scene.add_instance(meshes[usize::from(alternate && i % 2 == 1)], Mat4::from_translation(at));
    }
    scene
}

pub fn instances(renderer: &GpuRenderer, counts: &[usize], size: (u32, u32), frames: usize) -> Result<Value> {
    println!("\ninstances of one mesh: runs (one instanced draw) against one draw per instance, the same grid");
    let mut rows = Vec::new();
    for &n in counts {
        let mut times = Vec::new();
        let mut calls = Vec::new();
        for alternate in [false, true] {
            let mut scene = grid(n, alternate);
            let camera = defaults::framing_camera(&scene, size.0 as f32 / size.1 as f32);
            defaults::light_if_unlit(&mut scene, &camera);
            let view = View::new(camera, size.0, size.1);
            let prepared = renderer.prepare(&scene)?;
            calls.push(prepared.draw_calls());
            times.push(per_frame(frames, 2, |_| renderer.render(&prepared, &view).map(|_| ()).map_err(Into::into))?);
        }
        let (runs, singles) = (times[0], times[1]);
        println!(
            "  {n:6} cubes, {}x{}: runs {runs:7.2} ms ({} draw calls), one each {singles:7.2} ms ({} draw calls); one each ÷ runs {:.2}",
            size.0,
            size.1,
            calls[0],
            calls[1],
            singles / runs
        );
        rows.push(json!({
            "instances": n, "width": size.0, "height": size.1, "runs_ms": runs, "singles_ms": singles,
            "runs_draw_calls": calls[0], "singles_draw_calls": calls[1], "ratio": singles / runs,
        }));
    }
    Ok(Value::Array(rows))
}
