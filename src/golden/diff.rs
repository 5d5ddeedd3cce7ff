//! The difference heatmap: where two frames differ and by how much, with one level visible.
//!
//! Equal pixels show the expected image, dimmed to a quarter and gray, for context. A pixel that
//! differs by d levels (its largest channel difference, in 8-bit sRGB) takes a color on a
//! logarithmic ramp — blue at 1 level, green at 8, yellow at 32, red from 255 — so a single-level
//! change stands out as clearly as a missing object.

use crate::frame::{ColorFormat, Frame};

const RAMP: [(f32, [f32; 3]); 4] = [
    (0.0, [40.0, 110.0, 255.0]),
    (0.375, [0.0, 220.0, 120.0]),
    (0.625, [255.0, 220.0, 0.0]),
    (1.0, [255.0, 30.0, 30.0]),
];

fn ramp(t: f32) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    let k = RAMP.windows(2).position(|w| t <= w[1].0).unwrap_or(RAMP.len() - 2);
    let ((t0, c0), (t1, c1)) = (RAMP[k], RAMP[k + 1]);
    let f = (t - t0) / (t1 - t0);
    std::array::from_fn(|i| (c0[i] + (c1[i] - c0[i]) * f).round() as u8)
}

/// The heatmap of `actual` against `expected`, as opaque RGBA8 (rows top to bottom).
pub fn heatmap(actual: &Frame, expected: &Frame) -> Vec<u8> {
    let a = actual.to_rgba8(ColorFormat::Srgb8);
    let e = expected.to_rgba8(ColorFormat::Srgb8);
    a.chunks_exact(4)
        .zip(e.chunks_exact(4))
        .flat_map(|(p, q)| {
            let d = (0..4).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0);
            if d == 0 {
                let gray = ((q[0] as u32 + q[1] as u32 + q[2] as u32) / 12) as u8;
                [gray, gray, gray, 255]
            } else {
                let [r, g, b] = ramp((d as f32).log2() / 8.0);
                [r, g, b, 255]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Color;

    #[test]
    fn one_level_is_visible_and_equal_pixels_are_dim() {
        let e = Frame {
            width: 2,
            height: 1,
            color: Color::Srgb8(vec![100, 100, 100, 255, 100, 100, 100, 255]),
            depth: None,
        };
        let a = Frame { color: Color::Srgb8(vec![100, 100, 100, 255, 101, 100, 100, 255]), ..e.clone() };
        let h = heatmap(&a, &e);
        assert_eq!(&h[..4], &[25, 25, 25, 255]);
        assert_eq!(&h[4..8], &[40, 110, 255, 255], "a one-level difference is bright blue");
        assert_eq!(ramp(1.0), [255, 30, 30]);
    }
}
