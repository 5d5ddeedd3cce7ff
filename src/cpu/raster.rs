//! Coverage: which pixel centers a screen-space triangle covers, as Vulkan rasterizes.
//!
//! Framebuffer coordinates are the crate's [conventions](crate#conventions). Vertex positions are
//! snapped to 1/256 of a pixel (8 bits of sub-pixel precision, lavapipe's), so the edge functions
//! are exact 64-bit integers and a sample on an edge is decided by the top-left rule, never by
//! rounding: a sample exactly on an edge belongs to the triangle only if that edge is a top edge
//! (horizontal, with the triangle below it) or a left edge (the triangle to its right). Two
//! triangles sharing an edge therefore cover each sample on it exactly once: no cracks, no
//! double hits. (euc, for one, samples pixel corners and has no tie rule; this is the fix.)

/// Sub-pixel bits of the fixed-point grid.
pub const SUBPIXEL_BITS: u32 = 8;
const ONE: f64 = (1 << SUBPIXEL_BITS) as f64;
const HALF: i64 = 1 << (SUBPIXEL_BITS - 1);

/// A triangle ready for coverage tests, its vertices ordered so that every edge function is
/// positive inside (clockwise on the y-down screen).
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    v: [[i64; 2]; 3],
    /// Added to each edge function before the `>= 0` test: 0 for top-left edges, −1 otherwise.
    bias: [i64; 3],
    /// Pixel bounds, inclusive: x0, y0, x1, y1 (unclamped).
    pub bounds: [i64; 4],
    /// Whether vertices 1 and 2 were swapped to make the order clockwise on screen.
    pub swapped: bool,
}

