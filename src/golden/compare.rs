//! A per-pixel, per-channel comparison that understands rasterization.
//!
//! Two correct rasterizers disagree at edges: which pixel center a silhouette, an intersection
//! line or a hard shading edge (a spot's cutoff) falls on depends on the last bits of float
//! arithmetic. As the Vulkan conformance suite's fuzzy compares do, a pixel that fails the
//! threshold may still match one of its neighbors in the other image — but here only where the
//! expected picture has an edge (strong contrast in the pixel's neighborhood), so an error in a
//! smooth region, where a wrong shading term shows, is never excused by a neighbor.

//! The comparison: every metric of the harness behind one function, [`compare`] — a
//! [`Tolerance`] in, a [`Report`] out.
//!
//! Its core is a per-pixel, per-channel comparison that understands rasterization. Two correct
//! rasterizers disagree at edges: which pixel center a silhouette, an intersection line or a hard
//! shading edge (a spot's cutoff) falls on depends on the last bits of float arithmetic. As the
//! Vulkan conformance suite's fuzzy compares do, a pixel that fails the threshold may still match
//! one of its neighbors in the other image — but here only where the expected picture has an edge
//! (strong contrast in the pixel's neighborhood), so an error in a smooth region, where a wrong
//! shading term shows, is never excused by a neighbor. PSNR is summed in the same pass; FLIP is
//! computed only where the tolerance sets a limit on it; masks hide regions from all of them.

use std::borrow::Cow;
use std::cmp::Ordering;

use crate::frame::{Color, Frame};

use super::flip;
use super::tolerance::{Mask, Tolerance};

/// What a comparison found: the figures, the limits they were held to and the verdict.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Report {
    /// Pixels compared (masked ones included: they compare equal).
    pub pixels: usize,
    /// The largest per-pixel error (the largest channel difference), before any neighbor match.
    pub max_error: f32,
    /// The mean of the per-pixel errors.
    pub mean_error: f32,
    /// Pixels beyond the threshold that no neighbor excused.
    pub failing: usize,
    /// How many failing pixels the budget allows.
    pub budget: usize,
    /// The largest mean error the tolerance allows.
    pub mean_limit: f32,
    /// Edge pixels beyond the threshold that matched a neighbor in the other image.
    pub forgiven: usize,
    /// The largest depth difference (where both frames have depth), before neighbor matches.
    pub depth_max_error: Option<f32>,
    /// Depth samples beyond the depth tolerance that no neighbor excused.
    pub depth_failing: usize,
    /// The first failing pixel, if any.
    pub first_failure: Option<(u32, u32)>,
    /// PSNR over RGB in dB (8-bit levels, or float values clamped to [0, 1]); infinite for
    /// identical frames.
    pub psnr: f64,
    /// FLIP's mean, where the tolerance has FLIP limits.
    pub flip_mean: Option<f32>,
    /// The FLIP percentile the tolerance limits, as (p, value).
    pub flip_percentile: Option<(f32, f32)>,
    /// What failed, one phrase per metric; empty when everything passed.
    pub failures: Vec<String>,
}

impl Report {
    /// Every metric passed: no more pixels (color or depth) failed than the budget allows, the
    /// mean error is within its limit, and so are PSNR and FLIP where limited.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// A single number for "how bad": 0 when identical, larger when worse (for sorting).
    pub fn badness(&self) -> f64 {
        (!self.passed() as u8 as f64) * 1e6 + self.failing as f64 / self.pixels.max(1) as f64 + self.mean_error as f64
    }
}

/// The one-line verdict with its figures.
impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: max error {}, mean {:.4}{}, {} of {} pixels fail (budget {}; {} edge pixels matched a neighbor)",
            if self.passed() { "pass" } else { "FAIL" },
            self.max_error,
            self.mean_error,
            if self.mean_limit.is_finite() { format!(" (limit {})", self.mean_limit) } else { String::new() },
            self.failing,
            self.pixels,
            self.budget,
            self.forgiven
        )?;
        if let Some(d) = self.depth_max_error {
            write!(f, "; depth max error {d:e}, {} samples fail", self.depth_failing)?;
        }
        write!(f, "; PSNR {:.2} dB", self.psnr)?;
        if let Some(m) = self.flip_mean {
            write!(f, "; FLIP mean {m:.4}")?;
        }
        if let Some((p, v)) = self.flip_percentile {
            write!(f, ", FLIP p{:.0} {v:.4}", p * 100.0)?;
        }
        if let Some((x, y)) = self.first_failure {
            write!(f, "; first failure at ({x}, {y})")?;
        }
        if !self.failures.is_empty() {
            write!(f, " — {}", self.failures.join("; "))?;
        }
        Ok(())
    }
}

