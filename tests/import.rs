//! glTF import: Khronos samples, the `extras.blinn_phong` forms of docs/shading.md, and bad input.

mod common;

use std::f32::consts::PI;
use std::path::{Path, PathBuf};

use base64::Engine;
use common::gltf_files::{Doc, QUAD_INDICES, QUAD_POSITIONS, QUAD_UVS, glb, quad_bytes, quad_doc, temp_dir, write};
use common::*;
use glam::{Mat4, Vec3};
use halfway::{
    Attenuation, ImportOptions, Imported, LightKind, Projection, SpecularModel, SpotCone, View, defaults, load_gltf,
};
use serde_json::{Value, json};

fn load(path: impl AsRef<Path>) -> Imported {
    load_gltf(path.as_ref(), &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(path: impl AsRef<Path>) -> String {
    match load_gltf(path.as_ref(), &ImportOptions::default()) {
        Ok(_) => panic!("{} imported, but should not", path.as_ref().display()),
        Err(e) => e.to_string(),
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-6
}

#[test]
fn box_in_three_containers_is_the_same_scene() {
    let gltf = load(sample!("Box/glTF/Box.gltf")).scene;
    assert_eq!(gltf, load(sample!("Box/glTF-Binary/Box.glb")).scene);
    assert_eq!(gltf, load(sample!("Box/glTF-Embedded/Box.gltf")).scene);
    assert_eq!(gltf.meshes.len(), 1);
    assert_eq!(gltf.triangle_count(), 12);
    // Material "Red": base 0.8, metallic 0, roughness 1 (default): k_d = 0.8 red, k_s = 0.04,
    // k_a = k_d + k_s = (0.84, 0.04, 0.04), n_s = clamp(2 − 2, 1, 1024) = 1.
    let m = &gltf.materials[0];
    assert_eq!(m.name.as_deref(), Some("Red"));
    assert!(close(m.k_d, Vec3::new(0.8, 0.0, 0.0)) && close(m.k_a, Vec3::new(0.84, 0.04, 0.04)));
    assert!(close(m.k_s, Vec3::splat(0.04)));
    assert_eq!(m.n_s, 1.0);
    // The parent's matrix (Z-up to Y-up) places the child's mesh.
    let expected =
        Mat4::from_cols_array(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(gltf.instances[0].world_from_model, expected);
    // No extras: the default ambient; no camera, no light in the file.
    assert_eq!(gltf.ambient, defaults::AMBIENT_WITHOUT_LIGHTS);
    assert!(gltf.cameras.is_empty() && gltf.lights.is_empty());
}

#[test]
fn interleaved_buffer_views_read_like_separate_ones() {
    let plain = load(sample!("Box/glTF/Box.gltf")).scene;
    let interleaved = load(sample!("BoxInterleaved/glTF/BoxInterleaved.gltf")).scene;
    assert_eq!(plain.meshes[0].positions, interleaved.meshes[0].positions);
    assert_eq!(plain.meshes[0].normals, interleaved.meshes[0].normals);
    assert_eq!(plain.meshes[0].indices, interleaved.meshes[0].indices);
}

#[test]
fn missing_normals_become_flat_ones() {
    // Triangle: POSITION only, indexed, no material: three vertices with the face normal +Z and
    // glTF's default material.
    for file in ["Triangle/glTF/Triangle.gltf", "TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf"] {
        let scene = load(sample!(file)).scene;
        let mesh = &scene.meshes[0];
        assert_eq!(mesh.indices, vec![0, 1, 2], "{file}");
        assert!(mesh.normals.iter().all(|&n| n == Vec3::Z), "{file}: {:?}", mesh.normals);
        assert_eq!(scene.materials[mesh.material], halfway::Material::default().named("glTF default"));
    }
}

#[test]
fn a_mesh_shared_by_two_nodes_is_imported_once() {
    let scene = load(sample!("SimpleMeshes/glTF/SimpleMeshes.gltf")).scene;
    assert_eq!(scene.meshes.len(), 1);
    assert_eq!(scene.instances.len(), 2);
    assert_eq!(scene.instances[1].world_from_model, Mat4::from_translation(Vec3::new(1.0, 0.0, 0.0)));
}

#[test]
fn the_default_scene_is_the_files_and_another_can_be_chosen() {
    // MultipleScenes says "scene": 1; scene 1 holds node 1 (mesh 1), scene 0 node 0 (mesh 0).
    let path = sample!("MultipleScenes/glTF/MultipleScenes.gltf");
    let default = load(&path).scene;
    let zero = load_gltf(&path, &ImportOptions::default().with_scene(Some("0".into()))).unwrap().scene;
    assert_eq!(default.instances.len(), 1);
    assert_ne!(default.meshes[0].positions, zero.meshes[0].positions);
    let err = load_gltf(&path, &ImportOptions::default().with_scene(Some("7".into()))).unwrap_err().to_string();
    assert!(err.contains("no scene '7'"), "{err}");
}

#[test]
fn sparse_accessors_replace_their_vertices() {
    // SimpleSparseAccessor: vertices 8, 10, 12 (at (1,1,0), (3,1,0), (5,1,0)) are replaced by
    // (1,2,0), (3,3,0), (5,4,0).
    let scene = load(sample!("SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf")).scene;
    let positions = &scene.meshes[0].positions;
    for p in [Vec3::new(1.0, 2.0, 0.0), Vec3::new(3.0, 3.0, 0.0), Vec3::new(5.0, 4.0, 0.0)] {
        assert!(positions.contains(&p), "{p} missing");
    }
    for p in [Vec3::new(1.0, 1.0, 0.0), Vec3::new(3.0, 1.0, 0.0), Vec3::new(5.0, 1.0, 0.0)] {
        assert!(!positions.contains(&p), "{p} was not replaced");
    }
}

#[test]
fn cameras_perspective_and_orthographic() {
    let scene = load(sample!("Cameras/glTF/Cameras.gltf")).scene;
    assert_eq!(scene.cameras.len(), 2);
    assert!(
        matches!(scene.cameras[0].projection, Projection::Perspective { yfov, aspect_ratio: Some(a), .. } if yfov == 0.7 && a == 1.0)
    );
    assert!(matches!(scene.cameras[1].projection, Projection::Orthographic { xmag: 1.0, ymag: 1.0, .. }));
    assert_eq!(scene.cameras[1].eye(), Vec3::new(0.5, 0.5, 3.0));
    assert!(scene.find_camera("1").is_some() && scene.find_camera("9").is_none());
    assert_eq!(scene.cameras[0].default_size(), (1024, 1024));
    // The Duck has a camera on a node.
    assert_eq!(load(sample!("Duck/glTF/Duck.gltf")).scene.cameras.len(), 1);
}

#[test]
fn khr_lights_punctual_lights() {
    // IridescenceSuzanne: one directional light, color 1, intensity 2: I_L = 2.
    let imported = load(sample!("IridescenceSuzanne/glTF/IridescenceSuzanne.gltf"));
    assert_eq!(imported.scene.lights.len(), 1);
    assert_eq!(imported.scene.lights[0].intensity, Vec3::splat(2.0));
    assert!(matches!(imported.scene.lights[0].kind, LightKind::Directional { .. }));
    assert!(imported.warnings.iter().any(|w| w.contains("KHR_materials_iridescence")), "{:?}", imported.warnings);
    // LightsPunctualLamp: five point lights, inverse-square unless the file says otherwise.
    let scene = load(sample!("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf")).scene;
    assert_eq!(scene.lights.len(), 5);
    for l in &scene.lights {
        assert!(matches!(l.kind, LightKind::Point { attenuation: Attenuation::INVERSE_SQUARE, .. }), "{l:?}");
    }
}

#[test]
fn lights_take_their_nodes_transform_and_point_down_its_minus_z() {
    // A spot on a node translated to (1, 2, 3) and turned −90° about X: −Z becomes −Y.
    let dir = temp_dir("light-node");
    let mut doc = quad_doc();
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "spot", "color": [1.0, 0.5, 0.25], "intensity": 4.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.4}, "range": 9.0}
    ]}});
    let s = (PI / 4.0).sin();
    doc["nodes"] = json!([{"mesh": 0}, {"translation": [1.0, 2.0, 3.0], "rotation": [-s, 0.0, 0.0, s], "extensions": {"KHR_lights_punctual": {"light": 0}}}]);
    doc["scenes"] = json!([{"nodes": [0, 1]}]);
    let scene = load(write(&dir, "spot.gltf", &doc)).scene;
    let light = &scene.lights[0];
    assert_eq!(light.intensity, Vec3::new(4.0, 2.0, 1.0));
    let LightKind::Spot { position, direction, attenuation, range, cone } = light.kind else { panic!("{light:?}") };
    assert!(close(position, Vec3::new(1.0, 2.0, 3.0)));
    assert!(close(direction, Vec3::NEG_Y), "{direction}");
    assert_eq!(attenuation, Attenuation::INVERSE_SQUARE);
    assert_eq!(range, Some(9.0));
    assert_eq!(cone, SpotCone::Smooth { inner: 0.2, outer: 0.4 });
}

