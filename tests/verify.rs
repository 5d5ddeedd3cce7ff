//! The GPU renderer (lavapipe here, any adapter elsewhere) verified against the CPU reference.
//!
//! The matrix renders every scene below with a perspective and an orthographic camera, at
//! several sizes (1×1, 7×5, 160×90, 641×479), in sRGB 8-bit and in float, with depth, on both
//! renderers, and compares them with the one tolerance of the suite,
//! `halfway::golden::gpu_vs_reference` (its docs give the reason for each figure).
//! `cargo test --test verify -- --nocapture` prints the figures of every case.
//!
//! It has teeth: with each deliberate fault of `halfway::Fault` in the reference, the same
//! comparison fails. `Fault` is named without a cfg: Cargo.toml's dev-dependency on the crate
//! itself turns `fault-injection` on, and without it this file fails to compile rather than
//! quietly leaving its teeth out.

mod common;

use std::f32::consts::FRAC_PI_2;

use common::*;
use glam::{Mat4, Vec3};
use halfway::golden::{Tolerance, compare, gpu_vs_reference};
use halfway::{
    Attenuation, Camera, ColorFormat, CpuRenderer, Frame, Light, LightKind, Material, Projection, Scene, SpecularModel,
    SpotCone, View, ViewSpec, shapes,
};

fn floor(scene: &mut Scene, material: usize) {
    let quad = scene.add_mesh(shapes::quad(4.0, 0.0, material));
    scene.add_instance(quad, Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)) * Mat4::from_rotation_x(-FRAC_PI_2));
}

/// A sphere of `material` at the origin on a gray floor, lit by `lights`, with ambient 0.05.
fn sphere_on_floor(material: Material, lights: Vec<Light>) -> Scene {
    let mut scene = Scene::new();
    scene.ambient = Vec3::splat(0.05);
    let m = scene.add_material(material);
    let gray = scene.add_material(Material::new(Vec3::splat(0.6), Vec3::splat(0.2), 16.0));
    let sphere = scene.add_mesh(shapes::uv_sphere(1.0, 48, 24, m));
    scene.add_instance(sphere, Mat4::IDENTITY);
    floor(&mut scene, gray);
    scene.lights = lights;
    scene
}

fn plastic() -> Material {
    Material::plastic(Vec3::new(0.2, 0.4, 0.9))
}

fn spot(cone: SpotCone) -> Light {
    Light::spot(
        Vec3::new(1.0, 4.0, 1.0),
        Vec3::new(-0.25, -1.0, -0.25),
        Vec3::splat(12.0),
        Attenuation::INVERSE_SQUARE,
        cone,
    )
}

