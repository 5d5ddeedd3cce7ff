//! The renderer interface both back ends implement, and what a view of a scene is.

use crate::Error;
use crate::frame::{ColorFormat, Frame};
use crate::scene::{Camera, Scene};

/// A view that no renderer can take.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ViewError {
    /// A side of zero pixels.
    #[error("image size {width}x{height} is empty; both sides must be at least 1")]
    EmptySize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// A side beyond what the renderer can allocate.
    #[error("image size {width}x{height} exceeds the {renderer}'s limit of {limit} pixels per side")]
    SizeOverLimit {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The largest side.
        limit: u32,
        /// Whose limit: "adapter" or "CPU renderer".
        renderer: &'static str,
    },
}

/// One picture to take of a prepared scene: the camera, the image size and the output.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct View {
    /// The camera (from the scene, [`crate::scene::defaults::framing_camera`], or built in code).
    pub camera: Camera,
    /// Image width in pixels (`>= 1`).
    pub width: u32,
    /// Image height in pixels (`>= 1`).
    pub height: u32,
    /// The background, linear RGBA (stored through the same encoding as the surfaces).
    pub background: [f32; 4],
    /// How color is stored.
    pub format: ColorFormat,
    /// Read back the depth buffer too.
    pub depth: bool,
}

impl View {
    /// A view with a transparent black background, sRGB 8-bit color and no depth readback.
    pub fn new(camera: Camera, width: u32, height: u32) -> Self {
        View { camera, width, height, background: [0.0; 4], format: ColorFormat::Srgb8, depth: false }
    }

    /// Checks the size against a renderer's largest side.
    pub fn check_size(&self, limit: u32, renderer: &'static str) -> Result<(), ViewError> {
        let (width, height) = (self.width, self.height);
        if width == 0 || height == 0 {
            return Err(ViewError::EmptySize { width, height });
        }
        if width > limit || height > limit {
            return Err(ViewError::SizeOverLimit { width, height, limit, renderer });
        }
        Ok(())
    }

    /// The image's aspect, width / height.
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }
}

/// A renderer: takes a scene once ([`Renderer::prepare`]), then renders views of it.
///
/// The GPU renderer's prepared scene lives in GPU buffers; rendering many views of it re-creates
/// neither the device, nor the pipelines, nor the scene's buffers.
pub trait Renderer {
    /// The renderer's own form of a scene.
    type Prepared;

    /// Validates `scene` and converts it into the renderer's own form.
    fn prepare(&self, scene: &Scene) -> Result<Self::Prepared, Error>;

    /// Renders one view of a prepared scene.
    fn render(&self, prepared: &Self::Prepared, view: &View) -> Result<Frame, Error>;
}

/// The order in which BLEND instances are drawn, after everything opaque: back to front along
/// the camera's view direction, by the center of each instance's world bounds, ties in scene
/// order. Both renderers use it, so they blend in the same order.
pub fn back_to_front(centers: &[glam::Vec3], camera: &Camera) -> Vec<usize> {
    let (eye, forward) = (camera.eye(), camera.forward());
    let mut order: Vec<usize> = (0..centers.len()).collect();
    order.sort_by(|&a, &b| {
        let (da, db) = ((centers[a] - eye).dot(forward), (centers[b] - eye).dot(forward));
        db.total_cmp(&da)
    });
    order
}
