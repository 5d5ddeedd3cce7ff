//! Cluster back-face culling leaves out only what the pipeline would cull: every frame is the
//! same, bit for bit, with it and without it (color and depth), through mirroring and
//! non-uniform transforms, perspective and orthographic cameras, an eye inside a mesh, several
//! samples, and blended and double-sided draws among the culled ones.

mod common;

use glam::{Mat4, Quat, Vec3};
use halfway::{
    AlphaMode, Attenuation, Camera, ColorFormat, GpuOptions, GpuRenderer, Light, Material, Projection, Scene, View,
    shapes,
};

/// Fine spheres (12,000 triangles each, so each has clusters) drawn five ways.
fn scene() -> Scene {
    let mut scene = Scene::new();
    let plastic = scene.add_material(Material::plastic(Vec3::new(0.8, 0.3, 0.2)));
    let mut two_sided = Material::plastic(Vec3::new(0.2, 0.6, 0.3));
    two_sided.double_sided = true;
    let two_sided = scene.add_material(two_sided);
    let mut glass = Material::plastic(Vec3::new(0.3, 0.4, 0.9));
    glass.alpha_mode = AlphaMode::Blend;
    glass.alpha = 0.5;
    let glass = scene.add_material(glass);
    let sphere = scene.add_mesh(shapes::uv_sphere(1.0, 100, 61, plastic));
    let open = scene.add_mesh(shapes::uv_sphere(1.0, 100, 61, two_sided));
    let blended = scene.add_mesh(shapes::uv_sphere(1.0, 100, 61, glass));
    scene.add_instance(sphere, Mat4::IDENTITY);
    // Mirrored: the pipeline swaps its front face.
    scene.add_instance(
        sphere,
        Mat4::from_translation(Vec3::new(2.5, 0.0, 0.0)) * Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)),
    );
    // Squashed and turned: normals do not transform as points do.
    scene.add_instance(
        sphere,
        Mat4::from_scale_rotation_translation(
            Vec3::new(0.4, 1.3, 0.8),
            Quat::from_rotation_z(0.7) * Quat::from_rotation_x(-0.4),
            Vec3::new(-2.4, 0.3, -0.5),
        ),
    );
    scene.add_instance(open, Mat4::from_translation(Vec3::new(0.0, 2.3, -1.0)));
    scene.add_instance(blended, Mat4::from_translation(Vec3::new(0.2, -2.2, 0.6)) * Mat4::from_scale(Vec3::splat(0.9)));
    scene.lights = vec![
        Light::directional(Vec3::new(-0.4, -0.6, -0.7).normalize(), Vec3::splat(1.2)),
        Light::point(Vec3::new(2.0, 3.0, 4.0), Vec3::splat(20.0), Attenuation::INVERSE_SQUARE),
    ];
    scene.ambient = Vec3::splat(0.05);
    scene
}

fn views() -> Vec<(String, View)> {
    let perspective = Camera::perspective(std::f32::consts::FRAC_PI_3, 0.05);
    let mut views = Vec::new();
    for i in 0..6 {
        let a = std::f32::consts::TAU * i as f32 / 6.0;
        let eye = Vec3::new(7.0 * a.sin(), 1.5 * (i as f32 - 2.5), 7.0 * a.cos());
        views.push((format!("orbit {i}"), View::new(Camera::look_at(eye, Vec3::ZERO, Vec3::Y, perspective), 160, 120)));
    }
    let ortho = Projection::Orthographic { xmag: 4.0, ymag: 4.0, znear: 0.1, zfar: 30.0 };
    views.push((
        "orthographic".into(),
        View::new(Camera::look_at(Vec3::new(5.0, 4.0, 9.0), Vec3::ZERO, Vec3::Y, ortho), 128, 128),
    ));
    // Inside the first sphere, and close to the squashed one's surface.
    views.push((
        "inside".into(),
        View::new(Camera::look_at(Vec3::new(0.2, 0.1, 0.3), Vec3::X, Vec3::Y, perspective), 96, 96),
    ));
    views.push((
        "grazing".into(),
        View::new(Camera::look_at(Vec3::new(-2.4, 0.3, 1.2), Vec3::new(-2.4, 0.3, -3.0), Vec3::Y, perspective), 96, 96),
    ));
    let mut samples = views[1].1.clone();
    samples.samples = 4;
    samples.read_depth = true;
    views.push(("4 samples, depth".into(), samples));
    let mut float = views[3].1.clone();
    float.format = ColorFormat::LinearF32;
    float.read_depth = true;
    views.push(("float, depth".into(), float));
    views
}

#[test]
fn culled_and_unculled_frames_are_the_same_bit_for_bit() {
    let scene = scene();
    let culling = common::renderer();
    let drawing_all = GpuRenderer::new(&GpuOptions::default()).expect("a wgpu adapter").with_cluster_culling(false);
    let (a, b) = (culling.prepare(&scene).unwrap(), drawing_all.prepare(&scene).unwrap());
    for (name, view) in views() {
        let culled = culling.render(&a, &view).unwrap();
        let whole = drawing_all.render(&b, &view).unwrap();
        assert!(culled.color == whole.color, "{name}: the colors differ");
        assert!(culled.depth == whole.depth, "{name}: the depths differ");
        // The picture is not empty: the test looks at something.
        let drawn = match &culled.color {
            halfway::Color::Srgb8(bytes) => bytes.chunks(4).filter(|p| p[3] > 0).count(),
            halfway::Color::LinearF32(values) => values.chunks(4).filter(|p| p[3] > 0.0).count(),
            _ => unreachable!("the views are sRGB or float"),
        };
        assert!(drawn > 100, "{name}: only {drawn} pixels drawn");
    }
}

#[test]
fn a_pose_that_moves_a_mesh_moves_its_clusters() {
    // The same shape, turned half way about Y in its own space: clusters kept from the upload
    // would leave out the half that now faces the eye.
    let mut scene = scene();
    let culling = common::renderer();
    let drawing_all = GpuRenderer::new(&GpuOptions::default()).expect("a wgpu adapter").with_cluster_culling(false);
    let (mut a, mut b) = (culling.prepare(&scene).unwrap(), drawing_all.prepare(&scene).unwrap());
    let turn = Quat::from_rotation_y(std::f32::consts::PI);
    for p in &mut scene.meshes[0].positions {
        *p = turn * *p + Vec3::new(0.0, 0.0, 0.3);
    }
    culling.update_pose(&mut a, &scene).unwrap();
    drawing_all.update_pose(&mut b, &scene).unwrap();
    for (name, view) in views().into_iter().take(3) {
        let culled = culling.render(&a, &view).unwrap();
        let whole = drawing_all.render(&b, &view).unwrap();
        assert!(culled.color == whole.color, "{name}: the colors differ after the pose");
    }
}