/// The scenes of the matrix, by name.
fn scenes() -> Vec<(&'static str, Scene)> {
    let key = || Light::directional(Vec3::new(-0.5, -1.0, -0.7), Vec3::ONE);
    let mut out = vec![
        ("directional", sphere_on_floor(plastic(), vec![key()])),
        (
            "point (1, 0.2, 0.05)",
            sphere_on_floor(
                plastic(),
                vec![Light::point(Vec3::new(1.5, 2.0, 2.0), Vec3::splat(3.0), Attenuation::new(1.0, 0.2, 0.05))],
            ),
        ),
        ("point (0, 0, 1) with range", {
            let mut l = Light::point(Vec3::new(-1.5, 2.0, 1.5), Vec3::new(8.0, 6.0, 4.0), Attenuation::INVERSE_SQUARE);
            if let LightKind::Point { range, .. } = &mut l.kind {
                *range = Some(4.5);
            }
            sphere_on_floor(plastic(), vec![l])
        }),
        (
            "spot, lecture",
            sphere_on_floor(plastic(), vec![spot(SpotCone::Lecture { cutoff: 25f32.to_radians(), exponent: 8.0 })]),
        ),
        (
            "spot, glTF smooth",
            sphere_on_floor(
                plastic(),
                vec![spot(SpotCone::Smooth { inner: 12f32.to_radians(), outer: 28f32.to_radians() })],
            ),
        ),
        ("blinn-phong", sphere_on_floor(Material::new(Vec3::splat(0.3), Vec3::splat(0.7), 40.0), vec![key()])),
        ("phong", {
            let mut m = Material::new(Vec3::splat(0.3), Vec3::splat(0.7), 40.0);
            m.model = SpecularModel::Phong;
            sphere_on_floor(m, vec![key()])
        }),
        ("metal", sphere_on_floor(Material::metal(Vec3::new(1.0, 0.8, 0.4)), vec![key()])),
        ("converted, k_s and n_s stated", {
            // glTF's conversion for k_a and k_d, the stated k_s and n_s for the highlight: the
            // WGSL's STATED_* bits against the reference's Stated.
            let mut m = Material::from_metallic_roughness(Vec3::new(0.9, 0.5, 0.2), 0.3, 0.6, Vec3::ZERO);
            m.k_s = Vec3::new(0.2, 0.6, 0.9);
            m.n_s = 60.0;
            if let Some(mr) = &mut m.metallic_roughness {
                mr.stated = halfway::Stated { k_s: true, n_s: true, ..Default::default() };
            }
            sphere_on_floor(m, vec![key()])
        }),
        ("plastic", sphere_on_floor(Material::plastic(Vec3::new(0.9, 0.1, 0.1)), vec![key()])),
        ("planet", sphere_on_floor(Material::planet(Vec3::new(0.3, 0.5, 0.9)), vec![key()])),
        ("emissive only", {
            let mut m = black();
            m.k_e = Vec3::new(0.8, 0.4, 0.1);
            let mut s = sphere_on_floor(m, vec![]);
            s.ambient = Vec3::ZERO;
            s
        }),
        ("ambient only", {
            let mut s = sphere_on_floor(plastic(), vec![]);
            s.ambient = Vec3::new(0.6, 0.5, 0.4);
            s
        }),
        ("80 colored lights", {
            let lights = (0..80)
                .map(|i| {
                    let a = i as f32 * 0.4;
                    let color =
                        Vec3::new(0.5 + 0.5 * a.sin(), 0.5 + 0.5 * (a * 1.3).cos(), 0.5 + 0.5 * (a * 0.7).sin());
                    Light::point(
                        Vec3::new(3.0 * a.cos(), 0.5 + (i % 5) as f32, 3.0 * a.sin()),
                        color * 0.08,
                        Attenuation::new(1.0, 0.1, 0.05),
                    )
                })
                .collect();
            sphere_on_floor(plastic(), lights)
        }),
    ];
    // Back faces: a double-sided and a single-sided quad, both turned away from the camera, the
    // single-sided one culled.
    let mut back = Scene::new();
    back.ambient = Vec3::splat(0.1);
    let two = back.add_material(Material::new(Vec3::new(0.9, 0.6, 0.2), Vec3::splat(0.3), 20.0).double_sided());
    let one = back.add_material(Material::new(Vec3::new(0.2, 0.9, 0.3), Vec3::ZERO, 1.0));
    let q2 = back.add_mesh(shapes::quad(1.0, 0.0, two));
    let q1 = back.add_mesh(shapes::quad(1.0, 0.0, one));
    back.add_instance(q2, Mat4::from_translation(Vec3::new(-1.1, 0.0, 0.0)) * Mat4::from_rotation_y(2.6));
    back.add_instance(q1, Mat4::from_translation(Vec3::new(1.1, 0.0, 0.0)) * Mat4::from_rotation_y(2.6));
    back.lights.push(Light::directional(Vec3::new(0.3, -0.2, 1.0), Vec3::ONE));
    out.push(("back faces", back));
    // Intersecting geometry: two spheres through each other and a tilted quad through both.
    let mut cross = Scene::new();
    cross.ambient = Vec3::splat(0.1);
    let red = cross.add_material(Material::plastic(Vec3::new(0.9, 0.2, 0.2)));
    let green = cross.add_material(Material::plastic(Vec3::new(0.2, 0.9, 0.2)));
    let blue = cross.add_material(Material::new(Vec3::new(0.2, 0.3, 0.9), Vec3::ZERO, 1.0).double_sided());
    let a = cross.add_mesh(shapes::uv_sphere(1.0, 32, 16, red));
    let b = cross.add_mesh(shapes::uv_sphere(0.8, 32, 16, green));
    let c = cross.add_mesh(shapes::quad(1.6, 0.0, blue));
    cross.add_instance(a, Mat4::from_translation(Vec3::new(-0.5, 0.0, 0.0)));
    cross.add_instance(b, Mat4::from_translation(Vec3::new(0.6, 0.2, 0.2)));
    cross.add_instance(c, Mat4::from_rotation_y(0.7) * Mat4::from_rotation_x(0.4));
    cross.lights.push(Light::directional(Vec3::new(-0.4, -0.6, -1.0), Vec3::ONE));
    out.push(("intersecting", cross));
    // A mirrored instance (scale −1 in x) beside its original.
    let mut mirror = Scene::new();
    let m = mirror.add_material(Material::plastic(Vec3::new(0.7, 0.5, 0.9)));
    // Centerd at x = 0.9 so that it stays clear of its mirror image: where two surfaces tie in
    // depth exactly, no renderer is more right than another.
    let shape = mirror.add_mesh(shapes::cuboid(Vec3::new(0.9, 0.2, 0.0), Vec3::new(0.5, 0.8, 0.3), m));
    mirror.add_instance(shape, Mat4::from_rotation_y(0.5));
    mirror.add_instance(shape, Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * Mat4::from_rotation_y(0.5));
    mirror.lights.push(Light::directional(Vec3::new(-0.3, -0.5, -1.0), Vec3::ONE));
    out.push(("mirrored", mirror));
    out.push(("points and lines", points_and_lines()));
    out
}

