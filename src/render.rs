//! The renderer interface both back ends implement, and what a view of a scene is.

use crate::aov::{Aov, AovFrame, Moment};
use crate::error::Error;
use crate::frame::{ColorFormat, Frame};
use crate::scene::{Camera, Light, Projection, Scene, defaults};
use crate::shadow::{ShadowError, Shadows};

/// A view that no renderer can take.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ViewError {
    /// An exposure that is not a finite number of EV within ±64.
    #[error("exposure {0} EV must be a finite number within ±64")]
    Exposure(f32),
    /// A sample count other than 1 or 4.
    #[error("{0} samples per pixel: halfway takes 1 or 4")]
    Samples(u32),
    /// A point size or line width that is not a number of pixels in (0, 1024].
    #[error("{what} {value} px must be more than 0 and at most {MAX_PRIMITIVE_PIXELS} pixels")]
    PrimitiveSize {
        /// "point size" or "line width".
        what: &'static str,
        /// The value given.
        value: f32,
    },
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
    /// The view names a camera the scene does not have.
    #[error("camera '{wanted}': the scene has no such camera (it has {})", if available.is_empty() { "none".to_string() } else { available.join(", ") })]
    UnknownCamera {
        /// The name or index asked for.
        wanted: String,
        /// The scene's cameras, as `index "name"`.
        available: Vec<String>,
    },
    /// Both a camera and an orbit were chosen.
    #[error("view: a camera and an orbit cannot both be chosen; an orbit places a framing camera")]
    CameraAndOrbit,
    /// An orbit whose angles place no camera.
    #[error("orbit {azimuth}°, {elevation}°: the azimuth must be finite and the elevation within ±90° (exclusive)")]
    Orbit {
        /// Degrees around +Y.
        azimuth: f32,
        /// Degrees above the horizon.
        elevation: f32,
    },
    /// A view of intrinsics ([`crate::Projection::Intrinsics`]) whose aspect differs from the
    /// image's they are stated for: scaling them to it would stretch the picture.
    #[error(
        "image size {width}x{height} is not the {stated_width}x{stated_height} the camera's intrinsics are stated for, nor that size scaled"
    )]
    IntrinsicsAspect {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The width the intrinsics are stated for.
        stated_width: u32,
        /// The height the intrinsics are stated for.
        stated_height: u32,
    },
    /// A flow AOV asked of [`Renderer::render_aov`], which has no other moment to take it to,
    /// or another AOV asked of [`Renderer::render_flow`].
    #[error("{aov}: {}", if aov.is_flow() { "a flow is drawn from two moments: render it with render_flow" } else { "not a flow: render it with render_aov" })]
    FlowMoment {
        /// The AOV asked for.
        aov: Aov,
    },
    /// A shadow option no renderer can take ([`crate::Shadows`]).
    #[error(transparent)]
    Shadows(#[from] ShadowError),
    /// A pixel of a distorted view whose ray the lens does not give: its undistortion does not
    /// converge, or lands where the lens folds its image over.
    #[error(
        "lens distortion: pixel {x},{y} sees no ray (the coefficients fold the image over there, or the lens sees behind itself); the distortion is too strong for this image"
    )]
    LensOutside {
        /// Column.
        x: u32,
        /// Row.
        y: u32,
    },
    /// A distorted view whose rays a pinhole image of at most 4 times its sides cannot hold (a
    /// wide fisheye).
    #[error(
        "lens distortion: the {width}x{height} image sees a field that needs a {wide_width}x{wide_height} pinhole image, more than {} times its sides (a fisheye this wide is not drawn)",
        crate::lens::MAX_WIDENING
    )]
    LensTooWide {
        /// The image's width.
        width: u32,
        /// The image's height.
        height: u32,
        /// The pinhole image's width it would need.
        wide_width: u32,
        /// The pinhole image's height it would need.
        wide_height: u32,
    },
    /// A flow of a distorted view to a moment whose camera has another lens or intrinsics.
    #[error(
        "lens distortion: a flow is drawn between two moments of one lens (the camera may move; its intrinsics and distortion may not change)"
    )]
    LensFlow,
    /// A distorted view drawn into an embedder's texture, which the lens's resampling cannot
    /// write ([`crate::GpuRenderer::render_into`]).
    #[error(
        "lens distortion: render_into draws pinhole views only; render the distorted view with render, which reads it back"
    )]
    LensInto,
    /// A pixel outside the view's image.
    #[error("pixel {x},{y}: outside the {width}x{height} image")]
    PixelOutside {
        /// Column asked for.
        x: u32,
        /// Row asked for.
        y: u32,
        /// The image's width.
        width: u32,
        /// The image's height.
        height: u32,
    },
}

