//! Datasets: amodal and visible masks, `visib_fract`, the BOP folder and the COCO file, against
//! hand-worked geometry, on both renderers.
//!
//! The camera is a pinhole of intrinsics f = 100 px, principal point (60, 50), 120×100 pixels,
//! at the origin looking down −Z (glTF's axes: camera space is world space). A sphere of radius
//! r centered on the axis at distance d is seen as the disk about the principal point of radius
//! R = f r / √(d² − r²) (the cone tangent to it). Two of them:
//! - A ("front"), r = 1 at d = 5: R_A = 100 / √24 = 20.41 px;
//! - B ("back"), r = 3 at d = 12: R_B = 300 / √135 = 25.82 px, behind A.
//!
//! So A's amodal and visible masks are its disk; B's amodal mask is its disk, its visible mask
//! the ring R_A < ρ < R_B, and its visib_fract (R_B² − R_A²) / R_B² = 1 − (100² / 24) / (300² /
//! 135) = 1 − 416.7 / 666.7 = 0.375. Pixels within 0.5 px of an edge are not judged: the
//! spheres are tessellated (64 segments, 32 rings: the silhouette is within 0.03 px of the
//! sphere's) and a pixel counts by its center.

mod common;

use glam::{Mat3, Mat4, Vec3};
use halfway::dataset::{Bop, BopView, Coco, Labels, Mask, amodal_masks, groups};
use halfway::{Aov, AovData, Camera, CpuRenderer, Material, Projection, Renderer, Scene, View, shapes};
use serde_json::Value;

const F: f32 = 100.0;
const CX: f32 = 60.0;
const CY: f32 = 50.0;
const W: u32 = 120;
const H: u32 = 100;

fn disk_radius(r: f32, d: f32) -> f32 {
    F * r / (d * d - r * r).sqrt()
}

fn scene() -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_material(Material { k_e: Vec3::ONE, ..Material::default() });
    for (name, r, d) in [("front", 1.0, 5.0), ("back", 3.0, 12.0)] {
        let mut mesh = shapes::uv_sphere(r, 64, 32, m);
        mesh.name = Some(name.into());
        let mesh = scene.add_mesh(mesh);
        scene.add_instance(mesh, Mat4::from_translation(Vec3::new(0.0, 0.0, -d)));
    }
    scene
}

fn view() -> View {
    let projection = Projection::Intrinsics {
        fx: F,
        fy: F,
        cx: CX,
        cy: CY,
        width: W,
        height: H,
        znear: 0.1,
        zfar: Some(100.0),
        distortion: None,
    };
    let mut view = View::new(Camera { name: None, projection, world_from_view: Mat4::IDENTITY }, W, H);
    view.read_depth = true;
    view
}

const LABELS: &str = r#"[{"mesh": "front", "id": 7, "name": "ball"}, {"mesh": "back", "id": 9, "name": "globe"}]"#;

/// The distance of pixel (x, y)'s center from the principal point.
fn rho(x: u32, y: u32) -> f32 {
    (x as f32 + 0.5 - CX).hypot(y as f32 + 0.5 - CY)
}

/// Checks `mask` against the analytic set `inside` (a function of ρ) at every pixel farther than
/// 0.5 px from each of `edges`.
fn holds(mask: &Mask, what: &str, edges: &[f32], inside: impl Fn(f32) -> bool) {
    let mut judged = 0;
    for y in 0..H {
        for x in 0..W {
            let r = rho(x, y);
            if edges.iter().any(|e| (r - e).abs() <= 0.5) {
                continue;
            }
            judged += 1;
            let got = mask.pixels[(y * W + x) as usize];
            assert_eq!(got, inside(r), "{what}: pixel ({x}, {y}) at ρ = {r:.2} px");
        }
    }
    assert!(judged > 11_000, "{what}: only {judged} pixels judged");
}