/// Frames that cannot be compared.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// Different sizes.
    #[error("sizes differ: {0}x{1} against {2}x{3}")]
    Size(u32, u32, u32, u32),
    /// Different color formats.
    #[error("color formats differ: {0:?} against {1:?}")]
    Format(crate::frame::ColorFormat, crate::frame::ColorFormat),
    /// A neighborhood wider than [`Tolerance::MAX_NEIGHBORHOOD`].
    #[error("a neighborhood of {0} pixels is wider than the largest allowed, {max}", max = Tolerance::MAX_NEIGHBORHOOD)]
    Neighborhood(u32),
    /// A frame whose samples do not fill its size.
    #[error("a frame of {width}x{height} holds {samples} samples, not {width}x{height}x4")]
    Samples {
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// What it holds.
        samples: usize,
    },
}

/// The samples in the comparison's units.
fn samples(frame: &Frame) -> Vec<f32> {
    match &frame.color {
        Color::Srgb8(d) | Color::Linear8(d) => d.iter().map(|&b| b as f32).collect(),
        Color::LinearF32(d) => d.clone(),
    }
}

fn pixel_error(a: &[f32], b: &[f32], i: usize, j: usize) -> f32 {
    (0..4).map(|c| (a[i * 4 + c] - b[j * 4 + c]).abs()).fold(0.0, f32::max)
}

/// Whether every channel of a's pixel i is within the tolerance of b's pixel j.
fn within(a: &[f32], b: &[f32], i: usize, j: usize, t: &Tolerance) -> bool {
    (0..4).all(|c| {
        let (x, y) = (a[i * 4 + c], b[j * 4 + c]);
        (x - y).abs() <= t.threshold + t.relative * x.abs().max(y.abs())
    })
}

/// `frame` with the pixels under `masks` replaced by those of `expected` (so they compare equal
/// in every metric); the frame itself where there is no mask. Both frames are checked to hold
/// their size.
fn masked<'f>(frame: &'f Frame, expected: &Frame, masks: &[Mask]) -> Cow<'f, Frame> {
    if masks.is_empty() {
        return Cow::Borrowed(frame);
    }
    let mut out = frame.clone();
    let w = frame.width;
    for y in 0..frame.height {
        for x in 0..w {
            if masks.iter().any(|m| m.contains(x, y)) {
                let i = (y * w + x) as usize;
                match (&mut out.color, &expected.color) {
                    (Color::Srgb8(a), Color::Srgb8(b)) | (Color::Linear8(a), Color::Linear8(b)) => {
                        a[i * 4..i * 4 + 4].copy_from_slice(&b[i * 4..i * 4 + 4])
                    }
                    (Color::LinearF32(a), Color::LinearF32(b)) => {
                        a[i * 4..i * 4 + 4].copy_from_slice(&b[i * 4..i * 4 + 4])
                    }
                    _ => {}
                }
                if let (Some(a), Some(b)) = (out.depth.as_mut(), expected.depth.as_ref()) {
                    a[i] = b[i];
                }
            }
        }
    }
    Cow::Owned(out)
}

