//! Cameras: a rigid placement in the world and a projection.
//!
//! The axes, clip space and reversed depth are the crate's [conventions](crate#conventions).
//! Reversed Z is chosen because it puts the float's precision where perspective divides it
//! away, and makes glTF's infinite far plane an ordinary case.
//!
//! Aspect rule: the image's aspect always shapes the projection, keeping `yfov` (perspective) or
//! `ymag` (orthographic), so nothing is ever stretched. The camera's own aspect (glTF's
//! `aspectRatio`, or `xmag / ymag`) only chooses the default image size
//! ([`Camera::default_size`]).
//!
//! Intrinsics ([`Projection::Intrinsics`]) are the exception that datasets need: fx, fy, cx, cy
//! are stated for one image size, and a view of another size scales them with it, per axis
//! (`fx · W / width`, `cx · W / width`, and so for y), so the picture is the same one at another
//! resolution. That is a stretch where the view's aspect differs from the intrinsics', so such
//! a view is refused ([`crate::ViewError::IntrinsicsAspect`]).
//!
//! The inputs that state cameras — the CLI's cameras file, the harness's manifest, Python —
//! share three things from here rather than each its own: [`IntrinsicsInput`] (what a dataset
//! states of its lens), [`ZNEAR`] (the near plane where an input states none) and
//! [`Convention`] (the camera axes a placement is stated in, and the flip to glTF's).

use super::distortion::{Distortion, DistortionError};
use glam::{Mat4, Vec3, Vec4};
use serde::Deserialize;

/// The near plane's distance, meters, of a pinhole camera whose input states none (a cameras
/// file, a manifest's intrinsics, Python): 1 cm, near enough for a hand-held object and, with
/// reversed depth into a 32-bit float, with no loss of depth precision behind it. glTF requires
/// `znear` of its own cameras; orthographic inputs default to 0 instead (no division by depth).
pub const ZNEAR: f32 = 0.01;

/// A camera: where it is and how it projects.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// A name for messages and `--camera NAME`.
    pub name: Option<String>,
    /// The projection.
    pub projection: Projection,
    /// The camera's rigid placement (rotation and translation only).
    pub world_from_view: Mat4,
}

/// A camera's projection. Distances are positive, along the view direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A pinhole camera.
    Perspective {
        /// The vertical field of view, radians.
        yfov: f32,
        /// glTF's `aspectRatio` (width / height), if the file states one.
        aspect_ratio: Option<f32>,
        /// Distance to the near plane (`> 0`).
        znear: f32,
        /// Distance to the far plane; `None` is infinite.
        zfar: Option<f32>,
    },
    /// A parallel projection.
    Orthographic {
        /// Half the width of the view volume (used only for the default image size).
        xmag: f32,
        /// Half the height of the view volume.
        ymag: f32,
        /// Distance to the near plane (`>= 0`).
        znear: f32,
        /// Distance to the far plane (`> znear`).
        zfar: f32,
    },
    /// A pinhole camera stated as datasets state it: focal lengths and principal point in
    /// pixels of a `width × height` image, pixels x right and y down from the image's top-left
    /// corner, pixel centers at half-integers. A camera-space point (x, y, z) (glTF's axes; in
    /// OpenCV's, X = x, Y = −y, Z = −z) lands at `u = fx · X / Z + cx`, `v = fy · Y / Z + cy`.
    Intrinsics {
        /// Focal length along x, pixels (`> 0`).
        fx: f32,
        /// Focal length along y, pixels (`> 0`).
        fy: f32,
        /// Principal point, x, pixels from the left edge.
        cx: f32,
        /// Principal point, y, pixels from the top edge.
        cy: f32,
        /// The image width the four numbers are stated for (`>= 1`).
        width: u32,
        /// The image height the four numbers are stated for (`>= 1`).
        height: u32,
        /// Distance to the near plane (`> 0`).
        znear: f32,
        /// Distance to the far plane; `None` is infinite.
        zfar: Option<f32>,
        /// The lens's distortion, on the normalized coordinates (X / Z, Y / Z) before fx, fy,
        /// cx, cy apply, as OpenCV's `projectPoints` applies it; `None` for a pinhole. The
        /// renderers draw such a view through it (docs/datasets.md, "Lens distortion").
        distortion: Option<Distortion>,
    },
}

