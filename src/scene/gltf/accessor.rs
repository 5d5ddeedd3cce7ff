//! Reading accessors: every component type, normalized or not, strided or packed, sparse or not,
//! with every byte range checked against the buffer before anything is read.
//!
//! Our own reader rather than the gltf crate's, for two reasons: each range is checked first, so
//! a malformed file is an error instead of a panic and no count in the JSON can make us allocate
//! more than the file holds; and every integer component type converts, which is what
//! KHR_mesh_quantization needs.

use gltf::accessor::{DataType, Dimensions};

/// Accessors without a bufferView (zeros, usually under sparse values) allocate their elements
/// from nothing: at most this many, or as many as the file has bytes of buffers, so that no count
/// in the JSON makes the importer allocate far more than the file holds.
const MIN_UNBACKED_ELEMENTS: usize = 1 << 16;

fn components(dims: Dimensions) -> usize {
    dims.multiplicity()
}

fn component_size(ty: DataType) -> usize {
    ty.size()
}

/// One component as f32, normalized as glTF 2.0 §3.11 says when `normalized`.
fn to_f32(bytes: &[u8], ty: DataType, normalized: bool) -> f32 {
    match ty {
        DataType::F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        DataType::U8 => {
            let v = bytes[0] as f32;
            if normalized { v / 255.0 } else { v }
        }
        DataType::I8 => {
            let v = bytes[0] as i8 as f32;
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([bytes[0], bytes[1]]) as f32;
            if normalized { v / 65535.0 } else { v }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([bytes[0], bytes[1]]) as f32;
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
        DataType::U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f32,
    }
}

fn to_u32(bytes: &[u8], ty: DataType) -> Option<u32> {
    match ty {
        DataType::U8 => Some(bytes[0] as u32),
        DataType::U16 => Some(u16::from_le_bytes([bytes[0], bytes[1]]) as u32),
        DataType::U32 => Some(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]])),
        _ => None,
    }
}

/// The bytes a buffer view covers, checked against its buffer.
pub(super) fn view_bytes<'b>(view: &gltf::buffer::View, buffers: &'b [Vec<u8>]) -> Result<&'b [u8], String> {
    let data = &buffers[view.buffer().index()];
    let end = view.offset().checked_add(view.length());
    match end {
        Some(end) if end <= data.len() => Ok(&data[view.offset()..end]),
        _ => Err(format!(
            "bufferView {} covers bytes {}..{} but buffer {} has {} bytes",
            view.index(),
            view.offset(),
            view.offset() as u128 + view.length() as u128,
            view.buffer().index(),
            data.len()
        )),
    }
}

/// `count` elements of `elem` bytes every `stride` bytes from `offset` within `bytes`: checked.
fn check_range(
    what: &str,
    bytes: &[u8],
    offset: usize,
    stride: usize,
    elem: usize,
    count: usize,
) -> Result<(), String> {
    if count == 0 {
        return Ok(());
    }
    let last = (count - 1).checked_mul(stride).and_then(|x| x.checked_add(offset)).and_then(|x| x.checked_add(elem));
    match last {
        Some(end) if end <= bytes.len() => Ok(()),
        _ => Err(format!(
            "{what} needs {count} elements of {elem} bytes every {stride} bytes from byte {offset}, past the end of its {} byte bufferView",
            bytes.len()
        )),
    }
}

/// The accessor's elements as f32, `components` per element, flattened. `dims` lists the
/// element types allowed for the attribute.
pub fn read_f32(acc: &gltf::Accessor, buffers: &[Vec<u8>], dims: &[Dimensions]) -> Result<(Vec<f32>, usize), String> {
    read_f32_as(acc, buffers, dims, acc.normalized())
}

