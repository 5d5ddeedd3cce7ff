//! Lens distortion as OpenCV states it, on normalized image coordinates (x, y) = (X / Z, Y / Z)
//! of OpenCV's camera axes: the radial-tangential model (`cv2.projectPoints`' k1, k2, p1, p2,
//! k3) and the fisheye model (`cv2.fisheye.projectPoints`' k1..k4), each with its inverse.
//!
//! A camera of [`crate::Projection::Intrinsics`] carries one; the renderers draw its views
//! through it (`lens.rs`), and [`crate::View::project`] projects points through it.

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

/// Coefficients stated in a way no lens takes ([`Distortion::from_coefficients`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DistortionError {
    /// A camera model other than the two.
    #[error(
        "camera_model \"{0}\": halfway takes \"OPENCV\" (k1, k2, p1, p2, k3) or \"OPENCV_FISHEYE\" (k1, k2, k3, k4)"
    )]
    Model(String),
    /// A coefficient the model does not have.
    #[error("{coefficient} is not a coefficient of camera_model \"{model}\" ({takes})")]
    NotOfModel {
        /// The coefficient given.
        coefficient: &'static str,
        /// The model named (or implied).
        model: &'static str,
        /// The coefficients it takes.
        takes: &'static str,
    },
    /// A coefficient that is not a finite number.
    #[error("distortion coefficient {coefficient} = {value} must be finite")]
    NotFinite {
        /// Which.
        coefficient: &'static str,
        /// Its value.
        value: f64,
    },
}

/// The camera model names of nerfstudio's `transforms.json`, which the cameras file and the
/// manifest take too.
pub const OPENCV: &str = "OPENCV";
/// The fisheye model's name ([`OPENCV`]).
pub const OPENCV_FISHEYE: &str = "OPENCV_FISHEYE";
/// nerfstudio's name of no lens at all: no coefficients, or zeros.
pub const PINHOLE: &str = "PINHOLE";

impl Distortion {
    /// The lens that named coefficients state, as nerfstudio's `transforms.json` names them:
    /// `model` [`OPENCV`] (the default) takes k1, k2, p1, p2, k3, [`OPENCV_FISHEYE`] takes
    /// k1..k4, [`PINHOLE`] none; an absent coefficient is 0, and a zero one of the other model
    /// (the k4 = 0 some exporters write) is taken as absent. `None` for a radial-tangential lens of zero
    /// coefficients (a pinhole, so that its pictures are a pinhole's bytes) or no model and
    /// no coefficients; a fisheye of zero coefficients is still a fisheye (θ_d = θ).
    pub fn from_coefficients(
        model: Option<&str>,
        [k1, k2, k3, k4]: [Option<f64>; 4],
        [p1, p2]: [Option<f64>; 2],
    ) -> Result<Option<Distortion>, DistortionError> {
        let named = [("k1", k1), ("k2", k2), ("k3", k3), ("k4", k4), ("p1", p1), ("p2", p2)];
        for (coefficient, value) in named {
            if let Some(value) = value.filter(|v| !v.is_finite()) {
                return Err(DistortionError::NotFinite { coefficient, value });
            }
        }
        let refuse = |coefficient, model, takes| Err(DistortionError::NotOfModel { coefficient, model, takes });
        let z = |c: Option<f64>| c.unwrap_or(0.0);
        match model {
            Some(PINHOLE) => {
                if let Some((coefficient, _)) = named.iter().find(|(_, v)| v.is_some_and(|v| v != 0.0)) {
                    return refuse(coefficient, PINHOLE, "none");
                }
                Ok(None)
            }
            None | Some(OPENCV) => {
                if k4.is_some_and(|k| k != 0.0) {
                    return refuse("k4", OPENCV, "k1, k2, p1, p2, k3");
                }
                let lens = Distortion::RadialTangential { k1: z(k1), k2: z(k2), p1: z(p1), p2: z(p2), k3: z(k3) };
                Ok((lens != Distortion::RadialTangential { k1: 0.0, k2: 0.0, p1: 0.0, p2: 0.0, k3: 0.0 })
                    .then_some(lens))
            }
            Some(OPENCV_FISHEYE) => {
                if let Some(coefficient) =
                    [("p1", p1), ("p2", p2)].iter().find_map(|(n, v)| v.filter(|v| *v != 0.0).map(|_| *n))
                {
                    return refuse(coefficient, OPENCV_FISHEYE, "k1, k2, k3, k4");
                }
                Ok(Some(Distortion::Fisheye { k1: z(k1), k2: z(k2), k3: z(k3), k4: z(k4) }))
            }
            Some(other) => Err(DistortionError::Model(other.to_string())),
        }
    }

