//! Lens distortion, applied to every output of a view the same way by both renderers: a view
//! whose camera has a [`Distortion`] is drawn as a pinhole view wide enough to hold the ray of
//! every pixel of the distorted image (the "wide" view: the same focal lengths, a principal
//! point and size that take in the undistorted extent), and each output is then resampled onto
//! the distorted image's pixels, where pixel center (u, v) sees the ray of OpenCV's
//! undistortion of ((u − cx) / fx, (v − cy) / fy).
//!
//! The resampling filter is stated per output (docs/datasets.md, "Lens distortion"):
//! - the picture and the four term AOVs: bilinear, in linear light (a picture's edge pixels
//!   already average the surface with the background, as the resolve of its samples does);
//! - everything else (depth, distance, normals, positions, shadow, and the ids, whose values
//!   must never blend): the nearest wide pixel;
//! - flows: the flow of the point seen at the nearest wide pixel, taken from its distorted
//!   position now to its distorted position then, so a still point has a flow of exactly 0.
//!
//! A view without distortion never comes here, so its bytes are a pinhole's.

use std::sync::{Arc, Mutex};

use crate::aov::{AovData, AovFrame, Moment};
use crate::color::{quantize, srgb_decode_u8, srgb_encode_u8};
use crate::error::Error;
use crate::frame::{Color, Frame};
use crate::render::{View, ViewError};
use crate::scene::{Camera, Distortion, Projection};

/// The widest undistorted render a lens may ask for, as a multiple of the image's side: a lens
/// that needs more (a fisheye of a wide field) has rays that a pinhole image cannot hold.
pub(crate) const MAX_WIDENING: u32 = 4;

/// Pixels of margin around the undistorted extent, so that bilinear taps stay inside.
const MARGIN: f64 = 2.0;

/// How a distorted view is drawn and resampled ([`Lens::of`]).
#[derive(Debug)]
pub(crate) struct Lens {
    /// The pinhole view the renderer draws.
    pub(crate) wide: View,
    plan: Arc<Plan>,
}

/// What a lens's resampling depends on: the distortion, the intrinsics and the image size.
#[derive(Debug)]
struct Plan {
    key: (Projection, u32, u32),
    distortion: Distortion,
    /// fx, fy, cx, cy of the distorted image, in its pixels.
    k: [f64; 4],
    /// fx, fy, cx, cy of the wide image.
    k_wide: [f64; 4],
    wide_size: (u32, u32),
    /// Per pixel of the distorted image (rows top to bottom), where its center's ray lands in
    /// the wide image, in the wide image's pixels.
    at: Vec<[f32; 2]>,
}

/// The last plan made: a batch of views of one camera plans once.
static LAST: Mutex<Option<Arc<Plan>>> = Mutex::new(None);

impl Lens {
    /// The lens of `view`, `None` for a view without distortion (the renderers draw it as
    /// they always have).
    ///
    /// The view, its camera and the wide view must all fit the renderer's largest side
    /// `limit` (`renderer` names it in the error), checked before anything is planned.
    pub(crate) fn of(view: &View, limit: u32, renderer: &'static str) -> Result<Option<Lens>, Error> {
        let Projection::Intrinsics { distortion: Some(distortion), znear, zfar, .. } = view.camera.projection else {
            return Ok(None);
        };
        view.check_size(limit, renderer)?;
        view.check_intrinsics_aspect()?;
        crate::scene::validate_camera(&view.camera)?;
        let key = (view.camera.projection, view.width, view.height);
        let cached = LAST.lock().unwrap_or_else(|e| e.into_inner()).clone().filter(|p| p.key == key);
        let plan = match cached {
            Some(plan) => plan,
            None => {
                let k = view.pinhole_intrinsics().expect("intrinsics are a pinhole").map(f64::from);
                let plan = Arc::new(Plan::new(key, distortion, k)?);
                *LAST.lock().unwrap_or_else(|e| e.into_inner()) = Some(plan.clone());
                plan
            }
        };
        let [fx, fy, cx, cy] = plan.k_wide.map(|v| v as f32);
        let (width, height) = plan.wide_size;
        let projection = Projection::Intrinsics { fx, fy, cx, cy, width, height, znear, zfar, distortion: None };
        let wide = View { camera: Camera { projection, ..view.camera.clone() }, width, height, ..view.clone() };
        wide.check_size(limit, renderer)?;
        Ok(Some(Lens { wide, plan }))
    }

    /// The wide view's image of the moment `to` of a flow: its camera, drawn with the wide
    /// projection. The two moments' cameras must share the lens (a camera moving, its lens and
    /// intrinsics the same), since one wide image serves both.
    pub(crate) fn moment_camera(&self, view: &View, to: &Moment<'_>) -> Result<Camera, ViewError> {
        if to.camera.projection != view.camera.projection {
            return Err(ViewError::LensFlow);
        }
        Ok(Camera { projection: self.wide.camera.projection, ..to.camera.clone() })
    }