/// A new pose that does not fit the scene a renderer prepared ([`Renderer::update_pose`]): a
/// pose moves what is there, it does not add or remove anything.
#[derive(Debug, thiserror::Error)]
#[error("pose: the scene does not have the prepared scene's {what}")]
pub struct PoseError {
    /// What differs: "materials", or "meshes and instances".
    pub what: &'static str,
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
    /// Read back the depth buffer too, into [`Frame::depth`].
    pub read_depth: bool,
    /// Exposure in EV: every surface's I is multiplied by 2^EV before the tone map and the
    /// output encoding (float frames too). 0 by default. The background is stored as given.
    pub exposure: f32,
    /// The tone map applied after the exposure ([`Tonemap::None`] by default: the lecture's
    /// clamp).
    pub tonemap: Tonemap,
    /// Samples per pixel: 1 (the default here; the command line takes 4) or 4, multisampling
    /// at Vulkan's standard positions. Coverage and depth are per sample; each covered pixel is
    /// shaded once per triangle (at its center), and the samples are averaged. Depth read back
    /// from a view of 4 samples is that of 1 sample at the pixel centers.
    pub samples: u32,
    /// The side of a point's square, in pixels (glTF's 1 by default): it covers the pixel
    /// centers inside the square centered on the point's projection (docs/shading.md).
    pub point_size: f32,
    /// The width of a line segment's rectangle, in pixels (glTF's 1 by default).
    pub line_width: f32,
    /// Which lights cast shadows, and how their maps are made and read ([`Shadows`]): none by
    /// default, the lecture's model.
    pub shadows: Shadows,
}

/// The largest point size and line width, in pixels: more is a mistake (a point larger than
/// most images), and its fill would cost like a full-screen quad per point.
pub const MAX_PRIMITIVE_PIXELS: f32 = 1024.0;

/// A tone map from linear I (after exposure) to displayable values, per channel or per color.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Tonemap {
    /// None: I as it is (8-bit outputs clamp it to [0, 1]).
    #[default]
    None,
    /// The ACES filmic curve in Krzysztof Narkowicz's fit, per channel:
    /// `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clamped to [0, 1].
    Aces,
    /// Khronos PBR Neutral (Khronos, 2024): identity below 0.76, then a highlight compression
    /// that keeps hue and desaturates towards white.
    KhronosNeutral,
}

impl View {
    /// The view a renderer draws `aov` of this one with: linear float, over a zero background,
    /// no exposure or tone map; one sample for the surface AOVs, this view's for the terms.
    pub(crate) fn for_aov(&self, aov: Aov) -> View {
        let mut drawn = self.clone();
        drawn.format = ColorFormat::LinearF32;
        drawn.background = [0.0; 4];
        drawn.read_depth = false;
        drawn.exposure = 0.0;
        drawn.tonemap = Tonemap::None;
        if !aov.is_term() {
            drawn.samples = 1;
        }
        drawn
    }

    /// The other moment's `clip_from_world` for this view's image, after checking that `aov` is
    /// a flow and that the moment's camera can take the view's size.
    pub(crate) fn flow_target(&self, aov: Aov, to: &Moment<'_>) -> Result<glam::Mat4, Error> {
        if !aov.is_flow() {
            return Err(ViewError::FlowMoment { aov }.into());
        }
        crate::scene::validate_camera(to.camera)?;
        let moment = View { camera: to.camera.clone(), ..self.clone() };
        if moment.is_distorted() && !self.is_distorted() {
            return Err(ViewError::LensFlow.into());
        }
        moment.check_intrinsics_aspect()?;
        Ok(to.camera.clip_from_world(self.aspect()))
    }

