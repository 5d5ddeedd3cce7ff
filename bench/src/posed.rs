//! What a frame of an animated model costs at a changing time against the same model at rest:
//! Fox and CesiumMan from `../shared/gltf-samples` (skipped, and said so, where absent), a
//! turntable of `frames` views each posed at its own time (pose on the CPU, then
//! `update_pose` writes the vertex and instance buffers in place) against the same views at rest.

use std::time::Instant;

use anyhow::Result;
use halfway::{GpuRenderer, ImportOptions, View, ViewSpec, defaults, load_gltf};
use serde_json::{Value, json};

use crate::measure::median;
use crate::paths::samples;

/// The rigs measured: the file and the animation played.
const RIGS: [(&str, usize); 2] = [("Fox/glTF/Fox.gltf", 1), ("CesiumMan/glTF/CesiumMan.gltf", 0)];

pub fn posed(renderer: &GpuRenderer, size: (u32, u32), frames: usize) -> Result<Value> {
    println!("\nanimated models: a frame at a changing time (pose + update_pose + render) against one at rest");
    let root = samples();
    let mut rows = Vec::new();
    for (file, animation) in RIGS {
        let path = root.join(file);
        if !path.is_file() {
            println!("  {file}: not found under {}; skipped", root.display());
            continue;
        }
        let imported = load_gltf(&path, &ImportOptions::default())?;
        let mut scene = imported.scene.clone();
        let view = View::resolve(&scene, &ViewSpec::default().with_size(Some(size)))?;
        defaults::light_if_unlit(&mut scene, &view.camera);
        let mut prepared = renderer.prepare(&scene)?;
        let duration = imported.motion.animations()[animation].duration().max(1e-3);
        let (mut rest, mut posed, mut pose_only) = (Vec::new(), Vec::new(), Vec::new());
        // Alternate the two, after a warm-up of each, so that drift in the machine hits both.
        for i in 0..frames + 2 {
            let t = Instant::now();
            renderer.render(&prepared, &view)?;
            let rest_ms = t.elapsed().as_secs_f64() * 1e3;

            let time = duration * i as f32 / frames as f32;
            let t = Instant::now();
            imported.motion.pose(&mut scene, Some(animation), time)?;
            let pose_ms = t.elapsed().as_secs_f64() * 1e3;
            renderer.update_pose(&mut prepared, &scene)?;
            renderer.render(&prepared, &view)?;
            let posed_ms = t.elapsed().as_secs_f64() * 1e3;
            if i >= 2 {
                rest.push(rest_ms);
                posed.push(posed_ms);
                pose_only.push(pose_ms);
            }
        }
        let (rest, posed, pose_only) = (median(rest), median(posed), median(pose_only));
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        println!(
            "  {name:10} {} triangles, {}x{}: at rest {rest:6.2} ms, posed {posed:6.2} ms (of which the pose {pose_only:.2} ms); posed ÷ rest {:.2}",
            scene.triangle_count(),
            size.0,
            size.1,
            posed / rest
        );
        rows.push(json!({
            "file": name, "triangles": scene.triangle_count(), "width": size.0, "height": size.1,
            "rest_ms": rest, "posed_ms": posed, "pose_ms": pose_only, "ratio": posed / rest,
        }));
    }
    Ok(Value::Array(rows))
}
