//! The KTX2 decoder (KHR_texture_basisu) on arbitrary bytes: they are the one image of a textured
//! quad (a GLB's binary chunk after the quad's 140 bytes of `fuzz/resources/buffer.bin`), imported
//! and, where it imports, drawn by the CPU reference on a tiny view. Every input must give a scene
//! or an error, never a panic or a hang. Seeds: `fuzz/seeds-ktx2/` (ETC1S, UASTC with and without
//! Zstandard), so the fuzzer starts from streams that decode.
#![no_main]

use std::path::Path;

use halfway::{CpuRenderer, ImportOptions, View, ViewSpec, load_gltf_bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let quad = std::fs::read(resources.join("buffer.bin")).expect("fuzz/resources/buffer.bin");
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["KHR_texture_basisu"], "extensionsRequired": ["KHR_texture_basisu"],
        "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}}],
        "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}, "normalTexture": {{"index": 0}}}}],
        "textures": [{{"extensions": {{"KHR_texture_basisu": {{"source": 0}}}}}}],
        "images": [{{"bufferView": 4, "mimeType": "image/ktx2"}}],
        "buffers": [{{"byteLength": {total}}}],
        "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
          {{"buffer": 0, "byteOffset": 96, "byteLength": 32}}, {{"buffer": 0, "byteOffset": 128, "byteLength": 12}},
          {{"buffer": 0, "byteOffset": 140, "byteLength": {len}}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
          {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}}, {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
          {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        total = quad.len() + data.len(),
        len = data.len()
    );
    let glb = glb(json.as_bytes(), &[&quad[..], data].concat());
    let Ok(imported) = load_gltf_bytes(&glb, &resources.join("input.glb"), &ImportOptions::default()) else { return };
    let mut scene = imported.scene;
    let Ok(view) = View::resolve(&scene, &ViewSpec::default().with_size(Some((4, 4)))) else { return };
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let cpu = CpuRenderer::with_threads(1);
    let _ = cpu.prepare(&scene).and_then(|p| cpu.render(&p, &view));
});

/// A GLB of `json` and `bin`, each chunk padded to 4 bytes as the spec says.
fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |b: &[u8], with: u8| {
        let mut b = b.to_vec();
        b.resize(b.len().div_ceil(4) * 4, with);
        b
    };
    let (json, bin) = (pad(json, b' '), pad(bin, 0));
    let mut out = Vec::with_capacity(28 + json.len() + bin.len());
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(((28 + json.len() + bin.len()) as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}
