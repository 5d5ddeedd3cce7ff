//! AOVs on both renderers: hand-computed surfaces and terms, the terms' sum against the picture,
//! and the two renderers against each other on real scenes.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use halfway::{
    Aov, AovFrame, Camera, ColorFormat, CpuRenderer, Frame, ImportOptions, Light, Material, Projection, Renderer,
    Scene, View, ViewSpec, golden, load_gltf, shapes,
};

/// Every AOV of `view` from one renderer.
fn aovs<R: Renderer>(renderer: &R, scene: &Scene, view: &View, which: &[Aov]) -> Vec<AovFrame> {
    let prepared = renderer.prepare(scene).expect("prepare");
    which.iter().map(|&aov| renderer.render_aov(&prepared, view, aov).expect("aov")).collect()
}

/// One AOV from both renderers, GPU first.
fn both(scene: &Scene, view: &View, aov: Aov) -> [(&'static str, AovFrame); 2] {
    let [gpu] = aovs(renderer(), scene, view, &[aov]).try_into().unwrap();
    let [cpu] = aovs(&CpuRenderer::new(), scene, view, &[aov]).try_into().unwrap();
    [("gpu", gpu), ("cpu", cpu)]
}

/// A perspective camera at (0, 0, 5) looking down −Z.
fn front(yfov: f32) -> Camera {
    Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, Camera::perspective(yfov, 0.1))
}

#[test]
fn depth_of_a_plane_is_its_distance_along_the_view_axis() {
    // A plane 5 m and 6.5 m in front of the eye, filling the view: every pixel is 5 (6.5), the
    // corner pixels too, where the distance to the eye is larger (the depth is not radial).
    for (z, expected) in [(0.0, 5.0), (-1.5, 6.5)] {
        let mut scene = quad_scene(black());
        scene.instances[0].world_from_model =
            Mat4::from_translation(Vec3::new(0.0, 0.0, z)) * Mat4::from_scale(Vec3::splat(10.0));
        for (camera, what) in [(front(0.8), "perspective"), (ortho_front(2.0), "orthographic")] {
            let view = View::new(camera, 9, 7);
            for (name, frame) in both(&scene, &view, Aov::Depth) {
                for (x, y) in [(4, 3), (0, 0), (8, 6), (8, 0)] {
                    let d = frame.value(x, y).unwrap()[0];
                    assert!(
                        (d - expected).abs() <= 1e-5 * expected,
                        "{name} {what} ({x}, {y}): {d}, expected {expected}"
                    );
                }
            }
        }
    }
    // Nothing drawn: +inf.
    let view = View::new(ortho_front(2.0), 9, 7);
    for (name, frame) in both(&Scene::new(), &view, Aov::Depth) {
        assert_eq!(frame.value(0, 0).unwrap()[0], f32::INFINITY, "{name}");
    }
}

#[test]
fn surface_aovs_of_two_known_quads() {
    // Two quads side by side in an orthographic front view 4 units wide: the left one at z = 0
    // with material 1, the right one at z = 1 with material 0, the view's right quarter empty.
    let mut scene = Scene::new();
    let m0 = scene.add_material(black());
    let m1 = scene.add_material(black());
    let left = scene.add_mesh(shapes::quad(1.0, 0.0, m1));
    let right = scene.add_mesh(shapes::quad(0.5, 0.0, m0));
    scene.add_instance(left, Mat4::from_translation(Vec3::new(-1.0, 0.0, 0.0)));
    scene.add_instance(right, Mat4::from_translation(Vec3::new(0.5, 0.0, 1.0)));
    let (w, h) = (8, 4);
    let view = View::new(ortho_front(1.0), w, h);
    for aov in [Aov::Position, Aov::Normal, Aov::Instance, Aov::Material, Aov::Depth] {
        for (name, frame) in both(&scene, &view, aov) {
            // Pixel 1 (x = −1.25) is on the left quad, pixel 5 (x = 0.75) on the right one,
            // pixel 7 (x = 1.75) on nothing.
            for y in 0..h {
                let on_left = ortho_point(1.0, w, h, 1, y);
                let on_right = ortho_point(1.0, w, h, 5, y) + Vec3::Z * (y == 1 || y == 2) as u32 as f32;
                match aov {
                    Aov::Position => {
                        assert_close(name, frame.value(1, y).unwrap(), on_left.to_array());
                        if y == 1 || y == 2 {
                            assert_close(name, frame.value(5, y).unwrap(), on_right.to_array());
                        }
                        assert_eq!(frame.value(7, y).unwrap(), [0.0; 3], "{name}");
                    }
                    Aov::Normal => assert_close(name, frame.value(1, y).unwrap(), [0.0, 0.0, 1.0]),
                    Aov::Instance => {
                        assert_eq!(frame.id(1, y), Some(0), "{name} ({y})");
                        let right = if y == 1 || y == 2 { 1 } else { AovFrame::NO_ID };
                        assert_eq!(frame.id(5, y), Some(right), "{name} ({y})");
                        assert_eq!(frame.id(7, y), Some(AovFrame::NO_ID), "{name}");
                    }
                    Aov::Material => {
                        assert_eq!(frame.id(1, y), Some(1), "{name}");
                        assert_eq!(frame.id(5, y), Some(if y == 1 || y == 2 { 0 } else { AovFrame::NO_ID }), "{name}");
                    }
                    _ => {
                        // The camera is at z = 5: 5 to the left quad, 4 to the right one.
                        assert_close(name, frame.value(1, y).unwrap(), [5.0]);
                        if y == 1 || y == 2 {
                            assert_close(name, frame.value(5, y).unwrap(), [4.0]);
                        }
                    }
                }
            }
        }
    }
}

