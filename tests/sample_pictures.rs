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

/// A camera on +Z looking down −Z at the scene's bounds, far enough back for all of it: the
/// view these samples' READMEs show (they have no camera of their own). Stated here rather than
/// taken from halfway's default view, which may change.
fn front_camera(scene: &Scene) -> Camera {
    let b = scene.bounds().unwrap();
    let eye = b.center() + Vec3::new(0.0, 0.0, 3.0 * b.radius());
    Camera::look_at(eye, b.center(), Vec3::Y, Camera::perspective(0.8, 0.1 * b.radius()))
}

/// The pixel box (x0, y0, x1, y1) that the world bounds of the instances of meshes named `name`
/// cover in `view`, from the projection of their corners.
fn screen_box(scene: &Scene, view: &View, name: &str) -> (u32, u32, u32, u32) {
    let clip_from_world = view.camera.clip_from_world(view.aspect());
    let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for inst in scene.instances.iter().filter(|i| scene.meshes[i.mesh].name.as_deref() == Some(name)) {
        let b = scene.meshes[inst.mesh].bounds().unwrap().transformed(inst.world_from_model);
        for k in 0..8 {
            let pick = |bit: u32, l: f32, h: f32| if k & bit == 0 { l } else { h };
            let p = Vec3::new(pick(1, b.min.x, b.max.x), pick(2, b.min.y, b.max.y), pick(4, b.min.z, b.max.z));
            let c = clip_from_world * p.extend(1.0);
            let ndc = Vec2::new(c.x / c.w, c.y / c.w);
            // Pixel coordinates, rows top down (the crate's conventions).
            let px = Vec2::new((ndc.x + 1.0) * 0.5 * view.width as f32, (1.0 - ndc.y) * 0.5 * view.height as f32);
            (lo, hi) = (lo.min(px), hi.max(px));
        }
    }
    assert!(lo.x.is_finite(), "no mesh named {name}");
    let clamp = |v: f32, max: u32| v.clamp(0.0, max as f32) as u32;
    (clamp(lo.x, view.width), clamp(lo.y, view.height), clamp(hi.x, view.width), clamp(hi.y, view.height))
}

#[test]
fn texture_coordinate_test_puts_each_label_in_its_corner() {
    // Four squares, each textured with its own corner's label color: yellow top left, red
    // (orange) top right, blue bottom left, green bottom right — glTF's UV origin is the top left.
    // Each square is sampled at the center of the box its own geometry projects to.
    let path = sample!("TextureCoordinateTest/glTF/TextureCoordinateTest.gltf");
    let mut scene = load(&path);
    let view = View::new(front_camera(&scene), 96, 96);
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let center = |name: &str| {
        let (x0, y0, x1, y1) = screen_box(&scene, &view, name);
        ((x0 + x1) / 2, (y0 + y1) / 2)
    };
    let squares = ["TopLeftMesh", "TopRightMesh", "BottomLeftMesh", "BottomRightMesh"].map(center);
    // The squares are where their names say, on the picture.
    assert!(squares[0].0 < squares[1].0 && squares[0].1 < squares[2].1, "{squares:?}");
    for (backend, frame) in render(&scene, &view).each() {
        let [tl, tr, bl, br] = squares.map(|(x, y)| frame.rgba8(x, y).unwrap());
        assert!(tl[0] > 150 && tl[1] > 150 && tl[2] < 100, "{backend}: top left is yellow: {tl:?}");
        assert!(tr[0] > 150 && tr[1] < 140 && tr[2] < 100, "{backend}: top right is orange-red: {tr:?}");
        assert!(bl[2] > 150 && bl[0] < 100, "{backend}: bottom left is blue: {bl:?}");
        assert!(br[1] > 150 && br[0] < 100 && br[2] < 100, "{backend}: bottom right is green: {br:?}");
    }
}

