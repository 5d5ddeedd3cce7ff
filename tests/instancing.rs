//! EXT_mesh_gpu_instancing: instances placed where the arithmetic says (T · R · S under the
//! node's transform) on both renderers, each with its own id in the instance AOV; an animated
//! node carrying its instances; SimpleInstancing against the same file with its instances
//! written out as plain nodes; and malformed instancing as clear errors.

mod common;

use common::gltf_files::*;
use common::*;
use glam::{Mat4, Quat, Vec3};
use halfway::{Aov, AovFrame, CpuRenderer, ImportOptions, Imported, Projection, Renderer, Scene, View, load_gltf};
use serde_json::{Value, json};

fn import(name: &str, doc: Value) -> Result<Imported, String> {
    let dir = temp_dir(&format!("instancing-{name}"));
    let imported = load_gltf(write(&dir, &format!("{name}.gltf"), &doc), &ImportOptions::default());
    // Read whole on import: the folder is not needed after it.
    let _ = std::fs::remove_dir_all(&dir);
    imported.map_err(|e| e.to_string())
}

/// A 1 × 0.2 rectangle in z = 0 (x in [−0.5, 0.5], y in [−0.1, 0.1]), unlit white, drawn by
/// node 0 at translation (0, 0.5, 0) with instancing attributes `attributes` (name → floats and
/// components per element).
fn rectangles(attributes: &[(&str, &[f32], usize)]) -> Value {
    let mut doc = Doc::new();
    doc.json["extensionsUsed"] = json!(["KHR_materials_unlit", "EXT_mesh_gpu_instancing"]);
    let m = doc.material(
        json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1]}, "extensions": {"KHR_materials_unlit": {}}}),
    );
    #[rustfmt::skip]
    let positions = [-0.5, -0.1, 0.0,  0.5, -0.1, 0.0,  0.5, 0.1, 0.0,  -0.5, 0.1, 0.0];
    let position = doc.floats(&positions, 3);
    let indices = doc.indices(&QUAD_INDICES);
    let mesh = doc.mesh(json!({"attributes": {"POSITION": position}, "indices": indices, "material": m}));
    let mut instancing = serde_json::Map::new();
    for (name, values, n) in attributes {
        instancing.insert(name.to_string(), json!(doc.floats(values, *n)));
    }
    doc.node(json!({
        "mesh": mesh, "translation": [0, 0.5, 0],
        "extensions": {"EXT_mesh_gpu_instancing": {"attributes": instancing}},
    }));
    doc.finish()
}

/// Orthographic from +Z over x in [−4, 4], y in [−3, 3]: 80 × 60 pixels of 0.1 m.
fn front_view() -> View {
    let projection = Projection::Orthographic { xmag: 4.0, ymag: 3.0, znear: 1.0, zfar: 9.0 };
    let camera = halfway::Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, projection);
    View::new(camera, 80, 60)
}

/// The instance id at world (x, y) of [`front_view`], on one renderer.
fn id_at(ids: &AovFrame, x: f32, y: f32) -> u32 {
    let (px, py) = (((x + 4.0) / 0.1) as u32, ((3.0 - y) / 0.1) as u32);
    ids.id(px, py).unwrap()
}

fn instance_ids<R: Renderer>(renderer: &R, scene: &Scene) -> AovFrame {
    renderer.render_aov(&renderer.prepare(scene).unwrap(), &front_view(), Aov::Instance).unwrap()
}

