//! `--objects`: the sidecar's per-instance boxes and visibility, hand-computed, through the
//! `halfway` binary on both renderers.
//!
//! The camera is a `--cameras` entry of intrinsics, f = 100 px, principal point (40, 30), 80×60
//! pixels, at the origin looking down −Z (glTF's axes, so camera space is world space): a point
//! at camera coordinates (x, y, z) lands at u = 40 + 100 x / −z, v = 30 − 100 y / −z.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::cli::{halfway, stderr};
use common::gltf_files::temp_dir;
use exr::prelude::{FlatSamples, ReadChannels, ReadLayers, read};
use glam::{Mat4, Vec3};
use halfway::{Material, Scene, shapes, write_gltf};
use serde_json::Value;

const CAMERAS: &str = r#"[{"name": "k", "K": [[100, 0, 40], [0, 100, 30], [0, 0, 1]], "width": 80, "height": 60,
    "world_from_camera": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}]"#;

/// Four UV spheres (64 segments, 32 rings: a vertex at each pole and at ±x, ±z on the equator,
/// so each mesh's bounds are exactly its center ± its radius):
/// 0. radius 1 at (0, 0, −5), on the axis: inside the image;
/// 1. radius 0.5 at (2, 0, −5), its center on the right border (u = 40 + 100 · 2 / 5 = 80);
/// 2. radius 0.3 at (0, 0, −9), behind sphere 0 (at most 100 · 0.3 / 8.7 = 3.5 px from the
///    center, where sphere 0 covers 20 px): occluded;
/// 3. radius 0.5 at (0, 0, 3), behind the camera.
fn scene_file(dir: &Path) -> std::path::PathBuf {
    let mut scene = Scene::new();
    let m = scene.add_material(Material { k_e: Vec3::ONE, ..Material::default() });
    for (radius, center) in [
        (1.0, Vec3::new(0.0, 0.0, -5.0)),
        (0.5, Vec3::new(2.0, 0.0, -5.0)),
        (0.3, Vec3::new(0.0, 0.0, -9.0)),
        (0.5, Vec3::new(0.0, 0.0, 3.0)),
    ] {
        let mesh = scene.add_mesh(shapes::uv_sphere(radius, 64, 32, m));
        scene.add_instance(mesh, Mat4::from_translation(center));
    }
    let path = dir.join("spheres.gltf");
    write_gltf(&scene, &path).unwrap();
    path
}

/// The pixel count of each id in an instance AOV's EXR.
fn id_counts(path: &Path) -> BTreeMap<u32, u64> {
    let image = read().no_deep_data().largest_resolution_level().all_channels().all_layers().all_attributes();
    let image = image.from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let channel = image.layer_data[0].channel_data.list.iter().find(|c| c.name.to_string() == "id").expect("id");
    let FlatSamples::U32(ids) = &channel.sample_data else { panic!("u32 ids") };
    let mut counts = BTreeMap::new();
    for &id in ids {
        *counts.entry(id).or_default() += 1;
    }
    counts
}

/// Renders the scene with `--sidecar --objects` (and `extra`) and returns the sidecar.
fn render(dir: &Path, backend: &str, extra: &[&str]) -> Value {
    let scene = scene_file(dir);
    let cameras = dir.join("cameras.json");
    std::fs::write(&cameras, CAMERAS).unwrap();
    let out = dir.join("view.png");
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--cameras",
        cameras.to_str().unwrap(),
        "--backend",
        backend,
        "--sidecar",
        "--objects",
        "-q",
    ];
    args.extend(extra);
    let run = halfway(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    serde_json::from_str(&std::fs::read_to_string(dir.join("view.json")).unwrap()).unwrap()
}

fn pixel(corner: &Value) -> [f64; 2] {
    [corner[0].as_f64().unwrap(), corner[1].as_f64().unwrap()]
}