#[track_caller]
fn assert_close(name: &str, got: &[f32], expected: impl AsRef<[f32]>) {
    let expected = expected.as_ref();
    let close = got.iter().zip(expected).all(|(g, e)| (g - e).abs() <= 1e-5 * e.abs().max(1.0));
    assert!(close, "{name}: got {got:?}, expected {expected:?}");
}

#[test]
fn each_term_is_its_part_of_the_equation_by_hand() {
    // A quad facing the camera, lit head-on by a directional light of intensity 1 (L = V = N,
    // so N·L = N·H = 1 and spec = 1 for any n_s): emissive = k_e, ambient = k_a I_La,
    // diffuse = k_d, specular = k_s. The picture is exposed by +1 EV (twice the sum); the terms
    // are not.
    let mut m = Material::new(Vec3::new(0.4, 0.2, 0.1), Vec3::new(0.3, 0.3, 0.3), 10.0);
    m.k_e = Vec3::new(0.1, 0.0, 0.05);
    m.k_a = Vec3::new(0.2, 0.4, 0.6);
    let mut scene = quad_scene(m);
    scene.ambient = Vec3::splat(0.5);
    scene.lights.push(Light::directional(Vec3::NEG_Z, Vec3::ONE));
    let mut view = float_view(ortho_front(2.0), 5, 5);
    view.exposure = 1.0;
    let expected = [
        (Aov::Emissive, [0.1, 0.0, 0.05]),
        (Aov::Ambient, [0.1, 0.2, 0.3]),
        (Aov::Diffuse, [0.4, 0.2, 0.1]),
        (Aov::Specular, [0.3, 0.3, 0.3]),
    ];
    for (aov, rgb) in expected {
        for (name, frame) in both(&scene, &view, aov) {
            assert_close(&format!("{name} {aov}"), frame.value(2, 2).unwrap(), rgb);
        }
    }
    let picture = render(&scene, &view);
    assert_rgb(&picture, 2, 2, [1.8, 1.4, 1.5]);
}

/// The largest |picture − Σ terms| over the pixels, relative to max(1, |picture|).
fn sum_error(picture: &Frame, terms: &[AovFrame]) -> f32 {
    let mut worst = 0f32;
    for y in 0..picture.height {
        for x in 0..picture.width {
            let p = picture.linear(x, y);
            for (c, p) in p.iter().take(3).enumerate() {
                let sum: f32 = terms.iter().map(|t| t.value(x, y).unwrap()[c]).sum();
                worst = worst.max((p - sum).abs() / p.abs().max(1.0));
            }
        }
    }
    worst
}

#[test]
fn the_terms_sum_to_the_linear_picture_on_both_renderers() {
    let terms = [Aov::Emissive, Aov::Ambient, Aov::Diffuse, Aov::Specular];
    let mut scenes: Vec<(String, Scene)> = ["spheres", "highlights", "spots"]
        .iter()
        .map(|name| {
            let path = format!("{}/assets/{name}.gltf", env!("CARGO_MANIFEST_DIR"));
            (name.to_string(), load_gltf(&path, &ImportOptions::default()).unwrap().scene)
        })
        .collect();
    // Textures, normal maps, emission, BLEND and MASK.
    for sample in ["AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf", "BoxTextured/glTF/BoxTextured.gltf"] {
        let Some(path) = sample_path(sample) else { continue };
        let mut scene = load_gltf(&path, &ImportOptions::default()).unwrap().scene;
        if scene.lights.is_empty() {
            scene.lights.push(Light::directional(Vec3::new(-0.3, -0.8, -0.5).normalize(), Vec3::splat(2.0)));
        }
        scenes.push((sample.to_string(), scene));
    }
    for (name, scene) in &scenes {
        for samples in [1, 4] {
            let mut view = View::resolve(scene, &ViewSpec::default().with_size(Some((96, 64)))).unwrap();
            view.format = halfway::ColorFormat::LinearF32;
            view.samples = samples;
            let gpu = renderer();
            let prepared = gpu.prepare(scene).unwrap();
            let picture = gpu.render(&prepared, &view).unwrap();
            let error = sum_error(&picture, &aovs(gpu, scene, &view, &terms));
            assert!(error <= 1e-5, "{name}, {samples} samples, gpu: the terms miss the picture by {error}");
            let cpu = CpuRenderer::new();
            let picture = cpu.render(&cpu.prepare(scene).unwrap(), &view).unwrap();
            let error = sum_error(&picture, &aovs(&cpu, scene, &view, &terms));
            assert!(error <= 1e-5, "{name}, {samples} samples, cpu: the terms miss the picture by {error}");
        }
    }
}

