//! Shadows against their closed forms (docs/shading.md, "Shadows"), on both renderers and both
//! tiers of the GPU's pipelines: a sphere's shadow under a directional light is its projection
//! along the light, an ellipse of semi-axes r and r / cos θ on a plane lit at θ from its normal;
//! under a point or spot light straight above, a circle of radius H r / √(d² − r²); a plane lit at
//! 80° from its normal is not darkened outside the shadow (no acne); a box resting on the floor
//! casts a shadow that touches its base.
//!
//! Every scene is a floor at y = 0 (k_d = 0.5, no specular, no ambient) seen straight from above
//! by an orthographic camera in a float frame, so a floor pixel's value is V times what its light
//! gives it unshadowed, worked out by hand: V is read off each pixel. With the default map size
//! (2048²), filter and bias:
//! - the edge (V = ½) is within 1 px of the analytic one: a pixel whose points within 1 px are
//!   all inside the analytic shadow has V < ½, one whose points within 1 px are all outside V > ½;
//! - past the soft edge, nothing but the analytic shadow: where every point within 1 px plus the
//!   filter's reach on the floor (half its footprint of texels, stretched by 1 / cos θ at a
//!   grazing angle) is outside, V = 1, where all are inside, V = 0 (within float rounding). Acne,
//!   or a shadow moved by its bias, breaks this.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use halfway::{
    Attenuation, Camera, ColorFormat, Frame, Light, Material, Projection, Scene, ShadowLights, Shadows, SpotCone, View,
    shapes,
};

/// World units per pixel of the top views.
const PIXEL: f32 = 1.0 / 32.0;

/// The floor's k_d.
const K_D: f32 = 0.5;

/// A floor of half-size `half` at y = 0 facing up, k_d = 0.5 and nothing else.
fn floor_scene(half: f32) -> Scene {
    let mut scene = Scene::new();
    let gray = scene.add_material(Material::new(Vec3::splat(K_D), Vec3::ZERO, 1.0));
    let floor = scene.add_mesh(shapes::quad(half, 0.0, gray));
    scene.add_instance(floor, Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2));
    scene
}

/// A sphere of radius 1 with its center at `center`, smooth (its silhouette within a hair of
/// the true sphere's).
fn add_sphere(scene: &mut Scene, center: Vec3) {
    let white = scene.add_material(Material::new(Vec3::splat(0.8), Vec3::ZERO, 1.0));
    let sphere = scene.add_mesh(shapes::uv_sphere(1.0, 192, 96, white));
    scene.add_instance(sphere, Mat4::from_translation(center));
}

/// The top view of `w × h` pixels centered on (cx, cz): image x along +X, image y along +Z.
fn top_view((cx, cz): (f32, f32), (w, h): (u32, u32)) -> View {
    let projection =
        Projection::Orthographic { xmag: w as f32 * PIXEL / 2.0, ymag: h as f32 * PIXEL / 2.0, znear: 0.1, zfar: 60.0 };
    let camera = Camera::look_at(Vec3::new(cx, 30.0, cz), Vec3::new(cx, 0.0, cz), Vec3::NEG_Z, projection);
    let mut view = View::new(camera, w, h);
    view.format = ColorFormat::LinearF32;
    view.shadows = Shadows::of(ShadowLights::All);
    view
}

/// The world (x, z) of pixel (i, j)'s center in `view` (centered on `center`).
fn world_of(center: (f32, f32), view: &View, i: u32, j: u32) -> (f32, f32) {
    let x = center.0 + (i as f32 + 0.5 - view.width as f32 / 2.0) * PIXEL;
    let z = center.1 + (j as f32 + 0.5 - view.height as f32 / 2.0) * PIXEL;
    (x, z)
}

