//! The distance AOV from the depth AOV: each pixel's planar depth z turned into the distance
//! from the camera's center to the point at that depth on the pixel center's ray.
//!
//! For a pinhole camera of intrinsics (fx, fy, cx, cy) this is z · √(1 + ((u − cx) / fx)² +
//! ((v − cy) / fy)²) at the pixel center (u, v); it is computed from the view's own projection
//! (any camera, intrinsics scaled to the view's size) by unprojecting the center at two depths
//! and taking the point of that line at view-space z = −depth, in f64.

use glam::{DMat4, DVec3, DVec4};

use super::{Aov, AovData, AovFrame};
use crate::scene::Camera;

/// The [`Aov::Distance`] frame of `depth` (an [`Aov::Depth`] frame drawn by `camera` at the
/// frame's size). `+inf` stays `+inf` (nothing drawn).
pub fn distance_from_depth(depth: &AovFrame, camera: &Camera) -> AovFrame {
    let AovData::Float(z) = &depth.data else {
        unreachable!("a depth frame holds floats");
    };
    let aspect = depth.width as f32 / depth.height as f32;
    let view_from_clip = camera.clip_from_view(aspect).as_dmat4().inverse();
    let (w, h) = (f64::from(depth.width), f64::from(depth.height));
    let data = z
        .iter()
        .enumerate()
        .map(|(i, &z)| {
            if !z.is_finite() {
                return z;
            }
            let (x, y) = ((i as u32 % depth.width) as f64 + 0.5, (i as u32 / depth.width) as f64 + 0.5);
            let ndc = (2.0 * x / w - 1.0, 1.0 - 2.0 * y / h);
            point_at_depth(&view_from_clip, ndc, f64::from(z)).length() as f32
        })
        .collect();
    AovFrame { aov: Aov::Distance, width: depth.width, height: depth.height, data: AovData::Float(data) }
}

/// The view-space point at planar depth `z` on the ray through `ndc`: the clip-space line
/// through it (at NDC depths 1 and 0.5, both finite whatever the far plane) taken at view z = −z.
fn point_at_depth(view_from_clip: &DMat4, (x, y): (f64, f64), z: f64) -> DVec3 {
    let at = |d: f64| {
        let p = *view_from_clip * DVec4::new(x, y, d, 1.0);
        p.truncate() / p.w
    };
    let (a, b) = (at(1.0), at(0.5));
    let t = (-z - a.z) / (b.z - a.z);
    a + (b - a) * t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Projection;
    use glam::Mat4;

    #[test]
    fn a_pinhole_pixel_gets_the_hand_worked_distance() {
        // fx = 100, fy = 50, principal point (2, 1), a 4 x 2 image: pixel (3, 0) has its center
        // at (3.5, 0.5), 1.5 / 100 and -0.5 / 50 off the axis per unit of depth.
        let projection = Projection::Intrinsics {
            fx: 100.0,
            fy: 50.0,
            cx: 2.0,
            cy: 1.0,
            width: 4,
            height: 2,
            znear: 0.1,
            zfar: None,
            distortion: None,
        };
        let camera = Camera { name: None, projection, world_from_view: Mat4::IDENTITY };
        let z = 3.0_f32;
        let depth = AovFrame {
            aov: Aov::Depth,
            width: 4,
            height: 2,
            data: AovData::Float(vec![f32::INFINITY, 1.0, 1.0, z, 1.0, 1.0, 1.0, 1.0]),
        };
        let d = distance_from_depth(&depth, &camera);
        let AovData::Float(d) = d.data else { panic!() };
        let expected = f64::from(z) * (1.0 + 0.015f64.powi(2) + 0.01f64.powi(2)).sqrt();
        assert!((f64::from(d[3]) - expected).abs() < 1e-6, "{} {expected}", d[3]);
        assert_eq!(d[0], f32::INFINITY);
    }

    #[test]
    fn an_orthographic_pixel_is_measured_from_the_camera_position() {
        // xmag = ymag = 1 over a 2 x 2 image: pixel (1, 0)'s center is at view (0.5, 0.5).
        let projection = Projection::Orthographic { xmag: 1.0, ymag: 1.0, znear: 0.1, zfar: 10.0 };
        let camera = Camera { name: None, projection, world_from_view: Mat4::IDENTITY };
        let depth = AovFrame { aov: Aov::Depth, width: 2, height: 2, data: AovData::Float(vec![2.0; 4]) };
        let AovData::Float(d) = distance_from_depth(&depth, &camera).data else { panic!() };
        assert!((d[1] - (0.25f32 + 0.25 + 4.0).sqrt()).abs() < 1e-5, "{}", d[1]);
    }
}