    /// A view with a transparent black background, sRGB 8-bit color, no depth readback, no
    /// exposure or tone map.
    pub fn new(camera: Camera, width: u32, height: u32) -> Self {
        View {
            camera,
            width,
            height,
            background: [0.0; 4],
            format: ColorFormat::Srgb8,
            read_depth: false,
            exposure: 0.0,
            tonemap: Tonemap::None,
            samples: 1,
            point_size: 1.0,
            line_width: 1.0,
            shadows: Shadows::default(),
        }
    }

    /// Checks the exposure (finite, within ±64 EV) and the size against a renderer's largest side.
    pub(crate) fn check(&self, limit: u32, renderer: &'static str) -> Result<(), ViewError> {
        if !(self.exposure.is_finite() && self.exposure.abs() <= 64.0) {
            return Err(ViewError::Exposure(self.exposure));
        }
        if !matches!(self.samples, 1 | 4) {
            return Err(ViewError::Samples(self.samples));
        }
        for (what, value) in [("point size", self.point_size), ("line width", self.line_width)] {
            if !(value > 0.0 && value <= MAX_PRIMITIVE_PIXELS) {
                return Err(ViewError::PrimitiveSize { what, value });
            }
        }
        self.check_size(limit, renderer)?;
        self.check_intrinsics_aspect()
    }

    /// Refuses a view of intrinsics whose size is not their image's scaled by one factor, each
    /// side rounded: |W·h − H·w| ≤ (w + h) / 2. (The renderers check it with the rest; a caller
    /// with many views can check it before rendering any.)
    pub fn check_intrinsics_aspect(&self) -> Result<(), ViewError> {
        let crate::scene::Projection::Intrinsics { width: w, height: h, .. } = self.camera.projection else {
            return Ok(());
        };
        let (big_w, big_h) = (u64::from(self.width), u64::from(self.height));
        let skew = (big_w * u64::from(h)).abs_diff(big_h * u64::from(w));
        if 2 * skew > u64::from(w) + u64::from(h) {
            return Err(ViewError::IntrinsicsAspect {
                width: self.width,
                height: self.height,
                stated_width: w,
                stated_height: h,
            });
        }
        Ok(())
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

    /// The intrinsics (fx, fy, cx, cy) of a pinhole camera in this view's pixels (x right, y
    /// down from the top-left corner, centers at half-integers): a perspective camera's from
    /// its yfov, centered; intrinsics scaled from the size they are stated for. `None` for an
    /// orthographic camera, which has no K.
    pub fn pinhole_intrinsics(&self) -> Option<[f32; 4]> {
        let (w, h) = (self.width as f32, self.height as f32);
        match self.camera.projection {
            Projection::Perspective { yfov, .. } => {
                let f = 0.5 * h / (0.5 * yfov).tan();
                Some([f, f, 0.5 * w, 0.5 * h])
            }
            Projection::Intrinsics { fx, fy, cx, cy, width, height, .. } => {
                let (sx, sy) = (w / width as f32, h / height as f32);
                Some([fx * sx, fy * sy, cx * sx, cy * sy])
            }
            Projection::Orthographic { .. } => None,
        }
    }

    /// Where the world-space point `world` lands in this view's image, in its pixels (x right,
    /// y down from the top-left corner, centers at half-integers): through the camera's
    /// projection and, for intrinsics with distortion, its lens (OpenCV's `projectPoints`).
    /// `None` for a point at or behind a pinhole camera's plane, which has no image, and for
    /// one beyond its lens's fold ([`crate::Distortion::fold_radius`]). Occlusion plays no
    /// part. For many points, [`Self::projector`] works out the view's part once.
    pub fn project(&self, world: glam::Vec3) -> Option<[f32; 2]> {
        self.projector()(world)
    }

    /// [`Self::project`] as a function, the view's matrices, intrinsics and lens worked out
    /// once.
    pub fn projector(&self) -> impl Fn(glam::Vec3) -> Option<[f32; 2]> + '_ {
        let camera = &self.camera;
        let view_from_world = camera.view_from_world();
        let pinhole = !camera.is_orthographic();
        let clip_from_view = camera.clip_from_view(self.aspect());
        let lens = match camera.projection {
            Projection::Intrinsics { distortion: Some(lens), .. } => {
                let k = self.pinhole_intrinsics().expect("intrinsics are a pinhole").map(f64::from);
                Some((lens, lens.fold_radius(), k))
            }
            _ => None,
        };
        let (w, h) = (self.width as f32, self.height as f32);
        move |world| {
            let p = view_from_world.transform_point3(world);
            if pinhole && p.z >= 0.0 {
                return None;
            }
            if let Some((lens, fold, [fx, fy, cx, cy])) = lens {
                // OpenCV's axes: X = x, Y = −y, Z = −z.
                let (z, x, y) = (-f64::from(p.z), f64::from(p.x), -f64::from(p.y));
                let (x, y) = (x / z, y / z);
                if x.hypot(y) >= fold {
                    return None;
                }
                let (xd, yd) = lens.distort((x, y));
                return Some([(fx * xd + cx) as f32, (fy * yd + cy) as f32]);
            }
            let clip = clip_from_view * p.extend(1.0);
            let (x, y) = (clip.x / clip.w, clip.y / clip.w);
            Some([(x + 1.0) * 0.5 * w, (1.0 - y) * 0.5 * h])
        }
    }

