//! glTF documents written by the tests themselves, as JSON, so each test states exactly the file
//! it feeds the importer (and can break it on purpose).

use std::path::{Path, PathBuf};

use base64::Engine;
use glam::{Mat4, Vec3};
use serde_json::{Value, json};

/// The prefix of every folder [`temp_dir`] makes; the process's id and the test's name follow.
const TEMP_PREFIX: &str = "halfway-test-";

/// A fresh, empty folder for one test's files.
///
/// The folders stay when the test ends, so that a failing test's inputs can be read; the first
/// call in a process removes those of test processes that have ended ([`remove_stale_folders`]),
/// so that they do not pile up run after run.
pub fn temp_dir(name: &str) -> PathBuf {
    static SWEPT: std::sync::Once = std::sync::Once::new();
    SWEPT.call_once(remove_stale_folders);
    let dir = std::env::temp_dir().join(format!("{TEMP_PREFIX}{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Removes the [`temp_dir`] folders of processes that no longer run (Linux, where `/proc` says
/// which run; elsewhere nothing). A folder whose process still runs, another test binary's of
/// the same `cargo test`, is left alone.
fn remove_stale_folders() {
    let (Ok(entries), true) = (std::fs::read_dir(std::env::temp_dir()), Path::new("/proc/self").exists()) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = stale_pid(&name.to_string_lossy()) else { continue };
        if !Path::new("/proc").join(pid.to_string()).exists() {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

/// The process id in a [`temp_dir`] folder's name, `None` for any other name.
fn stale_pid(name: &str) -> Option<u32> {
    let (pid, _test) = name.strip_prefix(TEMP_PREFIX)?.split_once('-')?;
    pid.parse().ok()
}

/// The bytes of a 4×4 quad in z = 0 facing +Z: 4 positions (48 bytes), 4 normals (48 bytes),
/// 6 u16 indices (12 bytes).
pub fn quad_bytes() -> Vec<u8> {
    let positions: [f32; 12] = [-2.0, -2.0, 0.0, 2.0, -2.0, 0.0, 2.0, 2.0, 0.0, -2.0, 2.0, 0.0];
    let normals: [f32; 12] = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
    let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut bytes = Vec::new();
    bytes.extend(positions.iter().flat_map(|f| f.to_le_bytes()));
    bytes.extend(normals.iter().flat_map(|f| f.to_le_bytes()));
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    bytes
}

/// A valid glTF document: the quad with material 0 (white, metallic 0) and an embedded buffer.
pub fn quad_doc() -> Value {
    let bytes = quad_bytes();
    let uri =
        format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bytes));
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "quad", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "white", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0}}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2.0, -2.0, 0.0], "max": [2.0, 2.0, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 12}
        ],
        "buffers": [{"byteLength": bytes.len(), "uri": uri}]
    })
}

/// Writes `doc` as `name` in `dir` and returns the path.
pub fn write(dir: &Path, name: &str, doc: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    path
}

/// A GLB container around `doc` and `bin` (chunks padded to 4 bytes as the spec says).
pub fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

/// A glTF document under construction: JSON plus one binary buffer, for tests that need files
/// of their own with textures, vertex colors or unusual component types.
pub struct Doc {
    /// The JSON so far; tests add materials, meshes and nodes to it directly.
    pub json: Value,
    bin: Vec<u8>,
}

/// glTF component types.
pub const BYTE: u32 = 5120;
/// UNSIGNED_BYTE.
pub const UNSIGNED_BYTE: u32 = 5121;
/// SHORT.
pub const SHORT: u32 = 5122;
/// UNSIGNED_SHORT.
pub const UNSIGNED_SHORT: u32 = 5123;
/// FLOAT.
pub const FLOAT: u32 = 5126;

impl Doc {
    /// An empty document with one scene holding node 0.
    pub fn new() -> Self {
        Doc {
            json: json!({
                "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
                "nodes": [], "meshes": [], "materials": [], "accessors": [], "bufferViews": [],
            }),
            bin: Vec::new(),
        }
    }

