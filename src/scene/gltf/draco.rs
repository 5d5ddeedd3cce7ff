//! KHR_draco_mesh_compression: a primitive's geometry as one Draco bitstream (edgebreaker or
//! sequential, quantized or not), decoded by `draco-core` (a Rust port of Google's Draco 1.5.7
//! decoder, checked against it stream for stream) into the values of the primitive's accessors,
//! which in such a file have no bufferView of their own. The importer then reads those values
//! where it would have read the accessors.

use std::collections::HashMap;

use draco_core::mesh_decoder::MeshDecoder;
use draco_core::{DataType, DecodeLimits, DecoderBuffer, FaceIndex, Mesh};

/// The extension's name.
pub const EXTENSION: &str = "KHR_draco_mesh_compression";

/// A primitive's decoded geometry.
pub struct Decoded {
    /// By accessor index: the values as f32 (normalized where the accessor says) and the
    /// components per element.
    pub values: HashMap<usize, (Vec<f32>, usize)>,
    /// The triangle list.
    pub indices: Vec<u32>,
    /// The decoded vertex count.
    pub points: usize,
}

/// The largest value an unsigned or signed integer of `ty` holds, for normalization.
fn normalizer(ty: DataType) -> Option<f32> {
    match ty {
        DataType::Uint8 => Some(u8::MAX as f32),
        DataType::Int8 => Some(i8::MAX as f32),
        DataType::Uint16 => Some(u16::MAX as f32),
        DataType::Int16 => Some(i16::MAX as f32),
        _ => None,
    }
}

/// Decodes `primitive`'s Draco stream, if it has one. `max_bytes` bounds the decoded values.
pub fn decode(
    doc: &gltf::Document,
    primitive: &gltf::Primitive,
    buffers: &[Vec<u8>],
    max_bytes: u64,
) -> Result<Option<Decoded>, String> {
    let Some(ext) = primitive.extension_value(EXTENSION) else { return Ok(None) };
    let view = ext
        .get("bufferView")
        .and_then(serde_json::Value::as_u64)
        .ok_or_else(|| format!("{EXTENSION} has no bufferView"))? as usize;
    let attributes = ext
        .get("attributes")
        .and_then(serde_json::Value::as_object)
        .ok_or_else(|| format!("{EXTENSION} has no attributes"))?;
    let bytes = stream_bytes(doc, view, buffers)?;

    let mut limits = DecodeLimits::default();
    limits.max_decoded_bytes = limits.max_decoded_bytes.min(max_bytes);
    let mut buffer = DecoderBuffer::new(bytes).with_limits(limits);
    let mut mesh = Mesh::new();
    MeshDecoder::new()
        .decode(&mut buffer, &mut mesh)
        .map_err(|e| format!("{EXTENSION}: the stream does not decode: {e}"))?;
    let points = mesh.num_points();

    let mut values = HashMap::new();
    for (semantic, accessor) in primitive.attributes() {
        let name = semantic.to_string();
        let Some(id) = attributes.get(&name).and_then(serde_json::Value::as_u64) else {
            // An attribute outside the stream: glTF allows it, with its own bufferView.
            continue;
        };
        let attribute = mesh
            .attribute_by_unique_id(id as u32)
            .ok_or_else(|| format!("{EXTENSION}: {name} names Draco attribute {id}, which the stream lacks"))?;
        let components = accessor.dimensions().multiplicity();
        let mut v = attribute.read_f32s(points, components);
        // Integer attributes come out as their integers; glTF's normalized ones (and COLOR_n's,
        // always) map to [0, 1] or [-1, 1].
        let normalized = accessor.normalized() || matches!(semantic, gltf::Semantic::Colors(_));
        if normalized && let Some(max) = normalizer(attribute.data_type()) {
            v.iter_mut().for_each(|x| *x = (*x / max).max(-1.0));
        }
        values.insert(accessor.index(), (v, components));
    }
    let mut indices = Vec::with_capacity(mesh.num_faces() * 3);
    for f in 0..mesh.num_faces() {
        let face = mesh.face(FaceIndex(f as u32));
        indices.extend(face.iter().map(|p| p.0));
    }
    if let Some(i) = indices.iter().find(|&&i| i as usize >= points) {
        return Err(format!("{EXTENSION}: index {i} is past the {points} decoded vertices"));
    }
    Ok(Some(Decoded { values, indices, points }))
}

/// The bytes of the stream's bufferView, range-checked.
fn stream_bytes<'b>(doc: &gltf::Document, view: usize, buffers: &'b [Vec<u8>]) -> Result<&'b [u8], String> {
    let v = doc
        .views()
        .nth(view)
        .ok_or_else(|| format!("{EXTENSION}: bufferView {view} does not exist ({} views)", doc.views().len()))?;
    super::accessor::view_bytes(&v, buffers).map_err(|e| format!("{EXTENSION}: {e}"))
}