    /// Whether the camera has lens distortion, so that the renderers draw this view through it.
    pub fn is_distorted(&self) -> bool {
        matches!(self.camera.projection, Projection::Intrinsics { distortion: Some(_), .. })
    }

    /// K of a pinhole camera in this view's pixels, row-major ([`Self::pinhole_intrinsics`]);
    /// `None` for an orthographic one.
    pub fn pinhole_k(&self) -> Option<[f32; 9]> {
        let [fx, fy, cx, cy] = self.pinhole_intrinsics()?;
        Some([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
    }
}

/// What the caller states about a view; [`View::resolve`] fills in the rest by halfway's rule.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct ViewSpec {
    /// One of the scene's cameras, by index (`"0"`) or name; `None` takes the default.
    pub camera: Option<String>,
    /// The image size; `None` takes the camera's default.
    pub size: Option<(u32, u32)>,
    /// A viewpoint about the framing target instead of the scene's cameras; not with `camera`.
    pub orbit: Option<defaults::Orbit>,
    /// The bounds a framing camera frames instead of the scene's: those a
    /// [`defaults::Floor`] was placed under, so that the floor does not push the camera back.
    pub framing: Option<crate::scene::Bounds>,
}

impl ViewSpec {
    /// The same, with the scene's camera `camera` (index or name).
    pub fn with_camera(mut self, camera: Option<String>) -> Self {
        self.camera = camera;
        self
    }

    /// The same, with the image size `size`.
    pub fn with_size(mut self, size: Option<(u32, u32)>) -> Self {
        self.size = size;
        self
    }

    /// The same, from `orbit` about the framing target.
    pub fn with_orbit(mut self, orbit: Option<defaults::Orbit>) -> Self {
        self.orbit = orbit;
        self
    }

