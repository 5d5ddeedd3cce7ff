//! Cameras and lights as plain Python values, for pickle: what a Ray Data stage's constructor
//! arguments and rows need to cross to another process.
//!
//! The state is a dict of the library type's every field, floats as Python floats (an f32 goes
//! to an f64 and back exactly), so that a pickled camera or light is the same value, bit for bit,
//! and renders the same bytes. Each type is taken apart by a pattern without `..`: a field or a
//! variant added to the library's `Camera`, `Projection`, `Light`, `LightKind` or `SpotCone`
//! stops this file from compiling until it is carried here too, rather than being dropped
//! silently on the way to a worker. Scenes, materials with their textures and uploaded scenes
//! do not pickle (docs/python.md, "Python past one machine": they are built inside the worker).

use glam::{Mat4, Vec3};
use halfway::{Attenuation, Camera as RsCamera, Light as RsLight, LightKind, Projection, SpotCone};
use pyo3::conversion::FromPyObjectOwned;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn bad(what: &str, e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("not a pickled halfway {what}: {e}"))
}

/// `state[key]` as a `T`, or a `ValueError` naming the key.
fn get<'py, T: FromPyObjectOwned<'py>>(state: &Bound<'py, PyDict>, what: &str, key: &str) -> PyResult<T> {
    let value = state.get_item(key)?.ok_or_else(|| bad(what, format!("no '{key}'")))?;
    value.extract::<T>().map_err(|e| bad(what, format!("'{key}': {}", Into::<PyErr>::into(e))))
}

fn matrix_values(m: &Mat4) -> [f32; 16] {
    m.to_cols_array()
}

/// A camera's state: name, projection (its kind and every field) and world_from_view.
pub fn camera_state<'py>(py: Python<'py>, camera: &RsCamera) -> PyResult<Bound<'py, PyDict>> {
    let RsCamera { name, projection, world_from_view } = camera;
    let state = PyDict::new(py);
    state.set_item("name", name)?;
    state.set_item("world_from_view", matrix_values(world_from_view))?;
    match *projection {
        Projection::Perspective { yfov, aspect_ratio, znear, zfar } => {
            state.set_item("kind", "perspective")?;
            state.set_item("yfov", yfov)?;
            state.set_item("aspect_ratio", aspect_ratio)?;
            state.set_item("znear", znear)?;
            state.set_item("zfar", zfar)?;
        }
        Projection::Orthographic { xmag, ymag, znear, zfar } => {
            state.set_item("kind", "orthographic")?;
            state.set_item("xmag", xmag)?;
            state.set_item("ymag", ymag)?;
            state.set_item("znear", znear)?;
            state.set_item("zfar", zfar)?;
        }
        Projection::Intrinsics { fx, fy, cx, cy, width, height, znear, zfar, distortion } => {
            state.set_item("kind", "intrinsics")?;
            // OpenCV's order, as `Camera.from_intrinsics` takes it.
            let dist = distortion.map(|lens| {
                let c: Vec<f64> = lens.coefficients().into_iter().map(|(_, v)| v).collect();
                (c, matches!(lens, halfway::Distortion::Fisheye { .. }))
            });
            state.set_item("dist", dist.as_ref().map(|d| d.0.clone()))?;
            state.set_item("fisheye", dist.is_some_and(|d| d.1))?;
            for (key, value) in [("fx", fx), ("fy", fy), ("cx", cx), ("cy", cy), ("znear", znear)] {
                state.set_item(key, value)?;
            }
            state.set_item("width", width)?;
            state.set_item("height", height)?;
            state.set_item("zfar", zfar)?;
        }
    }
    Ok(state)
}