    fn size(&self) -> (usize, usize) {
        (self.wide.width as usize, self.wide.height as usize)
    }

    /// The index in the wide image of the pixel nearest to `p` (in its pixels).
    fn nearest(&self, [x, y]: [f32; 2]) -> usize {
        let (w, h) = self.size();
        let i = (x.floor().max(0.0) as usize).min(w - 1);
        let j = (y.floor().max(0.0) as usize).min(h - 1);
        j * w + i
    }

    /// The wide image's pixel nearest to the ray of the distorted image's pixel (x, y): what a
    /// probe of that pixel looks at.
    pub(crate) fn nearest_pixel(&self, x: u32, y: u32) -> (u32, u32) {
        let i = self.nearest(self.plan.at[y as usize * self.plan.key.1 as usize + x as usize]);
        ((i % self.size().0) as u32, (i / self.size().0) as u32)
    }

    /// The four wide pixels around `p` and their bilinear weights.
    fn bilinear(&self, [x, y]: [f32; 2]) -> [(usize, f32); 4] {
        let (w, h) = self.size();
        let (u, v) = (x - 0.5, y - 0.5);
        let (u0, v0) = (u.floor(), v.floor());
        let (tu, tv) = (u - u0, v - v0);
        let clamp = |c: f32, n: usize| (c.max(0.0) as usize).min(n - 1);
        let (i0, i1) = (clamp(u0, w), clamp(u0 + 1.0, w));
        let (j0, j1) = (clamp(v0, h), clamp(v0 + 1.0, h));
        [
            (j0 * w + i0, (1.0 - tu) * (1.0 - tv)),
            (j0 * w + i1, tu * (1.0 - tv)),
            (j1 * w + i0, (1.0 - tu) * tv),
            (j1 * w + i1, tu * tv),
        ]
    }

    /// The picture (and depth, if read back) of the distorted image, from the wide frame.
    pub(crate) fn frame(&self, wide: &Frame) -> Frame {
        let linear: Vec<[f32; 4]> = match &wide.color {
            Color::Srgb8(b) => b
                .chunks_exact(4)
                .map(|p| [srgb_decode_u8(p[0]), srgb_decode_u8(p[1]), srgb_decode_u8(p[2]), f32::from(p[3]) / 255.0])
                .collect(),
            Color::Linear8(b) => b.chunks_exact(4).map(|p| to4(p).map(|c| c / 255.0)).collect(),
            Color::LinearF32(f) => f.chunks_exact(4).map(to4).collect(),
        };
        let samples: Vec<[f32; 4]> = self.plan.at.iter().map(|&p| self.bilinear_rgba(&linear, p)).collect();
        let color = match &wide.color {
            Color::Srgb8(_) => Color::Srgb8(
                samples
                    .iter()
                    .flat_map(|c| [srgb_encode_u8(c[0]), srgb_encode_u8(c[1]), srgb_encode_u8(c[2]), quantize(c[3])])
                    .collect(),
            ),
            Color::Linear8(_) => Color::Linear8(samples.iter().flat_map(|c| c.map(quantize)).collect()),
            Color::LinearF32(_) => Color::LinearF32(samples.into_iter().flatten().collect()),
        };
        let depth = wide.depth.as_ref().map(|d| self.plan.at.iter().map(|&p| d[self.nearest(p)]).collect());
        let (_, width, height) = self.plan.key;
        Frame { width, height, color, depth }
    }

    /// The bilinear sample at `p` of RGBA texels. The frame's colors are already coverage-
    /// weighted (an edge pixel averages its samples with the background's, docs/shading.md,
    /// "Multisampling"), so the four are averaged as they are, as the resolve averages samples.
    fn bilinear_rgba(&self, texels: &[[f32; 4]], p: [f32; 2]) -> [f32; 4] {
        let mut sum = [0.0f32; 4];
        for (i, w) in self.bilinear(p) {
            for (s, t) in sum.iter_mut().zip(texels[i]) {
                *s += w * t;
            }
        }
        sum
    }