/// Compares `actual` against `expected` with every metric `tolerance` states.
pub fn compare(actual: &Frame, expected: &Frame, tolerance: &Tolerance) -> Result<Report, CompareError> {
    if (actual.width, actual.height) != (expected.width, expected.height) {
        return Err(CompareError::Size(actual.width, actual.height, expected.width, expected.height));
    }
    if actual.color.format() != expected.color.format() {
        return Err(CompareError::Format(actual.color.format(), expected.color.format()));
    }
    if tolerance.neighborhood > Tolerance::MAX_NEIGHBORHOOD {
        return Err(CompareError::Neighborhood(tolerance.neighborhood));
    }
    let (w, h) = (actual.width as i64, actual.height as i64);
    for frame in [actual, expected] {
        let len = match &frame.color {
            Color::Srgb8(d) | Color::Linear8(d) => d.len(),
            Color::LinearF32(d) => d.len(),
        };
        let depth_ok = frame.depth.as_ref().is_none_or(|d| d.len() as i64 == w * h);
        if len as i64 != w * h * 4 || !depth_ok {
            return Err(CompareError::Samples { width: frame.width, height: frame.height, samples: len });
        }
    }
    let actual = masked(actual, expected, &tolerance.masks);
    let (a, b) = (samples(&actual), samples(expected));
    let r = tolerance.neighborhood as i64;
    let neighbors = |x: i64, y: i64| {
        (-r..=r)
            .flat_map(move |dy| (-r..=r).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(nx, ny)| nx >= 0 && ny >= 0 && nx < w && ny < h && (nx, ny) != (x, y))
            .map(move |(nx, ny)| (ny * w + nx) as usize)
    };
    let is_edge = |x: i64, y: i64| {
        let i = (y * w + x) as usize;
        neighbors(x, y).any(|j| pixel_error(&b, &b, i, j) > tolerance.edge_contrast)
    };
    let pixels = (w * h) as usize;
    let mut report = Report {
        pixels,
        max_error: 0.0,
        mean_error: 0.0,
        failing: 0,
        budget: tolerance.budget.pixels(pixels),
        mean_limit: tolerance.mean,
        forgiven: 0,
        depth_max_error: None,
        depth_failing: 0,
        first_failure: None,
        psnr: f64::INFINITY,
        flip_mean: None,
        flip_percentile: None,
        failures: Vec::new(),
    };
    let mut sum = 0.0f64;
    // PSNR's peak and units: 8-bit levels, or float values clamped to [0, 1].
    let float = matches!(expected.color, Color::LinearF32(_));
    let peak = if float { 1.0 } else { 255.0 };
    let psnr_value: fn(f32) -> f64 = if float { |v| v.clamp(0.0, 1.0) as f64 } else { |v| v as f64 };
    let mut squared = 0.0f64;
    let depths = actual.depth.as_ref().zip(expected.depth.as_ref());
    let mut depth_max = 0.0f32;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let err = pixel_error(&a, &b, i, i);
            sum += err as f64;
            report.max_error = report.max_error.max(err);
            for c in 0..3 {
                let d = psnr_value(a[i * 4 + c]) - psnr_value(b[i * 4 + c]);
                squared += d * d;
            }
            let mut fail = false;
            if !within(&a, &b, i, i, tolerance) {
                // Both ways: a's pixel appears near it in b, and b's near it in a.
                let matched = r > 0
                    && is_edge(x, y)
                    && neighbors(x, y).any(|j| within(&a, &b, i, j, tolerance))
                    && neighbors(x, y).any(|j| within(&b, &a, i, j, tolerance));
                if matched {
                    report.forgiven += 1;
                } else {
                    report.failing += 1;
                    fail = true;
                }
            }
            // Depth 0 is the cleared far value: nothing was drawn there.
            if let Some((da, db)) = depths.filter(|(da, db)| da[i] != 0.0 && db[i] != 0.0) {
                let d = (da[i] - db[i]).abs();
                depth_max = depth_max.max(d);
                if d > tolerance.depth {
                    let matched = r > 0
                        && is_edge(x, y)
                        && neighbors(x, y).any(|j| (da[i] - db[j]).abs() <= tolerance.depth)
                        && neighbors(x, y).any(|j| (db[i] - da[j]).abs() <= tolerance.depth);
                    if !matched {
                        report.depth_failing += 1;
                        fail = true;
                    }
                }
            }
            if fail && report.first_failure.is_none() {
                report.first_failure = Some((x as u32, y as u32));
            }
        }
    }
    report.mean_error = (sum / pixels.max(1) as f64) as f32;
    report.depth_max_error = depths.map(|_| depth_max);
    let mse = squared / (pixels * 3).max(1) as f64;
    report.psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (peak * peak / mse).log10() };
    if report.failing > report.budget {
        report.failures.push(format!("{} pixels beyond the threshold, budget {}", report.failing, report.budget));
    } else if report.depth_failing > report.budget {
        report.failures.push(format!("{} depth samples beyond the tolerance", report.depth_failing));
    } else if !matches!(report.mean_error.partial_cmp(&report.mean_limit), Some(Ordering::Less | Ordering::Equal)) {
        report.failures.push(format!("mean error {:.4} above {}", report.mean_error, report.mean_limit));
    }
    if let Some(min) = tolerance.psnr
        && report.psnr < min
    {
        report.failures.push(format!("PSNR {:.2} dB below {min} dB", report.psnr));
    }
    if let Some(limits) = &tolerance.flip {
        let map = flip::error_map(&actual, expected, limits.pixels_per_degree);
        let mean = flip::mean(&map);
        report.flip_mean = Some(mean);
        if let Some(limit) = limits.mean
            && mean > limit
        {
            report.failures.push(format!("FLIP mean {mean:.4} above {limit}"));
        }
        if let Some((p, limit)) = limits.percentile {
            let value = flip::quantile(&map, p);
            report.flip_percentile = Some((p, value));
            if value > limit {
                report.failures.push(format!("FLIP p{:.0} {value:.4} above {limit}", p * 100.0));
            }
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::golden::Budget;

    fn frame(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Frame {
        let f = &f;
        let data = (0..h).flat_map(|y| (0..w).flat_map(move |x| f(x, y))).collect();
        Frame { width: w, height: h, color: Color::Srgb8(data), depth: None }
    }

    const TOL: Tolerance = Tolerance {
        threshold: 2.0,
        relative: 0.0,
        neighborhood: 1,
        edge_contrast: 16.0,
        depth: 1e-5,
        mean: f32::INFINITY,
        budget: Budget::Fraction(0.0),
        psnr: None,
        flip: None,
        masks: Vec::new(),
    };

    #[test]
    fn identical_frames_pass_exactly() {
        let a = frame(5, 4, |x, y| [x as u8 * 40, y as u8 * 50, 7, 255]);
        let r = compare(&a, &a, &Tolerance::EXACT).unwrap();
        assert!(r.passed() && r.max_error == 0.0 && r.forgiven == 0, "{r}");
        // A mean limit fails a small error that is everywhere, within every pixel's threshold.
        let b = frame(5, 4, |x, y| [x as u8 * 40 + 1, y as u8 * 50, 7, 255]);
        let r = compare(&b, &a, &Tolerance { mean: 0.5, ..TOL }).unwrap();
        assert!(r.failing == 0 && !r.passed(), "{r}");
    }

    #[test]
    fn an_edge_shifted_by_one_pixel_passes_only_with_the_neighborhood() {
        let a = frame(8, 8, |x, _| if x < 4 { [255, 0, 0, 255] } else { [0, 0, 0, 0] });
        let b = frame(8, 8, |x, _| if x < 5 { [255, 0, 0, 255] } else { [0, 0, 0, 0] });
        let r = compare(&a, &b, &TOL).unwrap();
        assert!(r.passed(), "{r}");
        assert_eq!(r.forgiven, 8);
        assert!(!compare(&a, &b, &Tolerance { neighborhood: 0, ..TOL }).unwrap().passed());
    }

    #[test]
    fn an_interior_error_is_not_excused_by_a_neighbor() {
        // A smooth ramp expected; the actual has one pixel off by 10 levels. Its neighbors hold
        // values near the wrong one, but the expected region has no edge (contrast 8 < 16), so
        // no neighbor may excuse it.
        let expected = frame(9, 9, |x, _| [x as u8 * 8, 0, 0, 255]);
        let actual = frame(9, 9, |x, y| if (x, y) == (4, 4) { [42, 0, 0, 255] } else { [x as u8 * 8, 0, 0, 255] });
        let r = compare(&actual, &expected, &TOL).unwrap();
        assert_eq!((r.failing, r.max_error, r.first_failure), (1, 10.0, Some((4, 4))), "{r}");
        assert!(!r.passed());
        // A budget of one pixel in 81 lets it pass, and says so.
        let r = compare(&actual, &expected, &Tolerance { budget: Budget::Fraction(1.0 / 81.0), ..TOL }).unwrap();
        assert!(r.passed() && r.failing == 1 && r.budget == 1, "{r}");
    }

    #[test]
    fn float_frames_take_a_relative_tolerance() {
        let f = |v: f32| Frame { width: 1, height: 1, color: Color::LinearF32(vec![v, v, v, 1.0]), depth: None };
        let t = Tolerance { threshold: 1e-4, relative: 1e-4, mean: 1.0, ..Tolerance::EXACT };
        assert!(compare(&f(180.0), &f(180.015), &t).unwrap().passed());
        assert!(!compare(&f(1.0), &f(1.015), &t).unwrap().passed());
    }

    #[test]
    fn sizes_and_formats_must_agree() {
        let a = frame(2, 2, |_, _| [0; 4]);
        assert!(matches!(compare(&a, &frame(3, 2, |_, _| [0; 4]), &TOL), Err(CompareError::Size(..))));
        let f = Frame { color: Color::LinearF32(vec![0.0; 16]), ..a.clone() };
        assert!(matches!(compare(&a, &f, &TOL), Err(CompareError::Format(..))));
    }
}