#[test]
fn both_renderers_agree_on_every_aov_of_real_scenes() {
    let mut files: Vec<std::path::PathBuf> = ["spheres", "highlights", "spots"]
        .iter()
        .map(|n| format!("{}/assets/{n}.gltf", env!("CARGO_MANIFEST_DIR")).into())
        .collect();
    for sample in [
        "AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf",
        "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf",
        "Avocado/glTF/Avocado.gltf",
    ] {
        files.extend(sample_path(sample));
    }
    for file in &files {
        let scene = load_gltf(file, &ImportOptions::default()).unwrap().scene;
        let mut scene = scene;
        if scene.lights.is_empty() {
            scene.lights.push(Light::directional(Vec3::new(-0.3, -0.8, -0.5).normalize(), Vec3::splat(2.0)));
        }
        let view = View::resolve(&scene, &ViewSpec::default().with_size(Some((128, 96)))).unwrap();
        // The flows, drawn from two moments, are tests/flow.rs's.
        let one_moment: Vec<Aov> = Aov::ALL.into_iter().filter(|a| !a.is_flow()).collect();
        let gpu = aovs(renderer(), &scene, &view, &one_moment);
        let cpu = aovs(&CpuRenderer::new(), &scene, &view, &one_moment);
        // The suite's float tolerance, that of textured scenes where there are textures.
        let tolerance = golden::gpu_vs_reference_for(ColorFormat::LinearF32, !scene.textures.is_empty());
        for (g, c) in gpu.iter().zip(&cpu) {
            let report = golden::compare(&g.to_frame(), &c.to_frame(), &tolerance).unwrap();
            eprintln!("{} {}: {report}", file.display(), g.aov);
            assert!(report.passed(), "{} {}: {report}", file.display(), g.aov);
        }
    }
}

#[test]
fn an_aov_of_an_impossible_view_is_an_error() {
    let scene = quad_scene(black());
    let mut view = View::new(ortho_front(1.0), 0, 4);
    for (name, result) in [
        ("gpu", renderer().render_aov(&renderer().prepare(&scene).unwrap(), &view, Aov::Depth).map(|_| ())),
        (
            "cpu",
            CpuRenderer::new().render_aov(&CpuRenderer::new().prepare(&scene).unwrap(), &view, Aov::Depth).map(|_| ()),
        ),
    ] {
        assert!(result.unwrap_err().to_string().contains("empty"), "{name}");
    }
    view.width = 4;
    view.camera.projection = Projection::Orthographic { xmag: 0.0, ymag: 1.0, znear: 1.0, zfar: 9.0 };
    assert!(CpuRenderer::new().render_aov(&CpuRenderer::new().prepare(&scene).unwrap(), &view, Aov::Normal).is_err());
}

#[test]
fn the_aov_comparison_catches_faults_of_the_reference() {
    // The same comparison as above, with a deliberate fault in the reference: each fault shows
    // in the AOV it touches.
    use halfway::Fault;
    let spheres = load_gltf(format!("{}/assets/spheres.gltf", env!("CARGO_MANIFEST_DIR")), &ImportOptions::default())
        .unwrap()
        .scene;
    let mut cases = vec![
        (spheres.clone(), Fault::NoAmbient, Aov::Ambient),
        (spheres.clone(), Fault::NoDiffuse, Aov::Diffuse),
        (spheres.clone(), Fault::NoSpecular, Aov::Specular),
        (spheres.clone(), Fault::ShininessPlusOne, Aov::Specular),
    ];
    if let Some(path) = sample_path("NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf") {
        let mut scene = load_gltf(&path, &ImportOptions::default()).unwrap().scene;
        scene.lights.push(Light::directional(Vec3::new(-0.3, -0.8, -0.5).normalize(), Vec3::splat(2.0)));
        cases.push((scene.clone(), Fault::NormalTextureIgnored, Aov::Normal));
        cases.push((scene, Fault::BitangentFlipped, Aov::Normal));
    }
    for (scene, fault, aov) in cases {
        let view = View::resolve(&scene, &ViewSpec::default().with_size(Some((128, 96)))).unwrap();
        let [gpu] = aovs(renderer(), &scene, &view, &[aov]).try_into().unwrap();
        let [cpu] = aovs(&CpuRenderer::new().with_fault(fault), &scene, &view, &[aov]).try_into().unwrap();
        let tolerance = golden::gpu_vs_reference_for(ColorFormat::LinearF32, !scene.textures.is_empty());
        let report = golden::compare(&gpu.to_frame(), &cpu.to_frame(), &tolerance).unwrap();
        eprintln!("{fault:?} on {aov}: {report}");
        assert!(!report.passed(), "{fault:?} is not caught by the {aov} AOV: {report}");
    }
}
