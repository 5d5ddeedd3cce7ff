//! EXT_mesh_gpu_instancing: one node's mesh drawn at many transforms.
//!
//! The extension gives a node accessors of TRANSLATION (VEC3), ROTATION (VEC4, a unit
//! quaternion; float, or normalized byte or short) and SCALE (VEC3), one element per instance,
//! each missing one the identity. Instance k is drawn at `world(node) · T_k · R_k · S_k`, as the
//! specification says (the node's own transform applies after the instance's). Each becomes one
//! of the scene's instances of the node's meshes, which share the meshes' vertices: nothing is
//! duplicated, and the instance AOV gives each its own id. Attributes of the application's own
//! (names starting with `_`, such as `_ID`) are not read, with a warning.

use glam::{Mat4, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};

use super::Importer;

/// The extension's name.
pub const EXTENSION: &str = "EXT_mesh_gpu_instancing";

impl Importer<'_> {
    /// The instance transforms of `node` (`T · R · S` each, before the node's own world
    /// transform), or `None` where the node does not use the extension.
    pub(super) fn instance_transforms(&mut self, node: &gltf::Node, item: &str) -> Result<Option<Vec<Mat4>>, String> {
        let Some(ext) = node.extension_value(EXTENSION) else { return Ok(None) };
        let item = format!("{item}: {EXTENSION}");
        let Some(attributes) = ext.get("attributes").and_then(|a| a.as_object()) else {
            return Err(format!("{item}: has no attributes object"));
        };
        let mut count: Option<(usize, &str)> = None;
        let mut read = |name: &'static str, dims: Dimensions| -> Result<Option<Vec<f32>>, String> {
            let Some(index) = attributes.get(name) else { return Ok(None) };
            let acc = index
                .as_u64()
                .and_then(|i| self.doc.accessors().nth(i as usize))
                .ok_or_else(|| format!("{item}: {name} is not an accessor of the file ({index})"))?;
            let allowed = match name {
                // Float, or (KHR_mesh_quantization's) normalized integers for a rotation.
                "ROTATION" => matches!(acc.data_type(), DataType::F32 | DataType::I8 | DataType::I16),
                _ => acc.data_type() == DataType::F32,
            };
            if !allowed || (acc.data_type() != DataType::F32 && !acc.normalized()) {
                return Err(format!(
                    "{item}: {name} accessor {} has components {:?}{}, which the extension does not allow",
                    acc.index(),
                    acc.data_type(),
                    if acc.normalized() { " (normalized)" } else { "" }
                ));
            }
            let (values, _) =
                self.read_accessor(&acc, &[dims], acc.normalized()).map_err(|e| format!("{item}: {name}: {e}"))?;
            match count {
                Some((n, other)) if n != acc.count() => {
                    return Err(format!(
                        "{item}: {name} has {} elements where {other} has {n}; every attribute needs one per instance",
                        acc.count()
                    ));
                }
                _ => count = Some((acc.count(), name)),
            }
            Ok(Some(values))
        };
        let translation = read("TRANSLATION", Dimensions::Vec3)?;
        let rotation = read("ROTATION", Dimensions::Vec4)?;
        let scale = read("SCALE", Dimensions::Vec3)?;
        for name in attributes.keys().filter(|k| !matches!(k.as_str(), "TRANSLATION" | "ROTATION" | "SCALE")) {
            let what = if name.starts_with('_') {
                "an application's own attribute"
            } else {
                "not an attribute of the extension"
            };
            self.warnings.push(format!("{item}: {name} is {what}; not read"));
        }
        let Some((n, _)) = count else {
            return Err(format!("{item}: has none of TRANSLATION, ROTATION and SCALE"));
        };
        let mut transforms = Vec::with_capacity(n);
        for k in 0..n {
            let t = translation.as_ref().map_or(Vec3::ZERO, |v| Vec3::from_slice(&v[k * 3..]));
            let s = scale.as_ref().map_or(Vec3::ONE, |v| Vec3::from_slice(&v[k * 3..]));
            let r = match &rotation {
                Some(v) => {
                    let q = Quat::from_slice(&v[k * 4..]);
                    if !(q.is_finite() && q.length_squared() > 0.0) {
                        return Err(format!("{item}: instance {k}'s ROTATION {q} is not a usable quaternion"));
                    }
                    q.normalize()
                }
                None => Quat::IDENTITY,
            };
            let m = Mat4::from_scale_rotation_translation(s, r, t);
            if !m.is_finite() {
                return Err(format!("{item}: instance {k}'s transform is not finite"));
            }
            transforms.push(m);
        }
        Ok(Some(transforms))
    }
}
