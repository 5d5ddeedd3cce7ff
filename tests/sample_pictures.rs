//! The Khronos samples' own test pictures come out as their READMEs describe, checked on a few
//! pixels of each, on both renderers.

mod common;

use common::*;
use glam::{Mat4, Quat, Vec2, Vec3};
use halfway::{Camera, Frame, ImportOptions, Projection, Scene, View, load_gltf};

fn load(path: &std::path::Path) -> Scene {
    load_gltf(path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}")).scene
}

fn ortho_from(eye: Vec3, up: Vec3, ymag: f32) -> Camera {
    Camera::look_at(eye, Vec3::ZERO, up, Projection::Orthographic { xmag: ymag, ymag, znear: 0.1, zfar: 100.0 })
}

/// The pixels of `frame` whose color is nearest to `color` (within 0.2 in every channel).
fn pixels_of(frame: &Frame, color: [f32; 3]) -> Vec<Vec2> {
    let mut out = Vec::new();
    for y in 0..frame.height {
        for x in 0..frame.width {
            let p = frame.linear(x, y);
            if (0..3).all(|c| (p[c] - color[c]).abs() < 0.2) && p[3] > 0.5 {
                out.push(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            }
        }
    }
    out
}

/// The angle (degrees, 0 to 90) between the principal axis of `points` and `direction`.
fn axis_angle(points: &[Vec2], direction: Vec2) -> f32 {
    let c = points.iter().copied().sum::<Vec2>() / points.len() as f32;
    let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = *p - c;
        xx += d.x * d.x;
        xy += d.x * d.y;
        yy += d.y * d.y;
    }
    // The principal axis of the 2×2 covariance.
    let theta = 0.5 * (2.0 * xy).atan2(xx - yy);
    let axis = Vec2::new(theta.cos(), theta.sin());
    axis.dot(direction.normalize()).abs().clamp(0.0, 1.0).acos().to_degrees()
}

/// OrientationTest: each arrow, placed by its node's rotation (quaternions for X1, Y1, Z1,
/// matrices for X2, Y2, Z2), must point at its target, whose placement is baked into its
/// vertices. Seen straight on from outside its face, with the arrow drawn red and the target
/// green, the arrow's long axis runs towards the target. A transposed rotation (the README's
/// failure) swings it away by the rotation's angle twice: 20° to 70° here.
fn orientation_angles(scene: &Scene) -> Vec<(String, f32)> {
    let views = [
        ("X1", Vec3::X, Vec3::Y),
        ("X2", Vec3::NEG_X, Vec3::Y),
        ("Y1", Vec3::Y, Vec3::Z),
        ("Y2", Vec3::NEG_Y, Vec3::Z),
        ("Z1", Vec3::Z, Vec3::Y),
        ("Z2", Vec3::NEG_Z, Vec3::Y),
    ];
    let mut out = Vec::new();
    for (name, axis, up) in views {
        let mut s = scene.clone();
        let emit = |c: Vec3| {
            let mut m = black();
            m.k_e = c;
            m.double_sided = true;
            m
        };
        s.materials = vec![emit(Vec3::ZERO), emit(Vec3::X), emit(Vec3::Y)];
        for mesh in &mut s.meshes {
            let n = mesh.name.clone().unwrap_or_default();
            mesh.material = if n == format!("ArrowMesh{name}") {
                1
            } else if n == format!("TargetMesh{name}") {
                2
            } else {
                0
            };
        }
        s.lights.clear();
        let view = float_view(ortho_from(axis * 30.0, up, 7.0), 128, 128);
        for (backend, frame) in render(&s, &view).each() {
            let arrow = pixels_of(frame, [1.0, 0.0, 0.0]);
            let target = pixels_of(frame, [0.0, 1.0, 0.0]);
            assert!(
                arrow.len() > 50 && target.len() > 5,
                "{name} on {backend}: arrow {} px, target {} px",
                arrow.len(),
                target.len()
            );
            let center = |p: &[Vec2]| p.iter().copied().sum::<Vec2>() / p.len() as f32;
            out.push((format!("{name} on {backend}"), axis_angle(&arrow, center(&target) - center(&arrow))));
        }
    }
    out
}

#[test]
fn orientation_test_arrows_point_at_their_targets() {
    let path = sample!("OrientationTest/glTF/OrientationTest.gltf");
    let scene = load(&path);
    for (name, angle) in orientation_angles(&scene) {
        assert!(angle < 5.0, "{name}: the arrow is {angle:.1}° off its target");
    }
    // The check has teeth: transposing each arrow's rotation (the README's failure) is caught.
    let mut wrong = scene.clone();
    for inst in &mut wrong.instances {
        let name = wrong.meshes[inst.mesh].name.clone().unwrap_or_default();
        if name.starts_with("ArrowMesh") {
            let (s, r, t) = inst.world_from_model.to_scale_rotation_translation();
            inst.world_from_model =
                Mat4::from_scale_rotation_translation(s, Quat::from_mat3(&glam::Mat3::from_quat(r).transpose()), t);
        }
    }
    for (name, angle) in orientation_angles(&wrong) {
        assert!(angle > 10.0, "{name}: a transposed rotation went unnoticed ({angle:.1}°)");
    }
}

