//! Animations, skins and morph targets: files written here, each expected vertex, value and pixel
//! worked out by hand from the glTF 2.0 specification's formulas, on both renderers; the Khronos
//! rigs posed on the GPU against the reference; a prepared scene posed again in place against a
//! fresh one; and malformed motion data as clear errors.

mod common;

use common::gltf_files::*;
use common::*;
use glam::{Mat4, Vec3};
use halfway::golden::{compare, gpu_vs_reference_sampled};
use halfway::{
    ColorFormat, CpuRenderer, Frame, ImportOptions, Imported, Renderer, View, ViewSpec, defaults, load_gltf,
};
use serde_json::{Value, json};

fn import(name: &str, doc: Value) -> Result<Imported, String> {
    let dir = temp_dir(&format!("motion-{name}"));
    let path = write(&dir, &format!("{name}.gltf"), &doc);
    load_gltf(&path, &ImportOptions::default()).map_err(|e| e.to_string())
}

/// The fraction of pixels drawn (the background is transparent).
fn coverage(frame: &Frame) -> f32 {
    let rgba = frame.to_rgba8(ColorFormat::Srgb8);
    rgba.chunks_exact(4).filter(|p| p[3] > 0).count() as f32 / (rgba.len() / 4) as f32
}

/// The most two frames differ in any 8-bit channel.
fn max_difference(a: &Frame, b: &Frame) -> u8 {
    let (a, b) = (a.to_rgba8(ColorFormat::Srgb8), b.to_rgba8(ColorFormat::Srgb8));
    a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}

#[track_caller]
fn assert_near(got: Vec3, expected: Vec3) {
    assert!((got - expected).abs().max_element() < 1e-5, "got {got}, expected {expected}");
}

/// An orthographic view from +Z of x, y in [−0.5, 2.5]: 24×24 pixels of 0.125.
fn strip_view() -> View {
    let projection = halfway::Projection::Orthographic { xmag: 1.5, ymag: 1.5, znear: 1.0, zfar: 9.0 };
    let camera = halfway::Camera::look_at(Vec3::new(1.0, 1.0, 5.0), Vec3::new(1.0, 1.0, 0.0), Vec3::Y, projection);
    float_view(camera, 24, 24)
}

/// The pixel whose center is nearest world (x, y) in [`strip_view`].
fn pixel(x: f32, y: f32) -> (u32, u32) {
    (((x + 0.5) / 0.125) as u32, ((2.5 - y) / 0.125) as u32)
}

#[test]
fn a_two_joint_strip_bends_as_its_animation_says() {
    let imported = import("strip", strip().finish()).unwrap();
    let motion = &imported.motion;
    assert_eq!(motion.animations().len(), 2);
    let bend = motion.find_animation("bend").expect("the animation named bend");
    assert_eq!(bend, 1);
    let mut scene = imported.scene.clone();

    // The tip pair: J_1 = world(elbow) · inverse_bind = T(1, 0, 0) · R(θ) · T(−1, 0, 0), so a
    // tip vertex (2, ±0.1) turns by θ about (1, 0): (1 + cos θ ∓ 0.1·(−sin θ)... written out:
    // x = 1 + cos θ − (±0.1) sin θ, y = sin θ + (±0.1) cos θ. LINEAR slerp from 0° to 90°:
    // θ(0) = 0, θ(0.25) = 22.5° (a slerp turns at a constant rate; a normalized lerp would
    // give 20.7°), θ(0.5) = 45°, θ(1) = 90°, and after the last key still 90°.
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let (c8, s8) = (22.5f32.to_radians().cos(), 22.5f32.to_radians().sin());
    for (t, (cos, sin)) in [(0.0, (1.0, 0.0)), (0.25, (c8, s8)), (0.5, (s, s)), (1.0, (0.0, 1.0)), (3.0, (0.0, 1.0))] {
        motion.pose(&mut scene, Some(bend), t).unwrap();
        let mesh = &scene.meshes[scene.instances[0].mesh];
        // The skinned node's translation (5, 5, 5) is ignored: the instance is the identity.
        assert_eq!(scene.instances[0].world_from_model, Mat4::IDENTITY);
        let find = |p: Vec3| mesh.positions.iter().any(|q| (*q - p).abs().max_element() < 1e-5);
        for (h, label) in [(-0.1f32, "lower"), (0.1, "upper")] {
            let expected = Vec3::new(1.0 + cos - h * sin, sin + h * cos, 0.0);
            assert!(find(expected), "t = {t}: the {label} tip vertex is not at {expected}: {:?}", mesh.positions);
            // The elbow pair follows joint 0, which does not move.
            assert!(find(Vec3::new(1.0, h, 0.0)));
        }
    }

    // Silhouettes, on both renderers: at t = 0 the strip lies along the x axis; at t = 1 its
    // second half points up from the elbow (x in [0.9, 1.1] at y = 1); at t = 0.5 the tip's
    // center is at (1 + cos 45°, sin 45°) = (1.707, 0.707).
    let view = strip_view();
    let covered = |scene: &halfway::Scene, x: f32, y: f32| {
        let frames = render(scene, &view);
        let (px, py) = pixel(x, y);
        frames.each().map(|(name, f)| (name, f.linear(px, py)[0]))
    };
    let expect = |scene: &halfway::Scene, t: f32, x: f32, y: f32, on: bool| {
        for (name, v) in covered(scene, x, y) {
            assert_eq!(
                v,
                if on { 1.0 } else { 0.0 },
                "{name}: t = {t}, pixel at ({x}, {y}) should be {}",
                if on { "covered" } else { "empty" }
            );
        }
    };
    for (t, on_axis, up, diagonal) in [(0.0, true, false, false), (0.5, false, false, true), (1.0, false, true, false)]
    {
        motion.pose(&mut scene, Some(bend), t).unwrap();
        expect(&scene, t, 1.8, 0.0, on_axis);
        expect(&scene, t, 1.0, 0.8, up);
        expect(&scene, t, 1.65, 0.65, diagonal);
        expect(&scene, t, 0.5, 0.0, true); // the first half never moves
    }
    // The other animation, by index, keeps the strip straight at every time.
    motion.pose(&mut scene, motion.find_animation("still"), 1.0).unwrap();
    expect(&scene, 1.0, 1.8, 0.0, true);
}

