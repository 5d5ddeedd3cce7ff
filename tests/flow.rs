//! The flow AOVs ([`Aov::Flow`], [`Aov::BackwardFlow`]) on both renderers: a face moved by a
//! known amount under an off-center pinhole camera, where the flow at every covered pixel is
//! worked out by hand from the intrinsics (to 0.01 px); camera motion against the opposite
//! object motion; a skinned strip bending between two times against the flow computed from its
//! posed vertices by hand (the pixel center's barycentrics on the posed triangle, carried to the
//! next pose); a Khronos rig on the GPU against the reference; and the mistakes refused.

mod common;

use common::gltf_files::*;
use common::*;
use glam::{Mat4, Vec2, Vec3};
use halfway::{
    Aov, AovFrame, Camera, CpuRenderer, Error, ImportOptions, Moment, PoseError, Projection, Renderer, Scene, View,
    ViewError, load_gltf, shapes,
};
use serde_json::json;

/// 64×48 pixels, fx ≠ fy, the principal point off the center (32, 24).
const K: Projection = Projection::Intrinsics {
    fx: 70.0,
    fy: 50.0,
    cx: 27.0,
    cy: 20.0,
    width: 64,
    height: 48,
    znear: 0.5,
    zfar: Some(20.0),
    distortion: None,
};
const FX: f32 = 70.0;
const FY: f32 = 50.0;
const CX: f32 = 27.0;
const CY: f32 = 20.0;

/// How far a flow may be from the hand-computed one: the 0.01 px.
const FLOW_TOLERANCE: f32 = 0.01;

/// A camera with glTF's axes (looking down −Z, +Y up) at `eye`.
fn camera_at(eye: Vec3) -> Camera {
    Camera { name: None, projection: K, world_from_view: Mat4::from_translation(eye) }
}

/// One face, 2 × 1.6, facing +Z at depth 4 in front of the origin, moved by `offset`.
fn face(offset: Vec3) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_material(black());
    let quad = scene.add_mesh(shapes::quad(1.0, 0.0, m));
    let at = Mat4::from_translation(Vec3::new(0.1, -0.21, -4.0) + offset) * Mat4::from_scale(Vec3::new(1.0, 0.8, 1.0));
    scene.add_instance(quad, at);
    scene
}

fn view(camera: Camera) -> View {
    View::new(camera, 64, 48)
}

/// The flow of `aov` rendered by `renderer` from `scene` seen by `camera` to the moment `to`.
fn flow<R: Renderer>(renderer: &R, scene: &Scene, camera: &Camera, aov: Aov, to: Moment) -> AovFrame {
    let prepared = renderer.prepare(scene).unwrap();
    renderer.render_flow(&prepared, &view(camera.clone()), aov, to).unwrap()
}