    /// An AOV of the distorted image from the wide one (a flow's is [`Self::flow`]'s).
    pub(crate) fn aov(&self, wide: &AovFrame) -> AovFrame {
        let (_, width, height) = self.plan.key;
        let at = &self.plan.at;
        let data = match &wide.data {
            AovData::Id(ids) => AovData::Id(at.iter().map(|&p| ids[self.nearest(p)]).collect()),
            AovData::Float(values) => {
                let c = wide.aov.channels();
                let texel = |i: usize| &values[i * c..(i + 1) * c];
                if wide.aov.is_term() {
                    AovData::Float(
                        at.iter()
                            .flat_map(|&p| {
                                let mut sum = vec![0.0f32; c];
                                for (i, w) in self.bilinear(p) {
                                    for (s, v) in sum.iter_mut().zip(texel(i)) {
                                        *s += w * v;
                                    }
                                }
                                sum
                            })
                            .collect(),
                    )
                } else {
                    AovData::Float(at.iter().flat_map(|&p| texel(self.nearest(p)).to_vec()).collect())
                }
            }
        };
        AovFrame { aov: wide.aov, width, height, data }
    }

    /// A flow of the distorted image from the wide image's flow `wide` (drawn with
    /// [`Self::moment_camera`]): at each pixel, the point seen at the nearest wide pixel c moves
    /// from D(c) to D(c + flow(c)), D taking wide pixels to distorted ones.
    pub(crate) fn flow(&self, wide: &AovFrame) -> AovFrame {
        let (_, width, height) = self.plan.key;
        let AovData::Float(values) = &wide.data else { unreachable!("a flow is float") };
        let w = self.size().0;
        let mut data = Vec::with_capacity(self.plan.at.len() * 2);
        for &p in &self.plan.at {
            let i = self.nearest(p);
            let (f, c) = ([values[2 * i], values[2 * i + 1]], [(i % w) as f64 + 0.5, (i / w) as f64 + 0.5]);
            if f[0].is_nan() || f[1].is_nan() {
                data.extend([f32::NAN, f32::NAN]);
                continue;
            }
            let now = self.plan.distorted_pixel(c);
            let then = self.plan.distorted_pixel([c[0] + f64::from(f[0]), c[1] + f64::from(f[1])]);
            data.extend([(then[0] - now[0]) as f32, (then[1] - now[1]) as f32]);
        }
        AovFrame { aov: wide.aov, width, height, data: AovData::Float(data) }
    }
}

fn to4<T: Copy + Into<f32>>(p: &[T]) -> [f32; 4] {
    [p[0].into(), p[1].into(), p[2].into(), p[3].into()]
}