/// Where the shadow is, analytically: `inside(x, z)` of the floor point (x, 0, z).
struct Case {
    name: String,
    scene: Scene,
    center: (f32, f32),
    size: (u32, u32),
    /// Whether the floor point (x, 0, z) is in the analytic shadow.
    inside: Box<dyn Fn(f32, f32) -> bool>,
    /// Whether a pixel sees the floor (not the caster): its neighborhood's points all must.
    floor: Box<dyn Fn(f32, f32) -> bool>,
    /// What the floor point gets unshadowed (its linear red value).
    lit: Box<dyn Fn(f32, f32) -> f32>,
    /// How far the filter reaches on the floor, in world units: half its footprint of
    /// (filter + 1) texels, each a texel of the map at the floor (stretched by 1 / cos θ).
    reach: f32,
}

/// The points at distance `r` around (x, z) in 16 directions, and (x, z) itself.
fn ring(x: f32, z: f32, r: f32) -> impl Iterator<Item = (f32, f32)> {
    (0..16)
        .map(move |k| {
            let a = k as f32 * std::f32::consts::TAU / 16.0;
            (x + r * a.cos(), z + r * a.sin())
        })
        .chain(std::iter::once((x, z)))
}

/// The pixels of `frame` that break the case (see the file's doc; V = value / lit).
fn check(case: &Case, frame: &Frame, what: &str, failures: &mut Vec<String>) {
    let view = top_view(case.center, case.size);
    let (mut bad, mut counts, mut first) = (0, [0usize; 4], None);
    for j in 0..frame.height {
        for i in 0..frame.width {
            let (x, z) = world_of(case.center, &view, i, j);
            let far = PIXEL + case.reach;
            if !ring(x, z, far).all(|(x, z)| (case.floor)(x, z)) {
                continue;
            }
            let v = frame.linear(i, j)[0] / (case.lit)(x, z);
            let all = |r: f32, inside: bool| ring(x, z, r).all(|(x, z)| (case.inside)(x, z) == inside);
            let checks = [
                (all(PIXEL, true), v < 0.5, "V < ½ within 1 px inside"),
                (all(PIXEL, false), v > 0.5, "V > ½ within 1 px outside"),
                (all(far, true), v.abs() < 1e-3, "V = 0 past the soft edge inside"),
                (all(far, false), (v - 1.0).abs() < 1e-3, "V = 1 past the soft edge outside"),
            ];
            for (k, (applies, holds, rule)) in checks.into_iter().enumerate() {
                counts[k] += usize::from(applies);
                if applies && !holds {
                    bad += 1;
                    first.get_or_insert((i, j, x, z, v, rule));
                }
            }
        }
    }
    assert!(counts.iter().all(|&n| n > 100), "{}: the view holds too little of the shadow: {counts:?}", case.name);
    if let Some((i, j, x, z, v, rule)) = first {
        failures.push(format!(
            "{} ({what}): {bad} checks fail, the first at ({i}, {j}), x {x:.3} z {z:.3}: V = {v}, where {rule}",
            case.name
        ));
    }
}