#[test]
fn extras_blinn_phong_forms_of_shading_md() {
    let dir = temp_dir("extras");
    let mut doc = quad_doc();
    doc["materials"][0]["extras"] = json!({"blinn_phong": {"ke": [0.1, 0.2, 0.3], "kd": [0.5, 0.25, 0.125], "ks": [0.9, 0.9, 0.9], "ns": 64, "model": "phong"}});
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "point", "intensity": 1.0, "extras": {"blinn_phong": {"attenuation": [1.0, 0.5, 0.25]}}},
        {"type": "spot", "intensity": 1.0, "spot": {"outerConeAngle": 0.5}, "extras": {"blinn_phong": {"attenuation": [1, 0, 0], "exponent": 8}}}
    ]}});
    doc["nodes"] = json!([{"mesh": 0}, {"translation": [0.0, 0.0, 2.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}, {"extensions": {"KHR_lights_punctual": {"light": 1}}}]);
    doc["scenes"] = json!([{"nodes": [0, 1, 2], "extras": {"blinn_phong": {"ambient": [0.01, 0.02, 0.03]}}}]);
    let imported = load(write(&dir, "extras.gltf", &doc));
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let scene = imported.scene;
    let m = &scene.materials[0];
    assert_eq!(
        (m.k_e, m.k_d, m.k_s, m.n_s, m.model),
        (Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.5, 0.25, 0.125), Vec3::splat(0.9), 64.0, SpecularModel::Phong)
    );
    // ka is not stated, so it is converted from glTF's factors (base 1, metallic 0: k_a = 1),
    // while the stated kd, ks and ns win over the conversion (docs/shading.md).
    let mr = m.metallic_roughness.expect("still converted where not stated");
    assert_eq!(mr.stated, halfway::Stated { k_a: false, k_d: true, k_s: true, n_s: true });
    assert!(matches!(
        scene.lights[0].kind,
        LightKind::Point { attenuation: Attenuation { a: 1.0, b: 0.5, c: 0.25 }, .. }
    ));
    assert!(matches!(
        scene.lights[1].kind,
        LightKind::Spot { cone: SpotCone::Lecture { cutoff: 0.5, exponent: 8.0 }, .. }
    ));
    assert_eq!(scene.ambient, Vec3::new(0.01, 0.02, 0.03));

    // And through the renderer: the point light at (0, 0, 2) over P = 0, r = 2, N·L = 1:
    // diffuse = k_d / (1 + 1 + 1) = (0.5, 0.25, 0.125) / 3. Phong with V = L = +Z: R·V = 1, spec
    // = 1, so + k_s / 3 = 0.3. Plus k_e and k_a ⊙ I_La with the converted k_a = 1:
    // (0.01, 0.02, 0.03). The spot at the origin points down −Z, away from the quad: N·L = 0
    // there, so B = 0.
    let frame = render(&scene, &float_view(ortho_front(1.0), 1, 1));
    let expected =
        Vec3::new(0.1, 0.2, 0.3) + Vec3::new(0.01, 0.02, 0.03) + (Vec3::new(0.5, 0.25, 0.125) + Vec3::splat(0.9)) / 3.0;
    assert_rgb(&frame, 0, 0, expected.into());
}

