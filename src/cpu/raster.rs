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

impl Setup {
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
}
