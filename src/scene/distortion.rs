//! Lens distortion as OpenCV states it, on normalized image coordinates (x, y) = (X / Z, Y / Z)
//! of OpenCV's camera axes: the radial-tangential model (`cv2.projectPoints`' k1, k2, p1, p2,
//! k3) and the fisheye model (`cv2.fisheye.projectPoints`' k1..k4), each with its inverse.
//!
//! Not yet applied by the renderers: this is the model the next step resamples by.

/// A lens's distortion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distortion {
    /// OpenCV's default model: with r² = x² + y² and R = 1 + k1 r² + k2 r⁴ + k3 r⁶,
    /// x' = x R + 2 p1 x y + p2 (r² + 2 x²), y' = y R + p1 (r² + 2 y²) + 2 p2 x y.
    RadialTangential {
        /// Radial, r².
        k1: f64,
        /// Radial, r⁴.
        k2: f64,
        /// Tangential.
        p1: f64,
        /// Tangential.
        p2: f64,
        /// Radial, r⁶.
        k3: f64,
    },
    /// OpenCV's fisheye model: with r = √(x² + y²), θ = atan r and
    /// θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸), (x', y') = (θ_d / r) (x, y).
    Fisheye {
        /// θ².
        k1: f64,
        /// θ⁴.
        k2: f64,
        /// θ⁶.
        k3: f64,
        /// θ⁸.
        k4: f64,
    },
}

impl Distortion {
    /// The distorted coordinates of the undistorted (x, y).
    pub fn distort(&self, (x, y): (f64, f64)) -> (f64, f64) {
        match *self {
            Distortion::RadialTangential { k1, k2, p1, p2, k3 } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                (
                    x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                    y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
                )
            }
            Distortion::Fisheye { k1, k2, k3, k4 } => {
                let r = x.hypot(y);
                if r < 1e-12 {
                    return (x, y);
                }
                let theta = r.atan();
                let t2 = theta * theta;
                let theta_d = theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))));
                (x * theta_d / r, y * theta_d / r)
            }
        }
    }

    /// The undistorted coordinates whose distortion is (x', y'), by Newton's method from the
    /// distorted point, to 1e-12; `None` where it does not converge (outside the lens's image).
    pub fn undistort(&self, target: (f64, f64)) -> Option<(f64, f64)> {
        let (mut x, mut y) = target;
        for _ in 0..50 {
            let (fx, fy) = self.distort((x, y));
            let (ex, ey) = (fx - target.0, fy - target.1);
            if ex.abs() < 1e-12 && ey.abs() < 1e-12 {
                return Some((x, y));
            }
            // The Jacobian by central differences: the models are smooth where they are used.
            let h = 1e-7;
            let (ax, ay) = self.distort((x + h, y));
            let (bx, by) = self.distort((x - h, y));
            let (cx, cy) = self.distort((x, y + h));
            let (dx, dy) = self.distort((x, y - h));
            let (j00, j10, j01, j11) =
                ((ax - bx) / (2.0 * h), (ay - by) / (2.0 * h), (cx - dx) / (2.0 * h), (cy - dy) / (2.0 * h));
            let det = j00 * j11 - j01 * j10;
            if det.abs() < 1e-15 {
                return None;
            }
            x -= (j11 * ex - j01 * ey) / det;
            y -= (-j10 * ex + j00 * ey) / det;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_points_of_each_model() {
        // k1 = 0.1 at (0.5, 0): R = 1 + 0.1 · 0.25 = 1.025.
        let d = Distortion::RadialTangential { k1: 0.1, k2: 0.0, p1: 0.0, p2: 0.0, k3: 0.0 };
        let (x, y) = d.distort((0.5, 0.0));
        assert!((x - 0.5125).abs() < 1e-15 && y == 0.0);
        // p1 = 0.01 at (0.2, 0.3): x' = 0.2 + 2 · 0.01 · 0.06, y' = 0.3 + 0.01 (0.13 + 0.18).
        let d = Distortion::RadialTangential { k1: 0.0, k2: 0.0, p1: 0.01, p2: 0.0, k3: 0.0 };
        let (x, y) = d.distort((0.2, 0.3));
        assert!((x - 0.2012).abs() < 1e-15 && (y - 0.3031).abs() < 1e-15, "{x} {y}");
        // Fisheye, no coefficients, at r = 1: θ = π/4, so (x', y') = (π/4) (x, y).
        let d = Distortion::Fisheye { k1: 0.0, k2: 0.0, k3: 0.0, k4: 0.0 };
        let (x, _) = d.distort((1.0, 0.0));
        assert!((x - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }

    #[test]
    fn opencvs_projections_of_one_point() {
        // cv2.projectPoints and cv2.fisheye.projectPoints of (0.3, -0.2, 1) with K = I, no
        // rotation or translation (opencv-python-headless, printed to 8 digits).
        let d = Distortion::RadialTangential { k1: -0.28, k2: 0.07, p1: 0.0012, p2: -0.0007, k3: 0.0 };
        let (x, y) = d.distort((0.3, -0.2));
        assert!((x - 0.2890739).abs() < 1e-7 && (y - -0.1926206).abs() < 1e-7, "{x} {y}");
        let d = Distortion::Fisheye { k1: -0.013, k2: 0.004, k3: -0.0006, k4: 0.0001 };
        let (x, y) = d.distort((0.3, -0.2));
        assert!((x - 0.28749645).abs() < 1e-8 && (y - -0.1916643).abs() < 1e-7, "{x} {y}");
    }

    #[test]
    fn undistort_inverts_distort_across_the_image() {
        let models = [
            Distortion::RadialTangential { k1: -0.28, k2: 0.07, p1: 0.0012, p2: -0.0007, k3: 0.0 },
            Distortion::Fisheye { k1: -0.013, k2: 0.004, k3: -0.0006, k4: 0.0001 },
        ];
        for d in models {
            for i in -10..=10 {
                for j in -8..=8 {
                    let p = (f64::from(i) * 0.06, f64::from(j) * 0.06);
                    let back = d.undistort(d.distort(p)).expect("converges");
                    assert!((back.0 - p.0).abs() < 1e-9 && (back.1 - p.1).abs() < 1e-9, "{d:?} {p:?} {back:?}");
                }
            }
        }
    }
}
