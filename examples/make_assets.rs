//! Writes the scenes in `assets/`: `cargo run --example make_assets`.
//!
//! Each scene is built here in code and written with `halfway::write_gltf`, so the files can be
//! regenerated at any time; `tests/assets.rs` checks that the committed files are exactly what this
//! program writes.

use std::f32::consts::FRAC_PI_2;
use std::path::Path;

use glam::{Mat4, Vec3};
use halfway::{Attenuation, Camera, Light, Material, Projection, Scene, SpecularModel, SpotCone, shapes};

/// Every asset: file name and scene.
pub fn scenes() -> Vec<(&'static str, Scene)> {
    vec![("spheres.gltf", spheres()), ("spots.gltf", spots()), ("highlights.gltf", highlights())]
}

fn floor(scene: &mut Scene, half: f32, y: f32, material: usize) {
    let quad = scene.add_mesh(shapes::quad(half, 0.0, material));
    // The quad faces +Z; turn it to face +Y.
    scene.add_instance(quad, Mat4::from_translation(Vec3::new(0.0, y, 0.0)) * Mat4::from_rotation_x(-FRAC_PI_2));
}

fn camera(name: &str, eye: Vec3, target: Vec3, yfov: f32, aspect: f32) -> Camera {
    let projection = Projection::Perspective { yfov, aspect_ratio: Some(aspect), znear: 0.1, zfar: Some(100.0) };
    let mut c = Camera::look_at(eye, target, Vec3::Y, projection);
    c.name = Some(name.into());
    c
}

/// The lecture's three materials — metal, plastic, planet — under a directional, a point and a
/// spot light.
fn spheres() -> Scene {
    let mut scene = Scene::new();
    scene.ambient = Vec3::splat(0.05);
    let metal = scene.add_material(Material::metal(Vec3::new(1.0, 0.78, 0.34)).named("gold metal"));
    let plastic = scene.add_material(Material::plastic(Vec3::new(0.1, 0.35, 0.9)).named("blue plastic"));
    let planet = scene.add_material(Material::planet(Vec3::new(0.35, 0.6, 0.3)).named("green planet"));
    let ground = scene.add_material(Material::new(Vec3::splat(0.6), Vec3::splat(0.1), 8.0).named("ground"));
    let sphere = shapes::uv_sphere(1.0, 48, 24, 0);
    for (x, material) in [(-2.4, metal), (0.0, plastic), (2.4, planet)] {
        let mesh = scene.add_mesh(halfway::Mesh { material, name: Some(format!("sphere {x}")), ..sphere.clone() });
        scene.add_instance(mesh, Mat4::from_translation(Vec3::new(x, 0.0, 0.0)));
    }
    floor(&mut scene, 6.0, -1.0, ground);
    scene.lights.push(Light::directional(Vec3::new(0.6, -1.0, -0.8), Vec3::splat(0.55)).named("sun"));
    scene.lights.push(
        Light::point(Vec3::new(-3.0, 2.5, 3.0), Vec3::new(1.0, 0.85, 0.7) * 3.0, Attenuation::new(1.0, 0.2, 0.05))
            .named("warm point"),
    );
    scene.lights.push(
        Light::spot(
            Vec3::new(2.4, 4.5, 0.5),
            Vec3::new(0.0, -1.0, -0.1),
            Vec3::splat(2.5),
            Attenuation::new(0.5, 0.1, 0.05),
            SpotCone::Lecture { cutoff: 12f32.to_radians(), exponent: 2.0 },
        )
        .named("spot"),
    );
    scene.cameras.push(camera("front", Vec3::new(0.0, 2.0, 8.0), Vec3::new(0.0, -0.2, 0.0), 0.65, 16.0 / 9.0));
    scene
}

/// The two spot models side by side on a floor: the lecture's (cutoff 25°, exponent 4, hard
/// edge) on the left, glTF's smooth cone (inner 15°, outer 25°) on the right.
fn spots() -> Scene {
    let mut scene = Scene::new();
    let ground = scene.add_material(Material::new(Vec3::splat(0.8), Vec3::ZERO, 1.0).named("floor").double_sided());
    floor(&mut scene, 5.0, 0.0, ground);
    let down = Vec3::NEG_Y;
    scene.lights.push(
        Light::spot(
            Vec3::new(-2.0, 4.0, 0.0),
            down,
            Vec3::splat(16.0),
            Attenuation::INVERSE_SQUARE,
            SpotCone::Lecture { cutoff: 25f32.to_radians(), exponent: 4.0 },
        )
        .named("lecture spot"),
    );
    scene.lights.push(
        Light::spot(
            Vec3::new(2.0, 4.0, 0.0),
            down,
            Vec3::splat(16.0),
            Attenuation::INVERSE_SQUARE,
            SpotCone::Smooth { inner: 15f32.to_radians(), outer: 25f32.to_radians() },
        )
        .named("glTF spot"),
    );
    scene.cameras.push(camera("above", Vec3::new(0.0, 7.0, 5.0), Vec3::ZERO, 0.8, 4.0 / 3.0));
    scene
}

/// The same plastic with Blinn-Phong (left) and Phong (right) highlights under one light.
fn highlights() -> Scene {
    let mut scene = Scene::new();
    scene.ambient = Vec3::splat(0.1);
    let blinn = scene.add_material(Material::plastic(Vec3::new(0.8, 0.15, 0.1)).named("blinn-phong"));
    let mut phong = Material::plastic(Vec3::new(0.8, 0.15, 0.1)).named("phong");
    phong.model = SpecularModel::Phong;
    let phong = scene.add_material(phong);
    let sphere = shapes::uv_sphere(1.0, 48, 24, 0);
    for (x, material) in [(-1.25, blinn), (1.25, phong)] {
        let mesh = scene.add_mesh(halfway::Mesh { material, ..sphere.clone() });
        scene.add_instance(mesh, Mat4::from_translation(Vec3::new(x, 0.0, 0.0)));
    }
    scene.lights.push(Light::directional(Vec3::new(-1.0, -1.0, -1.0), Vec3::ONE).named("key"));
    scene.cameras.push(camera("front", Vec3::new(0.0, 0.0, 6.0), Vec3::ZERO, 0.6, 2.0));
    scene
}

#[allow(dead_code)] // `tests/assets.rs` includes this file for `scenes()` only.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    std::fs::create_dir_all(&folder)?;
    for (name, scene) in scenes() {
        let path = folder.join(name);
        halfway::write_gltf(&scene, &path)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