/// The longer side of the default image, in pixels.
pub const DEFAULT_IMAGE_SIDE: u32 = 1024;

/// Intrinsics stated in a way no camera can take them ([`Projection::stated_intrinsics`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntrinsicsError {
    /// A K matrix with skew, or a last row other than (0, 0, 1).
    #[error("K {0:?} must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)")]
    NotPinhole([[f32; 3]; 3]),
    /// Some of fx, fy, cx, cy, not all four.
    #[error("intrinsics need all four of fx, fy, cx, cy")]
    Incomplete,
    /// Both K and some of the four numbers.
    #[error("give K or fx, fy, cx, cy, not both")]
    Both,
    /// Distortion coefficients no lens takes.
    #[error(transparent)]
    Distortion(#[from] DistortionError),
    /// Distortion coefficients without the intrinsics they go with.
    #[error("distortion coefficients (k1.., p1, p2, camera_model) go with intrinsics (K, or fx, fy, cx, cy)")]
    DistortionWithout,
    /// An image size, but no intrinsics for it.
    #[error("width and height go with intrinsics (K, or fx, fy, cx, cy)")]
    SizeWithout,
    /// Intrinsics without the image size they are stated for, where the reader has none to lend.
    #[error("intrinsics need width and height, the image size they are stated for")]
    NoSize,
}

/// A camera's intrinsics as datasets state them, the one input type of every reader that
/// parses them (with serde; the clip planes are the reader's, since they belong to every
/// projection): a pinhole's `K` or its four numbers, and the image size they are stated for.
/// Lens distortion is stated by nerfstudio's names: `camera_model` (`"OPENCV"`, the default, or
/// `"OPENCV_FISHEYE"`) and the coefficients `k1`..`k4`, `p1`, `p2` ([`Distortion`]).
///
/// Unknown keys are not refused here (so that a reader can flatten this into its own entry with
/// `#[serde(flatten)]`); the reader's entry refuses them, with `deny_unknown_fields`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct IntrinsicsInput {
    /// `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`, rows (the key is `K`).
    #[serde(rename = "K")]
    pub k: Option<[[f32; 3]; 3]>,
    /// Focal length along x, pixels.
    pub fx: Option<f32>,
    /// Focal length along y, pixels.
    pub fy: Option<f32>,
    /// Principal point, x, pixels from the left edge.
    pub cx: Option<f32>,
    /// Principal point, y, pixels from the top edge.
    pub cy: Option<f32>,
    /// The image width the numbers are stated for.
    pub width: Option<u32>,
    /// The image height the numbers are stated for.
    pub height: Option<u32>,
    /// The lens model: `"OPENCV"` (radial-tangential, the default) or `"OPENCV_FISHEYE"`.
    pub camera_model: Option<String>,
    /// Radial coefficient of r² (θ² for the fisheye).
    pub k1: Option<f64>,
    /// Radial coefficient of r⁴ (θ⁴).
    pub k2: Option<f64>,
    /// Radial coefficient of r⁶ (θ⁶).
    pub k3: Option<f64>,
    /// The fisheye's coefficient of θ⁸.
    pub k4: Option<f64>,
    /// Tangential coefficient (radial-tangential only).
    pub p1: Option<f64>,
    /// Tangential coefficient (radial-tangential only).
    pub p2: Option<f64>,
}