#[test]
fn boxes_visibility_and_truncation_of_known_spheres_on_both_renderers() {
    for backend in ["gpu", "cpu"] {
        let dir = temp_dir(&format!("objects-{backend}"));
        let sidecar = render(&dir, backend, &["--aov", "instance"]);
        let objects = sidecar["objects"].as_array().expect("an objects array");
        assert_eq!(objects.len(), 4, "{backend}: every instance is listed, seen or not");
        for (i, o) in objects.iter().enumerate() {
            assert_eq!(o["id"], i, "{backend}");
        }

        // Visible pixels are the instance AOV's own counts, id by id.
        let counts = id_counts(&dir.join("view.instance.exr"));
        for o in objects {
            let id = o["id"].as_u64().unwrap() as u32;
            assert_eq!(o["visible_pixels"].as_u64(), Some(counts.get(&id).copied().unwrap_or(0)), "{backend}: {o}");
        }
        assert!(objects[0]["visible_pixels"].as_u64().unwrap() > 1000, "{backend}: sphere 0 is seen");
        assert!(objects[1]["visible_pixels"].as_u64().unwrap() > 0, "{backend}: sphere 1 is seen");

        // Sphere 0's silhouette is the circle about (40, 30) of radius f / √(d² − 1) = 100 / √24
        // = 20.41 px. The box's edges are whole pixels, each the edge of the outermost pixel
        // whose center the silhouette covers, so each lies within half a pixel of the circle's
        // tangent line; the tessellation moves the silhouette in by at most
        // r (1 − cos(π / 32)) = 0.1 px. One pixel bounds both.
        let r = 100.0 / 24f64.sqrt();
        let analytic = [40.0 - r, 30.0 - r, 40.0 + r, 30.0 + r];
        let bbox: Vec<f64> =
            objects[0]["bbox_visible"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        for (edge, want) in bbox.iter().zip(analytic) {
            assert!((edge - want).abs() <= 1.0, "{backend}: box {bbox:?}, analytic {analytic:?}");
        }

        // Its bounds are (0, 0, −5) ± 1, and corner k takes the max on x, y, z for bits 1, 2, 4.
        for (key, want) in [("min", [-1.0, -1.0, -6.0]), ("max", [1.0, 1.0, -4.0])] {
            let got: Vec<f64> = (0..3).map(|a| objects[0]["bounds"][key][a].as_f64().unwrap()).collect();
            assert!(got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-5), "{backend}: {key} {got:?}");
        }
        let corners = objects[0]["bbox_3d_corners"].as_array().unwrap();
        assert_eq!(corners.len(), 8);
        for (k, corner) in corners.iter().enumerate() {
            let pick = |bit: usize, lo: f64, hi: f64| if k & bit == 0 { lo } else { hi };
            let (x, y, z) = (pick(1, -1.0, 1.0), pick(2, -1.0, 1.0), pick(4, -6.0, -4.0));
            let want = [40.0 + 100.0 * x / -z, 30.0 - 100.0 * y / -z];
            let got = pixel(corner);
            assert!(
                (got[0] - want[0]).abs() < 1e-3 && (got[1] - want[1]).abs() < 1e-3,
                "{backend}: corner {k} {got:?}, want {want:?}"
            );
        }

        // Sphere 1 is cut by the right border, and its visible box reaches it; sphere 0 is not.
        let truncated: Vec<Option<bool>> = objects.iter().map(|o| o["truncated"].as_bool()).collect();
        assert_eq!(truncated, [Some(false), Some(true), Some(false), Some(true)], "{backend}");
        assert_eq!(objects[1]["bbox_visible"][2], 80, "{backend}");

        // Sphere 2 is occluded: no pixel, no box, but its projected box is there (inside sphere 0's).
        assert_eq!(objects[2]["visible_pixels"], 0, "{backend}");
        assert!(objects[2]["bbox_visible"].is_null(), "{backend}");
        let [u, v] = pixel(&objects[2]["bbox_3d_corners"][0]);
        assert!((u - (40.0 - 30.0 / 9.3)).abs() < 1e-3 && (v - (30.0 + 30.0 / 9.3)).abs() < 1e-3, "{backend}: {u} {v}");

        // Sphere 3 is behind the camera: no corner has an image.
        assert_eq!(objects[3]["visible_pixels"], 0);
        assert!(objects[3]["bbox_3d_corners"].as_array().unwrap().iter().all(Value::is_null), "{backend}");

        // Without --aov instance the objects come from a pass of their own, and are the same.
        let alone = render(&dir, backend, &[]);
        assert!(alone["outputs"].get("instance").is_none(), "{backend}");
        assert_eq!(alone["objects"], sidecar["objects"], "{backend}");
    }
}

#[test]
fn objects_need_a_sidecar() {
    let run = halfway(&["render", "scene.gltf", "-o", "out.png", "--objects"]);
    assert!(!run.status.success());
    assert!(stderr(&run).contains("--sidecar"), "{}", stderr(&run));
}