/// A sphere's edges as lit lines, its vertices beside it as unlit points of varying color, one
/// segment running behind the eye (cut at the near plane), over the floor.
fn points_and_lines() -> Scene {
    let mut scene = Scene::new();
    scene.ambient = Vec3::splat(0.1);
    let lit = scene.add_material(Material::plastic(Vec3::new(0.9, 0.7, 0.2)));
    let mut unlit = Material::new(Vec3::ONE, Vec3::ZERO, 1.0);
    unlit.unlit = true;
    let unlit = scene.add_material(unlit);
    let gray = scene.add_material(Material::new(Vec3::splat(0.6), Vec3::splat(0.2), 16.0));
    let sphere = shapes::uv_sphere(0.9, 16, 8, lit);
    let edges = sphere.indices.chunks_exact(3).flat_map(|t| [t[0], t[1], t[1], t[2], t[2], t[0]]).collect();
    let lines = scene.add_mesh(halfway::Mesh { indices: edges, topology: halfway::Topology::Lines, ..sphere.clone() });
    scene.add_instance(lines, Mat4::from_translation(Vec3::new(-1.0, 0.0, 0.0)));
    let n = sphere.positions.len();
    let colors = sphere.positions.iter().map(|p| (*p * 0.5 + Vec3::splat(0.5)).extend(1.0)).collect();
    let points = halfway::Mesh {
        indices: (0..n as u32).collect(),
        colors,
        topology: halfway::Topology::Points,
        material: unlit,
        ..sphere
    };
    let points = scene.add_mesh(points);
    scene.add_instance(points, Mat4::from_translation(Vec3::new(1.2, 0.0, 0.0)));
    let behind = halfway::Mesh {
        positions: vec![Vec3::new(0.2, -0.5, 0.0), Vec3::new(0.6, 1.5, 9.0)],
        normals: vec![Vec3::Y; 2],
        indices: vec![0, 1],
        topology: halfway::Topology::Lines,
        material: lit,
        ..halfway::Mesh::default()
    };
    let behind = scene.add_mesh(behind);
    scene.add_instance(behind, Mat4::IDENTITY);
    floor(&mut scene, gray);
    scene.lights.push(Light::directional(Vec3::new(-0.5, -1.0, -0.7), Vec3::ONE));
    scene
}