fn masks_hold_on<R: Renderer>(renderer: &R, name: &str) {
    let scene = scene();
    let view = view();
    let labels = Labels::from_json(LABELS).unwrap().resolve(&scene, None).unwrap();
    let groups = groups(&labels.iter().map(|l| l.object).collect::<Vec<_>>());
    assert_eq!(groups, vec![vec![0], vec![1]]);
    let mut prepared = renderer.prepare(&scene).unwrap();
    let amodal = amodal_masks(renderer, &mut prepared, &scene, &view, &groups).unwrap();
    let ids = renderer.render_aov(&prepared, &view, Aov::Instance).unwrap();
    let (ra, rb) = (disk_radius(1.0, 5.0), disk_radius(3.0, 12.0));
    assert!((ra - 20.412).abs() < 1e-3 && (rb - 25.820).abs() < 1e-3, "{ra} {rb}");
    holds(&amodal[0], &format!("{name}: A amodal"), &[ra], |r| r < ra);
    holds(&amodal[1], &format!("{name}: B amodal"), &[rb], |r| r < rb);
    let visible_a = Mask::of_instances(&ids, &[0]);
    let visible_b = Mask::of_instances(&ids, &[1]);
    holds(&visible_a, &format!("{name}: A visible"), &[ra], |r| r < ra);
    holds(&visible_b, &format!("{name}: B visible"), &[ra, rb], |r| ra < r && r < rb);
    // The visible masks partition what is drawn: no pixel in both, and each is inside its
    // amodal mask.
    for i in 0..(W * H) as usize {
        assert!(!(visible_a.pixels[i] && visible_b.pixels[i]));
        assert!(!visible_b.pixels[i] || amodal[1].pixels[i]);
    }
    // visib_fract of B: (R_B² − R_A²) / R_B² = 1 − (100² / 24) / (300² / 135) = 1 − 0.625 = 0.375;
    // the pixel counts approximate the areas to the edge pixels' share (~2 · 2π R / (π R²)).
    let fract = visible_b.count() as f64 / amodal[1].count() as f64;
    assert!((fract - 0.375).abs() < 0.02, "{name}: visib_fract {fract}");
    // Distance against depth at pixel (70, 50), on A: its center (70.5, 50.5) is 10.5 and 0.5 px
    // off the principal point, so the ray is √(1 + 0.105² + 0.005²) times its depth.
    let depth = renderer.render_aov(&prepared, &view, Aov::Depth).unwrap();
    let distance = renderer.render_aov(&prepared, &view, Aov::Distance).unwrap();
    let (AovData::Float(z), AovData::Float(d)) = (&depth.data, &distance.data) else { panic!("floats") };
    let i = (50 * W + 70) as usize;
    let ratio = f64::from(d[i]) / f64::from(z[i]);
    let expected = (1.0 + 0.105f64.powi(2) + 0.005f64.powi(2)).sqrt();
    assert!((ratio - expected).abs() < 1e-6, "{name}: distance / depth {ratio}, expected {expected}");
    assert!(z[0].is_infinite() && d[0].is_infinite(), "{name}: nothing drawn is +inf in both");
    // The pose is written back: the picture after the masks is the picture before them.
    let again = renderer.render_aov(&prepared, &view, Aov::Instance).unwrap();
    assert_eq!(again, ids, "{name}: the amodal passes left the scene's pose changed");
}

#[test]
fn amodal_and_visible_masks_are_the_analytic_disks_on_both_renderers() {
    masks_hold_on(&CpuRenderer::new(), "cpu");
    masks_hold_on(common::renderer(), "gpu");
}

