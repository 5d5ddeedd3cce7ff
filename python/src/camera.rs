//! `Camera`: by look-at, by matrix (in a stated axis convention) or by intrinsics, or a file's.

use glam::{Mat4, Vec3};
use halfway::{
    Camera as RsCamera, Convention, Distortion, OPENCV, OPENCV_FISHEYE, Projection, View, ViewSpec, ZNEAR, defaults,
};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{Reduced, Scene, arrays, state, unpickler, vec3};

/// A camera: `Camera.look_at`, `Camera.from_matrix`, `Camera.from_intrinsics`, or one of a
/// file's.
#[pyclass(module = "halfway", from_py_object, eq)]
#[derive(Clone, PartialEq)]
pub(crate) struct Camera {
    pub(crate) inner: RsCamera,
}

pub(crate) fn projection(
    yfov: Option<f32>,
    ymag: Option<f32>,
    znear: Option<f32>,
    zfar: Option<f32>,
) -> PyResult<Projection> {
    match (yfov, ymag) {
        (Some(yfov), None) => {
            Ok(Projection::Perspective { yfov, aspect_ratio: None, znear: znear.unwrap_or(ZNEAR), zfar })
        }
        (None, Some(ymag)) => {
            let zfar = zfar.ok_or_else(|| PyValueError::new_err("an orthographic camera (ymag) needs zfar"))?;
            Ok(Projection::Orthographic { xmag: ymag, ymag, znear: znear.unwrap_or(0.0), zfar })
        }
        (None, None) => Ok(Projection::Perspective {
            yfov: defaults::YFOV,
            aspect_ratio: None,
            znear: znear.unwrap_or(ZNEAR),
            zfar,
        }),
        (Some(_), Some(_)) => Err(PyValueError::new_err("give yfov (perspective) or ymag (orthographic), not both")),
    }
}