#[test]
fn instances_land_where_translation_rotation_and_scale_say() {
    // Instance 0 at x = −2; instance 1 turned 90° about +Z (standing, 0.2 wide and 1 tall);
    // instance 2 at x = 2, its x halved (0.5 wide). All under the node's (0, 0.5, 0).
    let q = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let identity = [0.0, 0.0, 0.0, 1.0];
    let imported = import(
        "trs",
        rectangles(&[
            ("TRANSLATION", &[-2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0], 3),
            ("ROTATION", &[identity, q.to_array(), identity].concat(), 4),
            ("SCALE", &[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 1.0, 1.0], 3),
        ]),
    )
    .unwrap();
    assert_eq!(imported.instanced, 3);
    let scene = &imported.scene;
    assert_eq!((scene.instances.len(), scene.meshes.len()), (3, 1), "three instances of one mesh");
    for (name, ids) in [("gpu", instance_ids(renderer(), scene)), ("cpu", instance_ids(&CpuRenderer::new(), scene))] {
        let none = AovFrame::NO_ID;
        let expect = |x: f32, y: f32, id: u32| assert_eq!(id_at(&ids, x, y), id, "{name}: id at ({x}, {y})");
        // Instance 0: x in [−2.5, −1.5], y in [0.4, 0.6].
        expect(-2.45, 0.55, 0);
        expect(-1.55, 0.45, 0);
        expect(-2.55, 0.5, none);
        expect(-2.0, 0.65, none);
        // Instance 1: x in [−0.1, 0.1], y in [0, 1].
        expect(0.05, 0.95, 1);
        expect(-0.05, 0.05, 1);
        expect(0.3, 0.5, none);
        expect(0.0, 1.05, none);
        // Instance 2: x in [1.75, 2.25], y in [0.4, 0.6].
        expect(1.8, 0.5, 2);
        expect(2.2, 0.5, 2);
        expect(1.65, 0.5, none);
        expect(2.35, 0.5, none);
        // Nothing at the node's own place without an instance there (0, 0.5) but instance 1.
        expect(0.0, -0.5, none);
    }
    // The GPU draws the three as one instanced draw (the instance AOV above draws them one by
    // one, to tell them apart): the picture covers the same pixels.
    assert_eq!(renderer().prepare(scene).unwrap().draw_calls(), 1);
    let mut view = front_view();
    view.format = halfway::ColorFormat::LinearF32;
    let picture = render_gpu(scene, &view);
    let ids = instance_ids(&CpuRenderer::new(), scene);
    for y in 0..60 {
        for x in 0..80 {
            let covered = ids.id(x, y) != Some(AovFrame::NO_ID);
            assert_eq!(picture.linear(x, y)[3] > 0.0, covered, "gpu picture at pixel ({x}, {y})");
        }
    }
}

