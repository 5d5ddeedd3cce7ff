//! numpy arguments in: meshes, matrices and images, checked before they reach the library.
//!
//! Each argument goes through `numpy.asarray` and is checked for its dtype's kind, its shape and
//! its values here, so that a wrong array is a `ValueError` that names the argument (pyrender's
//! users pass float64, int64 and lists freely) rather than pyo3's `TypeError` about a dtype, or
//! the library's error about "mesh 3" after the fact.

use glam::Mat4;
use halfway::{Filter, Sampler, Texture, Wrap};
use numpy::PyReadonlyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

fn value_error(message: String) -> PyErr {
    PyValueError::new_err(message)
}

/// `obj` as a numpy array, with its dtype's kind (`f`, `i`, `u`, `b`, …) and item size.
fn as_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<(Bound<'py, PyAny>, char, usize)> {
    let numpy = obj.py().import("numpy")?;
    let array =
        numpy.call_method1("asarray", (obj,)).map_err(|e| value_error(format!("{name} is not an array: {e}")))?;
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let itemsize: usize = dtype.getattr("itemsize")?.extract()?;
    Ok((array, kind.chars().next().unwrap_or('?'), itemsize))
}

fn dtype_name(array: &Bound<'_, PyAny>) -> String {
    array.getattr("dtype").and_then(|d| d.str()).map_or_else(|_| "?".into(), |s| s.to_string())
}

/// A float or integer array as float32 values, row-major, with its shape; non-finite values are
/// refused.
fn float_values(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f32>)> {
    let (array, kind, _) = as_array(obj, name)?;
    if !matches!(kind, 'f' | 'i' | 'u') {
        return Err(value_error(format!("{name} must be an array of numbers, not of dtype {}", dtype_name(&array))));
    }
    let array = array.call_method1("astype", ("float32",))?;
    let array: PyReadonlyArrayDyn<'_, f32> = array.extract()?;
    let view = array.as_array();
    let shape = view.shape().to_vec();
    let values: Vec<f32> = view.iter().copied().collect();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        let at = unravel(i, &shape);
        return Err(value_error(format!("{name} has a value that is not finite ({}) at {at:?}", values[i])));
    }
    Ok((shape, values))
}

/// The multi-index of flat index `i` in an array of `shape`.
fn unravel(mut i: usize, shape: &[usize]) -> Vec<usize> {
    let mut at = vec![0; shape.len()];
    for (d, &n) in shape.iter().enumerate().rev() {
        at[d] = i % n.max(1);
        i /= n.max(1);
    }
    at
}

/// An (N, K) array of finite numbers for K in `widths`: (K, the values row-major).
pub fn float_rows(obj: &Bound<'_, PyAny>, name: &str, widths: &[usize]) -> PyResult<(usize, Vec<f32>)> {
    let (shape, values) = float_values(obj, name)?;
    match shape[..] {
        [_, k] if widths.contains(&k) => Ok((k, values)),
        _ => {
            let want: Vec<String> = widths.iter().map(|k| format!("(N, {k})")).collect();
            Err(value_error(format!("{name} must have shape {}, not {shape:?}", want.join(" or "))))
        }
    }
}

/// Row-major `values` of rows of `width`, each made into a `T` by `make`.
pub fn chunks<T>(values: &[f32], width: usize, make: impl Fn(&[f32]) -> T) -> Vec<T> {
    values.chunks_exact(width).map(make).collect()
}

/// A list of primitives of `width` vertices each (triangles 3, segments 2): an (M, width)
/// integer array whose values index `vertices` vertices.
pub fn index_rows(obj: &Bound<'_, PyAny>, name: &str, vertices: usize, width: usize) -> PyResult<Vec<u32>> {
    let (array, kind, _) = as_array(obj, name)?;
    if !matches!(kind, 'i' | 'u') {
        return Err(value_error(format!("{name} must be an array of integers, not of dtype {}", dtype_name(&array))));
    }
    let array = array.call_method1("astype", ("int64",))?;
    let array: PyReadonlyArrayDyn<'_, i64> = array.extract()?;
    let view = array.as_array();
    if !matches!(view.shape(), [_, w] if *w == width) {
        return Err(value_error(format!("{name} must have shape (M, {width}), not {:?}", view.shape())));
    }
    view.iter()
        .enumerate()
        .map(|(i, &v)| {
            u32::try_from(v).ok().filter(|&v| (v as usize) < vertices).ok_or_else(|| {
                value_error(format!(
                    "{name}[{}, {}] is {v}, not a vertex: there are {vertices} (0 to {})",
                    i / width,
                    i % width,
                    vertices as i64 - 1
                ))
            })
        })
        .collect()
}

/// An n x n matrix of finite numbers, row-major (as numpy prints it).
pub fn square(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f32>> {
    let (shape, values) = float_values(obj, name)?;
    if shape != [n, n] {
        return Err(value_error(format!("{name} must have shape ({n}, {n}), not {shape:?}")));
    }
    Ok(values)
}

/// A 4x4 matrix of finite numbers (rows, as numpy prints it) as glam's (columns).
pub fn matrix(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Mat4> {
    let values = square(obj, name, 4)?;
    Ok(Mat4::from_cols_array_2d(&std::array::from_fn(|c| std::array::from_fn(|r| values[r * 4 + c]))))
}

/// How numpy images are sampled: bilinear, trilinear minification and repeat, the importer's
/// defaults for a glTF texture whose sampler says nothing.
const IMAGE_SAMPLER: Sampler = Sampler {
    wrap_s: Wrap::Repeat,
    wrap_t: Wrap::Repeat,
    mag_filter: Filter::Linear,
    min_filter: Filter::Linear,
    mipmap_filter: Some(Filter::Linear),
};

/// An (H, W, 3) or (H, W, 4) image as an sRGB texture with its mips: uint8 as a PNG's bytes, or
/// floats in [0, 1] standing for those bytes / 255 (rounded to the nearest byte); no alpha is
/// opaque.
pub fn image(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Texture> {
    let (array, kind, itemsize) = as_array(obj, name)?;
    let (shape, bytes): (Vec<usize>, Vec<u8>) = match (kind, itemsize) {
        ('u', 1) => {
            let array: PyReadonlyArrayDyn<'_, u8> = array.extract()?;
            let view = array.as_array();
            (view.shape().to_vec(), view.iter().copied().collect())
        }
        ('f', _) => {
            let (shape, values) = float_values(&array, name)?;
            if let Some(i) = values.iter().position(|v| !(0.0..=1.0).contains(v)) {
                let at = unravel(i, &shape);
                return Err(value_error(format!(
                    "{name} is a float image, in [0, 1], but has {} at {at:?}",
                    values[i]
                )));
            }
            (shape, values.iter().map(|v| (v * 255.0).round() as u8).collect())
        }
        _ => {
            return Err(value_error(format!(
                "{name} must be a uint8 or float image, not of dtype {}",
                dtype_name(&array)
            )));
        }
    };
    let (h, w, c) = match shape[..] {
        [h, w, c @ (3 | 4)] if h > 0 && w > 0 => (h, w, c),
        _ => return Err(value_error(format!("{name} must have shape (H, W, 3) or (H, W, 4), not {shape:?}"))),
    };
    let (Ok(width), Ok(height)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(value_error(format!("{name} is too large: {shape:?}")));
    };
    let rgba: Vec<u8> =
        if c == 4 { bytes } else { bytes.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect() };
    Ok(Texture::new(width, height, rgba, true, IMAGE_SAMPLER).with_mips())
}