/// (b − a) × (p − a), the edge function of a → b at p.
fn edge(a: [i64; 2], b: [i64; 2], p: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

fn snap(v: [f64; 2]) -> [i64; 2] {
    [(v[0] * ONE).round() as i64, (v[1] * ONE).round() as i64]
}

/// Twice the signed area of the snapped triangle in the orientation of [`edge`]: negative means
/// counter-clockwise in NDC (y up), which is the front face for `FrontFace::Ccw`.
pub fn signed_area(fb: [[f64; 2]; 3]) -> i64 {
    let [a, b, c] = fb.map(snap);
    edge(a, b, c)
}

/// Prepares a triangle given in framebuffer coordinates; `None` if it is degenerate after
/// snapping. `reversed_fill_rule` exists only to prove that the tests notice a wrong rule
/// (`Rules::reversed_fill_rule`).
pub fn setup(fb: [[f64; 2]; 3], reversed_fill_rule: bool) -> Option<Setup> {
    let [a, mut b, mut c] = fb.map(snap);
    let area = edge(a, b, c);
    if area == 0 {
        return None;
    }
    let swapped = area < 0;
    if swapped {
        std::mem::swap(&mut b, &mut c);
    }
    let v = [a, b, c];
    // Edge i runs from v[i] to v[(i + 1) % 3]; the triangle lies to its right on screen.
    let bias = std::array::from_fn(|i| {
        let (p, q) = (v[i], v[(i + 1) % 3]);
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let top_left = dy < 0 || (dy == 0 && dx > 0);
        if top_left != reversed_fill_rule { 0 } else { -1 }
    });
    let min = |k: usize| v.iter().map(|p| p[k]).min().expect("3 vertices");
    let max = |k: usize| v.iter().map(|p| p[k]).max().expect("3 vertices");
    // Pixel x covers samples at x + 0.5; the first candidate center is ceil(min − 0.5).
    let to_pixel_lo =
        |m: i64| (m - HALF).div_euclid(1 << SUBPIXEL_BITS) + i64::from((m - HALF).rem_euclid(1 << SUBPIXEL_BITS) != 0);
    let to_pixel_hi = |m: i64| (m - HALF).div_euclid(1 << SUBPIXEL_BITS);
    let bounds = [to_pixel_lo(min(0)), to_pixel_lo(min(1)), to_pixel_hi(max(0)), to_pixel_hi(max(1))];
    Some(Setup { v, bias, bounds, swapped })
}

/// Where the one sample of a pixel lies, in 1/256 of a pixel from its top-left corner: its
/// center.
pub const CENTER: [[i64; 2]; 1] = [[HALF, HALF]];

/// Where four samples of a pixel lie, in 1/256 of a pixel from its top-left corner: Vulkan's
/// standard positions (the specification's table of standard sample locations: (0.375, 0.125),
/// (0.875, 0.375), (0.125, 0.625), (0.625, 0.875); lavapipe covers exactly these, measured on
/// edges crossing a pixel at 0.4, 0.5 and 0.7 of its width).
pub const FOUR_SAMPLES: [[i64; 2]; 4] = [[96, 32], [224, 96], [32, 160], [160, 224]];

/// The most pixels [`Setup::may_cover`] tests one by one; a triangle over more is kept untested.
const MAY_COVER_PIXELS: i64 = 16;

impl Setup {
    /// Whether the triangle may cover a pixel center or one of `offsets` in a `w × h` target:
    /// false only where it covers none (off the target, or small and between them), so that a
    /// renderer need not keep it. A triangle of more than a few pixels' bounds is taken to.
    pub fn may_cover(&self, (w, h): (i64, i64), offsets: &[[i64; 2]]) -> bool {
        // The bounds hold the pixel centers; a sample off the center may lie one pixel further.
        let margin = i64::from(offsets.iter().any(|&o| o != [HALF, HALF]));
        let [x0, y0, x1, y1] = self.bounds;
        let (xs, xe) = ((x0 - margin).max(0), (x1 + margin).min(w - 1));
        let (ys, ye) = ((y0 - margin).max(0), (y1 + margin).min(h - 1));
        if xs > xe || ys > ye {
            return false;
        }
        if (xe - xs + 1) * (ye - ys + 1) > MAY_COVER_PIXELS {
            return true;
        }
        // The center too, unless it is the one offset already.
        let center: &[[i64; 2]] = if offsets == CENTER { &[] } else { &CENTER };
        let points = || center.iter().chain(offsets);
        (ys..=ye).any(|y| (xs..=xe).any(|x| points().any(|&o| self.covers_at(x, y, o))))
    }

    /// Whether the triangle covers the center of pixel (x, y).
    #[cfg(test)]
    pub fn covers(&self, x: i64, y: i64) -> bool {
        self.covers_at(x, y, [HALF, HALF])
    }

    /// Whether the triangle covers the point `offset` (1/256 of a pixel) into pixel (x, y).
    #[inline]
    pub fn covers_at(&self, x: i64, y: i64, offset: [i64; 2]) -> bool {
        let p = [(x << SUBPIXEL_BITS) + offset[0], (y << SUBPIXEL_BITS) + offset[1]];
        (0..3).all(|i| edge(self.v[i], self.v[(i + 1) % 3], p) + self.bias[i] >= 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(tris: &[[[f64; 2]; 3]], w: i64, h: i64, reversed: bool) -> Vec<u32> {
        let mut hits = vec![0; (w * h) as usize];
        for t in tris {
            let Some(s) = setup(*t, reversed) else { continue };
            for y in s.bounds[1].max(0)..=s.bounds[3].min(h - 1) {
                for x in s.bounds[0].max(0)..=s.bounds[2].min(w - 1) {
                    if s.covers(x, y) {
                        hits[(y * w + x) as usize] += 1;
                    }
                }
            }
        }
        hits
    }

    #[test]
    fn shared_edges_through_pixel_centers_are_drawn_once() {
        // A fan of 8 triangles around (4.5, 4.5) — a pixel center — with spokes along rows,
        // columns and diagonals through pixel centers: every covered center is hit exactly once.
        let c = [4.5, 4.5];
        let ring = [[0.5, 0.5], [4.5, 0.5], [8.5, 0.5], [8.5, 4.5], [8.5, 8.5], [4.5, 8.5], [0.5, 8.5], [0.5, 4.5]];
        let tris: Vec<_> = (0..8).map(|i| [c, ring[i], ring[(i + 1) % 8]]).collect();
        let hits = count(&tris, 10, 10, false);
        assert!(hits.iter().all(|&h| h <= 1), "a double hit: {hits:?}");
        // The square's interior and its top and left sides are covered; its right and bottom
        // sides (x = 8.5, y = 8.5) belong to a neighbor that is not there.
        for y in 0..10 {
            for x in 0..10 {
                let inside = (0..=7).contains(&x) && (0..=7).contains(&y);
                assert_eq!(hits[y * 10 + x] == 1, inside, "pixel ({x}, {y})");
            }
        }
    }

    #[test]
    fn top_left_versus_reversed() {
        // The square [1, 3] × [1, 3] in pixel-center coordinates (samples at 1.5 .. 2.5 lie
        // strictly inside; samples at x = 0.5 or 3.5 lie outside): edges are not on centers.
        // Then a square whose edges run through centers: x = 1.5 .. 3.5.
        let square = |lo: f64, hi: f64| vec![[[lo, lo], [hi, lo], [hi, hi]], [[lo, lo], [hi, hi], [lo, hi]]];
        let hits = count(&square(1.5, 3.5), 5, 5, false);
        // Top-left: columns and rows 1 and 2 (the top and left sides at 1.5 are in, 3.5 out).
        let covered: Vec<usize> = (0..25).filter(|&i| hits[i] == 1).collect();
        assert_eq!(covered, vec![6, 7, 11, 12]);
        let reversed = count(&square(1.5, 3.5), 5, 5, true);
        let covered: Vec<usize> = (0..25).filter(|&i| reversed[i] == 1).collect();
        assert_eq!(covered, vec![12, 13, 17, 18]);
    }

    #[test]
    fn degenerate_triangles_cover_nothing_and_orientation_is_reported() {
        assert!(setup([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], false).is_none());
        // Counter-clockwise as seen on screen (down the left side first, here) has a negative
        // signed area with y down: that is the front face, counter-clockwise in NDC.
        assert!(signed_area([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]) < 0);
        assert!(setup([[0.0, 0.0], [0.0, 4.0], [4.0, 0.0]], false).unwrap().swapped);
    }

    #[test]
    fn a_triangle_is_dropped_only_where_it_covers_no_center_and_no_sample() {
        let four = &FOUR_SAMPLES[..];
        // Inside pixel (3, 3), short of its center (3.5, 3.5) and of every standard sample:
        // x + y ≤ 6.35 there, and the nearest sample, (3.375, 3.125), sums to 6.5.
        let corner = setup([[3.05, 3.05], [3.3, 3.05], [3.05, 3.3]], false).unwrap();
        assert!(!corner.may_cover((8, 8), &CENTER));
        assert!(!corner.may_cover((8, 8), four));
        // Reaching to x + y = 6.6: over sample 0 at (3.375, 3.125), still short of the center.
        let over_sample = setup([[3.3, 3.0], [3.6, 3.0], [3.3, 3.3]], false).unwrap();
        assert!(!over_sample.may_cover((8, 8), &CENTER));
        assert!(over_sample.may_cover((8, 8), four));
        assert!(over_sample.covers_at(3, 3, FOUR_SAMPLES[0]));
        // Off the target: left of it, and below an 8 × 3 one.
        let left = setup([[-10.0, 1.0], [-5.0, 1.0], [-5.0, 6.0]], false).unwrap();
        assert!(!left.may_cover((8, 8), four));
        assert!(!over_sample.may_cover((8, 3), four));
    }

    #[test]
    fn a_dropped_triangle_covers_nothing_anywhere() {
        // Small triangles at a grid of sub-pixel places and shapes: every one that may_cover
        // drops covers no center and none of the offsets it was asked of, in any pixel near it.
        let (mut dropped, mut kept) = (0, 0);
        for i in 0..40 {
            for j in 0..40 {
                let (x, y) = (2.0 + i as f64 * 0.037, 2.0 + j as f64 * 0.043);
                let (a, b) = (0.05 + (i % 7) as f64 * 0.09, 0.05 + (j % 5) as f64 * 0.11);
                let Some(s) = setup([[x, y], [x + a, y + b * 0.3], [x + a * 0.2, y + b]], false) else { continue };
                for offsets in [&CENTER[..], &FOUR_SAMPLES[..]] {
                    if s.may_cover((16, 16), offsets) {
                        kept += 1;
                        continue;
                    }
                    dropped += 1;
                    let points: Vec<[i64; 2]> = CENTER.iter().chain(offsets).copied().collect();
                    for (py, px) in (0..8).flat_map(|py| (0..8).map(move |px| (py, px))) {
                        assert!(
                            !points.iter().any(|&o| s.covers_at(px, py, o)),
                            "({x}, {y}) {a} {b}: pixel ({px}, {py})"
                        );
                    }
                }
            }
        }
        assert!(dropped > 100 && kept > 100, "{dropped} dropped, {kept} kept");
    }
}