impl Plan {
    /// The plan of the view of projection and size `key`, whose intrinsics in its pixels are
    /// `k` (fx, fy, cx, cy).
    fn new(key: (Projection, u32, u32), distortion: Distortion, k: [f64; 4]) -> Result<Plan, ViewError> {
        let (_, width, height) = key;
        let [fx, fy, cx, cy] = k;
        let fold = distortion.fold_radius();
        // Each row from its left end, each pixel's Newton from its neighbour's solution; rows
        // split among the cores.
        let rows: Vec<u32> = (0..height).collect();
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(height as usize).max(1);
        let chunk = rows.len().div_ceil(threads);
        let undistorted: Vec<Result<Vec<(f64, f64)>, ViewError>> = std::thread::scope(|s| {
            let handles: Vec<_> = rows
                .chunks(chunk)
                .map(|rows| {
                    s.spawn(move || {
                        let mut out = Vec::with_capacity(rows.len() * width as usize);
                        for &j in rows {
                            let yd = (f64::from(j) + 0.5 - cy) / fy;
                            let mut start = ((0.5 - cx) / fx, yd);
                            for i in 0..width {
                                let target = ((f64::from(i) + 0.5 - cx) / fx, yd);
                                let p = distortion
                                    .undistort_from(target, start)
                                    .or_else(|| distortion.undistort(target))
                                    .filter(|p| p.0.hypot(p.1) < fold)
                                    .ok_or(ViewError::LensOutside { x: i, y: j })?;
                                out.push(p);
                                start = p;
                            }
                        }
                        Ok(out)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("a plan's thread does not panic")).collect()
        });
        let mut points = Vec::with_capacity(width as usize * height as usize);
        for part in undistorted {
            points.extend(part?);
        }
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        for &(x, y) in &points {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        let wide_w = ((hi.0 - lo.0) * fx + 2.0 * MARGIN).ceil();
        let wide_h = ((hi.1 - lo.1) * fy + 2.0 * MARGIN).ceil();
        let limit = |side: u32| f64::from(side.saturating_mul(MAX_WIDENING));
        if !(wide_w <= limit(width) && wide_h <= limit(height)) {
            return Err(ViewError::LensTooWide {
                width,
                height,
                wide_width: wide_w.min(f64::from(u32::MAX)) as u32,
                wide_height: wide_h.min(f64::from(u32::MAX)) as u32,
            });
        }
        let k_wide = [fx, fy, MARGIN - lo.0 * fx, MARGIN - lo.1 * fy];
        let at = points.iter().map(|&(x, y)| [(x * fx + k_wide[2]) as f32, (y * fy + k_wide[3]) as f32]).collect();
        Ok(Plan { key, distortion, k, k_wide, wide_size: (wide_w as u32, wide_h as u32), at })
    }

    /// The distorted image's pixel where the ray of the wide image's pixel position `p` lands.
    fn distorted_pixel(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        let [fx, fy, cx, cy] = self.k;
        let [wfx, wfy, wcx, wcy] = self.k_wide;
        let (x, y) = self.distortion.distort(((u - wcx) / wfx, (v - wcy) / wfy));
        [x * fx + cx, y * fy + cy]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aov::Aov;
    use glam::Mat4;

    fn view(distortion: Distortion, width: u32, height: u32) -> View {
        let projection = Projection::Intrinsics {
            fx: 100.0,
            fy: 100.0,
            cx: width as f32 / 2.0,
            cy: height as f32 / 2.0,
            width,
            height,
            znear: 0.01,
            zfar: None,
            distortion: Some(distortion),
        };
        View::new(Camera { name: None, projection, world_from_view: Mat4::IDENTITY }, width, height)
    }

    const BARREL: Distortion = Distortion::RadialTangential { k1: -0.28, k2: 0.07, p1: 0.0012, p2: -0.0007, k3: 0.0 };

    #[test]
    fn the_wide_view_holds_every_ray_and_maps_back_onto_the_pixel_centers() {
        let lens = Lens::of(&view(BARREL, 160, 120), 4096, "test").unwrap().expect("a lens");
        let (w, h) = (lens.wide.width as f32, lens.wide.height as f32);
        // Barrel distortion squeezes the periphery: the undistorted extent is wider.
        assert!(w > 160.0 && h > 120.0, "{w} {h}");
        for (n, &[x, y]) in lens.plan.at.iter().enumerate() {
            assert!(x >= 1.0 && x <= w - 1.0 && y >= 1.0 && y <= h - 1.0, "pixel {n} lands at {x} {y}");
            let (i, j) = ((n % 160) as f64 + 0.5, (n / 160) as f64 + 0.5);
            let back = lens.plan.distorted_pixel([f64::from(x), f64::from(y)]);
            assert!((back[0] - i).abs() < 1e-3 && (back[1] - j).abs() < 1e-3, "{n}: {back:?}");
        }
    }

    #[test]
    fn the_center_pixel_sees_the_optical_axis() {
        // The principal point is a fixed point of every distortion: pixel center (80.5, 60.5)
        // of cx = 80, cy = 60 is 0.005 off the axis, which the lens barely moves.
        let lens = Lens::of(&view(BARREL, 160, 120), 4096, "test").unwrap().unwrap();
        let [x, y] = lens.plan.at[60 * 160 + 80];
        let [_, _, wcx, wcy] = lens.plan.k_wide;
        assert!((f64::from(x) - wcx - 0.5).abs() < 1e-3 && (f64::from(y) - wcy - 0.5).abs() < 1e-3);
    }

    #[test]
    fn a_fisheye_too_wide_for_a_pinhole_is_refused() {
        // f = 100 px over 800 px: the corners are θ_d ≈ 2.8 rad off the axis, behind the camera.
        let lens = Distortion::Fisheye { k1: 0.0, k2: 0.0, k3: 0.0, k4: 0.0 };
        let e = Lens::of(&view(lens, 800, 600), 4096, "test").unwrap_err();
        assert!(matches!(e, Error::View(ViewError::LensOutside { .. } | ViewError::LensTooWide { .. })), "{e}");
    }

    #[test]
    fn ids_are_never_blended_and_terms_are() {
        let lens = Lens::of(&view(BARREL, 40, 30), 4096, "test").unwrap().unwrap();
        let (w, h) = (lens.wide.width as usize, lens.wide.height as usize);
        let ids: Vec<u32> = (0..w * h).map(|i| (i % 7) as u32).collect();
        let out = lens.aov(&AovFrame { aov: Aov::Instance, width: w as u32, height: h as u32, data: AovData::Id(ids) });
        let AovData::Id(out) = out.data else { panic!() };
        assert!(out.iter().all(|&id| id < 7));
        let ramp: Vec<f32> = (0..w * h).flat_map(|i| [(i % w) as f32; 3]).collect();
        let wide = AovFrame { aov: Aov::Diffuse, width: w as u32, height: h as u32, data: AovData::Float(ramp) };
        let AovData::Float(out) = lens.aov(&wide).data else { panic!() };
        // A ramp of the column index, sampled bilinearly: x − 0.5 at every pixel's landing point.
        for (n, &[x, _]) in lens.plan.at.iter().enumerate() {
            assert!((out[3 * n] - (x - 0.5)).abs() < 1e-3, "{n}: {} vs {}", out[3 * n], x - 0.5);
        }
    }
}