#[test]
fn the_bop_folder_holds_the_documented_fields_and_a_pose_projects_onto_its_mask() {
    let dir = common::gltf_files::temp_dir("bop");
    let renderer = CpuRenderer::new();
    let scene = scene();
    let view = view();
    let labels = Labels::from_json(LABELS).unwrap().resolve(&scene, None).unwrap();
    let groups = groups(&labels.iter().map(|l| l.object).collect::<Vec<_>>());
    let mut prepared = renderer.prepare(&scene).unwrap();
    let amodal = amodal_masks(&renderer, &mut prepared, &scene, &view, &groups).unwrap();
    let frame = renderer.render(&prepared, &view).unwrap();
    let depth = renderer.render_aov(&prepared, &view, Aov::Depth).unwrap();
    let ids = renderer.render_aov(&prepared, &view, Aov::Instance).unwrap();
    let mut bop = Bop::new(&dir, 0.1).unwrap();
    let poses: Vec<Mat4> = scene.instances.iter().map(|i| i.world_from_model).collect();
    let v = BopView {
        frame: &frame,
        depth: &depth,
        ids: &ids,
        amodal: &amodal,
        view: &view,
        poses: &poses,
        labels: &labels,
    };
    assert_eq!(bop.add_view(&v).unwrap(), 0);
    assert_eq!(bop.add_view(&v).unwrap(), 1);
    bop.finish().unwrap();
    let json = |name: &str| -> Value { serde_json::from_slice(&std::fs::read(dir.join(name)).unwrap()).unwrap() };
    let camera = json("scene_camera.json");
    assert_eq!(camera["1"]["cam_K"], serde_json::json!([100.0, 0.0, 60.0, 0.0, 100.0, 50.0, 0.0, 0.0, 1.0]));
    assert_eq!(camera["0"]["depth_scale"], 0.1);
    // OpenCV's camera from glTF's world at the origin: y and z turn around.
    assert_eq!(camera["0"]["cam_R_w2c"], serde_json::json!([1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0]));
    let gt = json("scene_gt.json");
    let a = &gt["0"][0];
    assert_eq!(a["obj_id"], 7);
    // Sphere A at glTF (0, 0, −5) is at OpenCV (0, 0, 5) m = (0, 0, 5000) mm.
    let t: Vec<f32> = a["cam_t_m2c"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32).collect();
    assert!((t[0]).abs() < 1e-3 && (t[1]).abs() < 1e-3 && (t[2] - 5000.0).abs() < 1e-2, "{t:?}");
    // BOP's own projection of the model (mm) by cam_R_m2c, cam_t_m2c and cam_K lands each
    // vertex of sphere A on its mask, or within 1 px of it (a vertex on the silhouette).
    let r: Vec<f32> = a["cam_R_m2c"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32).collect();
    let r = Mat3::from_cols_array(&[r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8]]);
    let mask = image::open(dir.join("mask").join("000000_000000.png")).unwrap().to_luma8();
    let near = |u: f32, v: f32| {
        let (x0, y0) = ((u - 1.0).floor().max(0.0) as u32, (v - 1.0).floor().max(0.0) as u32);
        (x0..(u + 1.0).ceil().min(W as f32) as u32)
            .any(|x| (y0..(v + 1.0).ceil().min(H as f32) as u32).any(|y| mask.get_pixel(x, y)[0] == 255))
    };
    for p in &scene.meshes[0].positions {
        let c = r * (*p * 1000.0) + Vec3::from_slice(&t);
        let (u, v) = (F * c.x / c.z + CX, F * c.y / c.z + CY);
        assert!(near(u, v), "vertex {p} projects to ({u:.1}, {v:.1}), off A's mask");
    }
    let info = json("scene_gt_info.json");
    let b = &info["1"][1];
    let (all, visib) = (b["px_count_all"].as_f64().unwrap(), b["px_count_visib"].as_f64().unwrap());
    assert!((b["visib_fract"].as_f64().unwrap() - visib / all).abs() < 1e-12);
    assert!((visib / all - 0.375).abs() < 0.02);
    // bbox_obj of B: its disk, 25.82 px about (60, 50): x from floor(60 − 25.82) = 34 to 86.
    assert_eq!(b["bbox_obj"], serde_json::json!([34, 24, 52, 52]));
    // Depth in units of 0.1 mm: the center pixel sees A near its pole, 4 m away, on a facet of
    // the tessellation: its planar depth is where the pixel center's ray meets the nearest of
    // A's triangles (worked here by ray against triangle), to the unit.
    let d = image::open(dir.join("depth").join("000000.png")).unwrap().to_luma16();
    let center = d.get_pixel(60, 50)[0];
    let ray = Vec3::new((60.5 - CX) / F, -(50.5 - CY) / F, -1.0);
    let z = nearest_hit(&scene.meshes[0], Vec3::new(0.0, 0.0, -5.0), ray).expect("the ray meets A");
    assert!((3.999..4.01).contains(&z), "{z}");
    assert!((f32::from(center) - z * 10_000.0).abs() <= 1.0, "{center} for {z} m");
    assert_eq!(d.get_pixel(0, 0)[0], 0, "nothing drawn: 0");
    for sub in ["rgb/000001.png", "mask_visib/000001_000001.png", "mask/000001_000001.png"] {
        assert!(dir.join(sub).is_file(), "{sub}");
    }
}