impl IntrinsicsInput {
    /// The [`Projection::Intrinsics`] it states, `None` where it states no intrinsics at all;
    /// the size is `size`'s where the input gives none (a manifest's case), and required where
    /// `size` is `None` (a cameras file). The numbers themselves (fx, fy > 0, the principal
    /// point near the image) are [`crate::validate_camera`]'s to check, with the rest of the
    /// camera.
    pub fn projection(
        &self,
        size: Option<(u32, u32)>,
        znear: f32,
        zfar: Option<f32>,
    ) -> Result<Option<Projection>, IntrinsicsError> {
        let coefficients = [self.k1, self.k2, self.k3, self.k4, self.p1, self.p2];
        let Some([fx, fy, cx, cy]) = Projection::stated_intrinsics(self.k, [self.fx, self.fy, self.cx, self.cy])?
        else {
            if self.width.is_some() || self.height.is_some() {
                return Err(IntrinsicsError::SizeWithout);
            }
            if self.camera_model.is_some() || coefficients.iter().any(Option::is_some) {
                return Err(IntrinsicsError::DistortionWithout);
            }
            return Ok(None);
        };
        let distortion = Distortion::from_coefficients(
            self.camera_model.as_deref(),
            [self.k1, self.k2, self.k3, self.k4],
            [self.p1, self.p2],
        )?;
        let (Some(width), Some(height)) = (self.width.or(size.map(|s| s.0)), self.height.or(size.map(|s| s.1))) else {
            return Err(IntrinsicsError::NoSize);
        };
        Ok(Some(Projection::Intrinsics { fx, fy, cx, cy, width, height, znear, zfar, distortion }))
    }
}

/// The camera axes a placement (`world_from_camera`) is stated in. The flip between the two is
/// written once, here ([`Convention::flip`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize)]
#[serde(try_from = "String")]
pub enum Convention {
    /// glTF's (and OpenGL's): the camera looks down its −Z, +Y up, +X right. Named `"opengl"`.
    #[default]
    OpenGl,
    /// OpenCV's (and most datasets'): the camera looks down its +Z, +Y down, +X right. Named
    /// `"opencv"`.
    OpenCv,
}

impl Convention {
    /// Its name in inputs and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Convention::OpenGl => "opengl",
            Convention::OpenCv => "opencv",
        }
    }

    /// The change of camera axes between this convention's and glTF's: the identity for
    /// [`Convention::OpenGl`]; for [`Convention::OpenCv`], x kept, y and z turned around
    /// (`diag(1, −1, −1, 1)`), its own inverse, so it maps either way.
    pub const fn flip(self) -> Mat4 {
        match self {
            Convention::OpenGl => Mat4::IDENTITY,
            Convention::OpenCv => Mat4::from_cols(Vec4::X, Vec4::NEG_Y, Vec4::NEG_Z, Vec4::W),
        }
    }

    /// glTF's `world_from_view` of a camera placed by `world_from_camera` in this convention's
    /// axes (`world_from_camera · flip`).
    pub fn world_from_view(self, world_from_camera: Mat4) -> Mat4 {
        world_from_camera * self.flip()
    }

    /// The placement in this convention's axes of a camera whose glTF placement is
    /// `world_from_view` (the inverse of [`Convention::world_from_view`]).
    pub fn world_from_camera(self, world_from_view: Mat4) -> Mat4 {
        world_from_view * self.flip()
    }
}

impl std::str::FromStr for Convention {
    type Err = ConventionError;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        match name {
            "opengl" => Ok(Convention::OpenGl),
            "opencv" => Ok(Convention::OpenCv),
            other => Err(ConventionError(other.to_string())),
        }
    }
}

impl TryFrom<String> for Convention {
    type Error = ConventionError;

    fn try_from(name: String) -> Result<Self, Self::Error> {
        name.parse()
    }
}

/// A convention's name that is not one ([`Convention`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("convention '{0}': give \"opengl\" (glTF's, the default) or \"opencv\"")]
pub struct ConventionError(pub String);

