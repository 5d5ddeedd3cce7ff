//! Procedural meshes for scenes built in code: spheres, quads and boxes.
//!
//! They exist for the lecture scenes in `assets/`, for tests with closed-form pixels, and for
//! embedders who want a quick scene. All are counter-clockwise seen from outside, with exact
//! analytic normals.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use super::Mesh;

/// A UV sphere of `radius` about the origin: `segments` around the Y axis, `rings` from pole to
/// pole. Normals are the exact radial directions.
pub fn uv_sphere(radius: f32, segments: u32, rings: u32, material: usize) -> Mesh {
    let segments = segments.max(3);
    let rings = rings.max(2);
    let mut mesh = Mesh { name: Some("sphere".into()), material, ..Mesh::default() };
    for ring in 0..=rings {
        let v = ring as f32 / rings as f32;
        let theta = v * PI; // from +Y down to −Y
        for seg in 0..=segments {
            let u = seg as f32 / segments as f32;
            let phi = u * 2.0 * PI;
            let n = Vec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            mesh.positions.push(radius * n);
            mesh.normals.push(n);
            mesh.tex_coords.push(Vec2::new(u, v));
        }
    }
    let row = segments + 1;
    for ring in 0..rings {
        for seg in 0..segments {
            let a = ring * row + seg;
            let b = a + row;
            // a — a+1 on the upper ring, b — b+1 below; counter-clockwise from outside.
            if ring != 0 {
                mesh.indices.extend([a, b, a + 1]);
            }
            if ring != rings - 1 {
                mesh.indices.extend([a + 1, b, b + 1]);
            }
        }
    }
    mesh
}

/// A square in the plane z = `z`, from (−half, −half) to (half, half), facing +Z.
pub fn quad(half: f32, z: f32, material: usize) -> Mesh {
    let positions = vec![
        Vec3::new(-half, -half, z),
        Vec3::new(half, -half, z),
        Vec3::new(half, half, z),
        Vec3::new(-half, half, z),
    ];
    Mesh {
        name: Some("quad".into()),
        normals: vec![Vec3::Z; 4],
        tex_coords: vec![Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.0)],
        positions,
        indices: vec![0, 1, 2, 0, 2, 3],
        material,
        ..Mesh::default()
    }
}

/// An axis-aligned box centerd on `center` with the given half extents, flat-shaded.
pub fn cuboid(center: Vec3, half: Vec3, material: usize) -> Mesh {
    let mut mesh = Mesh { name: Some("box".into()), material, ..Mesh::default() };
    // For each face: its normal and two in-plane axes with u × v = n (counter-clockwise).
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ];
    for (n, u, v) in faces {
        let base = mesh.positions.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            mesh.positions.push(center + half * (n + su * u + sv * v));
            mesh.normals.push(n);
            mesh.tex_coords.push(Vec2::new(0.5 + 0.5 * su, 0.5 - 0.5 * sv));
        }
        mesh.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::mesh::face_normal;

    /// Every triangle's winding must agree with its vertices' normals (counter-clockwise from
    /// outside), or back-face culling would remove the visible side.
    fn assert_outward(mesh: &Mesh) {
        for tri in mesh.indices.chunks_exact(3) {
            let p = tri.iter().map(|&i| mesh.positions[i as usize]).collect::<Vec<_>>();
            let n = face_normal(p[0], p[1], p[2]);
            let avg = tri.iter().map(|&i| mesh.normals[i as usize]).sum::<Vec3>();
            assert!(n.dot(avg) > 0.0, "triangle {tri:?} winds against its normals");
        }
    }

    #[test]
    fn shapes_wind_outward() {
        assert_outward(&uv_sphere(1.0, 16, 8, 0));
        assert_outward(&quad(1.0, 0.0, 0));
        assert_outward(&cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), 0));
    }

    #[test]
    fn sphere_is_closed_and_on_radius() {
        let s = uv_sphere(2.0, 16, 8, 0);
        assert!(s.positions.iter().all(|p| (p.length() - 2.0).abs() < 1e-5));
        // 16 segments × (2 pole rings of 1 triangle + 6 middle rings of 2).
        assert_eq!(s.triangle_count(), 16 * (2 + 6 * 2));
    }
}