/// How many of `frame`'s pixels in the box (x0, y0)–(x1, y1) are check-mark green, and how
/// many cross red.
fn green_and_red(frame: &Frame, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> (usize, usize) {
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

/// The scene with the winding of every mesh a mirroring instance uses reversed: what a renderer
/// that forgot to flip the front face for a negative determinant would draw.
fn with_mirroring_ignored(scene: &Scene) -> Scene {
    let mut wrong = scene.clone();
    for inst in scene.instances.iter().filter(|i| i.is_mirrored()) {
        for tri in wrong.meshes[inst.mesh].indices.chunks_exact_mut(3) {
            tri.swap(1, 2);
        }
    }
    wrong
}

#[test]
fn negative_scale_test_shows_check_marks_not_crosses() {
    // NegativeScaleTest shows a green check mark on each test mesh where mirrored geometry keeps
    // its winding and normals, and a red cross where it does not (its README). In the box each
    // test mesh projects to: some green, no red.
    let path = sample!("NegativeScaleTest/glTF/NegativeScaleTest.gltf");
    let mut scene = load(&path);
    let view = View::new(front_camera(&scene), 256, 256);
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let tests = ["NegativeScaleBackMesh", "PositiveScaleTestMesh", "NegativeScaleFrontMesh"];
    for (backend, frame) in render(&scene, &view).each() {
        for name in tests {
            let (green, red) = green_and_red(frame, screen_box(&scene, &view, name));
            assert!(green > 0 && red == 0, "{backend}: {name}: {green} green, {red} red pixels");
        }
    }
    // It has teeth: a renderer that ignored mirroring shows red crosses.
    let wrong = with_mirroring_ignored(&scene);
    for (backend, frame) in render(&wrong, &view).each() {
        let red: usize = tests.iter().map(|name| green_and_red(frame, screen_box(&scene, &view, name)).1).sum();
        assert!(red > 0, "{backend}: ignoring mirroring went unnoticed");
    }
}

#[test]
fn alpha_blend_mode_test_shows_its_check_marks() {
    // AlphaBlendModeTest hides a red cross behind a green check for each mode: the cross shows
    // where OPAQUE used alpha or BLEND did not blend (its README). In the boxes the two decals
    // project to: some green, no red.
    let path = sample!("AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf");
    let mut scene = load(&path);
    let view = View::new(front_camera(&scene), 512, 512);
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let decals = ["DecalOpaqueMesh", "DecalBlendMesh"].map(|name| (name, screen_box(&scene, &view, name)));
    let counts = |scene: &Scene| -> Vec<(&'static str, &'static str, usize, usize)> {
        let frames = render(scene, &view);
        let mut out = Vec::new();
        for (backend, f) in frames.each() {
            for (name, rect) in decals {
                let (green, red) = green_and_red(f, rect);
                out.push((backend, name, green, red));
            }
        }
        out
    };
    for (backend, name, green, red) in counts(&scene) {
        assert!(green > 0 && red == 0, "{backend}: {name}: {green} green, {red} red pixels");
    }
    // With BLEND drawn opaque, the cross that blending should hide appears.
    let mut opaque = scene.clone();
    opaque.materials.iter_mut().for_each(|m| m.alpha_mode = halfway::AlphaMode::Opaque);
    for (backend, name, _, red) in counts(&opaque) {
        if name == "DecalBlendMesh" {
            assert!(red > 0, "{backend}: ignoring alpha should show a red cross");
        }
    }
}

/// The mean linear RGB of each cell of a 6×6 grid over the middle 80% of the box `b`: coarse
/// enough that tiles whose boxes round to pixels a little differently still line up.
fn tile_samples(frame: &Frame, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> Vec<[f32; 3]> {
    let (w, h) = ((x1 - x0) as f32, (y1 - y0) as f32);
    let mut out = Vec::new();
    for gy in 0..6 {
        for gx in 0..6 {
            let cell = |g: u32, len: f32, origin: u32, k: f32| origin as f32 + (0.1 + 0.8 * (g as f32 + k) / 6.0) * len;
            let (cx0, cx1) = (cell(gx, w, x0, 0.0) as u32, cell(gx, w, x0, 1.0) as u32);
            let (cy0, cy1) = (cell(gy, h, y0, 0.0) as u32, cell(gy, h, y0, 1.0) as u32);
            let mut sum = [0.0f32; 3];
            let mut n = 0.0;
            for y in cy0..cy1.max(cy0 + 1) {
                for x in cx0..cx1.max(cx0 + 1) {
                    let p = frame.linear(x, y);
                    (0..3).for_each(|c| sum[c] += p[c]);
                    n += 1.0;
                }
            }
            out.push(sum.map(|v| v / n));
        }
    }
    out
}

fn mean_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f32 {
    let sum: f32 = a.iter().zip(b).map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).sum::<f32>()).sum();
    sum / (3 * a.len()) as f32
}

/// The scene with every texture transform's rotation reversed (the README's "wrong math"):
/// T · R(r) · S becomes T · R(−r) · S.
fn with_rotation_reversed(scene: &Scene) -> Scene {
    let mut wrong = scene.clone();
    for m in &mut wrong.materials {
        let t = &mut m.textures;
        for r in [&mut t.base_color, &mut t.metallic_roughness, &mut t.emissive, &mut t.normal, &mut t.occlusion]
            .into_iter()
            .flatten()
        {
            let (c0, c1, c2) = (r.transform.x_axis, r.transform.y_axis, r.transform.z_axis);
            let (sx, sy) = (c0.truncate().length(), c1.truncate().length());
            let rotation = (-c0.y).atan2(c0.x);
            *r = r.with_transform(Vec2::new(c2.x, c2.y), -rotation, Vec2::new(sx, sy));
        }
    }
    wrong
}

#[test]
fn texture_transform_multi_test_tiles_match_their_sample() {
    // TextureTransformMultiTest: in each row, the tiles that read TEXCOORD_0 and TEXCOORD_1
    // through KHR_texture_transform must look like the "Sample" tile, which needs no transform
    // (its README: "each of the three tiles in a row look virtually identical").
    let path = sample!("TextureTransformMultiTest/glTF/TextureTransformMultiTest.gltf");
    let mut scene = load(&path);
    let view = View::new(front_camera(&scene), 768, 768);
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let rows = ["BaseColor", "Emission", "Unlit", "Normal", "Occlusion", "MetalRough"];
    let differences = |scene: &Scene| {
        let frames = render(scene, &view);
        let mut out = Vec::new();
        for (backend, frame) in frames.each() {
            for row in rows {
                let tile = |column: &str| tile_samples(frame, screen_box(scene, &view, &format!("{row}{column}")));
                let sample = tile("Sample");
                out.push((
                    backend,
                    row,
                    mean_difference(&tile("UV0"), &sample),
                    mean_difference(&tile("UV1"), &sample),
                ));
            }
        }
        out
    };
    let right = differences(&scene);
    let wrong = differences(&with_rotation_reversed(&scene));
    for ((backend, row, uv0, uv1), (_, _, wrong0, wrong1)) in right.iter().zip(&wrong) {
        eprintln!("{backend} {row}: UV0 {uv0:.4}, UV1 {uv1:.4}; rotation reversed: {wrong0:.4}, {wrong1:.4}");
    }
    // The tiles are ~40 pixels wide and their boxes round to pixels differently, so even right
    // tiles differ where a stroke of the check mark crosses a cell edge; what the test holds is
    // relative: each transformed tile is at least 2.5 times closer to its sample than the
    // README's "wrong math" (the rotation reversed) makes it, on every row, on both renderers.
    for ((backend, row, uv0, uv1), (_, _, wrong0, wrong1)) in right.iter().zip(&wrong) {
        assert!(
            *uv0 < 0.4 * wrong0 && *uv1 < 0.4 * wrong1,
            "{backend}: {row}: the transformed tiles are not nearer their sample ({uv0}, {uv1}) than a reversed rotation makes them ({wrong0}, {wrong1})"
        );
    }
}