#[test]
fn the_first_animation_at_zero_is_what_import_gives_and_none_is_the_rest_pose() {
    // Make "bend" the first animation and start it at 45°: the imported scene is posed at 45°;
    // posing with no animation gives the rest pose (the elbow's rest rotation: none).
    let mut doc = strip();
    let animations = doc.json["animations"].as_array().unwrap().clone();
    doc.json["animations"] = json!([animations[1], animations[0]]);
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let eighth = [0.0, 0.0, (std::f32::consts::PI / 8.0).sin(), (std::f32::consts::PI / 8.0).cos()];
    let quarter = [0.0, 0.0, s, s];
    let bend = sampler(&mut doc, "LINEAR", &[0.0, 1.0], &[eighth, quarter].concat(), 4);
    doc.json["animations"][0]["samplers"] = json!([bend]);
    let imported = import("strip-first", doc.finish()).unwrap();
    let tip = |scene: &halfway::Scene| {
        let mesh = &scene.meshes[0];
        mesh.positions.iter().copied().fold(Vec3::splat(f32::MIN), Vec3::max)
    };
    // Upper tip at 45°: (1 + s − 0.1 s, s + 0.1 s); the maximum x is the lower tip's, 1 + s + 0.1 s.
    assert_near(tip(&imported.scene), Vec3::new(1.0 + 1.1 * s, 1.1 * s, 0.0));
    let mut scene = imported.scene.clone();
    imported.motion.pose(&mut scene, None, 0.0).unwrap();
    assert_near(tip(&scene), Vec3::new(2.0, 0.1, 0.0));
}