/// [`read_f32`] with the normalization decided by the caller (COLOR_0's integers are always
/// normalized, whatever the accessor says).
pub fn read_f32_as(
    acc: &gltf::Accessor,
    buffers: &[Vec<u8>],
    dims: &[Dimensions],
    normalized: bool,
) -> Result<(Vec<f32>, usize), String> {
    let what = format!("accessor {}", acc.index());
    if !dims.contains(&acc.dimensions()) {
        return Err(format!("{what} has type {:?}, expected one of {dims:?}", acc.dimensions()));
    }
    let n = components(acc.dimensions());
    let ty = acc.data_type();
    let size = component_size(ty);
    let elem = n * size;
    let count = acc.count();
    let mut out = match acc.view() {
        Some(view) => {
            let bytes = view_bytes(&view, buffers).map_err(|e| format!("{what}: {e}"))?;
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(format!("{what}: byteStride {stride} is smaller than its {elem} byte elements"));
            }
            check_range(&what, bytes, acc.offset(), stride, elem, count)?;
            let mut out = Vec::with_capacity(count * n);
            for i in 0..count {
                let start = acc.offset() + i * stride;
                for c in 0..n {
                    out.push(to_f32(&bytes[start + c * size..], ty, normalized));
                }
            }
            out
        }
        None => {
            let limit = MIN_UNBACKED_ELEMENTS.max(buffers.iter().map(Vec::len).sum());
            if count > limit {
                return Err(format!(
                    "{what} has count {count} and no bufferView; more than {limit} (the file's bytes of buffers) is refused"
                ));
            }
            vec![0.0; count * n]
        }
    };
    if let Some(sparse) = acc.sparse() {
        let indices = sparse_indices(acc, &sparse, buffers)?;
        let values_view = sparse.values().view();
        let bytes = view_bytes(&values_view, buffers).map_err(|e| format!("{what} sparse values: {e}"))?;
        check_range(&format!("{what} sparse values"), bytes, sparse.values().offset(), elem, elem, indices.len())?;
        for (k, &target) in indices.iter().enumerate() {
            let start = sparse.values().offset() + k * elem;
            for c in 0..n {
                out[target as usize * n + c] = to_f32(&bytes[start + c * size..], ty, normalized);
            }
        }
    }
    Ok((out, n))
}

fn sparse_indices(
    acc: &gltf::Accessor,
    sparse: &gltf::accessor::sparse::Sparse,
    buffers: &[Vec<u8>],
) -> Result<Vec<u32>, String> {
    let what = format!("accessor {} sparse indices", acc.index());
    let indices = sparse.indices();
    let ty = match indices.index_type() {
        gltf::accessor::sparse::IndexType::U8 => DataType::U8,
        gltf::accessor::sparse::IndexType::U16 => DataType::U16,
        gltf::accessor::sparse::IndexType::U32 => DataType::U32,
    };
    let size = component_size(ty);
    let bytes = view_bytes(&indices.view(), buffers).map_err(|e| format!("{what}: {e}"))?;
    check_range(&what, bytes, indices.offset(), size, size, sparse.count())?;
    let mut out = Vec::with_capacity(sparse.count());
    for k in 0..sparse.count() {
        let i = to_u32(&bytes[indices.offset() + k * size..], ty).expect("integer type");
        if i as usize >= acc.count() {
            return Err(format!("{what}: index {k} is {i}, past the accessor's {} elements", acc.count()));
        }
        out.push(i);
    }
    Ok(out)
}

/// An index accessor: SCALAR of u8, u16 or u32, widened to u32 (wgpu cannot draw u8 indices).
pub fn read_indices(acc: &gltf::Accessor, buffers: &[Vec<u8>]) -> Result<Vec<u32>, String> {
    let what = format!("index accessor {}", acc.index());
    let ty = acc.data_type();
    if acc.dimensions() != Dimensions::Scalar || !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32) {
        return Err(format!(
            "{what} must be SCALAR of unsigned byte, short or int, not {:?} of {ty:?}",
            acc.dimensions()
        ));
    }
    if acc.sparse().is_some() {
        // Rare for indices; read through the general path and convert.
        let (values, _) = read_f32(acc, buffers, &[Dimensions::Scalar])?;
        return Ok(values.into_iter().map(|v| v as u32).collect());
    }
    let size = component_size(ty);
    let Some(view) = acc.view() else {
        return Err(format!("{what} has no bufferView"));
    };
    let bytes = view_bytes(&view, buffers).map_err(|e| format!("{what}: {e}"))?;
    let stride = view.stride().unwrap_or(size);
    check_range(&what, bytes, acc.offset(), stride, size, acc.count())?;
    Ok((0..acc.count()).map(|i| to_u32(&bytes[acc.offset() + i * stride..], ty).expect("integer type")).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalized_integers_decode_as_the_spec_says() {
        assert_eq!(to_f32(&[255], DataType::U8, true), 1.0);
        assert_eq!(to_f32(&[0x81], DataType::I8, true), -1.0); // −127 / 127
        assert_eq!(to_f32(&[0x80], DataType::I8, true), -1.0); // −128 clamps
        assert_eq!(to_f32(&32767i16.to_le_bytes(), DataType::I16, true), 1.0);
        assert_eq!(to_f32(&(-200i16).to_le_bytes(), DataType::I16, false), -200.0);
        assert_eq!(to_f32(&[0xff, 0xff], DataType::U16, true), 1.0);
    }

    #[test]
    fn ranges_are_checked_without_overflow() {
        let bytes = [0u8; 36];
        assert!(check_range("a", &bytes, 0, 12, 12, 3).is_ok());
        assert!(check_range("a", &bytes, 4, 12, 12, 3).is_err());
        assert!(check_range("a", &bytes, 0, 12, 12, usize::MAX).is_err());
    }
}
