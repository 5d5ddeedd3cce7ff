//! The bundled scenes: committed files equal what `examples/make_assets.rs` writes, they
//! survive a write → import round trip, and each renders.

mod common;

#[path = "../examples/make_assets.rs"]
mod make_assets;

use std::path::Path;

use common::*;
use glam::Vec3;
use halfway::{Attenuation, ImportOptions, LightKind, SpotCone, View, load_gltf, write_gltf};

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

/// Every field of two lights equal: names, kinds and cones exactly; intensities, positions,
/// directions, attenuations, ranges and angles within the rounding of a write → import (the
/// intensity is written as color × peak, directions as a node's rotation).
#[track_caller]
fn assert_same_light(scene: &str, a: &halfway::Light, b: &halfway::Light) {
    let near = |x: f32, y: f32| (x - y).abs() <= 1e-5 * (1.0 + x.abs().max(y.abs()));
    let near3 = |x: Vec3, y: Vec3| (0..3).all(|i| near(x[i], y[i]));
    let what = format!("{scene}: light {:?}: {a:?} against {b:?}", a.name);
    assert_eq!(a.name, b.name, "{what}");
    assert!(near3(a.intensity, b.intensity), "{what}: intensity");
    let abc = |t: &Attenuation| Vec3::new(t.a, t.b, t.c);
    let range = |x: Option<f32>, y: Option<f32>| match (x, y) {
        (Some(x), Some(y)) => near(x, y),
        (None, None) => true,
        _ => false,
    };
    match (&a.kind, &b.kind) {
        (LightKind::Directional { direction: d1 }, LightKind::Directional { direction: d2 }) => {
            assert!(near3(*d1, *d2), "{what}: direction");
        }
        (
            LightKind::Point { position: p1, attenuation: t1, range: r1 },
            LightKind::Point { position: p2, attenuation: t2, range: r2 },
        ) => {
            assert!(near3(*p1, *p2), "{what}: position");
            assert!(near3(abc(t1), abc(t2)), "{what}: attenuation");
            assert!(range(*r1, *r2), "{what}: range");
        }
        (
            LightKind::Spot { position: p1, direction: d1, attenuation: t1, range: r1, cone: c1 },
            LightKind::Spot { position: p2, direction: d2, attenuation: t2, range: r2, cone: c2 },
        ) => {
            assert!(near3(*p1, *p2), "{what}: position");
            assert!(near3(*d1, *d2), "{what}: direction");
            assert!(near3(abc(t1), abc(t2)), "{what}: attenuation");
            assert!(range(*r1, *r2), "{what}: range");
            match (c1, c2) {
                (SpotCone::Lecture { cutoff: a1, exponent: e1 }, SpotCone::Lecture { cutoff: a2, exponent: e2 }) => {
                    assert!(near(*a1, *a2) && near(*e1, *e2), "{what}: cone");
                }
                (SpotCone::Smooth { inner: i1, outer: o1 }, SpotCone::Smooth { inner: i2, outer: o2 }) => {
                    assert!(near(*i1, *i2) && near(*o1, *o2), "{what}: cone");
                }
                _ => panic!("{what}: the cone's model changed"),
            }
        }
        _ => panic!("{what}: the kind changed"),
    }
}

#[test]
fn scenes_survive_a_round_trip_through_gltf() {
    let dir = gltf_files::temp_dir("round-trip");
    // Beside the assets, a scene with every field of every kind of light set.
    let mut lights = halfway::Scene::new();
    let mut point =
        halfway::Light::point(Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 1.0, 0.5), Attenuation::new(0.5, 0.25, 0.125));
    if let LightKind::Point { range, .. } = &mut point.kind {
        *range = Some(7.5);
    }
    let mut spot = halfway::Light::spot(
        Vec3::new(-1.0, 4.0, 0.5),
        Vec3::new(0.3, -1.0, 0.2),
        Vec3::splat(3.0),
        Attenuation::new(1.0, 0.0, 0.5),
        SpotCone::Smooth { inner: 0.2, outer: 0.7 },
    );
    if let LightKind::Spot { range, .. } = &mut spot.kind {
        *range = Some(12.0);
    }
    let lecture = halfway::Light::spot(
        Vec3::new(0.0, 3.0, -2.0),
        Vec3::new(0.0, -1.0, 0.5),
        Vec3::new(1.0, 0.5, 0.25),
        Attenuation::NONE,
        SpotCone::Lecture { cutoff: 0.4, exponent: 12.0 },
    );
    let sun = halfway::Light::directional(Vec3::new(0.2, -1.0, -0.4), Vec3::splat(0.75));
    lights.lights = vec![point.named("p"), spot.named("smooth"), lecture.named("lecture"), sun.named("sun")];
    let all = make_assets::scenes().into_iter().chain([("lights.gltf", lights)]);
    for (name, scene) in all {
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
            assert_same_light(name, a, b);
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