    /// The same, a framing camera framing `bounds` (where given) instead of the scene's.
    pub fn with_framing(mut self, bounds: Option<crate::scene::Bounds>) -> Self {
        self.framing = bounds;
        self
    }
}

impl View {
    /// The view of `scene` that `spec` asks for, completed by halfway's one default-view rule,
    /// which the command line, the golden harness, the bench and the tests all use:
    ///
    /// - camera: the one `spec` names, else [`defaults::framing_camera_at`] its orbit if it gives
    ///   one, else the scene's first camera, else [`defaults::framing_camera`] for the image's
    ///   aspect (square when no size is given); a framing camera frames `spec.framing` where it
    ///   is given, else the scene's bounds;
    /// - size: `spec.size`, else [`Camera::default_size`] (1024 on the longer side);
    /// - the rest as [`View::new`]: sRGB 8-bit, transparent black, no depth readback.
    ///
    /// The scene's lights are not touched: [`defaults::light_if_unlit`] adds the headlight.
    pub fn resolve(scene: &Scene, spec: &ViewSpec) -> Result<View, ViewError> {
        let aspect = spec.size.map_or(1.0, |(w, h)| w as f32 / h as f32);
        let bounds = || spec.framing.or_else(|| scene.bounds());
        if let Some(orbit) = spec.orbit {
            if spec.camera.is_some() {
                return Err(ViewError::CameraAndOrbit);
            }
            if !(orbit.azimuth.is_finite() && orbit.elevation.is_finite() && orbit.elevation.abs() < 90.0) {
                return Err(ViewError::Orbit { azimuth: orbit.azimuth, elevation: orbit.elevation });
            }
            let camera = defaults::framing_camera_of(bounds(), aspect, orbit);
            let (width, height) = spec.size.unwrap_or_else(|| camera.default_size());
            return Ok(View::new(camera, width, height));
        }
        let camera = match &spec.camera {
            Some(key) => scene.find_camera(key).cloned().ok_or_else(|| ViewError::UnknownCamera {
                wanted: key.clone(),
                available: scene
                    .cameras
                    .iter()
                    .enumerate()
                    .map(|(i, c)| format!("{i} \"{}\"", c.name.as_deref().unwrap_or("")))
                    .collect(),
            })?,
            None => scene
                .cameras
                .first()
                .cloned()
                .unwrap_or_else(|| defaults::framing_camera_of(bounds(), aspect, defaults::DEFAULT_ORBIT)),
        };
        let (width, height) = spec.size.unwrap_or_else(|| camera.default_size());
        Ok(View::new(camera, width, height))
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

    /// Replaces the lights of a prepared scene (validated), keeping everything else.
    fn set_lights(&self, prepared: &mut Self::Prepared, lights: &[Light]) -> Result<(), Error>;

    /// Sets the ambient intensity I_La of a prepared scene (validated).
    fn set_ambient(&self, prepared: &mut Self::Prepared, ambient: glam::Vec3) -> Result<(), Error>;

    /// Replaces the geometry and instance transforms of a prepared scene with those of
    /// `scene`, a new pose of the scene it was prepared from ([`crate::Motion::pose`]); textures
    /// and materials stay as prepared, lights are [`Self::set_lights`]'s.
    fn update_pose(&self, prepared: &mut Self::Prepared, scene: &Scene) -> Result<(), Error>;

    /// Renders one view of a prepared scene.
    fn render(&self, prepared: &Self::Prepared, view: &View) -> Result<Frame, Error>;

    /// Renders `views` of a prepared scene in order: the frames [`Self::render`] gives each. The
    /// GPU renderer draws a view while it reads the one before back
    /// ([`crate::GpuRenderer::render_views`]); by default, one view after another.
    fn render_views(&self, prepared: &Self::Prepared, views: &[View]) -> Result<Vec<Frame>, Error> {
        views.iter().map(|view| self.render(prepared, view)).collect()
    }

    /// Renders one AOV of a view of a prepared scene ([`Aov`]): the same draws as
    /// [`Self::render`], writing that output instead of the picture.
    fn render_aov(&self, prepared: &Self::Prepared, view: &View, aov: Aov) -> Result<AovFrame, Error>;

    /// Renders a flow AOV ([`Aov::Flow`] or [`Aov::BackwardFlow`]) of a view of a prepared
    /// scene: for each pixel center, where the surface point seen there is in an image of the
    /// same size at the moment `to` (its pose of the scene, its camera), minus the pixel center
    /// (see [`Aov::Flow`]). Camera motion and object motion both count.
    fn render_flow(&self, prepared: &Self::Prepared, view: &View, aov: Aov, to: Moment<'_>) -> Result<AovFrame, Error>;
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