/// Each case on the reference and on both GPU tiers, which must also agree byte for byte.
fn run(cases: &[Case]) {
    let mut failures = Vec::new();
    for case in cases {
        let view = top_view(case.center, case.size);
        check(case, &render_cpu(&case.scene, &view), "reference", &mut failures);
        let (generic, baked) = render_gpu_tiers(&case.scene, std::slice::from_ref(&view));
        check(case, &generic[0], "GPU, generic tier", &mut failures);
        check(case, &baked[0], "GPU, baked tier", &mut failures);
        if let Some(d) = bytes_differ(&generic[0], &baked[0]) {
            failures.push(format!("{}: the tiers differ: {d}", case.name));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A sphere of radius 1 at height `h` over the floor, lit by a directional light at `theta` from
/// the floor's normal, travelling towards +X: the shadow is the ellipse centered at
/// (h tan θ, 0) of semi-axes 1 / cos θ along x and 1 along z.
fn directional_case(theta_degrees: f32, h: f32, center: (f32, f32), size: (u32, u32), floor: f32) -> Case {
    let theta = theta_degrees.to_radians();
    let mut scene = floor_scene(floor);
    add_sphere(&mut scene, Vec3::new(0.0, h, 0.0));
    scene.lights.push(Light::directional(Vec3::new(theta.sin(), -theta.cos(), 0.0), Vec3::ONE));
    let (x0, cos) = (h * theta.tan(), theta.cos());
    Case {
        name: format!("a sphere {h} above the floor, a directional light at {theta_degrees}°"),
        scene,
        center,
        size,
        inside: Box::new(move |x, z| ((x - x0) * cos).powi(2) + z * z < 1.0),
        floor: Box::new(|x, z| x * x + z * z > 1.0),
        lit: Box::new(move |_, _| K_D * cos),
        // The map's square holds the floor (its larger side seen along the light, 2 floor), a
        // few texels of margin aside.
        reach: 2.0 * (2.0 * floor / 2030.0) / cos,
    }
}

#[test]
fn a_sphere_under_a_directional_light_casts_its_projection_along_the_light() {
    run(&[
        directional_case(30.0, 3.0, (1.7, 0.0), (160, 128), 6.0),
        directional_case(60.0, 2.0, (3.5, 0.0), (256, 128), 8.0),
    ]);
}

#[test]
fn a_floor_lit_at_eighty_degrees_is_darkened_only_in_the_shadow() {
    // The ellipse reaches from x = 1.04 to 12.56: a long, thin shadow at a grazing angle, where
    // a map's texels are stretched most along the floor (acne would darken the lit floor).
    run(&[directional_case(80.0, 1.2, (6.8, 0.0), (448, 96), 14.0)]);
}

/// A point or spot light at height `h_light` straight above a sphere at `h`: the shadow is the
/// circle of radius R = H r / √(d² − r²) about the origin, d = H − h.
fn above_case(name: &str, light: Light, h_light: f32, h: f32) -> Case {
    let mut scene = floor_scene(6.0);
    add_sphere(&mut scene, Vec3::new(0.0, h, 0.0));
    scene.lights.push(light);
    let d = h_light - h;
    let radius = h_light / (d * d - 1.0).sqrt();
    Case {
        name: format!("a sphere {h} above the floor, a {name} light {h_light} above it"),
        scene,
        center: (0.0, 0.0),
        size: (160, 160),
        inside: Box::new(move |x, z| x * x + z * z < radius * radius),
        floor: Box::new(|x, z| x * x + z * z > 1.0),
        // s = 1 / r², N·L = H / r: k_d H / r³.
        lit: Box::new(move |x, z| {
            let r = (x * x + z * z + h_light * h_light).sqrt();
            K_D * h_light / (r * r * r)
        }),
        // A cube's or a spot's texel at the floor, H · 2 tan(45° or 60°) / 2048, seen straight on.
        reach: 2.0 * h_light * 2.0 * 60f32.to_radians().tan() / 2048.0,
    }
}

#[test]
fn a_sphere_under_a_point_or_spot_light_casts_the_circle_of_its_cone() {
    // R = 6 / √15 ≈ 1.549: an annulus 0.55 wide around the sphere's own disc, seen from above.
    let at = Vec3::new(0.0, 6.0, 0.0);
    let point = Light::point(at, Vec3::ONE, Attenuation::INVERSE_SQUARE);
    let cone = SpotCone::Smooth { inner: 55f32.to_radians(), outer: 60f32.to_radians() };
    let spot = Light::spot(at, Vec3::NEG_Y, Vec3::ONE, Attenuation::INVERSE_SQUARE, cone);
    // Wider than 60°, a spot casts through a cube, as the point light does.
    let wide = SpotCone::Smooth { inner: 70f32.to_radians(), outer: 75f32.to_radians() };
    let wide_spot =
        |intensity: f32| Light::spot(at, Vec3::NEG_Y, Vec3::splat(intensity), Attenuation::INVERSE_SQUARE, wide);
    // A spot of each way in one scene, each half as bright: the pipelines then take each
    // spot's way from its record (the others know it from the scene: overrides.rs, SpotMaps).
    let mut both = above_case("narrow and a wide spot", wide_spot(0.5), 6.0, 2.0);
    both.scene.lights.push(Light::spot(at, Vec3::NEG_Y, Vec3::splat(0.5), Attenuation::INVERSE_SQUARE, cone));
    run(&[
        above_case("point", point, 6.0, 2.0),
        above_case("spot", spot, 6.0, 2.0),
        above_case("wide spot", wide_spot(1.0), 6.0, 2.0),
        both,
    ]);
}

#[test]
fn a_box_on_the_floor_casts_a_shadow_that_touches_its_base() {
    // A unit box on the floor, a directional light at 45° towards +X: the shadow is the strip
    // from the box's side at x = 0.5 to x = 1.5, |z| < 0.5, and meets the box with no gap.
    let mut scene = floor_scene(4.0);
    let white = scene.add_material(Material::new(Vec3::splat(0.8), Vec3::ZERO, 1.0));
    let cube = scene.add_mesh(shapes::cuboid(Vec3::new(0.0, 0.5, 0.0), Vec3::splat(0.5), white));
    scene.add_instance(cube, Mat4::IDENTITY);
    let theta = 45f32.to_radians();
    scene.lights.push(Light::directional(Vec3::new(theta.sin(), -theta.cos(), 0.0), Vec3::ONE));
    run(&[Case {
        name: "a unit box on the floor, a directional light at 45°".into(),
        scene,
        center: (1.0, 0.0),
        size: (128, 96),
        inside: Box::new(|x, z| (0.5..1.5).contains(&x) && z.abs() < 0.5),
        floor: Box::new(|x, z| x.abs() > 0.5 || z.abs() > 0.5),
        lit: Box::new(move |_, _| K_D * theta.cos()),
        reach: 2.0 * (8.0 / 2030.0) / theta.cos(),
    }]);
}

#[test]
fn without_shadows_a_frame_is_the_lectures() {
    // The same scene and view with shadows off is the unshadowed floor everywhere it is seen.
    let case = directional_case(45.0, 3.0, (3.0, 0.0), (64, 40), 6.0);
    let mut view = top_view(case.center, case.size);
    view.shadows = Shadows::default();
    let frame = render_gpu(&case.scene, &view);
    let lit = K_D * 45f32.to_radians().cos();
    for j in 0..frame.height {
        for i in 0..frame.width {
            let (x, z) = world_of(case.center, &view, i, j);
            if x * x + z * z > 1.1 {
                assert!((frame.linear(i, j)[0] - lit).abs() < 1e-6, "({i}, {j}): {:?}", frame.linear(i, j));
            }
        }
    }
}

#[test]
fn the_shadow_aov_is_the_share_of_the_casting_light_that_arrives() {
    // One light casting: the AOV is its V_j, the picture's value over the unshadowed one, on
    // both renderers; 1 where nothing is drawn (the view's edge here shows no background, so a
    // corner of a view past the floor is checked apart).
    let case = directional_case(30.0, 3.0, (1.7, 0.0), (96, 64), 6.0);
    let view = top_view(case.center, case.size);
    let gpu = renderer();
    let prepared = gpu.prepare(&case.scene).unwrap();
    let picture = gpu.render(&prepared, &view).unwrap();
    let cpu = halfway::CpuRenderer::new();
    let cpu_scene = cpu.prepare(&case.scene).unwrap();
    for (who, aov) in [
        ("GPU", gpu.render_aov(&prepared, &view, halfway::Aov::Shadow).unwrap()),
        ("reference", cpu.render_aov(&cpu_scene, &view, halfway::Aov::Shadow).unwrap()),
    ] {
        let (mut compared, mut partly) = (0, 0);
        for j in 0..view.height {
            for i in 0..view.width {
                let (x, z) = world_of(case.center, &view, i, j);
                if !ring(x, z, PIXEL).all(|(x, z)| (case.floor)(x, z)) {
                    continue;
                }
                let v = picture.linear(i, j)[0] / (case.lit)(x, z);
                let share = aov.value(i, j).unwrap()[0];
                assert!((share - v).abs() < 2e-3, "{who} ({i}, {j}): the AOV says {share}, the picture {v}");
                compared += 1;
                partly += usize::from(share > 0.01 && share < 0.99);
            }
        }
        assert!(compared > 3000 && partly > 10, "{who}: {compared} pixels compared, {partly} in the soft edge");
    }
    // Where nothing casts, or nothing is drawn, the share is 1.
    let mut off = view.clone();
    off.shadows = Shadows::default();
    let unshadowed = gpu.render_aov(&prepared, &off, halfway::Aov::Shadow).unwrap();
    assert!(unshadowed.value(40, 20).unwrap()[0] == 1.0);
    let mut away = top_view((100.0, 100.0), (8, 8));
    away.shadows = Shadows::of(ShadowLights::All);
    let empty = gpu.render_aov(&prepared, &away, halfway::Aov::Shadow).unwrap();
    assert!((0..8).all(|i| empty.value(i, i).unwrap()[0] == 1.0));
}

#[test]
fn an_unlit_surface_receives_no_shadow() {
    // The floor unlit (I = its base color): the same bytes with shadows as without.
    let mut case = directional_case(30.0, 3.0, (1.7, 0.0), (96, 64), 6.0);
    case.scene.materials[0].unlit = true;
    let view = top_view(case.center, case.size);
    let mut off = view.clone();
    off.shadows = Shadows::default();
    for (who, on, without) in [
        ("GPU", render_gpu(&case.scene, &view), render_gpu(&case.scene, &off)),
        ("reference", render_cpu(&case.scene, &view), render_cpu(&case.scene, &off)),
    ] {
        // The sphere is lit, and shadowed where it faces away; compare the floor's pixels.
        for j in 0..view.height {
            for i in 0..view.width {
                let (x, z) = world_of(case.center, &view, i, j);
                if ring(x, z, PIXEL).all(|(x, z)| (case.floor)(x, z)) {
                    assert_eq!(on.linear(i, j), without.linear(i, j), "{who} ({i}, {j})");
                }
            }
        }
    }
}

#[test]
fn impossible_shadow_options_are_errors_naming_the_option() {
    let case = directional_case(30.0, 3.0, (1.7, 0.0), (16, 16), 6.0);
    let cpu = halfway::CpuRenderer::new();
    let cpu_scene = cpu.prepare(&case.scene).unwrap();
    let gpu_scene = renderer().prepare(&case.scene).unwrap();
    type Spoil = fn(&mut Shadows);
    let refusals: [(&str, Spoil); 5] = [
        ("map size 0 texels", |s| s.map_size = 0),
        ("map size 9000 texels", |s| s.map_size = 9000),
        ("filter 0", |s| s.filter = 0),
        ("bias constant -1", |s| s.bias.constant = -1.0),
        ("lights light 3: the scene has 1 light", |s| s.lights = ShadowLights::Indices(vec![0, 3])),
    ];
    for (said, spoil) in refusals {
        let mut view = top_view(case.center, (16, 16));
        spoil(&mut view.shadows);
        for (who, error) in [
            ("GPU", renderer().render(&gpu_scene, &view).unwrap_err().to_string()),
            ("reference", cpu.render(&cpu_scene, &view).unwrap_err().to_string()),
        ] {
            assert!(error.starts_with("shadows: ") && error.contains(said), "{who}: {error}");
        }
    }
}
