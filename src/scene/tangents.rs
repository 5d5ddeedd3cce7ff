//! Tangents for normal textures: MikkTSpace's (the `bevy_mikktspace` crate, byte-identical to the
//! reference C implementation), as glTF 2.0 asks for meshes that have a normal texture but no
//! TANGENT, and the checks on tangents a file supplies.
//!
//! MikkTSpace works per triangle corner and may give one vertex different tangents in different
//! triangles (at a UV seam, or where the UVs mirror); the mesh is unwelded to corners, given
//! their tangents, and welded again where every attribute agrees bit for bit, so vertices are
//! shared wherever they can be.

use std::collections::HashMap;

use glam::{Mat3, Vec2, Vec3, Vec4};

use super::Mesh;

/// The mesh seen as MikkTSpace's faces, with the corners' tangents written back.
struct Corners<'a> {
    mesh: &'a Mesh,
    uv: &'a [Vec2],
    /// The normal texture's KHR_texture_transform: tangents follow the coordinates the texture
    /// is read at (as glTF-Sample-Viewer's derivative tangents do), so a rotated normal texture
    /// still bumps the way its texels say.
    transform: Mat3,
    tangents: Vec<Vec4>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face * 3 + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)].into()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.vertex(face, vert)].into()
    }

    /// glTF's v runs down the image while its normal textures' +Y points up it, so MikkTSpace
    /// (whose bitangent follows +v) is given v flipped: its tangents then have glTF's w
    /// (B = cross(N, T) · w points up the image). three.js negates w for the same reason.
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.transform.transform_point2(self.uv[self.vertex(face, vert)]);
        [uv.x, 1.0 - uv.y]
    }

    fn set_tangent(&mut self, tangent_space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        let tangent = tangent_space.map(|t| Vec4::from(t.tangent_encoded()));
        // A corner MikkTSpace gives nothing or a zero tangent (a triangle degenerate in space or
        // in UV, whose texels do not vary along it): any unit tangent perpendicular to its
        // normal, which the normal texture then cannot tell from another.
        let tangent = match tangent {
            Some(t) if t.truncate().is_finite() && t.truncate().length_squared() > 0.0 => {
                t.truncate().normalize().extend(if t.w < 0.0 { -1.0 } else { 1.0 })
            }
            _ => any_perpendicular(self.mesh.normals[self.vertex(face, vert)]).extend(1.0),
        };
        self.tangents[face * 3 + vert] = tangent;
    }
}

/// A unit vector perpendicular to `n`.
fn any_perpendicular(n: Vec3) -> Vec3 {
    n.any_orthonormal_vector()
}

impl Mesh {
    /// This mesh with MikkTSpace tangents for the texture coordinates `tex_coord` (0 or 1) as
    /// `transform` (a normal texture's KHR_texture_transform; the identity for none) maps them,
    /// vertices split where a vertex's tangents differ between its triangles. The mesh must have
    /// those coordinates and its normals.
    pub fn with_generated_tangents(&self, tex_coord: u32, transform: Mat3) -> Mesh {
        self.generated_tangents_with_origin(tex_coord, transform).0
    }

