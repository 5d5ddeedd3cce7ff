//! Writing a [`Scene`] as a self-contained `.gltf` (one file, buffers in a `data:` URI).
//!
//! The lecture's parameters go in `extras.blinn_phong` (materials, lights, scene), so importing
//! the file gives the same scene back; a metallic-roughness approximation is written beside them
//! for other viewers; a clearcoat's factors go in KHR_materials_clearcoat (textures are not
//! written, for any slot). Used by the asset generator and by tests that need files of their own.

use std::path::Path;

use base64::Engine;
use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};

use crate::output::{OutputError, write_atomic};
use crate::scene::{LightKind, Projection, Scene, SpecularModel, SpotCone};

/// A scene that glTF cannot represent, or a file that could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The scene holds something glTF cannot say.
    #[error("{0}")]
    Unrepresentable(String),
    /// Writing failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Writes `scene` to `path` as glTF 2.0 JSON with embedded buffers, atomically.
pub fn write_gltf(scene: &Scene, path: &Path) -> Result<(), WriteError> {
    let doc = to_json(scene)?;
    let mut text = serde_json::to_string_pretty(&doc).expect("JSON values serialize");
    text.push('\n');
    write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// An f32 as the shortest decimal that reads back as the same f32 (`0.1`, not
/// `0.10000000149011612`), so the files stay readable.
fn num(x: f32) -> Value {
    let shortest: f64 = x.to_string().parse().expect("a float's decimal form parses");
    json!(shortest)
}

fn f32s(v: &[f32]) -> Value {
    Value::Array(v.iter().map(|&x| num(x)).collect())
}

fn rgb(v: Vec3) -> Value {
    f32s(&v.to_array())
}

fn matrix(m: Mat4) -> Value {
    f32s(&m.to_cols_array())
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

/// The one binary buffer being written, with its bufferViews and accessors.
#[derive(Default)]
struct Buffer {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buffer {
    /// Appends `bytes` as a bufferView with an accessor of `count` elements of `kind`; returns
    /// the accessor's index.
    fn accessor(&mut self, bytes: &[u8], target: u32, component: u32, count: usize, kind: &str) -> usize {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len(), "target": target}));
        let view = self.views.len() - 1;
        self.accessors.push(json!({"bufferView": view, "componentType": component, "count": count, "type": kind}));
        self.accessors.len() - 1
    }
}

/// A glTF mesh of one primitive for `mesh`, its data appended to `buffer`.
fn mesh_json(mesh: &crate::scene::Mesh, buffer: &mut Buffer) -> Value {
    let count = mesh.positions.len();
    let position = buffer.accessor(bytemuck::cast_slice(&mesh.positions), ARRAY_BUFFER, FLOAT, count, "VEC3");
    if let Some(b) = mesh.bounds() {
        buffer.accessors[position]["min"] = rgb(b.min);
        buffer.accessors[position]["max"] = rgb(b.max);
    }
    let mut attributes = json!({"POSITION": position});
    attributes["NORMAL"] =
        json!(buffer.accessor(bytemuck::cast_slice(&mesh.normals), ARRAY_BUFFER, FLOAT, count, "VEC3"));
    if !mesh.tex_coords.is_empty() {
        let uv = buffer.accessor(bytemuck::cast_slice(&mesh.tex_coords), ARRAY_BUFFER, FLOAT, count, "VEC2");
        attributes["TEXCOORD_0"] = json!(uv);
    }
    let indices = bytemuck::cast_slice(&mesh.indices);
    let indices = buffer.accessor(indices, ELEMENT_ARRAY_BUFFER, UNSIGNED_INT, mesh.indices.len(), "SCALAR");
    let mut primitive = json!({"attributes": attributes, "indices": indices, "material": mesh.material});
    // TRIANGLES (4) is glTF's default mode.
    match mesh.topology {
        crate::scene::Topology::Triangles => {}
        crate::scene::Topology::Points => primitive["mode"] = json!(0),
        crate::scene::Topology::Lines => primitive["mode"] = json!(1),
    }
    let mut m = json!({"primitives": [primitive]});
    if let Some(name) = &mesh.name {
        m["name"] = json!(name);
    }
    m
}