    /// Its model's name, [`OPENCV`] or [`OPENCV_FISHEYE`].
    pub fn model(&self) -> &'static str {
        match self {
            Distortion::RadialTangential { .. } => OPENCV,
            Distortion::Fisheye { .. } => OPENCV_FISHEYE,
        }
    }

    /// Its coefficients by name, in the model's order (OpenCV's `distCoeffs` / `D`).
    pub fn coefficients(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Distortion::RadialTangential { k1, k2, p1, p2, k3 } => {
                vec![("k1", k1), ("k2", k2), ("p1", p1), ("p2", p2), ("k3", k3)]
            }
            Distortion::Fisheye { k1, k2, k3, k4 } => vec![("k1", k1), ("k2", k2), ("k3", k3), ("k4", k4)],
        }
    }

    /// The undistorted radius r = √(x² + y²) up to which the lens's radial mapping keeps
    /// increasing (r (1 + k1 r² + k2 r⁴ + k3 r⁶), or the fisheye's θ_d(atan r)); beyond it the
    /// image folds back over itself, so points there have no image of their own. Infinite for
    /// a lens that never folds (the tangential terms, small by nature, are left out).
    pub fn fold_radius(&self) -> f64 {
        // The radial mapping's derivative, 1 + c0 t + c1 t² + c2 t³ + c3 t⁴ in t = r² (θ² for
        // the fisheye), and the range of t it is defined over.
        let (c, end) = match *self {
            Distortion::RadialTangential { k1, k2, k3, .. } => ([3.0 * k1, 5.0 * k2, 7.0 * k3, 0.0], 1e4),
            Distortion::Fisheye { k1, k2, k3, k4 } => {
                ([3.0 * k1, 5.0 * k2, 7.0 * k3, 9.0 * k4], std::f64::consts::FRAC_PI_2.powi(2))
            }
        };
        let slope = |t: f64| 1.0 + t * (c[0] + t * (c[1] + t * (c[2] + t * c[3])));
        // The first sign change on a fine grid (geometric, so that small radii are resolved),
        // then bisection.
        let steps = 4000;
        let at = |i: u32| end * (f64::from(i) / f64::from(steps)).powi(3);
        let Some(i) = (1..=steps).find(|&i| slope(at(i)) <= 0.0) else {
            return f64::INFINITY;
        };
        let (mut lo, mut hi) = (at(i - 1), at(i));
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if slope(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        match self {
            Distortion::RadialTangential { .. } => lo.sqrt(),
            Distortion::Fisheye { .. } => lo.sqrt().tan(),
        }
    }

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
    /// distorted point, to 1e-12; `None` where it does not converge, or converges where the
    /// lens folds its image over (the Jacobian's determinant is not positive): outside the
    /// lens's image.
    pub fn undistort(&self, target: (f64, f64)) -> Option<(f64, f64)> {
        self.undistort_from(target, target)
    }

    /// [`Self::undistort`], Newton's method starting from `start` (a neighbour's solution, for
    /// a whole image of points).
    pub fn undistort_from(&self, target: (f64, f64), start: (f64, f64)) -> Option<(f64, f64)> {
        let (mut x, mut y) = start;
        for _ in 0..50 {
            let (fx, fy) = self.distort((x, y));
            let (ex, ey) = (fx - target.0, fy - target.1);
            let converged = ex.abs() < 1e-12 && ey.abs() < 1e-12;
            // The Jacobian by central differences: the models are smooth where they are used.
            let h = 1e-7;
            let (ax, ay) = self.distort((x + h, y));
            let (bx, by) = self.distort((x - h, y));
            let (cx, cy) = self.distort((x, y + h));
            let (dx, dy) = self.distort((x, y - h));
            let (j00, j10, j01, j11) =
                ((ax - bx) / (2.0 * h), (ay - by) / (2.0 * h), (cx - dx) / (2.0 * h), (cy - dy) / (2.0 * h));
            let det = j00 * j11 - j01 * j10;
            if converged {
                return (det > 0.0).then_some((x, y));
            }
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
    fn named_coefficients_make_the_models_and_zeros_make_a_pinhole() {
        let some = |v: f64| Some(v);
        let rt = Distortion::from_coefficients(None, [some(-0.2), None, some(0.01), None], [None, some(0.002)]);
        assert_eq!(rt, Ok(Some(Distortion::RadialTangential { k1: -0.2, k2: 0.0, p1: 0.0, p2: 0.002, k3: 0.01 })));
        let zeros =
            Distortion::from_coefficients(Some(OPENCV), [some(0.0), some(0.0), some(0.0), None], [some(0.0); 2]);
        assert_eq!(zeros, Ok(None));
        // A fisheye of no coefficients is the equidistant lens, not a pinhole.
        let fisheye = Distortion::from_coefficients(Some(OPENCV_FISHEYE), [None; 4], [None; 2]);
        assert_eq!(fisheye, Ok(Some(Distortion::Fisheye { k1: 0.0, k2: 0.0, k3: 0.0, k4: 0.0 })));
        let e = Distortion::from_coefficients(Some(OPENCV_FISHEYE), [None; 4], [some(0.1), None]).unwrap_err();
        assert!(e.to_string().starts_with("p1 is not a coefficient of camera_model \"OPENCV_FISHEYE\""), "{e}");
        let e = Distortion::from_coefficients(None, [None, None, None, some(0.1)], [None; 2]).unwrap_err();
        assert!(e.to_string().starts_with("k4 is not a coefficient of camera_model \"OPENCV\""), "{e}");
        let e = Distortion::from_coefficients(Some("KANNALA"), [None; 4], [None; 2]).unwrap_err();
        assert!(e.to_string().starts_with("camera_model \"KANNALA\""), "{e}");
        assert_eq!(Distortion::from_coefficients(Some(PINHOLE), [None; 4], [None; 2]), Ok(None));
        assert!(Distortion::from_coefficients(Some(PINHOLE), [some(0.1), None, None, None], [None; 2]).is_err());
        // A zero of the other model is taken as absent.
        let k4 = Distortion::from_coefficients(None, [some(-0.2), None, None, some(0.0)], [None; 2]);
        assert!(matches!(k4, Ok(Some(Distortion::RadialTangential { .. }))));
        let e = Distortion::from_coefficients(None, [some(f64::NAN), None, None, None], [None; 2]).unwrap_err();
        assert!(e.to_string().contains("k1"), "{e}");
    }

    #[test]
    fn the_fold_radius_is_where_the_radial_mapping_stops_increasing() {
        // k1 = −0.5, k2 = 0.1: d/dr r (1 − 0.5 r² + 0.1 r⁴) = 1 − 1.5 t + 0.5 t² (t = r²), zero
        // first at t = 1.
        let d = Distortion::RadialTangential { k1: -0.5, k2: 0.1, p1: 0.0, p2: 0.0, k3: 0.0 };
        assert!((d.fold_radius() - 1.0).abs() < 1e-9, "{}", d.fold_radius());
        // k1 = −0.1 alone: 1 − 0.3 t = 0 at t = 10/3.
        let d = Distortion::RadialTangential { k1: -0.1, k2: 0.0, p1: 0.0, p2: 0.0, k3: 0.0 };
        assert!((d.fold_radius() - (10.0f64 / 3.0).sqrt()).abs() < 1e-9);
        let d = Distortion::RadialTangential { k1: 0.1, k2: 0.0, p1: 0.0, p2: 0.0, k3: 0.0 };
        assert!(d.fold_radius().is_infinite());
        // A fisheye with k1 = −0.1: 1 − 0.3 θ² = 0 at θ² = 10/3, beyond (π/2)²: it never folds.
        let d = Distortion::Fisheye { k1: -0.1, k2: 0.0, k3: 0.0, k4: 0.0 };
        assert!(d.fold_radius().is_infinite());
        // k1 = −0.5: θ² = 2/3.
        let d = Distortion::Fisheye { k1: -0.5, k2: 0.0, k3: 0.0, k4: 0.0 };
        assert!((d.fold_radius() - (2.0f64 / 3.0).sqrt().tan()).abs() < 1e-9);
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