impl Projection {
    /// The (fx, fy, cx, cy) of intrinsics as datasets state them: a matrix `k` (rows,
    /// `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`) or the four numbers `[fx, fy, cx, cy]`, not both;
    /// `None` where neither is stated. The numbers themselves (fx, fy > 0, the principal point
    /// near the image) are [`crate::validate_camera`]'s to check, with the rest of the camera.
    pub fn stated_intrinsics(
        k: Option<[[f32; 3]; 3]>,
        four: [Option<f32>; 4],
    ) -> Result<Option<[f32; 4]>, IntrinsicsError> {
        match (k, four) {
            (None, [None, None, None, None]) => Ok(None),
            (Some(k), [None, None, None, None]) => {
                if k[0][1] != 0.0 || k[1][0] != 0.0 || k[2] != [0.0, 0.0, 1.0] {
                    return Err(IntrinsicsError::NotPinhole(k));
                }
                Ok(Some([k[0][0], k[1][1], k[0][2], k[1][2]]))
            }
            (None, [Some(fx), Some(fy), Some(cx), Some(cy)]) => Ok(Some([fx, fy, cx, cy])),
            (None, _) => Err(IntrinsicsError::Incomplete),
            (Some(_), _) => Err(IntrinsicsError::Both),
        }
    }
}