/// A material: the lecture's parameters in `extras.blinn_phong`, and a metallic-roughness
/// approximation for other viewers.
fn material_json(m: &crate::scene::Material) -> Value {
    // Base color from k_d, roughness inverted from n_s = 2/r⁴ − 2.
    let base = m.k_d.min(Vec3::ONE);
    let roughness = (2.0 / (m.n_s + 2.0)).powf(0.25).clamp(0.0, 1.0);
    let model = match m.model {
        SpecularModel::BlinnPhong => "blinn",
        SpecularModel::Phong => "phong",
    };
    let mut v = json!({
        "pbrMetallicRoughness": {"baseColorFactor": f32s(&[base.x, base.y, base.z, 1.0]), "metallicFactor": 0.0, "roughnessFactor": num(roughness)},
        "extras": {"blinn_phong": {"ke": rgb(m.k_e), "ka": rgb(m.k_a), "kd": rgb(m.k_d), "ks": rgb(m.k_s), "ns": num(m.n_s), "model": model}},
    });
    if m.k_e != Vec3::ZERO {
        v["emissiveFactor"] = rgb(m.k_e.min(Vec3::ONE));
    }
    if m.double_sided {
        v["doubleSided"] = json!(true);
    }
    if let Some(name) = &m.name {
        v["name"] = json!(name);
    }
    if let Some(cc) = &m.clearcoat {
        v["extensions"] = json!({"KHR_materials_clearcoat": {
            "clearcoatFactor": num(cc.factor),
            "clearcoatRoughnessFactor": num(cc.roughness),
        }});
    }
    v
}

/// A perspective camera's object.
fn perspective_json(yfov: f32, aspect_ratio: Option<f32>, znear: f32, zfar: Option<f32>) -> Value {
    let mut p = json!({"yfov": num(yfov), "znear": num(znear)});
    if let Some(a) = aspect_ratio {
        p["aspectRatio"] = num(a);
    }
    if let Some(f) = zfar {
        p["zfar"] = num(f);
    }
    json!({"type": "perspective", "perspective": p})
}

/// Camera `i` as glTF states it. Intrinsics are written as the perspective they are where glTF
/// can say it (a centered principal point and fx = fy: yfov = 2 atan(h / 2fy), aspectRatio =
/// w / h); any other K is refused, since glTF has no off-center or anamorphic pinhole, and so is
/// a lens's distortion.
fn camera_json(i: usize, cam: &crate::scene::Camera) -> Result<Value, WriteError> {
    let mut c = match cam.projection {
        Projection::Perspective { yfov, aspect_ratio, znear, zfar } => {
            perspective_json(yfov, aspect_ratio, znear, zfar)
        }
        Projection::Intrinsics { fx, fy, cx, cy, width, height, znear, zfar, distortion } => {
            if let Some(lens) = distortion {
                return Err(WriteError::Unrepresentable(format!(
                    "camera {i}: lens distortion ({}): glTF's cameras are pinholes",
                    lens.model()
                )));
            }
            let (w, h) = (width as f32, height as f32);
            if fx != fy || cx != 0.5 * w || cy != 0.5 * h {
                return Err(WriteError::Unrepresentable(format!(
                    "camera {i}: intrinsics fx {fx}, fy {fy}, cx {cx}, cy {cy} for {width}x{height}: glTF's cameras have a centered principal point and fx = fy"
                )));
            }
            perspective_json(2.0 * (0.5 * h / fy).atan(), Some(w / h), znear, zfar)
        }
        Projection::Orthographic { xmag, ymag, znear, zfar } => {
            json!({"type": "orthographic", "orthographic": {"xmag": num(xmag), "ymag": num(ymag), "znear": num(znear), "zfar": num(zfar)}})
        }
    };
    if let Some(name) = &cam.name {
        c["name"] = json!(name);
    }
    Ok(c)
}