/// A perspective and an orthographic camera, both at (0, 1.2, 5) looking at the origin.
fn cameras() -> [(&'static str, Camera); 2] {
    let eye = Vec3::new(0.0, 1.2, 5.0);
    let perspective = Camera::look_at(eye, Vec3::ZERO, Vec3::Y, Camera::perspective(0.7, 0.1));
    let ortho = Projection::Orthographic { xmag: 2.2, ymag: 2.2, znear: 0.1, zfar: 20.0 };
    [("perspective", perspective), ("orthographic", Camera::look_at(eye, Vec3::ZERO, Vec3::Y, ortho))]
}

const SIZES: [(u32, u32); 4] = [(1, 1), (7, 5), (160, 90), (641, 479)];

fn both(scene: &Scene, camera: &Camera, (w, h): (u32, u32), format: ColorFormat) -> (Frame, Frame) {
    both_sampled(scene, camera, (w, h), format, 1)
}

fn both_sampled(
    scene: &Scene,
    camera: &Camera,
    (w, h): (u32, u32),
    format: ColorFormat,
    samples: u32,
) -> (Frame, Frame) {
    let mut view = View::new(camera.clone(), w, h);
    view.samples = samples;
    view.format = format;
    view.read_depth = true;
    view.background = [0.1, 0.1, 0.15, 1.0];
    (render_gpu(scene, &view), render_cpu(scene, &view))
}

#[test]
fn the_gpu_matches_the_reference_over_the_matrix_on_both_tiers() {
    let mut failures = Vec::new();
    for (name, scene) in scenes() {
        // One sample at every size; four samples (with depth from one sample) at the sizes where
        // edges are many; both formats; both cameras.
        let mut cases = Vec::new();
        for (camera_name, camera) in cameras() {
            for (size, samples) in SIZES.iter().map(|&s| (s, 1)).chain([(SIZES[2], 4), (SIZES[3], 4)]) {
                for format in [ColorFormat::Srgb8, ColorFormat::LinearF32] {
                    let mut view = View::new(camera.clone(), size.0, size.1);
                    view.samples = samples;
                    view.format = format;
                    view.read_depth = true;
                    view.background = [0.1, 0.1, 0.15, 1.0];
                    // Points and lines at glTF's 1 pixel through one camera, wider through the other.
                    if camera_name != "perspective" {
                        (view.point_size, view.line_width) = (3.0, 2.5);
                    }
                    cases.push((format!("{camera_name}, {}x{}, {samples} samples, {format:?}", size.0, size.1), view));
                }
            }
        }
        let views: Vec<View> = cases.iter().map(|(_, v)| v.clone()).collect();
        let (generic, baked) = render_gpu_tiers(&scene, &views);
        // Per scene and tier, the worst case of all its cameras, sizes and formats.
        let mut worst = [[(0f32, 0usize); 2]; 2];
        for (((case, view), generic), baked) in cases.iter().zip(&generic).zip(&baked) {
            let cpu = render_cpu(&scene, view);
            let tolerance = halfway::golden::gpu_vs_reference_sampled(view.format, false, view.samples);
            for (t, (tier, gpu)) in [("generic", generic), ("baked", baked)].into_iter().enumerate() {
                let report = compare(gpu, &cpu, &tolerance).unwrap();
                let w = &mut worst[t][usize::from(view.format == ColorFormat::LinearF32)];
                *w = (w.0.max(report.max_error), w.1.max(report.failing));
                if !report.passed() {
                    failures.push(format!("{name}, {case}, {tier} tier: {report}"));
                }
            }
            // The tiers draw the same picture, byte for byte (a frame's bytes may not depend on
            // when the background bake finished).
            if let Some(difference) = bytes_differ(baked, generic) {
                failures.push(format!("{name}, {case}: the baked tier against the generic one: {difference}"));
            }
        }
        for (t, tier) in ["generic", "baked"].iter().enumerate() {
            let [w8, wf] = worst[t];
            eprintln!(
                "{name:28} {tier:7} 8-bit: max error {} levels, at most {} failing pixels | float: max error {:.2e}, at most {} failing pixels",
                w8.0, w8.1, wf.0, wf.1
            );
        }
    }
    assert!(failures.is_empty(), "{} cases fail:\n{}", failures.len(), failures.join("\n"));
}

/// Quads whose edges run through pixel centers, where only the fill rule decides coverage:
/// an 8×8 view of x, y in [−4, 4] has its centers at −3.5, −2.5, …, 3.5.
fn fill_rule_scene() -> Scene {
    let mut scene = Scene::new();
    let corners = [(-3.5, -3.5, 0.5, 0.5), (0.5, -3.5, 3.5, 0.5), (-3.5, 0.5, 0.5, 3.5), (0.5, 0.5, 3.5, 3.5)];
    for (i, (x0, y0, x1, y1)) in corners.into_iter().enumerate() {
        let mut m = black();
        m.k_e = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE][i];
        let m = scene.add_material(m);
        // Two triangles split along the diagonal, which also runs through pixel centers.
        let mesh = halfway::Mesh {
            name: Some(format!("quad {i}")),
            positions: vec![
                Vec3::new(x0, y0, 0.0),
                Vec3::new(x1, y0, 0.0),
                Vec3::new(x1, y1, 0.0),
                Vec3::new(x0, y1, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            indices: vec![0, 1, 2, 0, 2, 3],
            material: m,
            ..Default::default()
        };
        let mesh = scene.add_mesh(mesh);
        scene.add_instance(mesh, Mat4::IDENTITY);
    }
    scene
}

fn fill_rule_frames(cpu: &CpuRenderer) -> (Frame, Frame) {
    fill_rule_frames_sampled(cpu, 1)
}

/// The fill-rule scene in float frames of `samples` samples: with 4, each resolved pixel is a
/// quarter per covered sample, exactly.
fn fill_rule_frames_sampled(cpu: &CpuRenderer, samples: u32) -> (Frame, Frame) {
    let mut view = View::new(ortho_front(4.0), 8, 8);
    view.samples = samples;
    if samples > 1 {
        view.format = ColorFormat::LinearF32;
    }
    let gpu = render_gpu(&fill_rule_scene(), &view);
    let cpu = cpu.render(&cpu.prepare(&fill_rule_scene()).unwrap(), &view).unwrap();
    (gpu, cpu)
}

#[test]
fn coverage_on_pixel_centers_matches_exactly() {
    // Every sample on an edge is decided by the fill rule alone, and the colors are 0 or 1, so
    // the frames must be identical: no tolerance, no neighborhood.
    let (gpu, cpu) = fill_rule_frames(&CpuRenderer::new());
    let report = compare(&gpu, &cpu, &Tolerance::EXACT).unwrap();
    assert!(report.passed(), "{report}");
    // And by hand: the top-left rule keeps the left column (x = −3.5) and the top row
    // (y = 3.5, row 0), and drops the right column (x = 3.5, pixel 7) and the bottom row.
    for (name, frame) in [("gpu", &gpu), ("cpu", &cpu)] {
        assert_eq!(frame.rgba8(0, 0).unwrap(), [0, 0, 255, 255], "{name}: top-left is the blue quad");
        assert_eq!(frame.rgba8(7, 3).unwrap()[3], 0, "{name}: the right column is not covered");
        assert_eq!(frame.rgba8(3, 7).unwrap()[3], 0, "{name}: the bottom row is not covered");
        // The shared edge x = 0.5 (pixel 4) belongs to the quad on its right.
        assert_eq!(frame.rgba8(4, 5).unwrap(), [0, 255, 0, 255], "{name}");
        assert_eq!(frame.rgba8(3, 5).unwrap(), [255, 0, 0, 255], "{name}");
    }
}

#[test]
fn coverage_at_four_samples_matches_exactly() {
    // The same quads at 4 samples, and a fan of slanted edges: every sample on an edge is
    // decided by the fill rule at Vulkan's standard positions, so the float frames (colors 0
    // or 1, resolved to multiples of a quarter) must be identical.
    let (gpu, cpu) = fill_rule_frames_sampled(&CpuRenderer::new(), 4);
    let report = compare(&gpu, &cpu, &Tolerance::EXACT).unwrap();
    assert!(report.passed(), "{report}");
    let mut fan = Scene::new();
    let white = {
        let mut m = black();
        m.k_e = Vec3::ONE;
        fan.add_material(m)
    };
    for k in 0..7 {
        let a = k as f32 * 0.9;
        let mesh = halfway::Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::new(3.7 * a.cos(), 3.7 * a.sin(), 0.0),
                Vec3::new(3.7 * (a + 0.45).cos(), 3.7 * (a + 0.45).sin(), 0.0),
            ],
            normals: vec![Vec3::Z; 3],
            indices: vec![0, 1, 2],
            material: white,
            ..Default::default()
        };
        let mesh = fan.add_mesh(mesh);
        fan.add_instance(mesh, Mat4::IDENTITY);
    }
    let mut view = float_view(ortho_front(4.0), 31, 29);
    view.samples = 4;
    let report = compare(&render_gpu(&fan, &view), &render_cpu(&fan, &view), &Tolerance::EXACT).unwrap();
    assert!(report.passed(), "{report}");
}

