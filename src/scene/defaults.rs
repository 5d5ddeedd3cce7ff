//! What a scene gets when its file does not say: a camera that frames it, a light that makes it
//! readable, and some ambient light.
//!
//! - Camera ([`framing_camera`]): glTF's default view direction (looking down −Z, +Y up), aimed at
//!   the center of the scene's bounds, far enough back that the bounding sphere fits the field of
//!   view in both directions; 45° vertical field of view; infinite far plane.
//! - Light ([`headlight`]): one white directional light of intensity 1 that comes from over the
//!   viewer's left shoulder: towards the light is (−0.5, 0.5, 1), normalized, in the camera's
//!   frame (about 35° off the view axis), so faces turned to the viewer are lit and their shapes
//!   read.
//! - Ambient ([`AMBIENT`]): I_La = 0.1 gray for imported files that state none, so unlit sides are
//!   not pure black. Scenes built in code start with no ambient light.

use glam::{Mat3, Vec3};

use super::{Camera, Light, Scene};

/// The default vertical field of view of [`framing_camera`]: 45°.
pub const YFOV: f32 = std::f32::consts::FRAC_PI_4;

/// I_La for imported scenes that state none.
pub const AMBIENT: Vec3 = Vec3::splat(0.1);

/// Towards the headlight, in the camera's frame (x right, y up, z back towards the viewer).
pub const HEADLIGHT_FROM_VIEW: Vec3 = Vec3::new(-0.5, 0.5, 1.0);

/// A camera that frames the whole scene for an image of the given aspect (width / height).
pub fn framing_camera(scene: &Scene, aspect: f32) -> Camera {
    let (center, radius) = match scene.bounds() {
        Some(b) if b.radius() > 0.0 && b.radius().is_finite() => (b.center(), b.radius()),
        Some(b) => (b.center(), 1.0),
        None => (Vec3::ZERO, 1.0),
    };
    let tan_y = (0.5 * YFOV).tan();
    let tan_x = tan_y * aspect;
    // The sphere fits when its tangent cone fits: distance = r / sin(half angle) of the narrower.
    let half = tan_y.min(tan_x).atan();
    let distance = radius / half.sin();
    let eye = center + Vec3::new(0.0, 0.0, distance);
    let znear = ((distance - radius) * 0.5).max(radius * 1e-3);
    let mut camera = Camera::look_at(eye, center, Vec3::Y, Camera::perspective(YFOV, znear));
    camera.name = Some("framing".into());
    camera
}

/// Adds the [`headlight`] for `camera` when `scene` has no light at all; returns whether it did.
pub fn light_if_unlit(scene: &mut Scene, camera: &Camera) -> bool {
    let unlit = scene.lights.is_empty();
    if unlit {
        scene.lights.push(headlight(camera));
    }
    unlit
}

/// The default light for a view from `camera`: see the module docs.
pub fn headlight(camera: &Camera) -> Light {
    let world_from_view = Mat3::from_mat4(camera.world_from_view);
    let towards_light = (world_from_view * HEADLIGHT_FROM_VIEW).normalize();
    Light::directional(-towards_light, Vec3::ONE).named("headlight")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes;

    #[test]
    fn framing_camera_sees_the_whole_sphere() {
        let mut scene = Scene::new();
        let m = scene.add_material(Default::default());
        let mesh = scene.add_mesh(shapes::uv_sphere(3.0, 16, 8, m));
        scene.add_instance(mesh, glam::Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0)));
        for aspect in [0.5, 1.0, 2.0] {
            let cam = framing_camera(&scene, aspect);
            let m = cam.clip_from_world(aspect);
            let b = scene.bounds().unwrap();
            for p in &scene.meshes[0].positions {
                let c = m * (*p + Vec3::new(10.0, 0.0, 0.0)).extend(1.0);
                let ndc = c.truncate() / c.w;
                assert!(ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0 && ndc.z > 0.0 && ndc.z <= 1.0, "{ndc}");
            }
            assert!((cam.forward() - Vec3::NEG_Z).length() < 1e-6);
            assert!(cam.eye().x == b.center().x);
        }
        assert!(matches!(framing_camera(&scene, 1.0).projection, crate::Projection::Perspective { zfar: None, .. }));
    }

    #[test]
    fn headlight_comes_from_the_viewer_side() {
        let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, Camera::perspective(YFOV, 0.1));
        let crate::LightKind::Directional { direction } = headlight(&cam).kind else { panic!() };
        let l = -direction;
        assert!(l.z > 0.8 && l.x < 0.0 && l.y > 0.0);
    }
}