/// The camera `camera_state` wrote.
pub fn camera_from_state(state: &Bound<'_, PyDict>) -> PyResult<RsCamera> {
    const WHAT: &str = "Camera";
    let f = |key: &str| get::<f32>(state, WHAT, key);
    let kind: String = get(state, WHAT, "kind")?;
    let projection = match kind.as_str() {
        "perspective" => Projection::Perspective {
            yfov: f("yfov")?,
            aspect_ratio: get(state, WHAT, "aspect_ratio")?,
            znear: f("znear")?,
            zfar: get(state, WHAT, "zfar")?,
        },
        "orthographic" => {
            Projection::Orthographic { xmag: f("xmag")?, ymag: f("ymag")?, znear: f("znear")?, zfar: f("zfar")? }
        }
        "intrinsics" => Projection::Intrinsics {
            fx: f("fx")?,
            fy: f("fy")?,
            cx: f("cx")?,
            cy: f("cy")?,
            width: get(state, WHAT, "width")?,
            height: get(state, WHAT, "height")?,
            znear: f("znear")?,
            zfar: get(state, WHAT, "zfar")?,
            // A camera pickled before lenses has neither key: a pinhole.
            distortion: crate::camera::distortion(
                state.get_item("dist")?.map(|d| d.extract::<Option<Vec<f64>>>()).transpose()?.flatten().as_deref(),
                state.get_item("fisheye")?.map(|f| f.extract::<bool>()).transpose()?.unwrap_or(false),
            )?,
        },
        other => return Err(bad(WHAT, format!("projection '{other}'"))),
    };
    let m: [f32; 16] = get(state, WHAT, "world_from_view")?;
    Ok(RsCamera { name: get(state, WHAT, "name")?, projection, world_from_view: Mat4::from_cols_array(&m) })
}

/// A light's state: name, intensity, and its kind with every field.
pub fn light_state<'py>(py: Python<'py>, light: &RsLight) -> PyResult<Bound<'py, PyDict>> {
    let RsLight { name, intensity, kind } = light;
    let state = PyDict::new(py);
    state.set_item("name", name)?;
    state.set_item("intensity", intensity.to_array())?;
    let attenuation = |a: &Attenuation| {
        let Attenuation { a, b, c } = *a;
        [a, b, c]
    };
    match kind {
        LightKind::Directional { direction } => {
            state.set_item("kind", "directional")?;
            state.set_item("direction", direction.to_array())?;
        }
        LightKind::Point { position, attenuation: att, range } => {
            state.set_item("kind", "point")?;
            state.set_item("position", position.to_array())?;
            state.set_item("attenuation", attenuation(att))?;
            state.set_item("range", *range)?;
        }
        LightKind::Spot { position, direction, attenuation: att, range, cone } => {
            state.set_item("kind", "spot")?;
            state.set_item("position", position.to_array())?;
            state.set_item("direction", direction.to_array())?;
            state.set_item("attenuation", attenuation(att))?;
            state.set_item("range", *range)?;
            match *cone {
                SpotCone::Lecture { cutoff, exponent } => {
                    state.set_item("cone", ("lecture", cutoff, exponent))?;
                }
                SpotCone::Smooth { inner, outer } => {
                    state.set_item("cone", ("smooth", inner, outer))?;
                }
            }
        }
    }
    Ok(state)
}

/// The light `light_state` wrote.
pub fn light_from_state(state: &Bound<'_, PyDict>) -> PyResult<RsLight> {
    const WHAT: &str = "Light";
    let v = |key: &str| get::<[f32; 3]>(state, WHAT, key).map(Vec3::from_array);
    let attenuation = || get::<[f32; 3]>(state, WHAT, "attenuation").map(|[a, b, c]| Attenuation { a, b, c });
    let kind: String = get(state, WHAT, "kind")?;
    let kind = match kind.as_str() {
        "directional" => LightKind::Directional { direction: v("direction")? },
        "point" => LightKind::Point {
            position: v("position")?,
            attenuation: attenuation()?,
            range: get(state, WHAT, "range")?,
        },
        "spot" => {
            let (model, p, q): (String, f32, f32) = get(state, WHAT, "cone")?;
            let cone = match model.as_str() {
                "lecture" => SpotCone::Lecture { cutoff: p, exponent: q },
                "smooth" => SpotCone::Smooth { inner: p, outer: q },
                other => return Err(bad(WHAT, format!("spot cone '{other}'"))),
            };
            LightKind::Spot {
                position: v("position")?,
                direction: v("direction")?,
                attenuation: attenuation()?,
                range: get(state, WHAT, "range")?,
                cone,
            }
        }
        other => return Err(bad(WHAT, format!("kind '{other}'"))),
    };
    Ok(RsLight { name: get(state, WHAT, "name")?, intensity: v("intensity")?, kind })
}