#[test]
fn the_coco_file_has_one_annotation_per_seen_labelled_object() {
    let renderer = CpuRenderer::new();
    let scene = scene();
    let view = view();
    let labels = Labels::from_json(LABELS).unwrap().resolve(&scene, None).unwrap();
    let prepared = renderer.prepare(&scene).unwrap();
    let ids = renderer.render_aov(&prepared, &view, Aov::Instance).unwrap();
    let AovData::Id(data) = &ids.data else { panic!("ids") };
    let mut coco = Coco::new(&halfway::dataset::categories(&labels));
    coco.add_view("000000.png", &ids, &labels);
    let j = coco.to_json();
    let anns = j["annotations"].as_array().unwrap();
    assert_eq!(anns.len(), 2);
    for (ann, id) in anns.iter().zip([0u32, 1]) {
        let count = data.iter().filter(|&&i| i == id).count() as u64;
        assert_eq!(ann["area"].as_u64(), Some(count));
        assert_eq!(ann["image_id"], 1);
    }
    assert_eq!(anns[0]["category_id"], 7);
    assert_eq!(anns[1]["category_id"], 9);
    assert_eq!(j["categories"].as_array().unwrap().len(), 2);
}

/// The planar depth (along −Z) at which the ray from the origin along `ray` (z = −1) first meets
/// `mesh` placed at `offset`, by Möller and Trumbore's ray-triangle test.
fn nearest_hit(mesh: &halfway::Mesh, offset: Vec3, ray: Vec3) -> Option<f32> {
    let p = |i: u32| mesh.positions[i as usize] + offset;
    mesh.indices
        .chunks_exact(3)
        .filter_map(|t| {
            let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
            let (e1, e2) = (b - a, c - a);
            let q = ray.cross(e2);
            let det = e1.dot(q);
            if det.abs() < 1e-12 {
                return None;
            }
            let s = -a;
            let u = s.dot(q) / det;
            let r = s.cross(e1);
            let v = ray.dot(r) / det;
            let t = e2.dot(r) / det;
            (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
        })
        .min_by(f32::total_cmp)
}

/// The two spheres as a glTF file whose nodes are named "Front" and "Back", the front one's
/// `extras` saying `"category": "ball", "category_id": 7`; and a labels file naming "Back".
fn labelled_files(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let path = dir.join("spheres.gltf");
    halfway::write_gltf(&scene(), &path).unwrap();
    let mut gltf: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let nodes = gltf["nodes"].as_array_mut().unwrap();
    assert_eq!(nodes.len(), 2, "one node per instance");
    nodes[0]["name"] = "Front".into();
    nodes[0]["extras"] = serde_json::json!({"category": "ball", "category_id": 7});
    nodes[1]["name"] = "Back".into();
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let labels = dir.join("labels.json");
    std::fs::write(&labels, r#"[{"node": "Back", "id": 9, "name": "globe"}]"#).unwrap();
    let cameras = dir.join("cameras.json");
    std::fs::write(
        &cameras,
        r#"[{"name": "k0", "K": [[100, 0, 60], [0, 100, 50], [0, 0, 1]], "width": 120, "height": 100,
             "world_from_camera": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]},
            {"name": "k1", "K": [[100, 0, 60], [0, 100, 50], [0, 0, 1]], "width": 120, "height": 100,
             "world_from_camera": [[1, 0, 0, 0.2], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}]"#,
    )
    .unwrap();
    (path, labels, cameras)
}

