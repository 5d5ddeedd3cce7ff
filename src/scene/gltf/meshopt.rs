//! EXT_meshopt_compression: buffer views whose bytes are meshoptimizer streams, decoded by
//! meshoptimizer itself (the `meshopt` crate's bindings to the C++ library, not a port) into the
//! view's own place in its buffer (usually a `fallback` buffer with no data of its own), so that
//! accessors then read them like any other view.
//!
//! Every parameter that the C library would `assert` on (stride, count, filter widths) is
//! checked first, so a malformed file is an error that names the view, never an abort.

use serde::Deserialize;

/// The extension's name.
pub const EXTENSION: &str = "EXT_meshopt_compression";

/// The largest fallback buffer allocated (zeros, filled by the decoded views): 2 GiB.
const MAX_FALLBACK_BYTES: usize = 2 << 30;

/// The extension's object on a bufferView.
#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct Compressed {
    buffer: usize,
    #[serde(default)]
    byte_offset: usize,
    byte_length: usize,
    byte_stride: usize,
    count: usize,
    mode: Mode,
    #[serde(default)]
    filter: Filter,
}

#[derive(Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "UPPERCASE")]
enum Mode {
    Attributes,
    Triangles,
    Indices,
}

#[derive(Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "UPPERCASE")]
enum Filter {
    #[default]
    None,
    Octahedral,
    Quaternion,
    Exponential,
}

/// Whether `buffer` only stands in for decoded data (`"fallback": true`): it is not read, but
/// allocated as zeros of its byteLength for the decoded views to fill.
pub fn fallback(buffer: &gltf::Buffer) -> Option<Result<Vec<u8>, String>> {
    let ext = buffer.extension_value(EXTENSION)?;
    if ext.get("fallback").and_then(serde_json::Value::as_bool) != Some(true) {
        return None;
    }
    let length = buffer.length();
    Some(if length > MAX_FALLBACK_BYTES {
        Err(format!(
            "buffer {}: a {EXTENSION} fallback of {length} bytes is more than the {MAX_FALLBACK_BYTES} halfway decodes",
            buffer.index()
        ))
    } else {
        Ok(vec![0; length])
    })
}

/// Decodes every compressed view of `doc` into `buffers`; returns the indices of the views it
/// decoded.
pub fn decode_views(doc: &gltf::Document, buffers: &mut [Vec<u8>]) -> Result<Vec<usize>, String> {
    let mut decoded = Vec::new();
    for view in doc.views() {
        let Some(ext) = view.extension_value(EXTENSION) else { continue };
        let what = format!("bufferView {} ({EXTENSION})", view.index());
        let c: Compressed = serde_json::from_value(ext.clone()).map_err(|e| format!("{what}: {e}"))?;
        let source = buffers.get(c.buffer).ok_or_else(|| format!("{what}: buffer {} does not exist", c.buffer))?;
        let encoded = c
            .byte_offset
            .checked_add(c.byte_length)
            .and_then(|end| source.get(c.byte_offset..end))
            .ok_or_else(|| {
                format!(
                    "{what}: bytes {}..{} are outside buffer {} ({} bytes)",
                    c.byte_offset,
                    c.byte_offset as u128 + c.byte_length as u128,
                    c.buffer,
                    source.len()
                )
            })?
            .to_vec();
        let size = c.count.checked_mul(c.byte_stride).filter(|&s| s <= view.length()).ok_or_else(|| {
            format!(
                "{what}: {} elements of {} bytes do not fit the view's {} bytes",
                c.count,
                c.byte_stride,
                view.length()
            )
        })?;
        let bytes = decode(&c, &encoded).map_err(|e| format!("{what}: {e}"))?;
        debug_assert_eq!(bytes.len(), size);
        let target = &mut buffers[view.buffer().index()];
        let place = target
            .get_mut(view.offset()..view.offset().saturating_add(size))
            .ok_or_else(|| format!("{what}: the view's bytes are outside buffer {}", view.buffer().index()))?;
        place.copy_from_slice(&bytes);
        decoded.push(view.index());
    }
    Ok(decoded)
}