#[test]
fn each_renderer_is_deterministic() {
    let (_, scene) = scenes().into_iter().find(|(n, _)| *n == "80 colored lights").unwrap();
    let [(_, camera), _] = cameras();
    for format in [ColorFormat::Srgb8, ColorFormat::LinearF32] {
        let (g1, c1) = both(&scene, &camera, (160, 90), format);
        let (g2, c2) = both(&scene, &camera, (160, 90), format);
        assert!(g1 == g2, "the GPU renderer is not bit-identical from run to run");
        assert!(c1 == c2, "the CPU reference is not bit-identical from run to run");
    }
}

#[test]
fn the_reference_clips_at_the_near_plane_like_the_gpu() {
    // A camera low over a large floor: many triangles cross the near plane and the frustum sides.
    let mut scene = sphere_on_floor(plastic(), vec![Light::directional(Vec3::new(0.2, -1.0, -0.3), Vec3::ONE)]);
    let camera =
        Camera::look_at(Vec3::new(0.0, -0.7, 3.0), Vec3::new(0.0, -0.2, 0.0), Vec3::Y, Camera::perspective(1.2, 0.5));
    scene.meshes[1] = shapes::quad(40.0, 0.0, 1);
    for format in [ColorFormat::Srgb8, ColorFormat::LinearF32] {
        let (gpu, cpu) = both(&scene, &camera, (320, 240), format);
        let report = compare(&gpu, &cpu, &gpu_vs_reference(format)).unwrap();
        assert!(report.passed(), "{format:?}: {report}");
    }
}

/// The comparison of the GPU against a reference with `fault`, on `scene` from the first camera.
fn with_fault(scene: &Scene, fault: halfway::Fault) -> (halfway::golden::Report, halfway::golden::Report) {
    let [(_, camera), _] = cameras();
    let mut view = View::new(camera, 160, 90);
    view.format = ColorFormat::LinearF32;
    view.read_depth = true;
    let gpu = render_gpu(scene, &view);
    let good = render_cpu(scene, &view);
    let bad_renderer = CpuRenderer::new().with_fault(fault);
    let bad = bad_renderer.render(&bad_renderer.prepare(scene).unwrap(), &view).unwrap();
    let tolerance = gpu_vs_reference(ColorFormat::LinearF32);
    (compare(&gpu, &good, &tolerance).unwrap(), compare(&gpu, &bad, &tolerance).unwrap())
}

#[test]
fn the_comparison_catches_each_deliberate_fault() {
    use halfway::Fault;
    let by_name = |name: &str| scenes().into_iter().find(|(n, _)| *n == name).unwrap().1;
    let cases = [
        (Fault::NoEmissive, by_name("emissive only")),
        (Fault::NoAmbient, by_name("ambient only")),
        (Fault::NoDiffuse, by_name("directional")),
        (Fault::NoSpecular, by_name("blinn-phong")),
        (Fault::NoBTerm, by_name("point (1, 0.2, 0.05)")),
        (Fault::SwappedAttenuation, by_name("point (1, 0.2, 0.05)")),
        (Fault::CutoffInDegrees, by_name("spot, lecture")),
        (Fault::ShininessPlusOne, by_name("plastic")),
    ];
    for (fault, scene) in cases {
        let (good, bad) = with_fault(&scene, fault);
        assert!(good.passed(), "{fault:?}: the faultless reference must pass first: {good}");
        assert!(!bad.passed(), "{fault:?} went unnoticed: {bad}");
        eprintln!("{fault:?}: {bad}");
    }
    // The fill rule, on the scene where only the fill rule decides.
    let (gpu, bad) = fill_rule_frames(&CpuRenderer::new().with_fault(Fault::ReversedFillRule));
    let report = compare(&gpu, &bad, &Tolerance::EXACT).unwrap();
    assert!(!report.passed(), "a reversed fill rule went unnoticed: {report}");
    eprintln!("ReversedFillRule: {report}");
    // The sample pattern, at 4 samples, with the verification's own tolerance.
    let [(_, camera), _] = cameras();
    let scene = by_name("intersecting");
    for format in [ColorFormat::Srgb8, ColorFormat::LinearF32] {
        let mut view = View::new(camera.clone(), 160, 90);
        view.samples = 4;
        view.format = format;
        let gpu = render_gpu(&scene, &view);
        let good = render_cpu(&scene, &view);
        let bad_renderer = CpuRenderer::new().with_fault(Fault::SamplePatternShifted);
        let bad = bad_renderer.render(&bad_renderer.prepare(&scene).unwrap(), &view).unwrap();
        let tolerance = halfway::golden::gpu_vs_reference_sampled(format, false, 4);
        assert!(compare(&gpu, &good, &tolerance).unwrap().passed());
        let report = compare(&gpu, &bad, &tolerance).unwrap();
        assert!(!report.passed(), "a shifted sample pattern went unnoticed ({format:?}): {report}");
        eprintln!("SamplePatternShifted ({format:?}): {report}");
    }
}