    fn push(&mut self, key: &str, value: Value) -> usize {
        let list = self.json[key].as_array_mut().expect("a list");
        list.push(value);
        list.len() - 1
    }

    /// A bufferView over `bytes` (4-byte aligned).
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.push("bufferViews", json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}))
    }

    /// An accessor of raw little-endian `bytes` holding `count` elements.
    pub fn accessor(&mut self, bytes: &[u8], component: u32, count: usize, ty: &str, normalized: bool) -> usize {
        let view = self.view(bytes);
        let mut a = json!({"bufferView": view, "componentType": component, "count": count, "type": ty});
        if normalized {
            a["normalized"] = json!(true);
        }
        self.push("accessors", a)
    }

    /// A float accessor of `values`, `n` per element (VEC2, VEC3, VEC4 or SCALAR); VEC3 gets
    /// min and max (as POSITION needs).
    pub fn floats(&mut self, values: &[f32], n: usize) -> usize {
        let ty = ["SCALAR", "VEC2", "VEC3", "VEC4"][n - 1];
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let i = self.accessor(&bytes, FLOAT, values.len() / n, ty, false);
        if n == 3 {
            let col = |k: usize| values.iter().skip(k).step_by(3).copied();
            let min: Vec<f32> = (0..3).map(|k| col(k).fold(f32::INFINITY, f32::min)).collect();
            let max: Vec<f32> = (0..3).map(|k| col(k).fold(f32::NEG_INFINITY, f32::max)).collect();
            self.json["accessors"][i]["min"] = json!(min);
            self.json["accessors"][i]["max"] = json!(max);
        }
        i
    }

    /// u16 indices.
    pub fn indices(&mut self, indices: &[u16]) -> usize {
        let bytes: Vec<u8> = indices.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, UNSIGNED_SHORT, indices.len(), "SCALAR", false)
    }

    /// A PNG image of `width × height` RGBA8 `rgba`, in a bufferView, and a texture of it with
    /// `sampler` (glTF sampler JSON). Returns the texture index.
    pub fn texture(&mut self, width: u32, height: u32, rgba: &[u8], sampler: Value) -> usize {
        let mut png = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new(&mut png),
            rgba,
            width,
            height,
            image::ExtendedColorType::Rgba8,
        )
        .unwrap();
        let view = self.view(&png);
        if self.json.get("images").is_none() {
            self.json["images"] = json!([]);
            self.json["samplers"] = json!([]);
            self.json["textures"] = json!([]);
        }
        let image = self.push("images", json!({"bufferView": view, "mimeType": "image/png"}));
        let sampler = self.push("samplers", sampler);
        self.push("textures", json!({"source": image, "sampler": sampler}))
    }

    /// Adds a material and returns its index.
    pub fn material(&mut self, material: Value) -> usize {
        self.push("materials", material)
    }

    /// Adds a mesh of one primitive and returns its index.
    pub fn mesh(&mut self, primitive: Value) -> usize {
        self.push("meshes", json!({"primitives": [primitive]}))
    }

    /// Adds a node and returns its index.
    pub fn node(&mut self, node: Value) -> usize {
        self.push("nodes", node)
    }

    /// The document with its buffer as a data URI (and without the lists left empty, which
    /// glTF forbids).
    pub fn finish(mut self) -> Value {
        let object = self.json.as_object_mut().expect("an object");
        object.retain(|_, v| !v.as_array().is_some_and(|a| a.is_empty()));
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bin)
        );
        self.json["buffers"] = json!([{"byteLength": self.bin.len(), "uri": uri}]);
        self.json
    }
}

/// The positions, normals and glTF UVs (v down from the top-left corner) of the 4×4 quad in
/// z = 0 facing +Z, and its two triangles.
pub const QUAD_POSITIONS: [f32; 12] = [-2.0, -2.0, 0.0, 2.0, -2.0, 0.0, 2.0, 2.0, 0.0, -2.0, 2.0, 0.0];
/// Normals of [`QUAD_POSITIONS`].
pub const QUAD_NORMALS: [f32; 12] = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
/// TEXCOORD_0 of [`QUAD_POSITIONS`]: (0, 0) at the top-left corner (−2, 2).
pub const QUAD_UVS: [f32; 8] = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
/// Indices of [`QUAD_POSITIONS`].
pub const QUAD_INDICES: [u16; 6] = [0, 1, 2, 0, 2, 3];

