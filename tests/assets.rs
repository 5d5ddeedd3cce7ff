//! The bundled scenes: committed files equal what `examples/make_assets.rs` writes, they
//! survive a write → import round trip, and each renders.

mod common;

#[path = "../examples/make_assets.rs"]
mod make_assets;

use std::path::Path;

use common::*;
use halfway::{ImportOptions, LightKind, View, load_gltf, write_gltf};

#[test]
fn committed_assets_are_what_the_generator_writes() {
    let dir = gltf_files::temp_dir("assets");
    for (name, scene) in make_assets::scenes() {
        let fresh = dir.join(name);
        write_gltf(&scene, &fresh).unwrap();
        let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets").join(name);
        assert!(
            std::fs::read(&committed).unwrap() == std::fs::read(&fresh).unwrap(),
            "assets/{name} differs from the generator's output: run `cargo run --example make_assets`"
        );
    }
}

#[test]
fn scenes_survive_a_round_trip_through_gltf() {
    let dir = gltf_files::temp_dir("round-trip");
    for (name, scene) in make_assets::scenes() {
        let path = dir.join(name);
        write_gltf(&scene, &path).unwrap();
        let back = load_gltf(&path, &ImportOptions::default()).unwrap();
        assert!(back.warnings.is_empty(), "{name}: {:?}", back.warnings);
        let back = back.scene;
        assert!(back.meshes == scene.meshes, "{name}: meshes differ after the round trip");
        assert!(back.materials == scene.materials, "{name}: materials differ after the round trip");
        assert!(back.instances == scene.instances, "{name}: instances differ after the round trip");
        assert!(back.cameras == scene.cameras, "{name}: cameras differ after the round trip");
        assert_eq!(back.ambient, scene.ambient, "{name}");
        assert_eq!(back.lights.len(), scene.lights.len());
        for (a, b) in back.lights.iter().zip(&scene.lights) {
            assert_eq!(a.name, b.name);
            assert!((a.intensity - b.intensity).abs().max_element() < 1e-5, "{a:?} vs {b:?}");
            let dirs = |k: &LightKind| match k {
                LightKind::Directional { direction } | LightKind::Spot { direction, .. } => Some(*direction),
                LightKind::Point { .. } => None,
            };
            match (dirs(&a.kind), dirs(&b.kind)) {
                (Some(x), Some(y)) => assert!((x - y).length() < 1e-5, "{x} vs {y}"),
                (None, None) => assert_eq!(a.kind, b.kind),
                _ => panic!("{a:?} vs {b:?}"),
            }
        }
    }
}

#[test]
fn every_asset_renders() {
    for (name, _) in make_assets::scenes() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets").join(name);
        let scene = load_gltf(&path, &ImportOptions::default()).unwrap().scene;
        let camera = scene.cameras[0].clone();
        for (backend, frame) in render(&scene, &View::new(camera, 64, 36)).each() {
            // Something was drawn: at least a tenth of the pixels are opaque.
            let opaque = (0..36)
                .flat_map(|y| (0..64).map(move |x| (x, y)))
                .filter(|&(x, y)| frame.rgba8(x, y).unwrap()[3] == 255)
                .count();
            assert!(opaque > 64 * 36 / 10, "{name} on {backend}: {opaque} opaque pixels");
        }
    }
}