#[test]
fn ill_formed_extras_are_errors_that_name_the_item() {
    let dir = temp_dir("bad-extras");
    let cases = [
        (json!({"blinn_phong": {"kd": [0.5, 0.5]}}), "kd must be an array of 3"),
        (json!({"blinn_phong": {"ks": [0.5, -0.1, 0.5]}}), "ks must be an array of 3 finite numbers >= 0"),
        (json!({"blinn_phong": {"ns": "shiny"}}), "ns must be a finite number"),
        (json!({"blinn_phong": {"model": "cook-torrance"}}), "model must be"),
        (json!({"blinn_phong": 3}), "must be an object"),
    ];
    for (extras, problem) in cases {
        let mut doc = quad_doc();
        doc["materials"][0]["extras"] = extras;
        let err = load_err(write(&dir, "bad.gltf", &doc));
        assert!(err.contains("material 0 \"white\"") && err.contains(problem), "{err}");
    }
    let mut doc = quad_doc();
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"name": "lamp", "type": "point", "extras": {"blinn_phong": {"attenuation": [0, 0, 0]}}}]}});
    doc["nodes"] = json!([{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}]);
    doc["scenes"] = json!([{"nodes": [0, 1]}]);
    let err = load_err(write(&dir, "zero.gltf", &doc));
    assert!(err.contains("light 0 \"lamp\"") && err.contains("all zero"), "{err}");
    // An unknown key is a warning, not silence.
    let mut doc = quad_doc();
    doc["materials"][0]["extras"] = json!({"blinn_phong": {"kd": [1, 1, 1], "shininess": 3}});
    let imported = load(write(&dir, "typo.gltf", &doc));
    assert!(imported.warnings.iter().any(|w| w.contains("shininess")), "{:?}", imported.warnings);
}