fn floor_material_normal(scene: &mut Scene, material: usize, texture: usize) {
    scene.materials[material].textures.normal = Some(halfway::TextureRef::new(texture));
    scene.materials[material].normal_scale = 1.5;
}

/// A scene for the texture faults: a tiled, receding floor (minified through its mips) of a
/// converted material with a colorful sRGB checker and a metallic-roughness texture, and a
/// sphere with a transformed base color texture, an emissive texture and stated k_s and n_s;
/// the floor has a normal texture, the sphere an occlusion texture, and the scene ambient
/// light.
fn texture_lab() -> Scene {
    use halfway::{Filter, Sampler, Texture, TextureRef, Wrap};
    let mut scene = Scene::new();
    scene.ambient = Vec3::splat(0.1);
    let trilinear = Sampler { mipmap_filter: Some(Filter::Linear), ..Sampler::default() };
    let palette = [[230, 40, 40], [40, 200, 60], [50, 70, 230], [240, 220, 60]];
    let checker: Vec<u8> = (0..16 * 16)
        .flat_map(|i: usize| {
            let [r, g, b] = palette[(i % 16 / 2 + i / 16 / 2) % 4];
            [r, g, b, 255]
        })
        .collect();
    let base = scene.textures.len();
    scene.textures.push(Texture::new(16, 16, checker, true, trilinear).with_mips());
    // G = roughness from 0.1 to 1 across, B = metallic from 0 to 1 down.
    let mr: Vec<u8> = (0..8 * 8).flat_map(|i| [0, 25 + (i % 8) as u8 * 32, (i / 8) as u8 * 36, 255]).collect();
    let mr_texture = scene.textures.len();
    scene.textures.push(Texture::new(8, 8, mr, false, trilinear).with_mips());
    let stripes: Vec<u8> =
        (0..8 * 8).flat_map(|i| if i % 8 < 4 { [255, 160, 40, 255] } else { [0, 0, 0, 255] }).collect();
    let emissive_texture = scene.textures.len();
    let clamp = Sampler { wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::MirroredRepeat, ..Sampler::default() };
    scene.textures.push(Texture::new(8, 8, stripes, true, clamp));

    let mut floor = Material::from_metallic_roughness(Vec3::ONE, 1.0, 1.0, Vec3::ZERO);
    floor.textures.base_color = Some(TextureRef::new(base));
    floor.textures.metallic_roughness = Some(TextureRef::new(mr_texture));
    let floor = scene.add_material(floor);
    // Its normal texture: stripes tilted ±35° along u and ±20° along v, with MikkTSpace tangents.
    let tilt = |i: usize| -> [u8; 4] {
        let (a, b) = (if i % 8 < 4 { 0.6f32 } else { -0.6 }, if (i / 8) % 4 < 2 { 0.35f32 } else { -0.35 });
        let n = Vec3::new(a.sin(), b.sin(), 1.0).normalize();
        let byte = |x: f32| ((x * 0.5 + 0.5) * 255.0).round() as u8;
        [byte(n.x), byte(n.y), byte(n.z), 255]
    };
    let normal_texels: Vec<u8> = (0..8 * 8).flat_map(tilt).collect();
    let normal_texture = scene.textures.len();
    scene.textures.push(Texture::new(8, 8, normal_texels, false, trilinear).with_mips());
    floor_material_normal(&mut scene, floor, normal_texture);
    let mut tiled = shapes::quad(6.0, 0.0, floor);
    tiled.tex_coords.iter_mut().for_each(|uv| *uv *= 6.0);
    let tiled = scene.add_mesh(tiled.with_generated_tangents(0, glam::Mat3::IDENTITY));
    scene.add_instance(tiled, Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)) * Mat4::from_rotation_x(-FRAC_PI_2));

    let mut ball = Material::from_metallic_roughness(Vec3::new(0.9, 0.8, 0.7), 0.4, 0.5, Vec3::splat(0.6));
    // u' = 2 cos(0.5) u + 2 sin(0.5) v + 0.25, v' = −2 sin(0.5) u + 2 cos(0.5) v (T · R · S).
    let (sin, cos) = 0.5f32.sin_cos();
    let transform = glam::Mat3::from_cols(
        Vec3::new(2.0 * cos, -2.0 * sin, 0.0),
        Vec3::new(2.0 * sin, 2.0 * cos, 0.0),
        Vec3::new(0.25, 0.0, 1.0),
    );
    ball.textures.base_color = Some(TextureRef { transform, ..TextureRef::new(base) });
    ball.textures.emissive = Some(TextureRef::new(emissive_texture));
    // An occlusion texture on the ball: red from 0.2 to 1 in bands along v.
    let occlusion: Vec<u8> = (0..8 * 8).flat_map(|i| [50 + (i / 8) as u8 * 29, 0, 0, 255]).collect();
    let occlusion_texture = scene.textures.len();
    scene.textures.push(Texture::new(8, 8, occlusion, false, Sampler::default()));
    ball.textures.occlusion = Some(TextureRef::new(occlusion_texture));
    ball.occlusion_strength = 0.8;
    ball.k_s = Vec3::new(0.7, 0.7, 0.3);
    ball.n_s = 40.0;
    if let Some(mr) = &mut ball.metallic_roughness {
        mr.stated = halfway::Stated { k_s: true, n_s: true, ..Default::default() };
    }
    let ball = scene.add_material(ball);
    let sphere = scene.add_mesh(shapes::uv_sphere(0.8, 48, 24, ball));
    scene.add_instance(sphere, Mat4::from_translation(Vec3::new(0.6, -0.2, 0.5)));
    scene.lights.push(Light::directional(Vec3::new(-0.3, -1.0, -0.6), Vec3::splat(0.9)));
    scene.lights.push(Light::point(Vec3::new(-1.5, 1.5, 2.0), Vec3::splat(4.0), Attenuation::INVERSE_SQUARE));
    scene
}