#[test]
fn texture_coordinate_test_puts_each_label_in_its_corner() {
    // Four squares, each textured with its own corner's label color: yellow top left, red
    // (orange) top right, blue bottom left, green bottom right — glTF's UV origin is the top left.
    let path = sample!("TextureCoordinateTest/glTF/TextureCoordinateTest.gltf");
    let mut scene = load(&path);
    let camera = halfway::defaults::framing_camera(&scene, 1.0);
    scene.lights.push(halfway::defaults::headlight(&camera));
    for (backend, frame) in render(&scene, &View::new(camera, 64, 64)).each() {
        let at = |x, y| frame.rgba8(x, y).unwrap();
        // The centers of the four squares (the squares fill about a third of the view each).
        let (tl, tr, bl, br) = (at(20, 20), at(44, 20), at(20, 44), at(44, 44));
        assert!(tl[0] > 150 && tl[1] > 150 && tl[2] < 100, "{backend}: top left is yellow: {tl:?}");
        assert!(tr[0] > 150 && tr[1] < 140 && tr[2] < 100, "{backend}: top right is orange-red: {tr:?}");
        assert!(bl[2] > 150 && bl[0] < 100, "{backend}: bottom left is blue: {bl:?}");
        assert!(br[1] > 150 && br[0] < 100 && br[2] < 100, "{backend}: bottom right is green: {br:?}");
    }
}

/// How many of `frame`'s pixels in the box (x0, y0)–(x1, y1) are check-mark green, and how
/// many cross red.
fn green_and_red(frame: &Frame, x0: u32, y0: u32, x1: u32, y1: u32) -> (usize, usize) {
    let (mut green, mut red) = (0, 0);
    for y in y0..y1 {
        for x in x0..x1 {
            let [r, g, b, _] = frame.rgba8(x, y).unwrap().map(|v| v as i32);
            if g > 120 && g > r + 50 && g > b + 50 {
                green += 1;
            }
            if r > 120 && r > g + 50 && r > b + 50 {
                red += 1;
            }
        }
    }
    (green, red)
}

#[test]
fn negative_scale_test_shows_check_marks_not_crosses() {
    // NegativeScaleTest shows a green check mark where mirrored geometry keeps its winding and
    // normals, and a red cross where it does not: six boxes (front, back, sample × scale ±1).
    let path = sample!("NegativeScaleTest/glTF/NegativeScaleTest.gltf");
    let mut scene = load(&path);
    let camera = halfway::defaults::framing_camera(&scene, 1.0);
    scene.lights.push(halfway::defaults::headlight(&camera));
    for (backend, frame) in render(&scene, &View::new(camera, 256, 256)).each() {
        // The six boxes (front, back, sample × scale 1, −1), centerd as measured on the picture.
        for (x, y) in [(128, 82), (161, 82), (194, 82), (128, 102), (161, 102), (194, 102)] {
            let (green, red) = green_and_red(frame, x - 7, y - 7, x + 7, y + 7);
            assert!(green > 20 && red == 0, "{backend}: box at ({x}, {y}): {green} green, {red} red pixels");
        }
    }
}

#[test]
fn alpha_blend_mode_test_shows_its_check_marks() {
    // AlphaBlendModeTest hides a red cross behind a green check for each mode: the cross shows
    // where OPAQUE used alpha or BLEND did not blend. Its labels row must show green, no red.
    let path = sample!("AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf");
    let mut scene = load(&path);
    let camera = halfway::defaults::framing_camera(&scene, 1.0);
    scene.lights.push(halfway::defaults::headlight(&camera));
    let labels = |scene: &Scene| -> Vec<(&'static str, usize, usize)> {
        let frames = render(scene, &View::new(camera.clone(), 512, 512));
        frames
            .each()
            .into_iter()
            .map(|(backend, f)| {
                // The label strip along the front of the stand.
                let (green, red) = green_and_red(f, 20, 300, 500, 340);
                (backend, green, red)
            })
            .collect()
    };
    for (backend, green, red) in labels(&scene) {
        assert!(green >= 8 && red == 0, "{backend}: {green} green, {red} red pixels in the labels");
    }
    // With BLEND drawn opaque, the cross that blending should hide appears.
    let mut opaque = scene.clone();
    opaque.materials.iter_mut().for_each(|m| m.alpha_mode = halfway::AlphaMode::Opaque);
    for (backend, _, red) in labels(&opaque) {
        assert!(red > 0, "{backend}: ignoring alpha should show a red cross");
    }
}