#[test]
fn unsupported_required_extensions_refuse_the_file() {
    // KHR_mesh_quantization is one the gltf crate refuses; halfway reads it.
    let dir = temp_dir("quantized");
    let mut doc = quad_doc();
    doc["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    doc["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
    assert!(load_gltf(write(&dir, "q.gltf", &doc), &ImportOptions::default()).is_ok());
    doc["extensionsRequired"] = json!(["EXT_made_up"]);
    let err = load_err(write(&dir, "made-up.gltf", &doc));
    assert!(err.contains("made-up.gltf") && err.contains("requires extension EXT_made_up"), "{err}");
    // KHR_texture_basisu is supported now (tests/ktx2.rs): requiring it refuses nothing.
    doc["extensionsRequired"] = json!(["KHR_texture_basisu"]);
    doc["extensionsUsed"] = json!(["KHR_texture_basisu"]);
    assert!(load_gltf(write(&dir, "basisu.gltf", &doc), &ImportOptions::default()).is_ok());
    // KHR_materials_unlit is supported now: UnlitTest imports, its materials unlit.
    let unlit = load(sample!("UnlitTest/glTF/UnlitTest.gltf")).scene;
    assert!(unlit.materials.iter().all(|m| m.unlit), "{:?}", unlit.materials);
}

#[test]
fn every_khronos_sample_imports_or_says_why_not() {
    // The renderer issue's bar: everything imports (with warnings for what is not drawn yet),
    // except files that require an extension halfway lacks, which are refused by name.
    let _ = sample!("");
    let files = common::sample_files();
    assert!(files.len() >= 54, "{} sample files", files.len());
    for file in files {
        match load_gltf(&file, &ImportOptions::default()) {
            Ok(imported) => assert!(imported.scene.triangle_count() > 0, "{}", file.display()),
            Err(e) => assert!(
                ["KHR_draco_mesh_compression"]
                    .iter()
                    .any(|ext| e.to_string().contains(&format!("requires extension {ext}"))),
                "{e}"
            ),
        }
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = temp_dir("bad-input");
    let quad = quad_doc();
    let mut cases: Vec<(PathBuf, &str)> = Vec::new();
    cases.push((dir.join("missing.gltf"), "cannot read the file"));
    std::fs::write(dir.join("noise.gltf"), [0x89, 0x50, 0x4e, 0x47, 1, 2, 3]).unwrap();
    cases.push((dir.join("noise.gltf"), "not a glTF file"));
    std::fs::write(dir.join("bad.json.gltf"), b"{\"asset\": {\"version\": \"2.0\"}, ").unwrap();
    cases.push((dir.join("bad.json.gltf"), "not a valid glTF file"));
    let whole = glb(
        &{
            let mut d = quad.clone();
            d["buffers"] = json!([{"byteLength": 108}]);
            d
        },
        &quad_bytes(),
    );
    std::fs::write(dir.join("truncated.glb"), &whole[..whole.len() - 40]).unwrap();
    cases.push((dir.join("truncated.glb"), "not a valid GLB file"));
    let mut d = quad.clone();
    d["buffers"] = json!([{"byteLength": 108, "uri": "nowhere.bin"}]);
    cases.push((write(&dir, "missing-bin.gltf", &d), "buffer 0: cannot read"));
    d["buffers"] = json!([{"byteLength": 108, "uri": "../outside.bin"}]);
    cases.push((write(&dir, "escape.gltf", &d), "leaves the glTF file's folder"));
    d["buffers"] = json!([{"byteLength": 108, "uri": "/etc/passwd"}]);
    cases.push((write(&dir, "absolute.gltf", &d), "is absolute"));
    let mut d = quad.clone();
    d["bufferViews"][0]["byteLength"] = json!(4000);
    cases.push((write(&dir, "view-past-buffer.gltf", &d), "bufferView 0 covers bytes 0..4000"));
    let mut d = quad.clone();
    d["accessors"][0]["count"] = json!(4_000_000_000u64);
    cases.push((write(&dir, "absurd-count.gltf", &d), "past the end of its 48 byte bufferView"));
    let mut d = quad.clone();
    d["accessors"][2]["byteOffset"] = json!(2);
    d["accessors"][2]["count"] = json!(6);
    cases.push((write(&dir, "index-past-view.gltf", &d), "index accessor 2 needs 6 elements"));
    let mut bytes = quad_bytes();
    bytes[96..98].copy_from_slice(&9u16.to_le_bytes());
    let mut d = quad.clone();
    d["buffers"] = json!([{"byteLength": 108, "uri": "quad.bin"}]);
    std::fs::write(dir.join("quad.bin"), &bytes).unwrap();
    cases.push((write(&dir, "index-past-vertices.gltf", &d), "index 0 is 9, past the 4 vertices"));
    let mut bytes = quad_bytes();
    bytes[0..4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(dir.join("nan.bin"), &bytes).unwrap();
    d["buffers"] = json!([{"byteLength": 108, "uri": "nan.bin"}]);
    cases.push((write(&dir, "nan.gltf", &d), "POSITION 0 is not finite"));
    let mut d = quad.clone();
    d["meshes"][0]["primitives"][0]["material"] = json!(5);
    cases.push((write(&dir, "bad-index.gltf", &d), "invalid glTF"));
    // Indices the gltf crate's own validation would follow without a bounds check.
    let mut d = quad.clone();
    d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(255);
    cases.push((
        write(&dir, "position-past-accessors.gltf", &d),
        "meshes[0].primitives[0].attributes.POSITION names accessor 255, but the file has 3 accessors",
    ));
    let mut d = quad.clone();
    d.as_object_mut().unwrap().remove("accessors");
    cases.push((write(&dir, "no-accessors.gltf", &d), "names accessor 0, but the file has 0 accessors"));
    // A data URI of multi-byte characters (its message quotes the start, on a character boundary).
    let mut d = quad.clone();
    d["buffers"][0]["uri"] = json!("data:é€𝄞 and more than forty characters of multi-byte text ✓✓✓;plain,AAAA");
    cases.push((write(&dir, "data-uri-multibyte.gltf", &d), "is not base64-encoded"));
    // Zeros from nothing: an accessor with no bufferView may not ask for more than the file has.
    let mut d = quad.clone();
    d["accessors"][0] = json!({"componentType": 5126, "count": 100_000_000, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0],
        "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}}});
    cases.push((
        write(&dir, "unbacked-count.gltf", &d),
        "accessor 0 has count 100000000 and no bufferView; more than 65536",
    ));
    let mut d = quad.clone();
    d["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    cases.push((write(&dir, "cycle.gltf", &d), "reached twice"));
    // Images: undecodable bytes, a decompression bomb, a URI that leaves the folder, a missing file.
    let textured = |image: Value| {
        let mut d = quad.clone();
        d["images"] = json!([image]);
        d["textures"] = json!([{"source": 0}]);
        d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({"index": 0});
        d
    };
    let junk = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(b"\x89PNG\r\n\x1a\nnot really")
    );
    cases.push((write(&dir, "bad-image.gltf", &textured(json!({"uri": junk}))), "image 0 cannot be read"));
    let bomb = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png_header(100_000, 100_000))
    );
    cases.push((write(&dir, "image-bomb.gltf", &textured(json!({"uri": bomb}))), "images must be 1 to 16384 pixels"));
    // A decompression bomb within the hard limit: refused on its header, before any decoding.
    let bomb =
        format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(png_header(16384, 16384)));
    cases.push((
        write(&dir, "texture-bomb.gltf", &textured(json!({"uri": bomb}))),
        "image 0 is 16384x16384, more than twice the texture budget of 4096 texels per side; refused before decoding",
    ));
    cases.push((
        write(&dir, "image-neither.gltf", &textured(json!({"name": "nothing"}))),
        "images[0] must have exactly one of uri and bufferView",
    ));
    cases.push((
        write(&dir, "image-view-no-mime.gltf", &textured(json!({"bufferView": 0}))),
        "images[0] has a bufferView but no mimeType",
    ));
    let gif = format!(
        "data:image/gif;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(b"GIF89a\x01\x00\x01\x00")
    );
    cases.push((write(&dir, "gif.gltf", &textured(json!({"uri": gif}))), "neither PNG nor JPEG"));
    cases.push((
        write(&dir, "image-escape.gltf", &textured(json!({"uri": "../../etc/x.png"}))),
        "leaves the glTF file's folder",
    ));
    cases.push((write(&dir, "image-missing.gltf", &textured(json!({"uri": "nowhere.png"}))), "image 0: cannot read"));
    let mut d = textured(json!({"uri": "x.png"}));
    d["textures"] = json!([{"source": 3}]);
    cases.push((write(&dir, "texture-bad-source.gltf", &d), "invalid glTF"));
    // Containers and JSON.
    std::fs::write(dir.join("empty.gltf"), b"").unwrap();
    cases.push((dir.join("empty.gltf"), "not a valid glTF file"));
    std::fs::write(dir.join("array.gltf"), b"[1, 2, 3]").unwrap();
    cases.push((dir.join("array.gltf"), "not a valid glTF file"));
    let mut v1 = glb(&quad, &quad_bytes());
    v1[4..8].copy_from_slice(&1u32.to_le_bytes());
    std::fs::write(dir.join("glb-version-1.glb"), &v1).unwrap();
    cases.push((dir.join("glb-version-1.glb"), "not a valid GLB file"));
    let mut long = glb(&quad, &quad_bytes());
    long[12..16].copy_from_slice(&1_000_000u32.to_le_bytes());
    std::fs::write(dir.join("glb-chunk-past-end.glb"), &long).unwrap();
    cases.push((dir.join("glb-chunk-past-end.glb"), "not a valid GLB file"));
    let mut d = quad.clone();
    d["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@");
    cases.push((write(&dir, "bad-base64.gltf", &d), "not valid base64"));
    let mut d = quad.clone();
    d["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode([0u8; 20])
    ));
    cases.push((write(&dir, "short-buffer.gltf", &d), "declares byteLength 108 but its data has 20 bytes"));
    // Accessors.
    let mut d = quad.clone();
    d["bufferViews"][0]["byteStride"] = json!(4);
    cases.push((write(&dir, "stride-too-small.gltf", &d), "byteStride 4 is smaller than its 12 byte elements"));
    let mut d = quad.clone();
    d["accessors"][0]["type"] = json!("VEC2");
    cases.push((write(&dir, "position-vec2.gltf", &d), "expected one of [Vec3]"));
    let mut d = quad.clone();
    d["accessors"][2]["componentType"] = json!(5126);
    d["accessors"][2]["count"] = json!(3);
    cases.push((write(&dir, "float-indices.gltf", &d), "must be SCALAR of unsigned byte, short or int"));
    let mut d = quad.clone();
    // Bytes 2..4 of the buffer hold the high half of −2.0f32: the index 0xC000 = 49152.
    d["bufferViews"].as_array_mut().unwrap().push(json!({"buffer": 0, "byteOffset": 2, "byteLength": 2}));
    d["accessors"][0]["sparse"] =
        json!({"count": 1, "indices": {"bufferView": 3, "componentType": 5123}, "values": {"bufferView": 0}});
    cases.push((write(&dir, "sparse-index-past-count.gltf", &d), "sparse indices: index 0 is"));
    let mut d = quad.clone();
    d["accessors"][0] = json!({"componentType": 5126, "count": 4_000_000_000u64, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0],
        "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}}});
    cases.push((write(&dir, "sparse-absurd-count.gltf", &d), "no bufferView; more than"));
    // Cameras, lights, nodes.
    let mut d = quad.clone();
    d["cameras"] = json!([{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 2.0, "zfar": 1.0}}]);
    d["nodes"] = json!([{"mesh": 0}, {"camera": 0}]);
    d["scenes"] = json!([{"nodes": [0, 1]}]);
    cases.push((write(&dir, "camera-far-before-near.gltf", &d), "camera 0: zfar 1 must be finite and > znear 2"));
    let mut d = quad.clone();
    d["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    d["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "spot", "spot": {"innerConeAngle": 0.1, "outerConeAngle": 2.5}}]}});
    d["nodes"] = json!([{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}]);
    d["scenes"] = json!([{"nodes": [0, 1]}]);
    cases.push((write(&dir, "spot-too-wide.gltf", &d), "π/2"));
    let mut d = quad.clone();
    d["nodes"] = json!([{"mesh": 0, "translation": [1e39, 0, 0]}]);
    cases.push((write(&dir, "infinite-translation.gltf", &d), "not finite"));
    let mut d = quad.clone();
    d["nodes"] = json!([{"mesh": 0, "rotation": [0, 0, 0, 0]}]);
    cases.push((write(&dir, "zero-quaternion.gltf", &d), "not a usable quaternion"));
    assert!(cases.len() >= 30, "{} malformed files", cases.len());
    for (path, problem) in cases {
        let err = load_err(&path);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(err.contains(&name), "the error names the file: {err}");
        assert!(err.contains(problem), "{name}: expected '{problem}' in: {err}");
    }
    // Files that are odd but valid glTF render: a node chain 20,000 deep, zero-length normals.
    let mut d = quad.clone();
    let mut nodes: Vec<Value> = (0..20_000).map(|i| json!({"children": [i + 1]})).collect();
    nodes.push(json!({"mesh": 0}));
    d["nodes"] = Value::Array(nodes);
    let deep = load(write(&dir, "deep.gltf", &d));
    assert_eq!(deep.nodes, 20_001);
    let mut bytes = quad_bytes();
    bytes[48..60].copy_from_slice(&[0; 12]);
    std::fs::write(dir.join("zero-normal.bin"), &bytes).unwrap();
    let mut d = quad.clone();
    d["buffers"] = json!([{"byteLength": 108, "uri": "zero-normal.bin"}]);
    let repaired = load(write(&dir, "zero-normal.gltf", &d));
    assert!(repaired.warnings.iter().any(|w| w.contains("1 zero-length")), "{:?}", repaired.warnings);
    assert_eq!(repaired.scene.meshes[0].normals[0], Vec3::Z);
    // With permission, a URI may reach outside the folder.
    let outside = dir.parent().unwrap().join(format!("halfway-outside-{}.bin", std::process::id()));
    std::fs::write(&outside, quad_bytes()).unwrap();
    let mut d = quad.clone();
    d["buffers"] = json!([{"byteLength": 108, "uri": format!("../halfway-outside-{}.bin", std::process::id())}]);
    let path = write(&dir, "allowed.gltf", &d);
    let (allowed, confined) = (
        load_gltf(&path, &ImportOptions::default().with_allow_outside(true)),
        load_gltf(&path, &ImportOptions::default()),
    );
    // Beside the temporary folders, not in one: removed here, before the assertions.
    std::fs::remove_file(&outside).unwrap();
    assert!(allowed.is_ok());
    assert!(confined.is_err());
}