#[test]
fn the_comparison_catches_each_texture_and_conversion_fault() {
    use halfway::Fault;
    let scene = texture_lab();
    let camera =
        Camera::look_at(Vec3::new(0.0, 1.2, 5.0), Vec3::new(0.0, -0.6, 0.0), Vec3::Y, Camera::perspective(0.8, 0.1));
    for format in [ColorFormat::Srgb8, ColorFormat::LinearF32] {
        let mut view = View::new(camera.clone(), 160, 90);
        view.format = format;
        let tolerance = halfway::golden::gpu_vs_reference_for(format, true);
        let gpu = render_gpu(&scene, &view);
        let good = compare(&gpu, &render_cpu(&scene, &view), &tolerance).unwrap();
        assert!(good.passed(), "{format:?}: the faultless reference must pass first: {good}");
        for fault in [
            Fault::MetallicIgnored,
            Fault::StatedIgnored,
            Fault::BaseColorTextureIgnored,
            Fault::MetallicRoughnessTextureIgnored,
            Fault::EmissiveTextureIgnored,
            Fault::WrapClamps,
            Fault::MipLevelOffByOne,
            Fault::SrgbNotDecoded,
            Fault::TextureTransformIgnored,
            Fault::TextureRotationReversed,
            Fault::NormalTextureIgnored,
            Fault::BitangentFlipped,
            Fault::OcclusionOnDirectLight,
        ] {
            let bad_renderer = CpuRenderer::new().with_fault(fault);
            let bad = bad_renderer.render(&bad_renderer.prepare(&scene).unwrap(), &view).unwrap();
            let report = compare(&gpu, &bad, &tolerance).unwrap();
            assert!(!report.passed(), "{fault:?} ({format:?}) went unnoticed: {report}");
            eprintln!("{fault:?} ({format:?}): {report}");
        }
    }
}

