//! Interpolation across a triangle, as the GPU does it.
//!
//! Screen-space barycentrics λ come from the (unsnapped) framebuffer positions. Depth is
//! interpolated linearly in screen space (z_ndc is affine there). Every other attribute is
//! perspective-correct: weights λ_i / w_i, renormalized.
//!
//! ```text
//! depth = Σ λ_i z_i            attribute = Σ (λ_i / w_i) a_i  /  Σ (λ_i / w_i)
//! ```

use glam::DVec2;

/// Screen-space barycentrics of `p` in the triangle `fb` (framebuffer coordinates).
pub fn barycentrics(fb: &[DVec2; 3], p: DVec2) -> [f64; 3] {
    let [a, b, c] = *fb;
    let area = (b - a).perp_dot(c - a);
    let l0 = (c - b).perp_dot(p - b) / area;
    let l1 = (a - c).perp_dot(p - c) / area;
    [l0, l1, 1.0 - l0 - l1]
}

/// Depth at barycentrics λ: affine in screen space.
pub fn depth(lambda: [f64; 3], z: [f32; 3]) -> f32 {
    (lambda[0] * z[0] as f64 + lambda[1] * z[1] as f64 + lambda[2] * z[2] as f64) as f32
}

/// Perspective-correct weights from screen-space barycentrics and the vertices' 1/w.
pub fn perspective_weights(lambda: [f64; 3], inv_w: [f32; 3]) -> [f32; 3] {
    let q = [lambda[0] * inv_w[0] as f64, lambda[1] * inv_w[1] as f64, lambda[2] * inv_w[2] as f64];
    let sum = q[0] + q[1] + q[2];
    [(q[0] / sum) as f32, (q[1] / sum) as f32, (q[2] / sum) as f32]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barycentrics_reproduce_the_point() {
        let fb = [DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0), DVec2::new(0.0, 2.0)];
        let p = DVec2::new(1.0, 0.5);
        let l = barycentrics(&fb, p);
        let back = fb[0] * l[0] + fb[1] * l[1] + fb[2] * l[2];
        assert!((back - p).length() < 1e-12);
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn perspective_weights_favor_the_near_vertex() {
        // Halfway on screen between a vertex at w = 1 and one at w = 3, the attribute is a
        // quarter of the way: (0.5 / 1) / (0.5 / 1 + 0.5 / 3) = 0.75 on the near one.
        let w = perspective_weights([0.5, 0.5, 0.0], [1.0, 1.0 / 3.0, 1.0]);
        assert!((w[0] - 0.75).abs() < 1e-6 && (w[1] - 0.25).abs() < 1e-6 && w[2] == 0.0);
    }
}