/// The lens of OpenCV's coefficients: `distCoeffs` (k1, k2, p1, p2[, k3]) or, for a fisheye, `D`
/// (k1, k2, k3, k4); also a pickled camera's.
pub(crate) fn distortion(dist: Option<&[f64]>, fisheye: bool) -> PyResult<Option<Distortion>> {
    let Some(d) = dist else {
        return if fisheye { Err(PyValueError::new_err("fisheye=True needs dist, its k1..k4")) } else { Ok(None) };
    };
    let (model, k, p) = match (fisheye, d.len()) {
        (false, 4) => (OPENCV, [Some(d[0]), Some(d[1]), None, None], [Some(d[2]), Some(d[3])]),
        (false, 5) => (OPENCV, [Some(d[0]), Some(d[1]), Some(d[4]), None], [Some(d[2]), Some(d[3])]),
        (true, 4) => (OPENCV_FISHEYE, [Some(d[0]), Some(d[1]), Some(d[2]), Some(d[3])], [None, None]),
        (false, n) => {
            return Err(PyValueError::new_err(format!(
                "dist has {n} coefficients: OpenCV's k1, k2, p1, p2[, k3] are 4 or 5"
            )));
        }
        (true, n) => {
            return Err(PyValueError::new_err(format!("dist has {n} coefficients: a fisheye's k1, k2, k3, k4 are 4")));
        }
    };
    Distortion::from_coefficients(Some(model), k, p).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A `world_from_camera` of `convention` as glTF's (looking down -Z, +Y up), by the library's
/// one rule (`halfway::Convention`).
pub(crate) fn world_from_view(world_from_camera: &Bound<'_, PyAny>, convention: &str) -> PyResult<Mat4> {
    let m = arrays::matrix(world_from_camera, "world_from_camera")?;
    let convention: Convention =
        convention.parse().map_err(|e: halfway::ConventionError| PyValueError::new_err(e.to_string()))?;
    Ok(convention.world_from_view(m))
}

#[pymethods]
impl Camera {
    /// A camera at `eye` looking at `target`; perspective with `yfov` (radians; default 45°), or
    /// orthographic with `ymag` (half the view's height) and `zfar`.
    #[staticmethod]
    #[pyo3(signature = (eye, target, up=(0.0, 1.0, 0.0), yfov=None, ymag=None, znear=None, zfar=None))]
    fn look_at(
        eye: [f32; 3],
        target: [f32; 3],
        up: (f32, f32, f32),
        yfov: Option<f32>,
        ymag: Option<f32>,
        znear: Option<f32>,
        zfar: Option<f32>,
    ) -> PyResult<Self> {
        let projection = projection(yfov, ymag, znear, zfar)?;
        Ok(Camera { inner: RsCamera::look_at(vec3(eye), vec3(target), Vec3::new(up.0, up.1, up.2), projection) })
    }

    /// A camera placed by a 4x4 `world_from_camera` matrix in `convention` "opengl" (glTF's and
    /// pyrender's: the camera looks down its -Z, +Y up) or "opencv" (+Z forward, +Y down),
    /// projecting as `look_at` does.
    #[staticmethod]
    #[pyo3(signature = (world_from_camera, yfov=None, ymag=None, znear=None, zfar=None, convention="opengl"))]
    fn from_matrix(
        world_from_camera: &Bound<'_, PyAny>,
        yfov: Option<f32>,
        ymag: Option<f32>,
        znear: Option<f32>,
        zfar: Option<f32>,
        convention: &str,
    ) -> PyResult<Self> {
        let world_from_view = world_from_view(world_from_camera, convention)?;
        Ok(Camera { inner: RsCamera { name: None, projection: projection(yfov, ymag, znear, zfar)?, world_from_view } })
    }

    /// A camera stated as datasets state it: `K` (3x3, `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`,
    /// pixels x right and y down, centers at half-integers) for a `width` x `height` image, placed
    /// by a 4x4 `world_from_camera` in `convention` "opengl" (glTF's: looking down -Z, +Y up) or
    /// "opencv" (+Z forward, +Y down). A render's size must have the image's aspect (K scales).
    ///
    /// `dist` is the lens's distortion as OpenCV gives it, in any shape (a list, or the arrays
    /// `cv2.calibrateCamera` and `cv2.fisheye.calibrate` return): `cv2.projectPoints`'
    /// `distCoeffs` (k1, k2, p1, p2[, k3]), or with `fisheye=True` `cv2.fisheye.projectPoints`'
    /// `D` (k1, k2, k3, k4). Every output of the camera's views is drawn through it.
    #[staticmethod]
    #[pyo3(signature = (world_from_camera, k, width, height, convention="opengl", znear=None, zfar=None, dist=None, fisheye=false))]
    #[allow(clippy::too_many_arguments)]
    fn from_intrinsics(
        world_from_camera: &Bound<'_, PyAny>,
        k: &Bound<'_, PyAny>,
        width: u32,
        height: u32,
        convention: &str,
        znear: Option<f32>,
        zfar: Option<f32>,
        dist: Option<&Bound<'_, PyAny>>,
        fisheye: bool,
    ) -> PyResult<Self> {
        // Any shape OpenCV hands out: calibrateCamera's (1, 5), fisheye.calibrate's (4, 1).
        let dist: Option<Vec<f64>> = dist
            .map(|d| d.py().import("numpy")?.call_method1("ravel", (d,))?.call_method0("tolist")?.extract())
            .transpose()?;
        let world_from_view = world_from_view(world_from_camera, convention)?;
        let k = arrays::square(k, "K", 3)?;
        if k[1] != 0.0 || k[3] != 0.0 || k[6..] != [0.0, 0.0, 1.0] {
            return Err(PyValueError::new_err(format!(
                "K {k:?} (rows) must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)"
            )));
        }
        let projection = Projection::Intrinsics {
            fx: k[0],
            fy: k[4],
            cx: k[2],
            cy: k[5],
            width,
            height,
            znear: znear.unwrap_or(ZNEAR),
            zfar,
            distortion: distortion(dist.as_deref(), fisheye)?,
        };
        let inner = RsCamera { name: None, projection, world_from_view };
        halfway::validate_camera(&inner).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Camera { inner })
    }

    /// The camera `Renderer.render(scene, size=size, orbit=orbit)` draws from: framing the
    /// whole of `scene` as posed now, from `orbit` = (azimuth, elevation) in degrees (default
    /// (35, 25), the command line's; the file's own cameras are not looked at), for an image of
    /// `size` (its aspect; a square without). For cameras to keep beside the pictures, or to
    /// hand to `render_many`.
    #[staticmethod]
    #[pyo3(signature = (scene, size=None, orbit=None))]
    fn framing(scene: PyRef<'_, Scene>, size: Option<(u32, u32)>, orbit: Option<(f32, f32)>) -> PyResult<Self> {
        if let Some((w, h)) = size
            && (w == 0 || h == 0)
        {
            return Err(PyValueError::new_err(format!("size {w}x{h} is empty: both sides must be at least 1")));
        }
        let (azimuth, elevation) =
            orbit.map_or((defaults::DEFAULT_ORBIT.azimuth, defaults::DEFAULT_ORBIT.elevation), |o| o);
        let spec = ViewSpec::default().with_size(size).with_orbit(Some(defaults::Orbit { azimuth, elevation }));
        let view = View::resolve(scene.library(), &spec).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Camera { inner: view.camera })
    }

    /// The 4x4 world_from_camera matrix (glTF's convention).
    #[getter]
    fn world_from_camera<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f32>> {
        let m = self.inner.world_from_view;
        Array2::from_shape_fn((4, 4), |(r, c)| m.col(c)[r]).into_pyarray(py)
    }

    /// The camera's name, if any.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }

    fn __repr__(&self) -> String {
        format!("Camera({:?}, eye={:?}, {:?})", self.inner.name, self.inner.eye(), self.inner.projection)
    }

    /// Pickles as its every field (`state.rs`): the same camera in another process.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        Ok((unpickler(py)?, ("Camera", state::camera_state(py, &self.inner)?)))
    }

    /// The camera a pickle's state holds (`halfway._unpickle`).
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyDict>) -> PyResult<Self> {
        Ok(Camera { inner: state::camera_from_state(state)? })
    }
}
