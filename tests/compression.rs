//! Compressed geometry: EXT_meshopt_compression files (made from the Khronos samples by
//! gltfpack; see `tests/data/meshopt/README.md`) and the Khronos samples' own
//! KHR_draco_mesh_compression variants decode to their originals' geometry and render like
//! them; a malformed stream is a clear error.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use glam::Vec3;
use halfway::golden::{compare, gpu_vs_reference_sampled};
use halfway::{
    ColorFormat, Frame, ImportOptions, Imported, Scene, View, ViewSpec, defaults, load_gltf, load_gltf_bytes,
};
use serde_json::{Value, json};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshopt").join(name)
}

fn import(path: &Path) -> Imported {
    load_gltf(path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Every vertex of every instance in world space, sorted, for comparing geometry whatever the
/// vertex order and node structure.
fn world_points(scene: &Scene) -> Vec<[f32; 3]> {
    let mut points: Vec<[f32; 3]> = scene
        .instances
        .iter()
        .flat_map(|i| scene.meshes[i.mesh].positions.iter().map(|p| i.world_from_model.transform_point3(*p).to_array()))
        .collect();
    points.sort_by(|a, b| a.partial_cmp(b).unwrap());
    points.dedup();
    points
}

/// `scene` through `view` with the headlight, on the GPU.
fn picture(mut scene: Scene, view: &View) -> Frame {
    defaults::light_if_unlit(&mut scene, &view.camera);
    render_gpu(&scene, view)
}

fn alpha_mask(frame: &Frame) -> Vec<bool> {
    frame.to_rgba8(ColorFormat::Srgb8).chunks_exact(4).map(|p| p[3] > 0).collect()
}

#[test]
fn a_float_meshopt_file_decodes_to_the_originals_vertices() {
    // gltfpack -c -noq: compressed but not quantized, so decoding is exact.
    let original = sample!("Box/glTF/Box.gltf");
    let (packed, original) = (import(&data("Box.meshopt.glb")), import(&original));
    assert_eq!(packed.compression, ["mesh 0 primitive 0: EXT_meshopt_compression"]);
    let (a, b) = (world_points(&packed.scene), world_points(&original.scene));
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(&b) {
        assert!((Vec3::from(*p) - Vec3::from(*q)).abs().max_element() < 1e-5, "{p:?} against {q:?}");
    }
    assert_eq!(packed.scene.triangle_count(), original.scene.triangle_count());
    // And the pictures agree within the verification tolerance.
    let view = View::resolve(&original.scene, &ViewSpec::default().with_size(Some((128, 128)))).unwrap();
    let report = compare(
        &picture(packed.scene, &view),
        &picture(original.scene, &view),
        &gpu_vs_reference_sampled(ColorFormat::Srgb8, false, 1),
    )
    .unwrap();
    assert!(report.passed(), "{report}");
}

#[test]
fn quantized_and_filtered_meshopt_files_render_like_their_originals() {
    // gltfpack -cc: 16-bit positions (RiggedSimple's with -vpf: floats through the EXPONENTIAL
    // filter), 8-bit OCTAHEDRAL normals, QUATERNION-filtered animation rotations, compressed
    // skin weights and morph targets. Quantization moves vertices by up to 2^-16 of the model's
    // extent, so silhouettes may differ by an edge pixel and shading by a level or two: held to
    // 0.5% of the covered pixels and a mean error under one level.
    for (packed, original, time) in [
        ("RiggedSimple.meshopt-vpf.glb", "RiggedSimple/glTF/RiggedSimple.gltf", 1.2),
        ("AnimatedMorphCube.meshopt.glb", "AnimatedMorphCube/glTF/AnimatedMorphCube.gltf", 1.5),
    ] {
        let original = sample!(original);
        let (packed, original) = (import(&data(packed)), import(&original));
        assert!(!packed.compression.is_empty());
        let mut a = packed.scene.clone();
        packed.motion.pose(&mut a, Some(0), time).unwrap();
        let mut b = original.scene.clone();
        original.motion.pose(&mut b, Some(0), time).unwrap();
        let view = View::resolve(&b, &ViewSpec::default().with_size(Some((256, 256)))).unwrap();
        let (fa, fb) = (picture(a, &view), picture(b, &view));
        let (ma, mb) = (alpha_mask(&fa), alpha_mask(&fb));
        let covered = mb.iter().filter(|&&m| m).count();
        let differ = ma.iter().zip(&mb).filter(|(x, y)| x != y).count();
        assert!(covered > 1000, "{}: the original covers only {covered} pixels", original.scene.meshes.len());
        assert!(differ * 200 <= covered, "{differ} of {covered} silhouette pixels differ at {time} s");
        let (ra, rb) = (fa.to_rgba8(ColorFormat::Srgb8), fb.to_rgba8(ColorFormat::Srgb8));
        let mean = ra.iter().zip(&rb).map(|(x, y)| x.abs_diff(*y) as f64).sum::<f64>() / ra.len() as f64;
        eprintln!("{time} s: {differ} of {covered} silhouette pixels differ, mean error {mean:.3} levels");
        assert!(mean < 1.0, "mean error {mean:.3} levels at {time} s");
    }
}

/// The GLB's JSON and binary chunk.
fn split(bytes: &[u8]) -> (Value, Vec<u8>) {
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    let bin_at = 20 + len + 8;
    (json, bytes[bin_at..].to_vec())
}

/// The EXT_meshopt_compression object of bufferView `v`.
fn ext(doc: &mut Value, v: usize) -> &mut Value {
    &mut doc["bufferViews"][v]["extensions"]["EXT_meshopt_compression"]
}

fn reimport(doc: &Value, bin: &[u8]) -> Result<Imported, String> {
    let bytes = gltf_files::glb(doc, bin);
    load_gltf_bytes(&bytes, Path::new("mutated.glb"), &ImportOptions::default()).map_err(|e| e.to_string())
}

#[test]
fn malformed_meshopt_data_is_a_clear_error() {
    let (doc, bin) = split(&std::fs::read(data("Box.meshopt.glb")).unwrap());
    assert!(reimport(&doc, &bin).is_ok());
    let compressed = |doc: &Value| {
        doc["bufferViews"]
            .as_array()
            .unwrap()
            .iter()
            .position(|v| v["extensions"]["EXT_meshopt_compression"]["mode"] == "ATTRIBUTES")
            .unwrap()
    };
    let v = compressed(&doc);

    // A stream cut short: meshoptimizer's decoder refuses it.
    let mut cut = doc.clone();
    let length = ext(&mut cut, v)["byteLength"].as_u64().unwrap();
    ext(&mut cut, v)["byteLength"] = json!(length / 2);
    let e = reimport(&cut, &bin).unwrap_err();
    assert!(
        e.contains(&format!("bufferView {v} (EXT_meshopt_compression): the compressed stream is malformed")),
        "{e}"
    );

    // A stride the decoder would assert on.
    let mut odd = doc.clone();
    ext(&mut odd, v)["byteStride"] = json!(6);
    let e = reimport(&odd, &bin).unwrap_err();
    assert!(e.contains("byteStride 6 must be a multiple of 4"), "{e}");

    // More elements than the view holds.
    let mut many = doc.clone();
    ext(&mut many, v)["count"] = json!(1_000_000_000u64);
    let e = reimport(&many, &bin).unwrap_err();
    assert!(e.contains("do not fit the view's"), "{e}");

    // A filter on indices, an unknown mode, and a source range outside the buffer.
    let mut filtered = doc.clone();
    let t = doc["bufferViews"]
        .as_array()
        .unwrap()
        .iter()
        .position(|v| v["extensions"]["EXT_meshopt_compression"]["mode"] == "TRIANGLES")
        .unwrap();
    filtered["bufferViews"][t]["extensions"]["EXT_meshopt_compression"]["filter"] = json!("OCTAHEDRAL");
    assert!(reimport(&filtered, &bin).unwrap_err().contains("a filter applies to ATTRIBUTES only"));
    let mut mode = doc.clone();
    ext(&mut mode, v)["mode"] = json!("TRIANGLE_FANS");
    assert!(reimport(&mode, &bin).unwrap_err().contains("bufferView"));
    let mut outside = doc.clone();
    ext(&mut outside, v)["byteOffset"] = json!(1u64 << 40);
    assert!(reimport(&outside, &bin).unwrap_err().contains("are outside buffer"));
}

/// How far two pictures of twins differ: silhouette pixels that differ, pixels covered, and the
/// mean 8-bit error.
fn twin_difference(a: &Frame, b: &Frame) -> (usize, usize, f64) {
    let (ma, mb) = (alpha_mask(a), alpha_mask(b));
    let covered = mb.iter().filter(|&&m| m).count();
    let differ = ma.iter().zip(&mb).filter(|(x, y)| x != y).count();
    let (ra, rb) = (a.to_rgba8(ColorFormat::Srgb8), b.to_rgba8(ColorFormat::Srgb8));
    let mean = ra.iter().zip(&rb).map(|(x, y)| x.abs_diff(*y) as f64).sum::<f64>() / ra.len() as f64;
    (differ, covered, mean)
}

#[test]
fn the_draco_variants_render_like_their_originals() {
    // The Khronos samples' glTF-Draco variants (quantized positions, normals, UVs, joints and
    // weights; MorphPrimitivesTest's morph targets stay uncompressed beside the stream), posed
    // at 0.7 s of their first animation where they have one, against the plain glTF. Held as
    // the meshopt twins are: 0.5% of the covered pixels and a mean under one level.
    for name in ["Box", "Duck", "Avocado", "CesiumMan", "CesiumMilkTruck", "RiggedSimple", "MorphPrimitivesTest"] {
        let original = sample!(&format!("{name}/glTF/{name}.gltf"));
        let packed = sample!(&format!("{name}/glTF-Draco/{name}.gltf"));
        let (packed, original) = (import(&packed), import(&original));
        assert!(
            !packed.compression.is_empty()
                && packed.compression.iter().all(|c| c.contains("KHR_draco_mesh_compression")),
            "{name}: {:?}",
            packed.compression
        );
        let pose = |imported: &Imported| {
            let mut scene = imported.scene.clone();
            let first = (!imported.motion.animations().is_empty()).then_some(0);
            imported.motion.pose(&mut scene, first, 0.7).unwrap();
            scene
        };
        let (a, b) = (pose(&packed), pose(&original));
        assert_eq!(a.triangle_count(), b.triangle_count(), "{name}");
        let view = View::resolve(&b, &ViewSpec::default().with_size(Some((200, 200)))).unwrap();
        let (differ, covered, mean) = twin_difference(&picture(a, &view), &picture(b, &view));
        eprintln!("{name}: {differ} of {covered} silhouette pixels differ, mean error {mean:.3} levels");
        assert!(covered > 1000, "{name}: the original covers only {covered} pixels");
        assert!(differ * 200 <= covered, "{name}: {differ} of {covered} silhouette pixels differ");
        assert!(mean < 1.0, "{name}: mean error {mean:.3} levels");
    }
}

#[test]
fn a_draco_box_decodes_to_the_boxs_vertices() {
    // Box's corners (±0.5) lie on the Draco quantization grid of its unit extent, so decoding
    // and dequantizing must give them back to within 1/2^14 (a bound finer than the encoder's
    // position step, so it checks the dequantization, not only the shape); as many of them.
    let (packed, original) = (import(&sample!("Box/glTF-Draco/Box.gltf")), import(&sample!("Box/glTF/Box.gltf")));
    let (a, b) = (world_points(&packed.scene), world_points(&original.scene));
    assert_eq!(a.len(), b.len());
    for p in &a {
        let near = b.iter().map(|q| (Vec3::from(*p) - Vec3::from(*q)).abs().max_element()).fold(f32::MAX, f32::min);
        assert!(near <= 1.0 / 16384.0 + 1e-6, "{p:?} is {near} from every original vertex");
    }
}

#[test]
fn a_malformed_draco_stream_is_a_clear_error() {
    let original = sample!("Box/glTF-Draco/Box.gltf");
    let folder = original.parent().unwrap();
    let doc: Value = serde_json::from_slice(&std::fs::read(&original).unwrap()).unwrap();
    let view = doc["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"]
        .as_u64()
        .unwrap() as usize;
    let load = |doc: &Value| {
        load_gltf_bytes(&serde_json::to_vec(doc).unwrap(), &folder.join("mutated.gltf"), &ImportOptions::default())
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert!(load(&doc).is_ok());
    // The stream cut in half.
    let mut cut = doc.clone();
    let length = cut["bufferViews"][view]["byteLength"].as_u64().unwrap();
    cut["bufferViews"][view]["byteLength"] = json!(length / 2);
    let e = load(&cut).unwrap_err();
    assert!(e.contains("mesh 0 \"Mesh\" primitive 0: KHR_draco_mesh_compression: the stream does not decode"), "{e}");
    // The stream starting in the wrong place.
    let mut shifted = doc.clone();
    let offset = shifted["bufferViews"][view]["byteOffset"].as_u64().unwrap_or(0);
    shifted["bufferViews"][view]["byteOffset"] = json!(offset + 4);
    shifted["bufferViews"][view]["byteLength"] = json!(length - 4);
    assert!(load(&shifted).unwrap_err().contains("KHR_draco_mesh_compression"));
    // An attribute id the stream does not have.
    let mut missing = doc.clone();
    missing["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["attributes"]["NORMAL"] =
        json!(9);
    assert!(load(&missing).unwrap_err().contains("NORMAL names Draco attribute 9, which the stream lacks"));
}
