//! Optical flow: where the surface point seen at each pixel center is in the image at another
//! moment.
//!
//! Both renderers draw a flow as they draw [`Aov::Position`], from one sample at the pixel
//! centers, with one change: each vertex carries its world position at the other moment
//! ([`moved_positions`]) instead of its position now. The triangles are rasterized where they
//! are now, and the attribute is interpolated with the perspective-correct weights λ of the
//! pixel center, so the pass writes P' = Σ λ_i P'_i: the same point of the same triangle, where
//! the motion (node animation, skin, morph targets: whatever moved the vertices) has taken it.
//! [`flow_from_moved`] then projects P' with the other moment's camera:
//!
//! ```text
//! (x', y', z', w') = clip_from_world' · P'
//! u' = (x'/w' · 0.5 + 0.5) · W,   v' = (0.5 − y'/w' · 0.5) · H      (pixels, y down)
//! flow(x, y) = (u' − (x + 0.5), v' − (y + 0.5))
//! ```
//!
//! (0, 0) where nothing was drawn; NaN where w' ≤ 0 (the point is at or behind the other
//! camera's plane, and has no image position there).

use glam::{DVec4, Mat4, Vec3};

use super::{Aov, AovData, AovFrame};
use crate::frame::{Color, Frame};
use crate::scene::{Camera, Scene};

/// The other moment of a flow ([`crate::Renderer::render_flow`]): the scene as posed then and
/// the camera then.
///
/// The scene is the prepared one's in another pose (the same meshes, with as many vertices,
/// and the same instances: [`crate::Motion::pose`] of a copy makes one); only its vertex
/// positions and instance transforms are read. For [`Aov::Flow`] it is the next moment (the
/// next frame's time, the next view's camera), for [`Aov::BackwardFlow`] the previous one.
#[derive(Clone, Copy, Debug)]
pub struct Moment<'a> {
    /// The scene then.
    pub scene: &'a Scene,
    /// The camera then.
    pub camera: &'a Camera,
}

/// Each instance's vertices in world space at the moment of `scene`, in the order of its
/// mesh's positions: world_from_model · P (a skinned mesh's vertices are in world space
/// already, under an identity transform). Hidden instances too, so the indices are the
/// instances'.
pub(crate) fn moved_positions(scene: &Scene) -> Vec<Vec<Vec3>> {
    scene
        .instances
        .iter()
        .map(|instance| {
            let world = instance.world_from_model;
            scene.meshes[instance.mesh].positions.iter().map(|&p| world.transform_point3(p)).collect()
        })
        .collect()
}

/// The flow `aov` from the float frame of moved positions a renderer drew (P' in RGB, the
/// coverage in A), with the other moment's `clip_from_world` for an image of the frame's size.
pub(crate) fn flow_from_moved(aov: Aov, frame: &Frame, clip_from_world: Mat4) -> AovFrame {
    let Color::LinearF32(rgba) = &frame.color else { unreachable!("a flow's view is float") };
    let (width, height) = (frame.width, frame.height);
    let (w, h) = (f64::from(width), f64::from(height));
    let m = clip_from_world.as_dmat4();
    let mut data = Vec::with_capacity(rgba.len() / 2);
    for (i, p) in rgba.chunks_exact(4).enumerate() {
        if p[3] <= 0.0 {
            data.extend([0.0, 0.0]);
            continue;
        }
        let clip = m * DVec4::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]), 1.0);
        if clip.w <= 0.0 {
            data.extend([f32::NAN, f32::NAN]);
            continue;
        }
        let (x, y) = ((i % width as usize) as f64 + 0.5, (i / width as usize) as f64 + 0.5);
        let u = (clip.x / clip.w * 0.5 + 0.5) * w;
        let v = (0.5 - clip.y / clip.w * 0.5) * h;
        data.extend([(u - x) as f32, (v - y) as f32]);
    }
    AovFrame { aov, width, height, data: AovData::Float(data) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4×2 frame of moved positions; pixel (1, 0) covered with P' = (0, 0, −2), (3, 1) with
    /// a point behind the camera, the rest empty.
    #[test]
    fn flows_are_the_projection_of_the_moved_point_minus_the_pixel_center() {
        let mut rgba = vec![0.0f32; 4 * 2 * 4];
        rgba[4..8].copy_from_slice(&[0.0, 0.0, -2.0, 1.0]);
        rgba[7 * 4..8 * 4].copy_from_slice(&[0.0, 0.0, 3.0, 1.0]);
        let frame = Frame { width: 4, height: 2, color: Color::LinearF32(rgba), depth: None };
        // An orthographic-like map: x_ndc = x / 2, y_ndc = y, w = −z / 2 (so w = 1 at z = −2).
        let m =
            Mat4::from_cols_array(&[0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0]);
        let flow = flow_from_moved(Aov::Flow, &frame, m);
        // P' projects to the image center (2, 1); the pixel center is (1.5, 0.5).
        assert_eq!(flow.value(1, 0), Some(&[0.5, 0.5][..]));
        assert_eq!(flow.value(0, 0), Some(&[0.0, 0.0][..]));
        assert!(flow.value(3, 1).unwrap().iter().all(|v| v.is_nan()));
    }
}