#[test]
fn every_khronos_sample_agrees_on_both_renderers() {
    // Each sample from its own first camera (or the framing one), with the headlight where it
    // has no light, at 256² in sRGB 8-bit (1 and 4 samples) and in float; textured samples with the textured
    // tolerance. (At 96², LightsPunctualLamp's lights of intensity up to 180 over minified
    // textures put 1% of its pixels beyond it; the tolerance's docs say how it was measured.)
    let mut failures = Vec::new();
    let files = sample_files();
    for file in &files {
        let imported = halfway::load_gltf(file, &halfway::ImportOptions::default())
            .unwrap_or_else(|e| panic!("{} does not import: {e}", file.display()));
        let mut scene = imported.scene;
        let mut view = View::resolve(&scene, &ViewSpec::default().with_size(Some((256, 256)))).unwrap();
        halfway::defaults::light_if_unlit(&mut scene, &view.camera);
        view.read_depth = true;
        let textured = !scene.textures.is_empty();
        // One sample in both formats, and four in sRGB (the command line's default), on both
        // tiers of pipelines.
        let views: Vec<View> = [(ColorFormat::Srgb8, 1), (ColorFormat::LinearF32, 1), (ColorFormat::Srgb8, 4)]
            .map(|(format, samples)| {
                let mut v = view.clone();
                (v.format, v.samples) = (format, samples);
                v
            })
            .to_vec();
        let (generic, baked) = render_gpu_tiers(&scene, &views);
        for ((view, generic), baked) in views.iter().zip(&generic).zip(&baked) {
            let (format, samples) = (view.format, view.samples);
            let tolerance = halfway::golden::gpu_vs_reference_sampled(format, textured, samples);
            let cpu = render_cpu(&scene, view);
            for (tier, gpu) in [("generic", generic), ("baked", baked)] {
                let report = compare(gpu, &cpu, &tolerance).unwrap();
                if !report.passed() {
                    failures.push(format!("{} ({format:?}, {samples} samples, {tier} tier): {report}", file.display()));
                }
            }
            if let Some(difference) = bytes_differ(baked, generic) {
                failures.push(format!(
                    "{} ({format:?}, {samples} samples): the tiers differ: {difference}",
                    file.display()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{} of {} samples disagree:\n{}", failures.len(), files.len(), failures.join("\n"));
}

#[test]
fn spots_that_cast_through_cubes_agree_on_both_renderers() {
    // assets/spheres.gltf's narrow spot (one map), and widened past 60°, so that it casts
    // through a cube whose faces its casters' shadows cross: alone (its pipelines know the way
    // from the scene's lights), beside the narrow spot it was (they take each spot's way from
    // its record), and set on a scene prepared and drawn with the narrow one (set_lights: new
    // pipelines and new maps).
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/spheres.gltf");
    let narrow = halfway::load_gltf(path, &halfway::ImportOptions::default()).unwrap().scene;
    let at = narrow.lights.iter().position(|l| matches!(l.kind, LightKind::Spot { .. })).expect("a spot light");
    let mut wide = narrow.clone();
    if let LightKind::Spot { cone, .. } = &mut wide.lights[at].kind {
        *cone = SpotCone::Smooth { inner: 65f32.to_radians(), outer: 75f32.to_radians() };
    }
    let mut both = wide.clone();
    both.lights.push(narrow.lights[at].clone());
    let view_of = |scene: &Scene| {
        let mut view = View::resolve(scene, &ViewSpec::default().with_size(Some((160, 160)))).unwrap();
        let mut shadows = halfway::Shadows::of(halfway::ShadowLights::All);
        shadows.map_size = 512;
        view.shadows = shadows;
        view
    };
    let tolerance = halfway::golden::gpu_vs_reference_sampled(ColorFormat::Srgb8, false, 1);
    let against_reference = |name: &str, gpu: &Frame, scene: &Scene, view: &View| {
        let report = compare(gpu, &render_cpu(scene, view), &tolerance).unwrap();
        (!report.passed()).then(|| format!("{name}: {report}"))
    };
    let mut failures = Vec::new();
    let cases = [("a narrow spot", &narrow), ("a wide spot", &wide), ("a wide and a narrow spot", &both)];
    for (name, scene) in cases {
        let view = view_of(scene);
        assert_eq!(view.format, ColorFormat::Srgb8);
        let (generic, baked) = render_gpu_tiers(scene, std::slice::from_ref(&view));
        failures.extend(against_reference(name, &generic[0], scene, &view));
        if let Some(difference) = bytes_differ(&baked[0], &generic[0]) {
            failures.push(format!("{name}: the tiers differ: {difference}"));
        }
    }
    let renderer = renderer();
    let view = view_of(&narrow);
    let mut prepared = renderer.prepare(&narrow).unwrap();
    renderer.render(&prepared, &view).unwrap();
    renderer.set_lights(&mut prepared, &wide.lights).unwrap();
    let relit = renderer.render(&prepared, &view).unwrap();
    failures.extend(against_reference("the narrow spot set wide", &relit, &wide, &view));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_khronos_sample_agrees_on_both_renderers_with_shadows() {
    // Every light casting, 512² maps (the reference draws each map on the CPU), one sample, at
    // 160²: GPU against the reference with the same tolerance, and the tiers byte for byte.
    let mut failures = Vec::new();
    let files = sample_files();
    for file in &files {
        let mut scene = halfway::load_gltf(file, &halfway::ImportOptions::default()).unwrap().scene;
        let mut view = View::resolve(&scene, &ViewSpec::default().with_size(Some((160, 160)))).unwrap();
        halfway::defaults::light_if_unlit(&mut scene, &view.camera);
        let mut shadows = halfway::Shadows::of(halfway::ShadowLights::All);
        shadows.map_size = 512;
        view.shadows = shadows;
        let (generic, baked) = render_gpu_tiers(&scene, std::slice::from_ref(&view));
        let tolerance = halfway::golden::gpu_vs_reference_sampled(view.format, !scene.textures.is_empty(), 1);
        let report = compare(&generic[0], &render_cpu(&scene, &view), &tolerance).unwrap();
        if !report.passed() {
            failures.push(format!("{}: {report}", file.display()));
        }
        if let Some(difference) = bytes_differ(&baked[0], &generic[0]) {
            failures.push(format!("{}: the tiers differ: {difference}", file.display()));
        }
    }
    assert!(failures.is_empty(), "{} of {} samples disagree:\n{}", failures.len(), files.len(), failures.join("\n"));
}