    /// [`Self::with_generated_tangents`], and for each of the result's vertices the vertex of
    /// `self` it came from (a posed mesh deforms them from the file's vertices). Corners of two
    /// vertices are never welded into one, even where their attributes agree: a skin may move
    /// them apart.
    pub(crate) fn generated_tangents_with_origin(&self, tex_coord: u32, transform: Mat3) -> (Mesh, Vec<u32>) {
        let uv = if tex_coord == 1 { &self.tex_coords1 } else { &self.tex_coords };
        let tangents = vec![Vec4::new(1.0, 0.0, 0.0, 1.0); self.indices.len()];
        let mut corners = Corners { mesh: self, uv, transform, tangents };
        // An error means the mesh has no faces MikkTSpace can use: the fallbacks stand.
        let _ = bevy_mikktspace::generate_tangents(&mut corners);
        let tangents = corners.tangents;

        let mut out = Mesh { name: self.name.clone(), material: self.material, ..Mesh::default() };
        let mut welded: HashMap<Vec<u32>, u32> = HashMap::new();
        let mut origin = Vec::new();
        for (corner, &v) in self.indices.iter().enumerate() {
            let v = v as usize;
            let t = tangents[corner];
            let mut key: Vec<u32> = Vec::with_capacity(21);
            key.push(v as u32);
            key.extend(self.positions[v].to_array().map(f32::to_bits));
            key.extend(self.normals[v].to_array().map(f32::to_bits));
            key.extend(t.to_array().map(f32::to_bits));
            for attribute in [&self.tex_coords, &self.tex_coords1] {
                if let Some(uv) = attribute.get(v) {
                    key.extend(uv.to_array().map(f32::to_bits));
                }
            }
            if let Some(c) = self.colors.get(v) {
                key.extend(c.to_array().map(f32::to_bits));
            }
            let index = *welded.entry(key).or_insert_with(|| {
                origin.push(v as u32);
                out.positions.push(self.positions[v]);
                out.normals.push(self.normals[v]);
                out.tangents.push(t);
                if let Some(&uv) = self.tex_coords.get(v) {
                    out.tex_coords.push(uv);
                }
                if let Some(&uv) = self.tex_coords1.get(v) {
                    out.tex_coords1.push(uv);
                }
                if let Some(&c) = self.colors.get(v) {
                    out.colors.push(c);
                }
                (out.positions.len() - 1) as u32
            });
            out.indices.push(index);
        }
        (out, origin)
    }

    /// Makes every tangent a unit xyz with w = ±1: a zero-length xyz becomes a unit vector
    /// perpendicular to the vertex's normal, a w that is not ±1 takes its sign (+1 for 0).
    /// Returns how many were repaired.
    pub(crate) fn normalize_tangents(&mut self) -> usize {
        let mut repaired = 0;
        for (t, n) in self.tangents.iter_mut().zip(&self.normals) {
            let xyz = t.truncate();
            let w = if t.w < 0.0 { -1.0 } else { 1.0 };
            let unit = xyz.try_normalize();
            if unit.is_none() || t.w.abs() != 1.0 {
                repaired += 1;
            }
            let unit = unit.unwrap_or_else(|| any_perpendicular(*n));
            // Unit length only where it is visibly off, as for normals (a write → import round
            // trip stays exact).
            let xyz = if (xyz.length() - 1.0).abs() > 1e-5 { unit } else { xyz };
            *t = xyz.extend(w);
        }
        repaired
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::shapes;

    #[test]
    fn a_quad_gets_tangents_along_u_and_the_bitangent_sign_of_its_uvs() {
        // The quad's UVs run u along +x and v along −y (glTF's v down, so up the image is +y):
        // T = +x, and B = cross(N, T) · w must point up the image, +y; with N = +z,
        // cross(N, T) = +y: w = +1.
        let quad = shapes::quad(1.0, 0.0, 0);
        let mesh = quad.with_generated_tangents(0, Mat3::IDENTITY);
        assert_eq!(mesh.positions.len(), 4, "no vertex needed splitting");
        for t in &mesh.tangents {
            assert!((t.truncate() - Vec3::X).length() < 1e-5 && t.w == 1.0, "{t}");
        }
        // Mirroring the UVs in u turns the tangent around (T = −x); up the image is still +y
        // while cross(N, T) = −y: w = −1.
        let mut mirrored = quad.clone();
        mirrored.tex_coords.iter_mut().for_each(|uv| uv.x = 1.0 - uv.x);
        for t in &mirrored.with_generated_tangents(0, Mat3::IDENTITY).tangents {
            assert!((t.truncate() - Vec3::NEG_X).length() < 1e-5 && t.w == -1.0, "{t}");
        }
    }

    #[test]
    fn bad_tangents_are_repaired() {
        let mut quad = shapes::quad(1.0, 0.0, 0);
        quad.tangents =
            vec![Vec4::new(2.0, 0.0, 0.0, 1.0), Vec4::ZERO, Vec4::new(1.0, 0.0, 0.0, -0.5), Vec4::X.with_w(1.0)];
        assert_eq!(quad.normalize_tangents(), 2);
        assert_eq!(quad.tangents[0], Vec4::new(1.0, 0.0, 0.0, 1.0));
        assert!(quad.tangents[1].truncate().dot(Vec3::Z).abs() < 1e-6 && quad.tangents[1].w == 1.0);
        assert_eq!(quad.tangents[2].w, -1.0);
    }
}