/// A node whose translation is driven by one channel of `interpolation`, keys at t = 1 and 3.
fn translated(interpolation: &str, output: &[f32]) -> Imported {
    let mut doc = Doc::new();
    let m = unlit_white(&mut doc);
    let position = doc.floats(&QUAD_POSITIONS, 3);
    let indices = doc.indices(&QUAD_INDICES);
    let mesh = doc.mesh(json!({"attributes": {"POSITION": position}, "indices": indices, "material": m}));
    doc.node(json!({"mesh": mesh}));
    let s = sampler(&mut doc, interpolation, &[1.0, 3.0], output, 3);
    doc.json["animations"] =
        json!([{"samplers": [s], "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}]);
    import(&format!("translated-{interpolation}"), doc.finish()).unwrap()
}

fn translation_at(imported: &Imported, t: f32) -> Vec3 {
    let mut scene = imported.scene.clone();
    imported.motion.pose(&mut scene, Some(0), t).unwrap();
    scene.instances[0].world_from_model.w_axis.truncate()
}

#[test]
fn step_linear_and_cubic_spline_channels_follow_the_specification() {
    // STEP between keys holds the earlier key; before the first and after the last, the ends.
    let step = translated("STEP", &[1.0, 2.0, 3.0, 5.0, 6.0, 7.0]);
    assert_near(translation_at(&step, 0.0), Vec3::new(1.0, 2.0, 3.0));
    assert_near(translation_at(&step, 2.9), Vec3::new(1.0, 2.0, 3.0));
    assert_near(translation_at(&step, 3.0), Vec3::new(5.0, 6.0, 7.0));
    assert_near(translation_at(&step, 10.0), Vec3::new(5.0, 6.0, 7.0));
    // LINEAR at t = 1.5: u = 0.25, (1 − u)(1, 2, 3) + u(5, 6, 7) = (2, 3, 4).
    let linear = translated("LINEAR", &[1.0, 2.0, 3.0, 5.0, 6.0, 7.0]);
    assert_near(translation_at(&linear, 1.5), Vec3::new(2.0, 3.0, 4.0));
    assert_near(translation_at(&linear, -4.0), Vec3::new(1.0, 2.0, 3.0));
    assert_near(translation_at(&linear, 4.0), Vec3::new(5.0, 6.0, 7.0));
    // CUBICSPLINE, per key (in-tangent, value, out-tangent); x only, y and z zero:
    // key 1: a = 9, v = 0, b = 4; key 3: a = −2, v = 10, b = 9. t_d = 2.
    // At t = 2 (u = ½): h00 = ½, h10 = ⅛, h01 = ½, h11 = −⅛:
    //   ½·0 + 2·⅛·4 + ½·10 + 2·(−⅛)·(−2) = 1 + 5 + 0.5 = 6.5.
    // At t = 1.5 (u = ¼): h10 = 0.140625, h01 = 0.15625, h11 = −0.046875:
    //   2·0.140625·4 + 0.15625·10 + 2·(−0.046875)·(−2) = 1.125 + 1.5625 + 0.1875 = 2.875.
    let x = |v: f32| [v, 0.0, 0.0];
    let output = [x(9.0), x(0.0), x(4.0), x(-2.0), x(10.0), x(9.0)].concat();
    let spline = translated("CUBICSPLINE", &output);
    assert_near(translation_at(&spline, 2.0), Vec3::new(6.5, 0.0, 0.0));
    assert_near(translation_at(&spline, 1.5), Vec3::new(2.875, 0.0, 0.0));
    assert_near(translation_at(&spline, 0.0), Vec3::new(0.0, 0.0, 0.0));
    assert_near(translation_at(&spline, 99.0), Vec3::new(10.0, 0.0, 0.0));
}

/// The test quad (top edge at y = 2) with one morph target that lifts the top pair by 1.
fn morphed(mesh_weights: Option<f32>, node_weights: Option<f32>, animated: Option<f32>) -> Imported {
    let mut doc = Doc::new();
    let m = unlit_white(&mut doc);
    let position = doc.floats(&QUAD_POSITIONS, 3);
    let normal = doc.floats(&QUAD_NORMALS, 3);
    let indices = doc.indices(&QUAD_INDICES);
    let lift = doc.floats(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0], 3);
    let mesh = doc.mesh(json!({
        "attributes": {"POSITION": position, "NORMAL": normal}, "indices": indices, "material": m,
        "targets": [{"POSITION": lift}],
    }));
    if let Some(w) = mesh_weights {
        doc.json["meshes"][mesh]["weights"] = json!([w]);
    }
    let node = doc.node(json!({"mesh": mesh}));
    if let Some(w) = node_weights {
        doc.json["nodes"][node]["weights"] = json!([w]);
    }
    if let Some(w) = animated {
        let s = sampler(&mut doc, "STEP", &[0.0], &[w], 1);
        doc.json["animations"] =
            json!([{"samplers": [s], "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]);
    }
    import("morph", doc.finish()).unwrap()
}

fn top(imported: &Imported) -> f32 {
    imported.scene.meshes[0].positions.iter().map(|p| p.y).fold(f32::MIN, f32::max)
}

#[test]
fn morph_weights_come_from_the_mesh_then_the_node_then_the_animation() {
    // P = P_rest + Σ w_i ΔP_i: the top at 2 + w.
    assert_eq!(top(&morphed(None, None, None)), 2.0);
    assert_eq!(top(&morphed(Some(0.5), None, None)), 2.5);
    assert_eq!(top(&morphed(Some(0.5), Some(1.0), None)), 3.0);
    assert_eq!(top(&morphed(Some(0.5), Some(1.0), Some(0.25))), 2.25);
    // The pictures: an orthographic view of y in [−3, 3] from +Z, 12×12 pixels of 0.5: row 0
    // (centers at y = 2.75) is covered at full weight (top 3) and not at half weight (top 2.5);
    // row 1 (y = 2.25) at both, row 2 (y = 1.75) at rest too.
    let view = float_view(ortho_front(3.0), 12, 12);
    for (imported, on) in [(morphed(Some(0.5), None, None), false), (morphed(Some(1.0), None, None), true)] {
        for (name, frame) in render(&imported.scene, &view).each() {
            assert_eq!(frame.linear(6, 0)[0], if on { 1.0 } else { 0.0 }, "{name}: top {}", top(&imported));
            assert_eq!(frame.linear(6, 1)[0], 1.0, "{name}");
        }
    }
}

#[test]
fn malformed_motion_data_is_a_clear_error_or_a_warning() {
    // A joint index past the skin's joints.
    let mut doc = strip();
    let bad: Vec<u8> = [[0u8, 0, 0, 0]; 4].into_iter().chain([[7, 0, 0, 0]; 2]).flatten().collect();
    let joints = doc.accessor(&bad, UNSIGNED_BYTE, 6, "VEC4", false);
    doc.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(joints);
    let e = import("bad-joint", doc.finish()).unwrap_err();
    assert!(e.contains("JOINTS_0 4 names joint 7, but skin 0 has 2 joints"), "{e}");

    // Key times that do not increase.
    let mut doc = strip();
    let s = sampler(&mut doc, "LINEAR", &[0.0, 1.0, 1.0], &[0.0, 0.0, 0.0, 1.0].repeat(3), 4);
    doc.json["animations"][1]["samplers"] = json!([s]);
    let e = import("bad-times", doc.finish()).unwrap_err();
    assert!(e.contains("animation 1 \"bend\" channel 0: key times must increase, but key 2 is 1 after 1"), "{e}");

    // Too few output values for the keys.
    let mut doc = strip();
    let s = sampler(&mut doc, "CUBICSPLINE", &[0.0, 1.0], &[0.0, 0.0, 0.0, 1.0].repeat(2), 4);
    doc.json["animations"][0]["samplers"] = json!([s]);
    let e = import("bad-output", doc.finish()).unwrap_err();
    assert!(e.contains("8 output values for 2 keys of 12 values"), "{e}");

    // A channel on a node that does not exist, or on no property (gltf's own reader would
    // panic on either).
    let mut doc = strip();
    doc.json["animations"][0]["channels"][0]["target"]["node"] = json!(99);
    let e = import("bad-target", doc.finish()).unwrap_err();
    assert!(e.contains("animations[0].channels[0].target.node is 99, but the file has 4 nodes"), "{e}");
    let mut doc = strip();
    doc.json["animations"][0]["channels"][0]["target"]["path"] = json!("colour");
    let e = import("bad-path", doc.finish()).unwrap_err();
    assert!(e.contains("animations[0].channels[0].target.path must be"), "{e}");

    // Weights that do not sum to 1: normalized, with a warning naming the primitive.
    let mut doc = strip();
    let weights = doc.floats(&[0.5, 0.0, 0.0, 0.0].repeat(6), 4);
    doc.json["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = json!(weights);
    let imported = import("bad-weights", doc.finish()).unwrap();
    assert!(
        imported
            .warnings
            .iter()
            .any(|w| w.contains("mesh 0 primitive 0: the skin weights of 6 vertices do not sum to 1")),
        "{:?}",
        imported.warnings
    );
    // Normalized, the pose is the well-formed file's.
    let good = import("good-weights", strip().finish()).unwrap();
    assert_eq!(imported.scene.meshes[0].positions, good.scene.meshes[0].positions);

    // A weight channel on a node without morph targets is ignored with a warning; a morph
    // weight count that does not match the targets is an error.
    let mut doc = strip();
    let s = sampler(&mut doc, "STEP", &[0.0], &[1.0], 1);
    doc.json["animations"][0]["samplers"] = json!([s]);
    doc.json["animations"][0]["channels"][0]["target"]["path"] = json!("weights");
    let imported = import("weights-without-targets", doc.finish()).unwrap();
    assert!(
        imported.warnings.iter().any(|w| w.contains("morph weights of a node without morph targets")),
        "{:?}",
        imported.warnings
    );
    let mut doc = Doc::new();
    let position = doc.floats(&QUAD_POSITIONS, 3);
    let indices = doc.indices(&QUAD_INDICES);
    let lift = doc.floats(&[0.0; 12], 3);
    let mesh =
        doc.mesh(json!({"attributes": {"POSITION": position}, "indices": indices, "targets": [{"POSITION": lift}]}));
    doc.json["meshes"][mesh]["weights"] = json!([0.5, 0.5]);
    doc.node(json!({"mesh": mesh}));
    let e = import("weight-count", doc.finish()).unwrap_err();
    assert!(e.contains("node 0: 2 morph weights for a mesh of 1 morph targets"), "{e}");

    // Posing with an animation that does not exist, or at a time that is not a number.
    let imported = import("pose-errors", strip().finish()).unwrap();
    let mut scene = imported.scene.clone();
    let e = imported.motion.pose(&mut scene, Some(5), 0.0).unwrap_err().to_string();
    assert!(e.contains("animation 5") && e.contains("does not exist (2 animations)"), "{e}");
    let e = imported.motion.pose(&mut scene, Some(0), f32::NAN).unwrap_err().to_string();
    assert!(e.contains("not finite"), "{e}");
    // And a scene that is not the motion's.
    let mut other = halfway::Scene::new();
    assert!(imported.motion.pose(&mut other, Some(0), 0.0).is_err());
}

/// The Khronos rigs posed mid-animation: the GPU against the reference with the tolerances of
/// the verification matrix's Khronos samples (at 256², one sample in sRGB and in float).
#[test]
fn posed_rigs_render_alike_on_both_renderers() {
    let cases = [
        ("Fox/glTF/Fox.gltf", 1, 0.3),
        ("CesiumMan/glTF/CesiumMan.gltf", 0, 0.7),
        ("RiggedSimple/glTF/RiggedSimple.gltf", 0, 1.2),
        ("AnimatedMorphCube/glTF/AnimatedMorphCube.gltf", 0, 1.5),
    ];
    for (file, animation, time) in cases {
        let path = sample!(file);
        let imported = load_gltf(&path, &ImportOptions::default()).unwrap();
        let mut scene = imported.scene.clone();
        imported.motion.pose(&mut scene, Some(animation), time).unwrap();
        let mut view = View::resolve(&scene, &ViewSpec::default().with_size(Some((256, 256)))).unwrap();
        defaults::light_if_unlit(&mut scene, &view.camera);
        let textured = !scene.textures.is_empty();
        for format in [ColorFormat::Srgb8, ColorFormat::LinearF32] {
            view.format = format;
            let gpu = render_gpu(&scene, &view);
            let report =
                compare(&gpu, &render_cpu(&scene, &view), &gpu_vs_reference_sampled(format, textured, 1)).unwrap();
            assert!(report.passed(), "{file} at {time} s ({format:?}): {report}");
            // The posed model is in the picture.
            assert!(coverage(&gpu) > 0.02, "{file}: only {:.3} of the frame covered", coverage(&gpu));
        }
    }
}

/// A prepared scene posed again in place ([`Renderer::update_pose`]) renders exactly as one
/// prepared from the posed scene, on both renderers; and a pose changes the picture.
#[test]
fn update_pose_matches_a_fresh_prepare() {
    let path = sample!("Fox/glTF/Fox.gltf");
    let imported = load_gltf(&path, &ImportOptions::default()).unwrap();
    let mut scene = imported.scene.clone();
    let view = View::resolve(&scene, &ViewSpec::default().with_size(Some((96, 96)))).unwrap();
    defaults::light_if_unlit(&mut scene, &view.camera);
    fn check<R: Renderer>(r: &R, motion: &halfway::Motion, scene: &halfway::Scene, view: &View) {
        let mut posed = scene.clone();
        let mut prepared = r.prepare(scene).unwrap();
        let before = r.render(&prepared, view).unwrap();
        motion.pose(&mut posed, Some(2), 0.4).unwrap();
        r.update_pose(&mut prepared, &posed).unwrap();
        let updated = r.render(&prepared, view).unwrap();
        let fresh = r.render(&r.prepare(&posed).unwrap(), view).unwrap();
        assert_eq!(max_difference(&updated, &fresh), 0);
        assert!(max_difference(&updated, &before) > 0, "the pose changed nothing");
        // A scene of another shape is refused.
        assert!(r.update_pose(&mut prepared, &halfway::Scene::new()).is_err());
    }
    check(renderer(), &imported.motion, &scene, &view);
    check(&CpuRenderer::new(), &imported.motion, &scene, &view);
}