#[test]
fn budgets_bound_what_a_small_file_can_take() {
    let dir = temp_dir("budgets");
    // An 8192×2 texture of black and white columns, twice the default budget of 4096: decoded,
    // then halved to 4096×1 with a warning. Each pair of sRGB texels 0 and 255 averages to linear
    // 0.5, sRGB byte 188 (0.5 → 0.7354 → 187.5, rounded as the mips are).
    let mut doc = Doc::new();
    let columns: Vec<u8> = (0..8192 * 2).flat_map(|i| if i % 2 == 0 { [0, 0, 0, 255] } else { [255; 4] }).collect();
    let texture = doc.texture(8192, 2, &columns, json!({}));
    let m = doc.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": texture}}}));
    let position = doc.floats(&QUAD_POSITIONS, 3);
    let uv = doc.floats(&QUAD_UVS, 2);
    let indices = doc.indices(&QUAD_INDICES);
    let mesh =
        doc.mesh(json!({"attributes": {"POSITION": position, "TEXCOORD_0": uv}, "indices": indices, "material": m}));
    doc.node(json!({"mesh": mesh}));
    let path = write(&dir, "wide.gltf", &doc.finish());
    let imported = load(&path);
    let t = &imported.scene.textures[0];
    assert_eq!((t.width, t.height), (4096, 1));
    assert_eq!(&t.levels[0][..8], &[188, 188, 188, 255, 188, 188, 188, 255]);
    assert!(
        imported.warnings.iter().any(|w| w.contains("image 0: 8192x2 is larger than the texture budget of 4096")),
        "{:?}",
        imported.warnings
    );
    // A looser budget keeps it whole; one less than half its size refuses it before decoding.
    let with = |max| load_gltf(&path, &ImportOptions::default().with_max_texture_size(max));
    assert_eq!(with(8192).unwrap().scene.textures[0].width, 8192);
    let err = with(2047).unwrap_err().to_string();
    assert!(err.contains("image 0 is 8192x2, more than twice the texture budget of 2047"), "{err}");
    // The budget of decoded bytes over all images, checked on the headers.
    let mut options = ImportOptions::default();
    options.max_texture_bytes = 65535;
    let err = load_gltf(&path, &options).unwrap_err().to_string();
    assert!(
        err.contains("wide.gltf")
            && err.contains("would take 65536 bytes decoded, more than the budget of 65535 bytes"),
        "{err}"
    );
    // The budget of triangles over all instances.
    let mut options = ImportOptions::default();
    options.max_triangles = 1;
    let err = load_gltf(&path, &options).unwrap_err().to_string();
    assert!(err.contains("the scene draws 2 triangles over its instances, more than the budget of 1"), "{err}");
}