impl Camera {
    /// A camera at `eye` looking at `target`, with `up` as the image's up direction.
    ///
    /// ```text
    /// forward = normalize(target − eye),  right = normalize(forward × up),  up' = right × forward
    /// world_from_view = [right | up' | −forward | eye]   (columns)
    /// ```
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, projection: Projection) -> Self {
        let forward = (target - eye).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        Camera {
            name: None,
            projection,
            world_from_view: Mat4::from_cols(
                right.extend(0.0),
                up.extend(0.0),
                (-forward).extend(0.0),
                eye.extend(1.0),
            ),
        }
    }

    /// A perspective projection with an infinite far plane.
    pub fn perspective(yfov: f32, znear: f32) -> Projection {
        Projection::Perspective { yfov, aspect_ratio: None, znear, zfar: None }
    }

    /// The world-to-view transform, the inverse of [`Camera::world_from_view`].
    pub fn view_from_world(&self) -> Mat4 {
        self.world_from_view.inverse()
    }

    /// The view-to-clip transform for an image of the given aspect (width / height), with
    /// reversed depth (near → 1, far → 0).
    ///
    /// ```text
    /// perspective, f = 1 / tan(yfov / 2), d = −z_view (distance in front):
    ///   x_clip = f / aspect · x,  y_clip = f · y,  w_clip = d
    ///   depth  = z_clip / w_clip = n (F − d) / (d (F − n))     finite far F
    ///          = n / d                                          infinite far
    /// orthographic:
    ///   x_ndc = x / (ymag · aspect),  y_ndc = y / ymag,  depth = (F − d) / (F − n)
    /// intrinsics (stated for w × h; the same for any view size, see the module's docs):
    ///   u = fx x / d + cx,  v = −fy y / d + cy   (pixels, y down)
    ///   x_ndc = 2u / w − 1 = (2 fx / w) x / d + (2 cx / w − 1)
    ///   y_ndc = 1 − 2v / h = (2 fy / h) y / d + (1 − 2 cy / h)      depth as perspective
    /// ```
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        // Columns; z_clip = A z + B, w_clip = −z, so depth = (A z + B) / −z.
        let reversed = |n: f32, zfar: Option<f32>| match zfar {
            Some(far) => (n / (far - n), n * far / (far - n)),
            None => (0.0, n),
        };
        match self.projection {
            Projection::Perspective { yfov, znear: n, zfar, .. } => {
                let f = 1.0 / (0.5 * yfov).tan();
                let (a, b) = reversed(n, zfar);
                Mat4::from_cols(
                    Vec4::new(f / aspect, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, f, 0.0, 0.0),
                    Vec4::new(0.0, 0.0, a, -1.0),
                    Vec4::new(0.0, 0.0, b, 0.0),
                )
            }
            Projection::Intrinsics { fx, fy, cx, cy, width, height, znear: n, zfar, .. } => {
                let (w, h) = (width as f32, height as f32);
                let (a, b) = reversed(n, zfar);
                // x_clip = (2fx/w) x + (2cx/w − 1) d with d = −z: the offset sits in the z column.
                Mat4::from_cols(
                    Vec4::new(2.0 * fx / w, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, 2.0 * fy / h, 0.0, 0.0),
                    Vec4::new(1.0 - 2.0 * cx / w, 2.0 * cy / h - 1.0, a, -1.0),
                    Vec4::new(0.0, 0.0, b, 0.0),
                )
            }
            Projection::Orthographic { ymag, znear: n, zfar: far, .. } => {
                let xmag = ymag * aspect;
                // depth = (F − d) / (F − n) with d = −z: depth = z / (F − n) + F / (F − n).
                Mat4::from_cols(
                    Vec4::new(1.0 / xmag, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, 1.0 / ymag, 0.0, 0.0),
                    Vec4::new(0.0, 0.0, 1.0 / (far - n), 0.0),
                    Vec4::new(0.0, 0.0, far / (far - n), 1.0),
                )
            }
        }
    }

    /// `clip_from_view · view_from_world`.
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }

    /// The eye point, in world space.
    pub fn eye(&self) -> Vec3 {
        self.world_from_view.w_axis.truncate()
    }

    /// The unit direction the camera looks in (its −Z), in world space.
    pub fn forward(&self) -> Vec3 {
        (-self.world_from_view.z_axis.truncate()).normalize()
    }

    /// Whether the projection is orthographic (then V = −forward everywhere).
    pub fn is_orthographic(&self) -> bool {
        matches!(self.projection, Projection::Orthographic { .. })
    }

    /// The camera's own aspect (width / height), if it has one.
    pub fn aspect(&self) -> Option<f32> {
        match self.projection {
            Projection::Perspective { aspect_ratio, .. } => aspect_ratio,
            Projection::Orthographic { xmag, ymag, .. } => Some(xmag / ymag),
            Projection::Intrinsics { width, height, .. } => Some(width as f32 / height as f32),
        }
    }

    /// The default image size: the size intrinsics are stated for; otherwise 1024 pixels on the
    /// longer side, in the camera's aspect (square when it has none).
    pub fn default_size(&self) -> (u32, u32) {
        if let Projection::Intrinsics { width, height, .. } = self.projection {
            return (width, height);
        }
        let side = DEFAULT_IMAGE_SIDE as f32;
        match self.aspect() {
            Some(a) if a.is_finite() && a > 1.0 => (DEFAULT_IMAGE_SIDE, (side / a).round().max(1.0) as u32),
            Some(a) if a.is_finite() && a > 0.0 && a < 1.0 => ((side * a).round().max(1.0) as u32, DEFAULT_IMAGE_SIDE),
            _ => (DEFAULT_IMAGE_SIDE, DEFAULT_IMAGE_SIDE),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_opencv_flip_puts_forward_along_glts_minus_z_and_down_along_minus_y() {
        // A camera at (1, 2, 3) whose OpenCV axes are the world's: the point 5 m ahead and 1 m
        // below its center (OpenCV camera coordinates (0, 1, 5)) is at world (1, 3, 8), and in
        // glTF's camera axes at (0, −1, −5): ahead is −Z, down is −Y.
        let world_from_camera = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let world_from_view = Convention::OpenCv.world_from_view(world_from_camera);
        let view = world_from_view.inverse().transform_point3(Vec3::new(1.0, 3.0, 8.0));
        assert!(view.abs_diff_eq(Vec3::new(0.0, -1.0, -5.0), 1e-6), "{view}");
        assert_eq!(Convention::OpenCv.world_from_camera(world_from_view), world_from_camera);
        assert_eq!(Convention::OpenGl.world_from_view(world_from_camera), world_from_camera);
        assert_eq!(Convention::OpenCv.flip() * Convention::OpenCv.flip(), Mat4::IDENTITY);
    }

    #[test]
    fn conventions_are_named_as_inputs_name_them() {
        for c in [Convention::OpenGl, Convention::OpenCv] {
            assert_eq!(c.name().parse::<Convention>(), Ok(c));
            assert_eq!(serde_json::from_str::<Convention>(&format!("\"{}\"", c.name())).unwrap(), c);
        }
        assert_eq!(Convention::default(), Convention::OpenGl, "glTF's axes unless stated");
        let e = serde_json::from_str::<Convention>("\"vulkan\"").unwrap_err().to_string();
        assert!(e.contains("convention 'vulkan': give \"opengl\""), "{e}");
    }

    #[test]
    fn intrinsics_inputs_give_their_projection_or_say_what_is_missing() {
        let k: IntrinsicsInput =
            serde_json::from_str(r#"{"K": [[600, 0, 310], [0, 620, 250], [0, 0, 1]], "width": 640, "height": 480}"#)
                .unwrap();
        let four: IntrinsicsInput =
            serde_json::from_str(r#"{"fx": 600, "fy": 620, "cx": 310, "cy": 250, "width": 640, "height": 480}"#)
                .unwrap();
        let expected = Projection::Intrinsics {
            fx: 600.0,
            fy: 620.0,
            cx: 310.0,
            cy: 250.0,
            width: 640,
            height: 480,
            znear: ZNEAR,
            zfar: None,
            distortion: None,
        };
        assert_eq!(k.projection(None, ZNEAR, None), Ok(Some(expected)));
        assert_eq!(four.projection(Some((64, 48)), ZNEAR, None), Ok(Some(expected)), "a stated size wins");
        // The size lent by the reader, axis by axis, where the input states none.
        let sizeless = IntrinsicsInput { width: None, height: None, ..k.clone() };
        let lent = sizeless.projection(Some((64, 48)), 0.5, Some(9.0)).unwrap().unwrap();
        assert!(matches!(lent, Projection::Intrinsics { width: 64, height: 48, znear: 0.5, zfar: Some(9.0), .. }));
        assert_eq!(sizeless.projection(None, ZNEAR, None), Err(IntrinsicsError::NoSize));
        assert_eq!(IntrinsicsInput::default().projection(None, ZNEAR, None), Ok(None));
        let size_only = IntrinsicsInput { width: Some(64), ..IntrinsicsInput::default() };
        assert_eq!(size_only.projection(None, ZNEAR, None), Err(IntrinsicsError::SizeWithout));
    }

    fn depth(m: Mat4, p: Vec3) -> f32 {
        let c = m * p.extend(1.0);
        c.z / c.w
    }

    #[test]
    fn reversed_depth_perspective() {
        let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, Camera::perspective(1.0, 0.5));
        let m = cam.clip_from_world(1.0);
        // Infinite far: depth = n / d.
        assert!((depth(m, Vec3::new(0.0, 0.0, 4.5)) - 1.0).abs() < 1e-6);
        assert!((depth(m, Vec3::new(0.0, 0.0, 0.0)) - 0.1).abs() < 1e-6);
        let finite = Camera {
            projection: Projection::Perspective { yfov: 1.0, aspect_ratio: None, znear: 1.0, zfar: Some(9.0) },
            ..cam
        };
        let m = finite.clip_from_world(1.0);
        assert!((depth(m, Vec3::new(0.0, 0.0, 4.0)) - 1.0).abs() < 1e-6);
        assert!(depth(m, Vec3::new(0.0, 0.0, -4.0)).abs() < 1e-6);
        // d = 5: 1·(9 − 5) / (5 · 8) = 0.1.
        assert!((depth(m, Vec3::ZERO) - 0.1).abs() < 1e-6);
    }

    #[test]
    fn orthographic_maps_ymag_and_depth() {
        let proj = Projection::Orthographic { xmag: 2.0, ymag: 1.0, znear: 1.0, zfar: 9.0 };
        let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, proj);
        let m = cam.clip_from_world(2.0);
        let c = m * Vec4::new(2.0, 1.0, 0.0, 1.0);
        assert!((c.x - 1.0).abs() < 1e-6 && (c.y - 1.0).abs() < 1e-6);
        assert!((c.z - 0.5).abs() < 1e-6);
        assert_eq!(cam.default_size(), (1024, 512));
        assert!((cam.forward() - Vec3::NEG_Z).length() < 1e-6);
    }
}
