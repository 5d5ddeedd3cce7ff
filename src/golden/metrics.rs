//! Every metric of the harness behind one interface: [`Criteria`] in, [`Outcome`] out.
//!
//! The per-pixel comparison (`compare.rs`) gives the threshold, the rasterization-aware
//! neighborhood, the budget of failing pixels and the max and mean errors; PSNR and FLIP
//! (NVIDIA's perceptual metric, through the `nv-flip` binding) are added here, each optional,
//! and all of them see the same masks.

use crate::frame::{Color, ColorFormat, Frame};

use super::compare::{CompareError, Report, Tolerance, compare};

/// A rectangle of pixels to ignore: x in [x0, x1), y in [y0, y1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// One past the right column.
    pub x1: u32,
    /// One past the bottom row.
    pub y1: u32,
}

impl Mask {
    fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

/// FLIP thresholds: on its mean, and/or on one percentile of its error map (values in [0, 1]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlipCriteria {
    /// The largest mean FLIP error allowed.
    pub mean: Option<f32>,
    /// (p, v): the p-th quantile (p in [0, 1]) of the error map must be at most v.
    pub percentile: Option<(f32, f32)>,
    /// The viewing condition, in pixels per degree of visual angle (FLIP's default: 67, a 0.7 m
    /// wide 4K monitor seen from 0.7 m).
    pub pixels_per_degree: f32,
}

impl Default for FlipCriteria {
    fn default() -> Self {
        FlipCriteria { mean: None, percentile: None, pixels_per_degree: nv_flip::DEFAULT_PIXELS_PER_DEGREE }
    }
}

/// What two frames must satisfy. Every metric that is set must pass.
#[derive(Clone, Debug, PartialEq)]
pub struct Criteria {
    /// The per-pixel comparison (threshold, neighborhood, depth, mean, budget as a fraction).
    pub tolerance: Tolerance,
    /// A budget as a count of pixels, instead of the tolerance's fraction.
    pub budget_pixels: Option<usize>,
    /// The lowest PSNR allowed, in dB (over RGB, 8-bit levels or values clamped to [0, 1]).
    pub psnr: Option<f64>,
    /// FLIP thresholds.
    pub flip: Option<FlipCriteria>,
    /// Regions ignored by every metric.
    pub masks: Vec<Mask>,
}

impl Criteria {
    /// The per-pixel comparison alone.
    pub fn new(tolerance: Tolerance) -> Self {
        Criteria { tolerance, budget_pixels: None, psnr: None, flip: None, masks: Vec::new() }
    }
}

/// The figures of one comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Every metric passed.
    pub passed: bool,
    /// The per-pixel report.
    pub report: Report,
    /// PSNR in dB (infinite for identical frames).
    pub psnr: f64,
    /// FLIP's mean, when FLIP was asked for.
    pub flip_mean: Option<f32>,
    /// FLIP's percentile asked for, as (p, value).
    pub flip_percentile: Option<(f32, f32)>,
    /// What failed, one phrase each.
    pub failures: Vec<String>,
}

impl Outcome {
    /// A one-line verdict with the figures.
    pub fn verdict(&self) -> String {
        let r = &self.report;
        let mut line = format!(
            "{}: max error {}, mean {:.4}, {} of {} pixels beyond the threshold (budget {}), PSNR {:.2} dB",
            if self.passed { "pass" } else { "FAIL" },
            r.max_error,
            r.mean_error,
            r.failing,
            r.pixels,
            r.budget,
            self.psnr
        );
        if let Some(m) = self.flip_mean {
            line += &format!(", FLIP mean {m:.4}");
        }
        if let Some((p, v)) = self.flip_percentile {
            line += &format!(", FLIP p{:.0} {v:.4}", p * 100.0);
        }
        if !self.failures.is_empty() {
            line += &format!(" — {}", self.failures.join("; "));
        }
        line
    }

    /// A single number for "how bad": 0 when identical, larger when worse (for sorting).
    pub fn badness(&self) -> f64 {
        let r = &self.report;
        (!self.passed as u8 as f64) * 1e6 + r.failing as f64 / r.pixels.max(1) as f64 + r.mean_error as f64
    }
}