#[test]
fn an_animated_node_carries_its_instances() {
    let mut doc: Value = rectangles(&[("TRANSLATION", &[-2.0, 0.0, 0.0, 2.0, 0.0, 0.0], 3)]);
    // Append an animation of node 0's translation to (0, 0.5, 0) → (0, 1.5, 0) over 1 s, as a
    // second buffer, so the document's own stays as written.
    let times: Vec<u8> = [0.0f32, 1.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    let values: Vec<u8> = [0.0f32, 0.5, 0.0, 0.0, 1.5, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    let bytes = [times, values].concat();
    let uri = format!("data:application/octet-stream;base64,{}", base64_encode(&bytes));
    let buffers = doc["buffers"].as_array_mut().unwrap();
    buffers.push(json!({"byteLength": bytes.len(), "uri": uri}));
    let buffer = buffers.len() - 1;
    let views = doc["bufferViews"].as_array_mut().unwrap();
    views.push(json!({"buffer": buffer, "byteOffset": 0, "byteLength": 8}));
    views.push(json!({"buffer": buffer, "byteOffset": 8, "byteLength": 24}));
    let v = views.len();
    let accessors = doc["accessors"].as_array_mut().unwrap();
    accessors.push(
        json!({"bufferView": v - 2, "componentType": FLOAT, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0]}),
    );
    accessors.push(json!({"bufferView": v - 1, "componentType": FLOAT, "count": 2, "type": "VEC3"}));
    let a = accessors.len();
    doc["animations"] = json!([{
        "samplers": [{"input": a - 2, "output": a - 1, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
    }]);
    let imported = import("animated", doc).unwrap();
    let mut scene = imported.scene.clone();
    imported.motion.pose(&mut scene, Some(0), 0.5).unwrap();
    // At 0.5 s the node is at (0, 1, 0): the instances at (∓2, 1, 0).
    let at = |i: usize| scene.instances[i].world_from_model.w_axis.truncate();
    assert!((at(0) - Vec3::new(-2.0, 1.0, 0.0)).length() < 1e-6, "{}", at(0));
    assert!((at(1) - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-6, "{}", at(1));
}

fn base64_encode(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// SimpleInstancing, and the same file with each instance written out as a node of its own
/// (matrix T · R · S, the same mesh): the same scene, so the same pixels, on both renderers.
#[test]
fn simple_instancing_renders_as_its_instances_written_out() {
    // sample_path says what is skipped (and fails in CI) where the samples are absent.
    let Some(path) = sample_path("SimpleInstancing/glTF/SimpleInstancing.gltf") else { return };
    let instanced = load_gltf(&path, &ImportOptions::default()).unwrap();
    assert_eq!(instanced.scene.instances.len(), 125);
    assert_eq!(instanced.instanced, 125);
    let mut doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let node = doc["nodes"][0].clone();
    let ext = &node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
    // The accessors' floats, read from the sample's own buffer file.
    let buffer = std::fs::read(path.with_file_name(doc["buffers"][0]["uri"].as_str().unwrap())).unwrap();
    let floats = |accessor: &Value| -> Vec<f32> {
        let a = &doc["accessors"][accessor.as_u64().unwrap() as usize];
        let view = &doc["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        let n = a["count"].as_u64().unwrap() as usize * if a["type"] == "VEC4" { 4 } else { 3 };
        (0..n).map(|i| f32::from_le_bytes(buffer[start + 4 * i..start + 4 * i + 4].try_into().unwrap())).collect()
    };
    let (t, r, s) = (floats(&ext["TRANSLATION"]), floats(&ext["ROTATION"]), floats(&ext["SCALE"]));
    let nodes: Vec<Value> = (0..125)
        .map(|k| {
            let m = Mat4::from_scale_rotation_translation(
                Vec3::from_slice(&s[k * 3..]),
                Quat::from_slice(&r[k * 4..]).normalize(),
                Vec3::from_slice(&t[k * 3..]),
            );
            json!({"mesh": node["mesh"], "matrix": m.to_cols_array()})
        })
        .collect();
    doc["nodes"] = json!(nodes);
    doc["scenes"] = json!([{"nodes": (0..125).collect::<Vec<_>>()}]);
    doc.as_object_mut().unwrap().remove("extensionsUsed");
    let twin_path = path.with_file_name("SimpleInstancing-expanded.gltf");
    let dir = temp_dir("instancing-twin");
    let twin_file = dir.join(twin_path.file_name().unwrap());
    std::fs::write(&twin_file, serde_json::to_vec(&doc).unwrap()).unwrap();
    std::fs::copy(
        path.with_file_name(doc["buffers"][0]["uri"].as_str().unwrap()),
        dir.join(doc["buffers"][0]["uri"].as_str().unwrap()),
    )
    .unwrap();
    let expanded = load_gltf(&twin_file, &ImportOptions::default()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(expanded.instanced, 0);
    let view = View::resolve(&instanced.scene, &halfway::ViewSpec::default().with_size(Some((128, 128)))).unwrap();
    let both = |scene: &Scene| (render_gpu(scene, &view), render_cpu(scene, &view));
    let (gpu, cpu) = both(&instanced.scene);
    let (gpu_twin, cpu_twin) = both(&expanded.scene);
    // Instance transforms composed as T · R · S by the importer and by glam here may differ in
    // the last bit; the pictures may then differ where an edge passes a pixel center, nowhere else.
    for (name, a, b) in [("gpu", &gpu, &gpu_twin), ("cpu", &cpu, &cpu_twin)] {
        let (a, b) = (a.to_rgba8(halfway::ColorFormat::Srgb8), b.to_rgba8(halfway::ColorFormat::Srgb8));
        let differing = a.chunks_exact(4).zip(b.chunks_exact(4)).filter(|(p, q)| p != q).count();
        assert!(differing <= 8, "{name}: {differing} pixels differ from the expanded twin's");
    }
    // One instanced draw on the GPU, against the reference's 125 instances one by one.
    assert_eq!(renderer().prepare(&instanced.scene).unwrap().draw_calls(), 1);
    let report = halfway::golden::compare(&gpu, &cpu, &halfway::golden::GPU_VS_REFERENCE_8BIT).unwrap();
    assert!(report.passed(), "GPU against the reference: {report}");
    let covered = gpu.to_rgba8(halfway::ColorFormat::Srgb8).chunks_exact(4).filter(|p| p[3] > 0).count();
    assert!(covered > 128 * 128 / 4, "the grid covers a good part of the view: {covered} pixels");
}

#[test]
fn malformed_instancing_is_a_clear_error() {
    let q = [0.0, 0.0, 0.0, 1.0];
    for (attributes, wanted) in [
        (
            vec![("TRANSLATION", &[0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0][..], 3), ("ROTATION", &q[..], 4)],
            "ROTATION has 1 elements where TRANSLATION has 2",
        ),
        (vec![("ROTATION", &[0.0, 0.0, 1.0][..], 3)], "ROTATION"),
        (vec![], "has none of TRANSLATION, ROTATION and SCALE"),
        (vec![("ROTATION", &[0.0, 0.0, 0.0, 0.0][..], 4)], "instance 0's ROTATION"),
    ] {
        let err = import("bad", rectangles(&attributes)).unwrap_err();
        assert!(err.contains("node 0") && err.contains("EXT_mesh_gpu_instancing") && err.contains(wanted), "{err}");
    }
    // An accessor that is not there, and an application's own attribute (read nowhere: a warning).
    let mut doc = rectangles(&[("TRANSLATION", &[0.0, 0.0, 0.0], 3)]);
    doc["nodes"][0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["SCALE"] = json!(99);
    let err = import("missing", doc).unwrap_err();
    assert!(err.contains("SCALE is not an accessor of the file"), "{err}");
    let mut doc = rectangles(&[("TRANSLATION", &[0.0, 0.0, 0.0], 3)]);
    doc["nodes"][0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["_ID"] = json!(0);
    let imported = import("custom", doc).unwrap();
    assert!(imported.warnings.iter().any(|w| w.contains("_ID") && w.contains("not read")), "{:?}", imported.warnings);
}