/// A PNG signature and IHDR chunk claiming `width × height` RGBA8, then an empty IDAT and IEND:
/// a decoder that trusted the header would allocate width × height × 4 bytes.
fn png_header(width: u32, height: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = 0xffff_ffffu32;
        for &b in bytes {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 { 0xedb8_8320 ^ (crc >> 1) } else { crc >> 1 };
            }
        }
        !crc
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(data);
        out.extend(&body);
        out.extend(crc32(&body).to_be_bytes());
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend(width.to_be_bytes());
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &[]);
    chunk(&mut out, b"IEND", &[]);
    out
}

#[test]
fn a_glb_of_our_own_renders_its_hand_computed_pixel() {
    // The quad in a GLB, lit by a directional light along −Z from the file: k_d = 1 × (1 − 0) = 1,
    // N·L = 1, I_La 0 (stated): I = 1 + k_s spec; k_s = 0.04, Blinn H = +Z, spec = 1: 1.04.
    let dir = temp_dir("glb");
    let mut doc = quad_doc();
    doc["buffers"] = json!([{"byteLength": 108}]);
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 1.0}]}});
    doc["nodes"] = json!([{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}]);
    doc["scenes"] = json!([{"nodes": [0, 1], "extras": {"blinn_phong": {"ambient": [0, 0, 0]}}}]);
    let path = dir.join("quad.glb");
    std::fs::write(&path, glb(&doc, &quad_bytes())).unwrap();
    let scene = load(&path).scene;
    let frame = render(&scene, &float_view(ortho_front(1.0), 1, 1));
    assert_rgb(&frame, 0, 0, [1.04; 3]);
    let _ = View::new(ortho_front(1.0), 1, 1);
}