/// `frame` with the pixels under `masks` replaced by those of `expected` (so they compare equal).
fn apply_masks(frame: &Frame, expected: &Frame, masks: &[Mask]) -> Frame {
    let mut out = frame.clone();
    if masks.is_empty() {
        return out;
    }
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
    out
}

/// PSNR over the RGB channels: 8-bit levels, or float values clamped to [0, 1].
pub fn psnr(actual: &Frame, expected: &Frame) -> f64 {
    let (peak, a, b): (f64, Vec<f64>, Vec<f64>) = match (&actual.color, &expected.color) {
        (Color::LinearF32(a), Color::LinearF32(b)) => (
            1.0,
            a.iter().map(|&v| v.clamp(0.0, 1.0) as f64).collect(),
            b.iter().map(|&v| v.clamp(0.0, 1.0) as f64).collect(),
        ),
        _ => (
            255.0,
            actual.to_rgba8(actual.color.format()).iter().map(|&v| v as f64).collect(),
            expected.to_rgba8(actual.color.format()).iter().map(|&v| v as f64).collect(),
        ),
    };
    let (mut sum, mut n) = (0.0, 0usize);
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        if i % 4 != 3 {
            sum += (x - y) * (x - y);
            n += 1;
        }
    }
    let mse = sum / n.max(1) as f64;
    if mse == 0.0 { f64::INFINITY } else { 10.0 * (peak * peak / mse).log10() }
}

/// FLIP's error map of `actual` against `expected` (sRGB-encoded RGB; alpha is not seen).
pub fn flip_map(actual: &Frame, expected: &Frame, pixels_per_degree: f32) -> Vec<f32> {
    let rgb = |f: &Frame| -> Vec<u8> {
        f.to_rgba8(ColorFormat::Srgb8).chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
    };
    let reference = nv_flip::FlipImageRgb8::with_data(expected.width, expected.height, &rgb(expected));
    let test = nv_flip::FlipImageRgb8::with_data(actual.width, actual.height, &rgb(actual));
    nv_flip::flip(reference, test, pixels_per_degree).to_vec()
}

/// Evaluates every metric of `criteria` on `actual` against `expected`.
pub fn evaluate(actual: &Frame, expected: &Frame, criteria: &Criteria) -> Result<Outcome, CompareError> {
    let masked = apply_masks(actual, expected, &criteria.masks);
    let mut report = compare(&masked, expected, &criteria.tolerance)?;
    if let Some(n) = criteria.budget_pixels {
        report.budget = n;
    }
    let mut failures = Vec::new();
    if !report.passed() {
        failures.push(if report.failing > report.budget {
            format!("{} pixels beyond the threshold, budget {}", report.failing, report.budget)
        } else if report.depth_failing > report.budget {
            format!("{} depth samples beyond the tolerance", report.depth_failing)
        } else {
            format!("mean error {:.4} above {}", report.mean_error, report.mean_limit)
        });
    }
    let db = psnr(&masked, expected);
    if let Some(min) = criteria.psnr
        && db < min
    {
        failures.push(format!("PSNR {db:.2} dB below {min} dB"));
    }
    let (mut flip_mean, mut flip_percentile) = (None, None);
    if let Some(f) = &criteria.flip {
        let map = flip_map(&masked, expected, f.pixels_per_degree);
        let mean = map.iter().map(|&v| v as f64).sum::<f64>() / map.len().max(1) as f64;
        flip_mean = Some(mean as f32);
        if let Some(limit) = f.mean
            && mean as f32 > limit
        {
            failures.push(format!("FLIP mean {mean:.4} above {limit}"));
        }
        if let Some((p, limit)) = f.percentile {
            let mut sorted = map.clone();
            sorted.sort_by(f32::total_cmp);
            let k = ((p.clamp(0.0, 1.0) * (sorted.len() - 1) as f32).round() as usize).min(sorted.len() - 1);
            let value = sorted[k];
            flip_percentile = Some((p, value));
            if value > limit {
                failures.push(format!("FLIP p{:.0} {value:.4} above {limit}", p * 100.0));
            }
        }
    }
    Ok(Outcome { passed: failures.is_empty(), report, psnr: db, flip_mean, flip_percentile, failures })
}