/// A KHR_lights_punctual light and the placement of its node (whose −Z is the light's
/// direction); light `i` of the scene, for messages.
fn light_json(i: usize, light: &crate::scene::Light) -> Result<(Value, Mat4), WriteError> {
    let peak = light.intensity.max_element();
    let color = if peak > 0.0 { light.intensity / peak } else { Vec3::ONE };
    let mut l = json!({"color": rgb(color), "intensity": num(peak)});
    let aim = |d: Vec3| Quat::from_rotation_arc(Vec3::NEG_Z, d.normalize());
    let abc = |a: &crate::scene::Attenuation| f32s(&[a.a, a.b, a.c]);
    let placement = match &light.kind {
        LightKind::Directional { direction } => {
            l["type"] = json!("directional");
            Mat4::from_quat(aim(*direction))
        }
        LightKind::Point { position, attenuation, range } => {
            l["type"] = json!("point");
            l["extras"] = json!({"blinn_phong": {"attenuation": abc(attenuation)}});
            if let Some(r) = range {
                l["range"] = num(*r);
            }
            Mat4::from_translation(*position)
        }
        LightKind::Spot { position, direction, attenuation, range, cone } => {
            l["type"] = json!("spot");
            let mut bp = json!({"attenuation": abc(attenuation)});
            match *cone {
                SpotCone::Lecture { cutoff, exponent } => {
                    if cutoff > std::f32::consts::FRAC_PI_2 {
                        return Err(WriteError::Unrepresentable(format!(
                            "light {i}: a cutoff of {cutoff} rad is wider than glTF's largest outerConeAngle, π/2"
                        )));
                    }
                    l["spot"] = json!({"innerConeAngle": 0.0, "outerConeAngle": num(cutoff)});
                    bp["exponent"] = num(exponent);
                }
                SpotCone::Smooth { inner, outer } => {
                    l["spot"] = json!({"innerConeAngle": num(inner), "outerConeAngle": num(outer)});
                }
            }
            l["extras"] = json!({"blinn_phong": bp});
            if let Some(r) = range {
                l["range"] = num(*r);
            }
            Mat4::from_rotation_translation(aim(*direction), *position)
        }
    };
    if let Some(name) = &light.name {
        l["name"] = json!(name);
    }
    Ok((l, placement))
}

/// The scene as a glTF JSON document: a node per instance, camera and light, in that order.
pub fn to_json(scene: &Scene) -> Result<Value, WriteError> {
    let mut buffer = Buffer::default();
    let meshes: Vec<Value> = scene.meshes.iter().map(|m| mesh_json(m, &mut buffer)).collect();
    let materials: Vec<Value> = scene.materials.iter().map(material_json).collect();
    let mut nodes = Vec::new();
    for inst in &scene.instances {
        let mut node = json!({"mesh": inst.mesh});
        if inst.world_from_model != Mat4::IDENTITY {
            node["matrix"] = matrix(inst.world_from_model);
        }
        nodes.push(node);
    }
    let cameras = scene.cameras.iter().enumerate().map(|(i, c)| camera_json(i, c)).collect::<Result<Vec<_>, _>>()?;
    for (i, cam) in scene.cameras.iter().enumerate() {
        nodes.push(json!({"camera": i, "matrix": matrix(cam.world_from_view)}));
    }
    let mut lights = Vec::new();
    for (i, light) in scene.lights.iter().enumerate() {
        let (l, placement) = light_json(i, light)?;
        lights.push(l);
        nodes.push(json!({"matrix": matrix(placement), "extensions": {"KHR_lights_punctual": {"light": i}}}));
    }

    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "halfway"},
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>(), "extras": {"blinn_phong": {"ambient": rgb(scene.ambient)}}}],
        "nodes": nodes,
    });
    if !meshes.is_empty() {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&buffer.bin)
        );
        doc["buffers"] = json!([{"byteLength": buffer.bin.len(), "uri": uri}]);
        doc["bufferViews"] = Value::Array(buffer.views);
        doc["accessors"] = Value::Array(buffer.accessors);
        doc["meshes"] = Value::Array(meshes);
    }
    if !materials.is_empty() {
        doc["materials"] = Value::Array(materials);
    }
    if !cameras.is_empty() {
        doc["cameras"] = Value::Array(cameras);
    }
    let mut used = Vec::new();
    if !lights.is_empty() {
        used.push("KHR_lights_punctual");
    }
    if scene.materials.iter().any(|m| m.clearcoat.is_some()) {
        used.push("KHR_materials_clearcoat");
    }
    if !used.is_empty() {
        doc["extensionsUsed"] = json!(used);
    }
    if !lights.is_empty() {
        doc["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
    }
    Ok(doc)
}
