//! `--objects`: per-instance boxes and visibility for the sidecar, from the instance AOV and the
//! scene's bounds (a job-layer computation over the library's outputs, DESIGN.md).
//!
//! Pixel units throughout are the sidecar's: x right and y down from the image's top-left
//! corner, pixel `(i, j)` covering `[i, i + 1) × [j, j + 1)` with its center at half-integers.

use glam::{Mat4, Vec3};
use halfway::{AovData, AovFrame, Bounds, Scene, View};
use serde_json::{Value, json};

/// What a dataset records of one instance in one view.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Its id in the instance AOV: the index in [`Scene::instances`].
    pub id: usize,
    /// The number of pixels whose center sees it (the instance AOV's count of `id`).
    pub pixels: u64,
    /// The box of those pixels as half-open edges `[x0, y0, x1, y1]`: pixels `x0 ≤ x < x1`,
    /// `y0 ≤ y < y1`; `None` when no pixel sees it.
    pub bbox: Option<[u32; 4]>,
    /// Its world-space bounds (its mesh's bounds through its transform); `None` for a mesh
    /// without vertices.
    pub bounds: Option<Bounds>,
    /// The 8 corners of `bounds` in pixels, corner `k` taking `max` on x where bit 0 of `k` is
    /// set, on y for bit 1, on z for bit 2 (`min` otherwise); `None` for a corner at or behind a
    /// pinhole camera's plane (view-space z ≥ 0), which has no image.
    pub corners: Vec<Option<[f32; 2]>>,
    /// Whether part of its surface lies outside the image: a vertex projects beyond the image's
    /// border or lies at or behind a pinhole camera's plane. Occlusion plays no part.
    pub truncated: bool,
    /// Whether its transform has a zero scale, so it is drawn nowhere.
    pub hidden: bool,
}

/// The records of every instance of `scene` seen from `view`, in id order, with the visible
/// pixels of `ids` (the view's [`halfway::Aov::Instance`] frame).
pub fn objects(ids: &AovFrame, scene: &Scene, view: &View) -> Vec<Object> {
    let n = scene.instances.len();
    let mut pixels = vec![0u64; n];
    let mut boxes: Vec<Option<[u32; 4]>> = vec![None; n];
    if let AovData::Id(data) = &ids.data {
        for (i, &id) in data.iter().enumerate() {
            let Some(count) = pixels.get_mut(id as usize) else { continue };
            *count += 1;
            let (x, y) = (i as u32 % ids.width, i as u32 / ids.width);
            let b = boxes[id as usize].get_or_insert([x, y, x + 1, y + 1]);
            *b = [b[0].min(x), b[1].min(y), b[2].max(x + 1), b[3].max(y + 1)];
        }
    }
    // The renderers' own projection, through the lens where the camera has one.
    let (w, h) = (view.width as f32, view.height as f32);
    let project = view.projector();
    let outside = |pixel: Option<[f32; 2]>| match pixel {
        None => true,
        Some([u, v]) => !(0.0..=w).contains(&u) || !(0.0..=h).contains(&v),
    };
    scene
        .instances
        .iter()
        .enumerate()
        .map(|(id, inst)| {
            let mesh = scene.meshes.get(inst.mesh);
            let bounds = mesh.and_then(|m| m.bounds()).map(|b| b.transformed(inst.world_from_model));
            let corners = bounds.map_or_else(Vec::new, |b| corners(b).map(&project).to_vec());
            let hidden = inst.is_hidden();
            let model: Mat4 = inst.world_from_model;
            let truncated = !hidden
                && mesh.is_some_and(|m| m.positions.iter().any(|&p| outside(project(model.transform_point3(p)))));
            Object { id, pixels: pixels[id], bbox: boxes[id], bounds, corners, truncated, hidden }
        })
        .collect()
}

/// The 8 corners of `b`, corner `k` at `max` on the axes of `k`'s set bits (x 1, y 2, z 4).
fn corners(b: Bounds) -> [Vec3; 8] {
    std::array::from_fn(|k| {
        let pick = |bit: usize, lo: f32, hi: f32| if k & bit == 0 { lo } else { hi };
        Vec3::new(pick(1, b.min.x, b.max.x), pick(2, b.min.y, b.max.y), pick(4, b.min.z, b.max.z))
    })
}