#[test]
fn the_command_line_writes_bop_coco_and_nerf_that_their_readers_take() {
    let dir = common::gltf_files::temp_dir("datasets-cli");
    let (scene_file, labels, cameras) = labelled_files(&dir);
    let out = dir.join("out");
    let arg = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (bop, coco, nerf) = (out.join("bop"), out.join("coco.json"), out.join("nerf"));
    let run = common::cli::halfway(&[
        "render",
        &arg(&scene_file),
        "-o",
        &arg(&out.join("images/{camera}.png")),
        "--cameras",
        &arg(&cameras),
        "--labels",
        &arg(&labels),
        "--aov",
        "instance,depth,amodal,class",
        "--dataset",
        &format!("bop:{}", arg(&bop)),
        "--dataset",
        &format!("coco:{}", arg(&coco)),
        "--dataset",
        &format!("nerf:{}", arg(&nerf)),
        "--backend",
        "cpu",
        "--sidecar",
        "-q",
    ]);
    assert!(run.status.success(), "{}", common::cli::stderr(&run));
    let json = |p: &std::path::Path| -> Value { serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap() };
    // BOP: scene 000000, two images, the extras' and the rule's categories as obj_id.
    let gt = json(&bop.join("000000/scene_gt.json"));
    assert_eq!(gt["1"].as_array().unwrap().iter().map(|g| g["obj_id"].clone()).collect::<Vec<_>>(), [7, 9]);
    let info = json(&bop.join("000000/scene_gt_info.json"));
    let fract = info["0"][1]["visib_fract"].as_f64().unwrap();
    assert!((fract - 0.375).abs() < 0.02, "{fract}");
    for f in ["rgb/000001.png", "depth/000001.png", "mask/000001_000001.png", "mask_visib/000001_000000.png"] {
        assert!(bop.join("000000").join(f).is_file(), "{f}");
    }
    // COCO: relative file names, one annotation per sphere per image.
    let c = json(&coco);
    assert_eq!(c["images"][1]["file_name"], "images/k1.png");
    assert_eq!(c["annotations"].as_array().unwrap().len(), 4);
    assert_eq!(
        c["categories"],
        serde_json::json!([{"id": 7, "name": "ball", "supercategory": "ball"}, {"id": 9, "name": "globe", "supercategory": "globe"}])
    );
    // NeRF: the intrinsics once, the frames' pictures relative to its folder, the poses as given.
    let t = json(&nerf.join("transforms.json"));
    assert_eq!((t["fl_x"].as_f64(), t["cx"].as_f64(), t["w"].as_u64()), (Some(100.0), Some(60.0), Some(120)));
    assert_eq!(t["frames"][1]["file_path"], "../images/k1.png");
    assert_eq!(t["frames"][1]["transform_matrix"][0], serde_json::json!([1.0, 0.0, 0.0, 0.2]));
    assert_eq!(t["frames"][0]["depth_file_path"], "depth/000000.png");
    // The sidecar lists each instance's label.
    let side = json(&out.join("images/k0.json"));
    assert_eq!(side["labels"][0]["category"], serde_json::json!({"id": 7, "name": "ball"}));
    assert_eq!(side["outputs"]["class"], "k0.class.exr");
    // The class AOV holds the categories where the instance AOV holds their instances.
    let channel = |file: &str, name: &str| -> Vec<u32> {
        use exr::prelude::{FlatSamples, ReadChannels, ReadLayers, read};
        let image = read().no_deep_data().largest_resolution_level().all_channels().all_layers().all_attributes();
        let image = image.from_file(out.join("images").join(file)).unwrap();
        let c = image.layer_data[0].channel_data.list.iter().find(|c| c.name.to_string() == name).expect(name);
        let FlatSamples::U32(v) = &c.sample_data else { panic!("u32") };
        v.clone()
    };
    let (ids, classes) = (channel("k0.instance.exr", "id"), channel("k0.class.exr", "class"));
    for (id, class) in ids.iter().zip(&classes) {
        assert_eq!(*class, [7, 9].get(*id as usize).copied().unwrap_or(0));
    }
    // The amodal EXR: a channel per object; B's whole disk is more than what is seen of it.
    let b_amodal = channel("k0.amodal.exr", "object.1");
    let b_seen = ids.iter().filter(|&&i| i == 1).count();
    assert!(b_amodal.iter().filter(|&&v| v == 1).count() > b_seen + 1000);

    // The ecosystem's own reader: pycocotools loads the file, and each annotation's decoded
    // mask is its object's pixels in the instance AOV.
    let python = std::env::var("HALFWAY_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = std::process::Command::new(&python).args(["-c", "import pycocotools, numpy"]).output();
    if !probe.is_ok_and(|o| o.status.success()) {
        assert!(std::env::var_os("CI").is_none(), "CI: {python} lacks pycocotools (pip install pycocotools)");
        eprintln!("skipped: {python} has no pycocotools; the COCO file is not read back by it");
        return;
    }
    let ids_file = out.join("ids.json");
    std::fs::write(&ids_file, serde_json::to_vec(&ids).unwrap()).unwrap();
    let check = format!(
        r#"
import json, numpy as np
from pycocotools.coco import COCO
coco = COCO({coco:?})
ids = np.array(json.load(open({ids:?})), dtype=np.int64).reshape(100, 120)
anns = coco.loadAnns(coco.getAnnIds(imgIds=[1]))
assert len(anns) == 2, anns
for ann in anns:
    (instance,) = ann["halfway_instances"]
    mask = coco.annToMask(ann).astype(bool)
    assert (mask == (ids == instance)).all(), (instance, int((mask != (ids == instance)).sum()))
    assert mask.sum() == ann["area"]
print("ok", [a["category_id"] for a in anns])
"#,
        coco = arg(&coco),
        ids = arg(&ids_file)
    );
    let run = std::process::Command::new(&python).args(["-c", &check]).output().unwrap();
    assert!(run.status.success(), "{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    // pycocotools says what it loads before the check's line.
    assert_eq!(String::from_utf8_lossy(&run.stdout).lines().last(), Some("ok [7, 9]"));
}

#[test]
fn a_node_rule_makes_its_instances_one_object_and_extras_name_the_rest() {
    // The spheres under a parent node "Pair"; the front one's extras name a category too, but
    // a rule goes first.
    let dir = common::gltf_files::temp_dir("labels-parts");
    let path = dir.join("pair.gltf");
    halfway::write_gltf(&scene(), &path).unwrap();
    let mut gltf: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    gltf["nodes"][0]["extras"] = serde_json::json!({"category": "ball"});
    gltf["nodes"].as_array_mut().unwrap().push(serde_json::json!({"name": "Pair", "children": [0, 1]}));
    gltf["scenes"][0]["nodes"] = serde_json::json!([2]);
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let imported = halfway::load_gltf(&path, &halfway::ImportOptions::default()).unwrap();
    let resolve =
        |text: &str| Labels::from_json(text).unwrap().resolve(&imported.scene, Some(&imported.motion)).unwrap();
    let one = resolve(r#"[{"node": "Pa*", "id": 3, "name": "pair", "one_object": true}]"#);
    assert_eq!(one.iter().map(|l| l.object).collect::<Vec<_>>(), [0, 0]);
    assert!(one.iter().all(|l| l.category.as_ref().is_some_and(|c| c.id == 3)));
    // Without one_object each is an object of its own.
    let two = resolve(r#"[{"node": "Pair", "id": 3, "name": "pair"}]"#);
    assert_eq!(two.iter().map(|l| l.object).collect::<Vec<_>>(), [0, 1]);
    // No rule: the extras name the front sphere (the next free id, 1), the back one nothing.
    let extras = resolve("[]");
    assert_eq!(extras[0].category.as_ref().map(|c| (c.id, c.name.as_str())), Some((1, "ball")));
    assert_eq!(extras[1].category, None);
    // A rule naming "ball" with id 5 gives the extras' category that id.
    let named = resolve(r#"[{"mesh": "nothing", "id": 5, "name": "ball"}]"#);
    assert_eq!(named[0].category.as_ref().map(|c| c.id), Some(5));
    // Extras that give a rule's id another name are refused, naming the node.
    gltf["nodes"][0]["extras"] = serde_json::json!({"category": "ball", "category_id": 5});
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    let imported = halfway::load_gltf(&path, &halfway::ImportOptions::default()).unwrap();
    let e = Labels::from_json(r#"[{"mesh": "nothing", "id": 5, "name": "cube"}]"#)
        .unwrap()
        .resolve(&imported.scene, Some(&imported.motion))
        .unwrap_err();
    assert!(e.to_string().contains("node 0") && e.to_string().contains("\"cube\""), "{e}");
}

#[test]
fn impossible_dataset_options_are_refused_naming_what_is_wrong() {
    let dir = common::gltf_files::temp_dir("datasets-refused");
    let (scene_file, labels, _) = labelled_files(&dir);
    let scene = scene_file.to_str().unwrap().to_string();
    let out = dir.join("x.png").to_str().unwrap().to_string();
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let pattern = dir.join("{scene}.png").to_str().unwrap().to_string();
    let refused = |extra: &[&str], says: &str| {
        // Two scenes need {scene} in the pattern.
        let out = if extra.iter().filter(|a| a.ends_with(".gltf")).count() > 0 { &pattern } else { &out };
        let mut args = vec!["render", scene.as_str(), "-o", out.as_str(), "--backend", "cpu", "-q"];
        args.extend(extra);
        let run = common::cli::halfway(&args);
        let stderr = common::cli::stderr(&run);
        assert!(!run.status.success(), "{extra:?} was not refused");
        assert!(stderr.contains(says), "{extra:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{extra:?}: {stderr}");
    };
    refused(&["--dataset", "coco:a.txt"], "a COCO file ends in .json");
    refused(&["--dataset", "kitti:a"], "not a dataset format");
    refused(&["--dataset", "bop:a", "--dataset", "bop:b"], "each format once");
    std::fs::copy(&scene_file, dir.join("again.gltf")).unwrap();
    refused(&["--dataset", &format!("nerf:{}", at("n")), &at("again.gltf")], "one scene's views; 2 scenes given");
    refused(&["--dataset", &format!("bop:{}", at("b")), "--shard", "1/2"], "--dataset with --shard");
    refused(&["--dataset", &format!("bop:{}", at("b")), "--depth-scale", "0"], "--depth-scale 0");
    refused(&["--labels", &at("missing.json"), "--aov", "class"], "missing.json");
    std::fs::write(dir.join("bad.json"), r#"[{"node": "a", "id": 0, "name": "a"}]"#).unwrap();
    refused(&["--labels", &at("bad.json"), "--aov", "class"], "rule 0: id 0");
    // An orthographic view has no K: the job fails, saying why, and nothing of BOP's is made up.
    std::fs::write(dir.join("ortho.json"), r#"[{"name": "o", "eye": [0, 0, 5], "target": [0, 0, 0], "ymag": 2}]"#)
        .unwrap();
    let labels = labels.to_str().unwrap();
    refused(
        &["--dataset", &format!("bop:{}", at("ortho")), "--cameras", &at("ortho.json"), "--labels", labels],
        "orthographic",
    );
    assert!(!dir.join("ortho/000000/scene_gt.json").exists(), "no BOP entry for a view without K");
}