/// One view's stream, decoded and filtered: `count × byte_stride` bytes.
fn decode(c: &Compressed, encoded: &[u8]) -> Result<Vec<u8>, String> {
    let (count, stride) = (c.count, c.byte_stride);
    let malformed = |rc: i32| format!("the compressed stream is malformed (meshoptimizer's decoder returned {rc})");
    match c.mode {
        Mode::Attributes => {
            if stride == 0 || stride > 256 || !stride.is_multiple_of(4) {
                return Err(format!("byteStride {stride} must be a multiple of 4 from 4 to 256 for ATTRIBUTES"));
            }
            // u32 words, so that the filters see aligned 16-bit components.
            let mut words = vec![0u32; count * stride / 4];
            if count > 0 {
                // SAFETY: `words` holds count × stride bytes, the decoder writes exactly that many
                // and reads at most `encoded.len()` bytes; stride is as the decoder requires.
                let rc = unsafe {
                    meshopt::ffi::meshopt_decodeVertexBuffer(
                        words.as_mut_ptr().cast(),
                        count,
                        stride,
                        encoded.as_ptr(),
                        encoded.len(),
                    )
                };
                if rc != 0 {
                    return Err(malformed(rc));
                }
            }
            filter(c.filter, &mut words, count, stride)?;
            Ok(bytemuck::cast_slice(&words).to_vec())
        }
        Mode::Triangles | Mode::Indices => {
            if c.filter != Filter::None {
                return Err("a filter applies to ATTRIBUTES only".into());
            }
            if c.mode == Mode::Triangles && !count.is_multiple_of(3) {
                return Err(format!("count {count} is not a multiple of 3 for TRIANGLES"));
            }
            let triangles = c.mode == Mode::Triangles;
            let result = match stride {
                2 if triangles => {
                    meshopt::decode_index_buffer::<u16>(encoded, count).map(|v| bytemuck::cast_slice(&v).to_vec())
                }
                4 if triangles => {
                    meshopt::decode_index_buffer::<u32>(encoded, count).map(|v| bytemuck::cast_slice(&v).to_vec())
                }
                2 => meshopt::decode_index_sequence::<u16>(encoded, count).map(|v| bytemuck::cast_slice(&v).to_vec()),
                4 => meshopt::decode_index_sequence::<u32>(encoded, count).map(|v| bytemuck::cast_slice(&v).to_vec()),
                _ => return Err(format!("byteStride {stride} must be 2 or 4 for indices")),
            };
            result.map_err(|e| format!("the compressed stream is malformed ({e})"))
        }
    }
}

/// Applies the view's filter in place to `count` elements of `stride` bytes.
fn filter(filter: Filter, words: &mut [u32], count: usize, stride: usize) -> Result<(), String> {
    let ptr = words.as_mut_ptr().cast();
    // SAFETY (each call): `words` holds count × stride bytes, 4-byte aligned, and the stride
    // is one the filter accepts (checked just before).
    match filter {
        Filter::None => {}
        Filter::Octahedral => {
            if stride != 4 && stride != 8 {
                return Err(format!("byteStride {stride} must be 4 or 8 for the OCTAHEDRAL filter"));
            }
            unsafe { meshopt::ffi::meshopt_decodeFilterOct(ptr, count, stride) };
        }
        Filter::Quaternion => {
            if stride != 8 {
                return Err(format!("byteStride {stride} must be 8 for the QUATERNION filter"));
            }
            unsafe { meshopt::ffi::meshopt_decodeFilterQuat(ptr, count, stride) };
        }
        Filter::Exponential => unsafe { meshopt::ffi::meshopt_decodeFilterExp(ptr, count, stride) },
    }
    Ok(())
}
