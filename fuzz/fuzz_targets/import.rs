//! The importer on arbitrary bytes (JSON or GLB), then, where they import, posing with their
//! animations and the CPU reference on a tiny view: every input must give a scene or an error,
//! never a panic or a hang.
//! Relative URIs resolve against `fuzz/resources/`, which holds a small buffer and image.
#![no_main]

use std::path::Path;

use halfway::{CpuRenderer, ImportOptions, Renderer, View, ViewSpec, load_gltf_bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/input.gltf");
    let Ok(imported) = load_gltf_bytes(data, &path, &ImportOptions::default()) else { return };
    let mut scene = imported.scene;
    if scene.triangle_count() > 100_000 {
        return;
    }
    // Posing: every animation (at most 3) before, inside and far after its keys.
    let motion = &imported.motion;
    for animation in 0..motion.animations().len().min(3) {
        for time in [-1.0, 0.37, 1e6] {
            let _ = motion.pose(&mut scene, Some(animation), time);
        }
    }
    let Ok(view) = View::resolve(&scene, &ViewSpec::default().with_size(Some((4, 4)))) else { return };
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let cpu = CpuRenderer::with_threads(1);
    let _ = cpu.prepare(&scene).and_then(|p| cpu.render(&p, &view));
});
