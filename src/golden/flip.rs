//! FLIP (NVIDIA's perceptual difference metric), through the `nv-flip` binding: its error map
//! and the figures [`compare`](super::compare) takes from it.

use crate::frame::{ColorFormat, Frame};

/// FLIP's error map of `actual` against `expected` (sRGB-encoded RGB; alpha is not seen), one
/// value in [0, 1] per pixel.
pub(super) fn error_map(actual: &Frame, expected: &Frame, pixels_per_degree: f32) -> Vec<f32> {
    let rgb = |f: &Frame| -> Vec<u8> {
        f.to_rgba8(ColorFormat::Srgb8).chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
    };
    let reference = nv_flip::FlipImageRgb8::with_data(expected.width, expected.height, &rgb(expected));
    let test = nv_flip::FlipImageRgb8::with_data(actual.width, actual.height, &rgb(actual));
    nv_flip::flip(reference, test, pixels_per_degree).to_vec()
}

/// The mean of `map` (0 for an empty map).
pub(super) fn mean(map: &[f32]) -> f32 {
    (map.iter().map(|&v| v as f64).sum::<f64>() / map.len().max(1) as f64) as f32
}

/// The `p`-th quantile of `map` (p clamped to [0, 1]; the nearest rank; 0 for an empty map).
pub(super) fn quantile(map: &[f32], p: f32) -> f32 {
    let mut sorted = map.to_vec();
    sorted.sort_by(f32::total_cmp);
    let Some(last) = sorted.len().checked_sub(1) else { return 0.0 };
    sorted[((p.clamp(0.0, 1.0) * last as f32).round() as usize).min(last)]
}

#[cfg(test)]
mod tests {
    #[test]
    fn quantiles_take_the_nearest_rank() {
        let map = [0.4, 0.1, 0.3, 0.2, 0.0];
        assert_eq!(
            (super::quantile(&map, 0.0), super::quantile(&map, 0.5), super::quantile(&map, 1.0)),
            (0.0, 0.2, 0.4)
        );
        assert_eq!(super::quantile(&[], 0.99), 0.0);
        assert!((super::mean(&map) - 0.2).abs() < 1e-7);
    }
}