/// Both renderers' flow of the same case.
fn flows(scene: &Scene, camera: &Camera, aov: Aov, to: Moment) -> [(&'static str, AovFrame); 2] {
    [("gpu", flow(renderer(), scene, camera, aov, to)), ("cpu", flow(&CpuRenderer::new(), scene, camera, aov, to))]
}

/// The pixels the instance AOV covers.
fn covered(scene: &Scene, camera: &Camera) -> Vec<(u32, u32)> {
    let cpu = CpuRenderer::new();
    let ids = cpu.render_aov(&cpu.prepare(scene).unwrap(), &view(camera.clone()), Aov::Instance).unwrap();
    let mut out = Vec::new();
    for y in 0..ids.height {
        for x in 0..ids.width {
            if ids.id(x, y) != Some(AovFrame::NO_ID) {
                out.push((x, y));
            }
        }
    }
    out
}

#[track_caller]
fn assert_flow(name: &str, frame: &AovFrame, x: u32, y: u32, expected: Vec2) {
    let got = frame.value(x, y).unwrap();
    assert!(
        (got[0] - expected.x).abs() <= FLOW_TOLERANCE && (got[1] - expected.y).abs() <= FLOW_TOLERANCE,
        "{name}: flow at ({x}, {y}) is {got:?}, expected {expected}"
    );
}

#[test]
fn a_face_moved_by_a_known_amount_flows_as_the_intrinsics_say() {
    let camera = camera_at(Vec3::ZERO);
    let now = face(Vec3::ZERO);
    let pixels = covered(&now, &camera);
    // The face spans x in [−0.9, 1.1] and y in [−1.01, 0.59] at depth 4: u from 11.25 to
    // 46.25, v from 12.625 to 32.625, so 35 × 20 pixel centers.
    assert_eq!(pixels.len(), 35 * 20);

    // Parallel to the image: every point moves by fx·dx/Z, −fy·dy/Z (y down), the same at each
    // pixel: (70·0.2/4, 50·0.1/4) = (3.5, 1.25).
    let across = face(Vec3::new(0.2, -0.1, 0.0));
    for (name, frame) in flows(&now, &camera, Aov::Flow, Moment { scene: &across, camera: &camera }) {
        assert_eq!(frame.aov, Aov::Flow);
        for &(x, y) in &pixels {
            assert_flow(name, &frame, x, y, Vec2::new(3.5, 1.25));
        }
        // Nothing drawn: (0, 0).
        assert_eq!(frame.value(0, 0), Some(&[0.0, 0.0][..]));
    }

    // Towards the camera as well: the point seen at pixel center (u, v) at depth 4 is
    // X = (u − cx)·4/fx, Y = −(v − cy)·4/fy; it moves to X + 0.2, Y − 0.1 at depth 3.5, and lands
    // at u' = cx + fx (X + 0.2)/3.5, v' = cy − fy (Y − 0.1)/3.5.
    let nearer = face(Vec3::new(0.2, -0.1, 0.5));
    for (name, frame) in flows(&now, &camera, Aov::Flow, Moment { scene: &nearer, camera: &camera }) {
        for &(x, y) in &pixels {
            let (u, v) = (x as f32 + 0.5, y as f32 + 0.5);
            let (big_x, big_y) = ((u - CX) * 4.0 / FX, -(v - CY) * 4.0 / FY);
            let landed = Vec2::new(CX + FX * (big_x + 0.2) / 3.5, CY - FY * (big_y - 0.1) / 3.5);
            assert_flow(name, &frame, x, y, landed - Vec2::new(u, v));
        }
    }

    // The backward flow of the moved picture, back to the first moment: (−3.5, −1.25) on the
    // face where it is then.
    let back_pixels = covered(&across, &camera);
    for (name, frame) in flows(&across, &camera, Aov::BackwardFlow, Moment { scene: &now, camera: &camera }) {
        assert_eq!(frame.aov, Aov::BackwardFlow);
        for &(x, y) in &back_pixels {
            assert_flow(name, &frame, x, y, Vec2::new(-3.5, -1.25));
        }
    }
}

#[test]
fn camera_motion_flows_as_the_opposite_object_motion_and_both_add_up() {
    let camera = camera_at(Vec3::ZERO);
    let now = face(Vec3::ZERO);
    let pixels = covered(&now, &camera);
    let moved_camera = camera_at(Vec3::new(-0.2, 0.1, -0.5));
    let moved_object = face(Vec3::new(0.2, -0.1, 0.5));
    let [(_, gpu_object), (_, cpu_object)] =
        flows(&now, &camera, Aov::Flow, Moment { scene: &moved_object, camera: &camera });
    let by_camera = flows(&now, &camera, Aov::Flow, Moment { scene: &now, camera: &moved_camera });
    for ((name, frame), reference) in by_camera.iter().zip([&gpu_object, &cpu_object]) {
        for &(x, y) in &pixels {
            let expected = reference.value(x, y).unwrap();
            assert_flow(name, frame, x, y, Vec2::new(expected[0], expected[1]));
        }
    }
    // Half the motion by the object, half by the camera: the same flow.
    let half_object = face(Vec3::new(0.1, -0.05, 0.25));
    let half_camera = camera_at(Vec3::new(-0.1, 0.05, -0.25));
    let both = flows(&now, &camera, Aov::Flow, Moment { scene: &half_object, camera: &half_camera });
    for ((name, frame), reference) in both.iter().zip([&gpu_object, &cpu_object]) {
        for &(x, y) in &pixels {
            let expected = reference.value(x, y).unwrap();
            assert_flow(name, frame, x, y, Vec2::new(expected[0], expected[1]));
        }
    }
    // A camera that turns, the object still: a pinhole's rotation moves each pixel whatever the
    // depth. Turned by θ about +Y (to the left), a point seen at angle a = atan((u − cx)/fx)
    // right of the axis is at a + θ, and nearer the image plane by cos(a + θ)/cos(a):
    // u' = cx + fx·tan(a + θ), v' = cy + (v − cy)·cos(a)/cos(a + θ).
    let turn = 2f32.to_radians();
    let turned = Camera { world_from_view: Mat4::from_rotation_y(turn), ..camera.clone() };
    for (name, frame) in flows(&now, &camera, Aov::Flow, Moment { scene: &now, camera: &turned }) {
        for &(x, y) in &pixels {
            let (u, v) = (x as f32 + 0.5, y as f32 + 0.5);
            let a = ((u - CX) / FX).atan();
            let landed = Vec2::new(CX + FX * (a + turn).tan(), CY + (v - CY) * a.cos() / (a + turn).cos());
            assert_flow(name, &frame, x, y, landed - Vec2::new(u, v));
        }
    }
}

fn import(name: &str, doc: serde_json::Value) -> halfway::Imported {
    let dir = temp_dir(&format!("flow-{name}"));
    load_gltf(write(&dir, &format!("{name}.gltf"), &doc), &ImportOptions::default()).unwrap()
}

/// Barycentric weights of `p` in the 2D triangle `t`, where `p` is inside it and off its edges
/// (a pixel center on an edge is the fill rule's to give to one side or the other).
fn inside(t: [Vec2; 3], p: Vec2) -> Option<[f32; 3]> {
    let cross = |a: Vec2, b: Vec2| a.x * b.y - a.y * b.x;
    let area = cross(t[1] - t[0], t[2] - t[0]);
    let l1 = cross(p - t[0], t[2] - t[0]) / area;
    let l2 = cross(t[1] - t[0], p - t[0]) / area;
    let l0 = 1.0 - l1 - l2;
    [l0, l1, l2].iter().all(|l| *l > 1e-4).then_some([l0, l1, l2])
}

#[test]
fn a_skinned_strip_flows_as_its_posed_vertices_say() {
    // tests/common's strip: its tip pair follows the elbow joint, which "bend" turns about +Z
    // from 0° at t = 0 to 90° at t = 1.
    let imported = import("strip", strip().finish());
    let bend = imported.motion.find_animation("bend");
    let (t, dt) = (0.3, 0.25);
    let mut now = imported.scene.clone();
    imported.motion.pose(&mut now, bend, t).unwrap();
    let mut next = imported.scene.clone();
    imported.motion.pose(&mut next, bend, t + dt).unwrap();

    // Orthographic from +Z over x, y in [−0.5, 2.5]: 32×32 pixels of 3/32; a world point (x, y)
    // is at pixel coordinates ((x + 0.5)·32/3, (2.5 − y)·32/3).
    let projection = Projection::Orthographic { xmag: 1.5, ymag: 1.5, znear: 1.0, zfar: 9.0 };
    let camera = Camera::look_at(Vec3::new(1.0, 1.0, 5.0), Vec3::new(1.0, 1.0, 0.0), Vec3::Y, projection);
    let scale = 32.0 / 3.0;
    let to_pixels = |p: Vec3| Vec2::new((p.x + 0.5) * scale, (2.5 - p.y) * scale);
    let (mesh_now, mesh_next) = (&now.meshes[now.instances[0].mesh], &next.meshes[next.instances[0].mesh]);
    let view = View::new(camera.clone(), 32, 32);

    for (name, frame) in [
        ("gpu", flow_of(renderer(), &now, &view, &next, &camera)),
        ("cpu", flow_of(&CpuRenderer::new(), &now, &view, &next, &camera)),
    ] {
        let mut checked = 0;
        let mut moving = 0;
        for y in 0..32 {
            for x in 0..32 {
                let center = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                // The pixel center's triangle and weights on the strip as posed now (its
                // vertices projected by hand); where it is on none, nothing is drawn.
                let hit = mesh_now.indices.chunks_exact(3).find_map(|tri| {
                    let corners = [0, 1, 2].map(|k| to_pixels(mesh_now.positions[tri[k] as usize]));
                    inside(corners, center).map(|l| (tri, l))
                });
                let got = frame.value(x, y).unwrap();
                let Some((tri, l)) = hit else {
                    continue;
                };
                let moved: Vec3 = (0..3).map(|k| mesh_next.positions[tri[k] as usize] * l[k]).sum();
                let expected = to_pixels(moved) - center;
                assert!(
                    (got[0] - expected.x).abs() <= FLOW_TOLERANCE && (got[1] - expected.y).abs() <= FLOW_TOLERANCE,
                    "{name}: flow at ({x}, {y}) is {got:?}, expected {expected}"
                );
                checked += 1;
                moving += usize::from(expected.length() > 0.5);
            }
        }
        // The strip covers about 2 × 0.2 world units: 45 pixels; the bending half moves.
        assert!(checked > 30 && moving > 10, "{name}: {checked} pixels checked, {moving} moving");
    }
}

fn flow_of<R: Renderer>(renderer: &R, now: &Scene, view: &View, next: &Scene, camera: &Camera) -> AovFrame {
    let prepared = renderer.prepare(now).unwrap();
    renderer.render_flow(&prepared, view, Aov::Flow, Moment { scene: next, camera }).unwrap()
}

/// A Khronos rig between two times, skin and node animation, on the GPU against the reference:
/// where both draw, the flows agree (skip, saying so, without `../shared`).
#[test]
fn a_khronos_rig_flows_alike_on_both_renderers() {
    // sample_path says what is skipped (and fails in CI) where the samples are absent.
    let Some(path) = sample_path("CesiumMan/glTF/CesiumMan.gltf") else { return };
    let imported = load_gltf(&path, &ImportOptions::default()).unwrap();
    let (mut now, mut next) = (imported.scene.clone(), imported.scene.clone());
    imported.motion.pose(&mut now, Some(0), 0.5).unwrap();
    imported.motion.pose(&mut next, Some(0), 0.5 + 1.0 / 24.0).unwrap();
    let view = halfway::View::resolve(&now, &halfway::ViewSpec::default().with_size(Some((96, 96)))).unwrap();
    let camera = view.camera.clone();
    let gpu = flow_of(renderer(), &now, &view, &next, &camera);
    let cpu = flow_of(&CpuRenderer::new(), &now, &view, &next, &camera);
    let ids = CpuRenderer::new().render_aov(&CpuRenderer::new().prepare(&now).unwrap(), &view, Aov::Instance).unwrap();
    let (mut compared, mut largest, mut moving) = (0, 0.0f32, 0);
    for y in 0..96 {
        for x in 0..96 {
            if ids.id(x, y) == Some(AovFrame::NO_ID) {
                continue;
            }
            let (g, c) = (gpu.value(x, y).unwrap(), cpu.value(x, y).unwrap());
            // Both renderers see the same triangle at nearly every pixel center; where an edge
            // passes through the center they may take neighbours, whose points differ.
            let d = (g[0] - c[0]).abs().max((g[1] - c[1]).abs());
            if d > FLOW_TOLERANCE {
                largest = largest.max(d);
                continue;
            }
            compared += 1;
            moving += usize::from(c[0].hypot(c[1]) > 0.1);
        }
    }
    let total = (0..96 * 96).filter(|i| ids.id(i % 96, i / 96) != Some(AovFrame::NO_ID)).count();
    assert!(
        compared * 100 >= total * 99,
        "{compared} of {total} pixels agree to {FLOW_TOLERANCE} px (worst {largest})"
    );
    assert!(moving * 4 > total, "the walk moves most of the figure: {moving} of {total} pixels");
}

#[test]
fn flows_without_their_moment_and_moments_of_another_scene_are_refused() {
    let camera = camera_at(Vec3::ZERO);
    let scene = face(Vec3::ZERO);
    let cpu = CpuRenderer::new();
    let prepared = cpu.prepare(&scene).unwrap();
    let err = cpu.render_aov(&prepared, &view(camera.clone()), Aov::Flow).unwrap_err();
    assert!(matches!(err, Error::View(ViewError::FlowMoment { aov: Aov::Flow })), "{err:?}");
    assert!(err.to_string().contains("render_flow"), "{err}");
    let result =
        cpu.render_flow(&prepared, &view(camera.clone()), Aov::Depth, Moment { scene: &scene, camera: &camera });
    assert!(matches!(result, Err(Error::View(ViewError::FlowMoment { aov: Aov::Depth }))), "{:?}", result.err());

    // A moment whose scene has another shape (one more instance) cannot be paired vertex by vertex.
    let mut other = scene.clone();
    other.add_instance(0, Mat4::IDENTITY);
    let gpu = renderer();
    let gpu_prepared = gpu.prepare(&scene).unwrap();
    let to = Moment { scene: &other, camera: &camera };
    for result in [
        cpu.render_flow(&prepared, &view(camera.clone()), Aov::Flow, to),
        gpu.render_flow(&gpu_prepared, &view(camera.clone()), Aov::Flow, to),
    ] {
        assert!(matches!(result, Err(Error::Pose(PoseError { .. }))), "{:?}", result.err());
    }
    // The other camera's intrinsics must take the view's size, as the view's own must.
    let wide = Projection::Intrinsics {
        fx: FX,
        fy: FY,
        cx: CX,
        cy: CY,
        width: 100,
        height: 48,
        znear: 0.5,
        zfar: None,
        distortion: None,
    };
    let wide = Camera { projection: wide, ..camera.clone() };
    let result = cpu.render_flow(&prepared, &view(camera.clone()), Aov::Flow, Moment { scene: &scene, camera: &wide });
    assert!(matches!(result, Err(Error::View(ViewError::IntrinsicsAspect { .. }))), "{:?}", result.err());
}

/// The flow channels (R = dx, G = dy) of a flow AOV's EXR, row by row.
fn read_flow(path: &std::path::Path) -> (Vec<f32>, Vec<f32>) {
    use exr::prelude::{FlatSamples, ReadChannels, ReadLayers, read};
    let image = read().no_deep_data().largest_resolution_level().all_channels().all_layers().all_attributes();
    let image = image.from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let channel = |name: &str| {
        let list = &image.layer_data[0].channel_data.list;
        let c = list.iter().find(|c| c.name.to_string() == name).unwrap_or_else(|| panic!("channel {name}"));
        let FlatSamples::F32(v) = &c.sample_data else { panic!("f32 flow") };
        v.clone()
    };
    (channel("R"), channel("G"))
}

/// Through the binary, on both renderers: a quad whose node moves at 1 m/s along +x, at depth 4,
/// seen by two `--cameras` of intrinsics (fx = fy = 80), "a" at the origin and "b" 0.05 m to its
/// left, at --time 0.5 and --fps 10 (dt = 0.1 s). A point at depth 4 shifted by s meters
/// relative to the camera moves 80 · s / 4 = 20 s pixels:
/// - view a forward: the quad +0.1, the camera to b (−0.05): +0.15 m, 3 px;
/// - view a backward: the first view keeps its camera, the quad −0.1: −2 px;
/// - view b forward: the last view keeps its camera, the quad +0.1: +2 px;
/// - view b backward: the camera back to a (+0.05), the quad −0.1: −3 px.
#[test]
fn the_binary_writes_flows_between_times_and_views() {
    let dir = temp_dir("flow-cli");
    let mut doc = Doc::new();
    let m = doc.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1]}}));
    let position = doc.floats(&QUAD_POSITIONS, 3);
    let normal = doc.floats(&QUAD_NORMALS, 3);
    let indices = doc.indices(&QUAD_INDICES);
    let mesh =
        doc.mesh(json!({"attributes": {"POSITION": position, "NORMAL": normal}, "indices": indices, "material": m}));
    doc.node(json!({"mesh": mesh, "translation": [0, 0, -4]}));
    let input = doc.floats(&[0.0, 1.0], 1);
    let output = doc.floats(&[0.0, 0.0, -4.0, 1.0, 0.0, -4.0], 3);
    doc.json["animations"] = json!([{
        "samplers": [{"input": input, "output": output, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
    }]);
    let scene = write(&dir, "moving.gltf", &doc.finish());
    let cameras = dir.join("cameras.json");
    let camera = |name: &str, x: f32| {
        json!({"name": name, "K": [[80, 0, 32], [0, 80, 24], [0, 0, 1]], "width": 64, "height": 48,
               "world_from_camera": [[1, 0, 0, x], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]})
    };
    std::fs::write(&cameras, json!([camera("a", 0.0), camera("b", -0.05)]).to_string()).unwrap();
    for backend in ["gpu", "cpu"] {
        let out = dir.join(backend);
        let pattern = out.join("{camera}.png");
        let run = common::cli::halfway(&[
            "render",
            scene.to_str().unwrap(),
            "--cameras",
            cameras.to_str().unwrap(),
            "-o",
            pattern.to_str().unwrap(),
            "--aov",
            "flow,backward_flow",
            "--time",
            "0.5",
            "--fps",
            "10",
            "--sidecar",
            "--backend",
            backend,
            "-q",
        ]);
        assert!(run.status.success(), "{backend}: {}", common::cli::stderr(&run));
        for (view, forward, backward) in [("a", 3.0, -2.0), ("b", 2.0, -3.0)] {
            for (aov, expected) in [("flow", forward), ("backward_flow", backward)] {
                let (dx, dy) = read_flow(&out.join(format!("{view}.{aov}.exr")));
                // Columns 8 to 55 see the quad at every moment (its edges are at u = 2 and 62 now).
                for y in [0usize, 24, 47] {
                    for x in [8usize, 32, 55] {
                        let (got_x, got_y) = (dx[y * 64 + x], dy[y * 64 + x]);
                        assert!(
                            (got_x - expected).abs() <= FLOW_TOLERANCE && got_y.abs() <= FLOW_TOLERANCE,
                            "{backend}: {view}.{aov}.exr at ({x}, {y}) is ({got_x}, {got_y}), expected ({expected}, 0)"
                        );
                    }
                }
            }
            let sidecar: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join(format!("{view}.json"))).unwrap()).unwrap();
            // The next view of both is b (the last has none but itself), the previous one a.
            assert_eq!(sidecar["flow"]["flow"]["view"], 1, "{sidecar:#}");
            assert_eq!(sidecar["flow"]["backward_flow"]["view"], 0, "{sidecar:#}");
            assert!((sidecar["flow"]["dt"].as_f64().unwrap() - 0.1).abs() < 1e-6);
            assert!((sidecar["flow"]["flow"]["time"].as_f64().unwrap() - 0.6).abs() < 1e-6);
        }
    }
    // A time step without a flow to use it, and one that is not a time.
    for (extra, wanted) in
        [(&["--fps", "30"][..], "no flow is asked"), (&["--aov", "flow", "--flow-dt", "0"][..], "above 0")]
    {
        let mut args = vec!["render", scene.to_str().unwrap(), "-o", "/tmp/halfway-flow-refused.png", "-q"];
        args.extend(extra);
        let run = common::cli::halfway(&args);
        assert!(!run.status.success(), "{extra:?} should fail");
        assert!(common::cli::stderr(&run).contains(wanted), "{extra:?}: {}", common::cli::stderr(&run));
    }
}