/// The sidecar's `"objects"` array.
pub fn to_json(objects: &[Object], scene: &Scene) -> Value {
    let one = |o: &Object| {
        let mesh = scene.instances[o.id].mesh;
        json!({
            "id": o.id,
            "mesh": mesh,
            "mesh_name": scene.meshes.get(mesh).and_then(|m| m.name.clone()),
            "visible_pixels": o.pixels,
            "bbox_visible": o.bbox,
            "bounds": o.bounds.map(|b| json!({"min": b.min.to_array(), "max": b.max.to_array()})),
            "bbox_3d_corners": o.corners,
            "truncated": o.truncated,
            "hidden": o.hidden,
        })
    };
    Value::Array(objects.iter().map(one).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use halfway::{Aov, Camera, Material, Projection, shapes};

    /// 8×6 pixels, f = 10, principal point (4, 3): a camera at the origin looking down −Z.
    fn view() -> View {
        let projection = Projection::Intrinsics {
            fx: 10.0,
            fy: 10.0,
            cx: 4.0,
            cy: 3.0,
            width: 8,
            height: 6,
            znear: 0.1,
            zfar: None,
            distortion: None,
        };
        View::new(Camera { name: None, projection, world_from_view: Mat4::IDENTITY }, 8, 6)
    }

    /// A cube of half-size 0.1 at each of `centers`.
    fn cubes(centers: &[Vec3]) -> Scene {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::default());
        for &c in centers {
            let mesh = scene.add_mesh(shapes::cuboid(Vec3::ZERO, Vec3::splat(0.1), m));
            scene.add_instance(mesh, Mat4::from_translation(c));
        }
        scene
    }

    fn ids(data: Vec<u32>) -> AovFrame {
        AovFrame { aov: Aov::Instance, width: 8, height: 6, data: AovData::Id(data) }
    }

    #[test]
    fn counts_and_boxes_are_the_ids_own() {
        let scene = cubes(&[Vec3::new(0.0, 0.0, -2.0), Vec3::new(0.0, 0.0, -3.0), Vec3::new(0.0, 0.0, 1.0)]);
        let mut data = vec![AovFrame::NO_ID; 48];
        // Id 0 at (2, 1), (5, 1) and (3, 4): its box is x 2..6, y 1..5 as half-open edges.
        for (x, y) in [(2, 1), (5, 1), (3, 4)] {
            data[y * 8 + x] = 0;
        }
        let objects = objects(&ids(data), &scene, &view());
        assert_eq!(objects.len(), 3, "every instance is listed, seen or not");
        assert_eq!((objects[0].pixels, objects[0].bbox), (3, Some([2, 1, 6, 5])));
        assert_eq!((objects[1].pixels, objects[1].bbox), (0, None));
        // Corner 0 of the first cube, (−0.1, −0.1, −2.1): u = 4 + 10 · (−0.1) / 2.1, v = 3 + 10 · 0.1 / 2.1.
        let [u, v] = objects[0].corners[0].unwrap();
        assert!((u - (4.0 - 1.0 / 2.1)).abs() < 1e-5 && (v - (3.0 + 1.0 / 2.1)).abs() < 1e-5, "{u} {v}");
        // Corner 7, (0.1, 0.1, −1.9).
        let [u, v] = objects[0].corners[7].unwrap();
        assert!((u - (4.0 + 1.0 / 1.9)).abs() < 1e-5 && (v - (3.0 - 1.0 / 1.9)).abs() < 1e-5, "{u} {v}");
        assert!(!objects[0].truncated && !objects[1].truncated);
        // Behind the camera: no corner has an image, and it is outside the picture.
        assert!(objects[2].corners.iter().all(Option::is_none));
        assert!(objects[2].truncated);
    }

    #[test]
    fn an_object_across_the_border_is_truncated() {
        // At x = 0.8, z = −2 the cube's center lands at u = 4 + 10 · 0.8 / 2 = 8, the right
        // border; at x = 0.6 it spans u 6.6 … 7.7, inside.
        let scene = cubes(&[Vec3::new(0.8, 0.0, -2.0), Vec3::new(0.6, 0.0, -2.0)]);
        let objects = objects(&ids(vec![AovFrame::NO_ID; 48]), &scene, &view());
        assert!(objects[0].truncated);
        assert!(!objects[1].truncated);
    }

    #[test]
    fn truncation_is_of_the_surface_not_of_its_box() {
        // A sphere of radius 0.16 about (0.6, 0.4, −2), which lands at pixel (7, 1): its vertices
        // reach u 7.86 and v 0.17, inside the 8×6 image, while its bounds' corner (0.76, 0.56,
        // −1.84) lands at u = 4 + 10 · 0.76 / 1.84 = 8.13, outside.
        let mut scene = Scene::new();
        let m = scene.add_material(Material::default());
        let mesh = scene.add_mesh(shapes::uv_sphere(0.16, 64, 32, m));
        scene.add_instance(mesh, Mat4::from_translation(Vec3::new(0.6, 0.4, -2.0)));
        let objects = objects(&ids(vec![AovFrame::NO_ID; 48]), &scene, &view());
        assert!(objects[0].corners.iter().flatten().any(|[u, _]| *u > 8.1));
        assert!(!objects[0].truncated);
    }
}
