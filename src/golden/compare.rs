//! A per-pixel, per-channel comparison that understands rasterization.
//!
//! Two correct rasterizers disagree at edges: which pixel center a silhouette, an intersection
//! line or a hard shading edge (a spot's cutoff) falls on depends on the last bits of float
//! arithmetic. As the Vulkan conformance suite's fuzzy compares do, a pixel that fails the
//! threshold may still match one of its neighbors in the other image — but here only where the
//! expected picture has an edge (strong contrast in the pixel's neighborhood), so an error in a
//! smooth region, where a wrong shading term shows, is never excused by a neighbor.

use crate::frame::{Color, Frame};

/// How close two frames must be. Thresholds are in the frames' own units: levels (0 to 255) of
/// the stored bytes for 8-bit frames, linear values for float frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// The largest difference allowed in any channel (RGBA) of a pixel...
    pub threshold: f32,
    /// ...plus this fraction of the larger of the two values (for float frames, whose values
    /// can be far above 1; 0 for 8-bit frames).
    pub relative: f32,
    /// How far (in pixels) an edge pixel may look for a match in the other image; 0 compares
    /// exact positions only.
    pub neighborhood: u32,
    /// A pixel is on an edge when, in the expected image, some channel differs by more than this
    /// between it and a pixel of its neighborhood. (Only the expected image: an error must not
    /// make its own excuse.)
    pub edge_contrast: f32,
    /// The largest depth difference allowed, where both frames have depth and both drew the
    /// pixel (where only one did, the color comparison judges the coverage).
    pub depth: f32,
    /// The largest mean per-pixel error allowed (infinite: no limit): where the threshold is
    /// wide, the mean still catches an error that is small but everywhere.
    pub mean: f32,
    /// The fraction of pixels that may fail (0: none). A budget for isolated disagreements that
    /// no local rule can tell from errors, such as which of two triangles owns a sample lying on
    /// their shared edge when the two renderers' vertex arithmetic differs in the last bit.
    pub budget: f64,
}

impl Tolerance {
    /// The widest neighborhood allowed, in pixels. A rasterizer's edge lands within a pixel of
    /// another's; a few pixels cover any blur or resampling a user may compare, while each pixel
    /// that fails costs (2r + 1)² lookups, so a radius in the millions would never return.
    pub const MAX_NEIGHBORHOOD: u32 = 16;

    /// Exact equality: no threshold, no neighborhood.
    pub const EXACT: Tolerance = Tolerance {
        threshold: 0.0,
        relative: 0.0,
        neighborhood: 0,
        edge_contrast: 0.0,
        depth: 0.0,
        mean: 0.0,
        budget: 0.0,
    };
}

/// What a comparison found.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Pixels compared.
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
}

impl Report {
    /// No more pixels (color or depth) failed than the budget allows, and the mean error is
    /// within its limit.
    pub fn passed(&self) -> bool {
        self.failing <= self.budget && self.depth_failing <= self.budget && self.mean_error <= self.mean_limit
    }
}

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
        if let Some((x, y)) = self.first_failure {
            write!(f, "; first failure at ({x}, {y})")?;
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

/// Compares `actual` against `expected`.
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
    let (a, b) = (samples(actual), samples(expected));
    for (frame, s) in [(actual, &a), (expected, &b)] {
        let depth_ok = frame.depth.as_ref().is_none_or(|d| d.len() as i64 == w * h);
        if s.len() as i64 != w * h * 4 || !depth_ok {
            return Err(CompareError::Samples { width: frame.width, height: frame.height, samples: s.len() });
        }
    }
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
    let mut report = Report {
        pixels: (w * h) as usize,
        max_error: 0.0,
        mean_error: 0.0,
        failing: 0,
        budget: (tolerance.budget * (w * h) as f64).floor() as usize,
        mean_limit: tolerance.mean,
        forgiven: 0,
        depth_max_error: None,
        depth_failing: 0,
        first_failure: None,
    };
    let mut sum = 0.0f64;
    let depths = actual.depth.as_ref().zip(expected.depth.as_ref());
    let mut depth_max = 0.0f32;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let err = pixel_error(&a, &b, i, i);
            sum += err as f64;
            report.max_error = report.max_error.max(err);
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
    report.mean_error = (sum / report.pixels.max(1) as f64) as f32;
    report.depth_max_error = depths.map(|_| depth_max);
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        budget: 0.0,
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
        let r = compare(&actual, &expected, &Tolerance { budget: 1.0 / 81.0, ..TOL }).unwrap();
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
