//! glTF primitives into meshes: every attribute halfway reads (POSITION, NORMAL, TANGENT,
//! TEXCOORD_0 and _1, COLOR_0), indices of any width, strips and fans as triangle lists, flat
//! normals where a primitive has none, and tangents where its material has a normal texture.

use glam::{Mat4, Vec2, Vec3, Vec4};
use gltf::accessor::Dimensions;
use gltf::mesh::Mode;

use super::{Importer, accessor};
use crate::scene::Mesh;

impl Importer<'_> {
    pub(super) fn place_mesh(&mut self, mesh: &gltf::Mesh, world: Mat4) -> Result<(), String> {
        // A zero scale hides a node (glTF allows it); it has no area and no defined normals.
        if glam::Mat3::from_mat4(world).determinant() == 0.0 {
            return Ok(());
        }
        for primitive in mesh.primitives() {
            let key = (mesh.index(), primitive.index());
            let ours = match self.meshes.get(&key) {
                Some(&ours) => ours,
                None => {
                    let ours = self.convert_primitive(mesh, &primitive)?.map(|m| self.scene.add_mesh(m));
                    self.meshes.insert(key, ours);
                    ours
                }
            };
            if let Some(ours) = ours {
                self.scene.add_instance(ours, world);
            }
        }
        Ok(())
    }

    fn convert_primitive(&mut self, mesh: &gltf::Mesh, primitive: &gltf::Primitive) -> Result<Option<Mesh>, String> {
        // A one-primitive mesh keeps its name; several primitives are told apart by index.
        let name = match (mesh.name(), mesh.primitives().len()) {
            (Some(n), 1) => Some(n.to_string()),
            (Some(n), _) => Some(format!("{n}/{}", primitive.index())),
            (None, _) => None,
        };
        let item = format!("mesh {} \"{}\" primitive {}", mesh.index(), mesh.name().unwrap_or(""), primitive.index());
        let item = item.replace(" \"\"", "");
        let fail = |e: String| format!("{item}: {e}");
        if matches!(primitive.mode(), Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
            self.warnings
                .push(format!("{item}: mode {:?} is not drawn (halfway draws triangles); skipped", primitive.mode()));
            return Ok(None);
        }
        let Some(positions_acc) = primitive.get(&gltf::Semantic::Positions) else {
            self.warnings.push(format!("{item}: no POSITION attribute; skipped"));
            return Ok(None);
        };
        let (flat, _) = accessor::read_f32(&positions_acc, &self.buffers, &[Dimensions::Vec3]).map_err(fail)?;
        let positions: Vec<Vec3> = flat.chunks_exact(3).map(Vec3::from_slice).collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(fail(format!("POSITION {i} is not finite")));
        }
        let count = positions.len();
        let attribute = |semantic: gltf::Semantic, dims: &[Dimensions]| -> Result<Option<(Vec<f32>, usize)>, String> {
            match primitive.get(&semantic) {
                None => Ok(None),
                Some(acc) => {
                    // COLOR_0's integers are normalized by definition (glTF 2.0 §3.7.2.1).
                    let normalized = acc.normalized() || matches!(semantic, gltf::Semantic::Colors(_));
                    let (values, n) = accessor::read_f32_as(&acc, &self.buffers, dims, normalized).map_err(fail)?;
                    if values.len() / n != count {
                        return Err(fail(format!(
                            "{semantic:?} has {} elements but POSITION has {count}",
                            values.len() / n
                        )));
                    }
                    Ok(Some((values, n)))
                }
            }
        };
        let normals = attribute(gltf::Semantic::Normals, &[Dimensions::Vec3])?
            .map(|(v, _)| v.chunks_exact(3).map(Vec3::from_slice).collect::<Vec<_>>());
        let uv = |set: u32| -> Result<Vec<Vec2>, String> {
            Ok(attribute(gltf::Semantic::TexCoords(set), &[Dimensions::Vec2])?
                .map(|(v, _)| v.chunks_exact(2).map(Vec2::from_slice).collect())
                .unwrap_or_default())
        };
        let (tex_coords, tex_coords1) = (uv(0)?, uv(1)?);
        let colors: Vec<Vec4> = match attribute(gltf::Semantic::Colors(0), &[Dimensions::Vec3, Dimensions::Vec4])? {
            Some((v, 3)) => v.chunks_exact(3).map(|c| Vec3::from_slice(c).extend(1.0)).collect(),
            Some((v, _)) => v.chunks_exact(4).map(Vec4::from_slice).collect(),
            None => Vec::new(),
        };
        let tangents: Vec<Vec4> = attribute(gltf::Semantic::Tangents, &[Dimensions::Vec4])?
            .map(|(v, _)| v.chunks_exact(4).map(Vec4::from_slice).collect())
            .unwrap_or_default();
        if primitive.morph_targets().len() > 0 {
            self.warnings.push(format!("{item}: morph targets are not supported; drawn at rest"));
        }

        let vertex_order: Vec<u32> = match primitive.indices() {
            Some(acc) => accessor::read_indices(&acc, &self.buffers).map_err(fail)?,
            None => (0..count as u32).collect(),
        };
        if let Some((k, &i)) = vertex_order.iter().enumerate().find(|&(_, &i)| i as usize >= count) {
            return Err(fail(format!("index {k} is {i}, past the {count} vertices")));
        }
        let indices = triangulate(primitive.mode(), &vertex_order);
        if primitive.mode() == Mode::Triangles && !vertex_order.len().is_multiple_of(3) {
            self.warnings.push(format!(
                "{item}: {} indices is not a multiple of 3; the last {} dropped",
                vertex_order.len(),
                vertex_order.len() % 3
            ));
        }

        let material = match primitive.material().index() {
            Some(i) => i,
            None => self.default_material(),
        };
        let has_normals = normals.is_some();
        let mesh =
            Mesh { name, positions, normals: Vec::new(), tex_coords, tex_coords1, colors, tangents, indices, material };
        let mut mesh = match normals {
            // Flat normals; glTF 2.0 §3.7.2.1: "the provided tangents (if present) MUST be ignored".
            None => Mesh::flat(&Mesh { tangents: Vec::new(), ..mesh }),
            Some(normals) => {
                let mut mesh = Mesh { normals, ..mesh };
                let repaired = mesh.repair_normals();
                if repaired > 0 {
                    self.warnings.push(format!("{item}: {repaired} zero-length or non-finite normals replaced by the normals of their triangles"));
                }
                mesh
            }
        };
        self.tangents_for_normal_map(&mut mesh, &item, has_normals)?;
        Ok(Some(mesh))
    }

    /// A mesh whose material has a normal texture needs tangents: the file's TANGENT (checked),
    /// else MikkTSpace's from the positions, normals and the normal texture's coordinates, as
    /// glTF 2.0 asks. Without those coordinates the normal texture cannot apply: a warning, and
    /// the material's normal map is dropped for this mesh only by leaving it without tangents.
    fn tangents_for_normal_map(&mut self, mesh: &mut Mesh, item: &str, has_normals: bool) -> Result<(), String> {
        let material = &self.scene.materials[mesh.material];
        let Some(normal) = material.textures.normal else {
            mesh.tangents.clear();
            return Ok(());
        };
        if has_normals && !mesh.tangents.is_empty() {
            if let Some((i, t)) = mesh.tangents.iter().enumerate().find(|(_, t)| !t.is_finite()) {
                return Err(format!("{item}: TANGENT {i} {t} is not finite"));
            }
            let fixed = mesh.normalize_tangents();
            if fixed > 0 {
                self.warnings
                    .push(format!("{item}: {fixed} tangents of zero length or with w neither 1 nor −1 repaired"));
            }
            return Ok(());
        }
        let uv = if normal.tex_coord == 1 { &mesh.tex_coords1 } else { &mesh.tex_coords };
        if uv.is_empty() {
            self.warnings.push(format!(
                "{item}: its material's normal texture reads TEXCOORD_{}, which the primitive lacks; the normal texture is not applied to it",
                normal.tex_coord
            ));
            mesh.tangents.clear();
            return Ok(());
        }
        *mesh = mesh.with_generated_tangents(normal.tex_coord, normal.transform);
        Ok(())
    }
}

/// Triangle lists from the vertex order of a triangle, strip or fan primitive (glTF 2.0 §3.7.2.1).
fn triangulate(mode: Mode, order: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => (0..order.len().saturating_sub(2))
            .flat_map(|i| {
                if i % 2 == 0 { [order[i], order[i + 1], order[i + 2]] } else { [order[i], order[i + 2], order[i + 1]] }
            })
            .collect(),
        Mode::TriangleFan => {
            (1..order.len().saturating_sub(1)).flat_map(|i| [order[i], order[i + 1], order[0]]).collect()
        }
        _ => order[..order.len() - order.len() % 3].to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_keep_counter_clockwise_winding() {
        assert_eq!(triangulate(Mode::TriangleStrip, &[0, 1, 2, 3]), vec![0, 1, 2, 1, 3, 2]);
        assert_eq!(triangulate(Mode::TriangleFan, &[0, 1, 2, 3]), vec![1, 2, 0, 2, 3, 0]);
        assert_eq!(triangulate(Mode::Triangles, &[0, 1, 2, 3]), vec![0, 1, 2]);
        assert!(triangulate(Mode::TriangleStrip, &[0, 1]).is_empty());
    }
}