/// An unlit white material, so a covered pixel is exactly 1 and the background 0.
pub fn unlit_white(doc: &mut Doc) -> usize {
    doc.json["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    doc.material(
        json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1]}, "extensions": {"KHR_materials_unlit": {}}}),
    )
}

/// Keys and values as a sampler: `interpolation`, times `input`, values `output` (n per key).
pub fn sampler(doc: &mut Doc, interpolation: &str, input: &[f32], output: &[f32], n: usize) -> Value {
    let input = doc.floats(input, 1);
    let output = doc.floats(output, n);
    json!({"input": input, "output": output, "interpolation": interpolation})
}

/// A strip along +x from x = 0 to 2, 0.2 high (y = ±0.1), three pairs of vertices at x = 0, 1,
/// 2; the pairs at x = 0 and 1 follow joint 0 (at the origin), the pair at x = 2 joint 1 (at
/// x = 1, a child of joint 0). Two animations of joint 1's rotation about +Z: "still" (0° at
/// t = 0 and 1) and "bend" (0° at t = 0, 90° at t = 1, LINEAR). The skinned node itself is
/// moved by (5, 5, 5), which the specification says to ignore.
pub fn strip() -> Doc {
    let mut doc = Doc::new();
    let m = unlit_white(&mut doc);
    #[rustfmt::skip]
    let positions = [0.0, -0.1, 0.0,  0.0, 0.1, 0.0,  1.0, -0.1, 0.0,  1.0, 0.1, 0.0,  2.0, -0.1, 0.0,  2.0, 0.1, 0.0];
    let position = doc.floats(&positions, 3);
    let normal = doc.floats(&[0.0, 0.0, 1.0].repeat(6), 3);
    let indices = doc.indices(&[0, 2, 3, 0, 3, 1, 2, 4, 5, 2, 5, 3]);
    let joints: Vec<u8> = [[0u8, 0, 0, 0]; 4].into_iter().chain([[1, 0, 0, 0]; 2]).flatten().collect();
    let joints = doc.accessor(&joints, UNSIGNED_BYTE, 6, "VEC4", false);
    let weights = doc.floats(&[1.0, 0.0, 0.0, 0.0].repeat(6), 4);
    let mesh = doc.mesh(json!({
        "attributes": {"POSITION": position, "NORMAL": normal, "JOINTS_0": joints, "WEIGHTS_0": weights},
        "indices": indices, "material": m,
    }));
    let ibm: Vec<f32> = [Mat4::IDENTITY, Mat4::from_translation(Vec3::new(-1.0, 0.0, 0.0))]
        .iter()
        .flat_map(|m| m.to_cols_array())
        .collect();
    let ibm: Vec<u8> = ibm.iter().flat_map(|v| v.to_le_bytes()).collect();
    let ibm = doc.accessor(&ibm, FLOAT, 2, "MAT4", false);
    doc.json["nodes"] = json!([
        {"children": [1, 2]},
        {"mesh": mesh, "skin": 0, "translation": [5, 5, 5]},
        {"name": "root", "children": [3]},
        {"name": "elbow", "translation": [1, 0, 0]},
    ]);
    doc.json["skins"] = json!([{"joints": [2, 3], "inverseBindMatrices": ibm}]);
    let identity = [0.0, 0.0, 0.0, 1.0];
    let quarter = [0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2];
    let still = sampler(&mut doc, "LINEAR", &[0.0, 1.0], &[identity, identity].concat(), 4);
    let bend = sampler(&mut doc, "LINEAR", &[0.0, 1.0], &[identity, quarter].concat(), 4);
    let channel = json!([{"sampler": 0, "target": {"node": 3, "path": "rotation"}}]);
    doc.json["animations"] = json!([
        {"name": "still", "samplers": [still], "channels": channel},
        {"name": "bend", "samplers": [bend], "channels": channel},
    ]);
    doc
}
