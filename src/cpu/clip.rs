//! Clipping in homogeneous clip space, before the divide by w.
//!
//! Vulkan clips every primitive to the view volume −w ≤ x, y ≤ w, 0 ≤ z ≤ w. With reversed depth
//! the near plane is z = w and the far plane z = 0. Near and far are clipped exactly, as the GPU
//! does; for x and y a guard band (|x|, |y| ≤ 64 w) is enough: what lies between the viewport and
//! the band is cut by the rasterizer's bounding box, and the band only keeps fixed-point screen
//! coordinates small enough for exact 64-bit edge functions. Attributes are interpolated
//! linearly in clip space, which is what perspective-correct interpolation needs.

use glam::{Vec2, Vec3, Vec4};

/// |x|, |y| ≤ GUARD_BAND · w after clipping.
pub const GUARD_BAND: f32 = 64.0;

/// A vertex in clip space with the attributes the shading needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex {
    /// Clip-space position.
    pub clip: Vec4,
    /// World-space position.
    pub world: Vec3,
    /// World-space normal (not normalized).
    pub normal: Vec3,
    /// TEXCOORD_0.
    pub uv0: Vec2,
    /// TEXCOORD_1.
    pub uv1: Vec2,
    /// COLOR_0, linear RGBA.
    pub color: Vec4,
    /// World-space tangent (xyz, not normalized) and the bitangent's sign (w).
    pub tangent: Vec4,
}

impl ClipVertex {
    pub(super) fn lerp(a: &ClipVertex, b: &ClipVertex, t: f32) -> ClipVertex {
        ClipVertex {
            clip: a.clip + (b.clip - a.clip) * t,
            world: a.world + (b.world - a.world) * t,
            normal: a.normal + (b.normal - a.normal) * t,
            uv0: a.uv0 + (b.uv0 - a.uv0) * t,
            uv1: a.uv1 + (b.uv1 - a.uv1) * t,
            color: a.color + (b.color - a.color) * t,
            tangent: a.tangent + (b.tangent - a.tangent) * t,
        }
    }
}

/// The planes, as `dot(plane, clip) >= 0` inside.
const PLANES: [Vec4; 6] = [
    Vec4::new(0.0, 0.0, -1.0, 1.0),        // near: w − z ≥ 0
    Vec4::new(0.0, 0.0, 1.0, 0.0),         // far: z ≥ 0
    Vec4::new(1.0, 0.0, 0.0, GUARD_BAND),  // x ≥ −G w
    Vec4::new(-1.0, 0.0, 0.0, GUARD_BAND), // x ≤ G w
    Vec4::new(0.0, 1.0, 0.0, GUARD_BAND),  // y ≥ −G w
    Vec4::new(0.0, -1.0, 0.0, GUARD_BAND), // y ≤ G w
];

/// A convex polygon of at most 3 + 6 vertices (each plane adds at most one).
#[derive(Clone, Debug)]
pub struct Polygon {
    vertices: [ClipVertex; 9],
    len: usize,
}

impl Polygon {
    /// The polygon's vertices, in the triangle's winding.
    pub fn vertices(&self) -> &[ClipVertex] {
        &self.vertices[..self.len]
    }
}

/// Clips a triangle against the view volume (Sutherland–Hodgman). The result keeps the
/// triangle's winding; it is empty when nothing of the triangle is inside.
pub fn clip_triangle(triangle: [ClipVertex; 3]) -> Polygon {
    let mut poly = Polygon { vertices: [triangle[0]; 9], len: 3 };
    poly.vertices[..3].copy_from_slice(&triangle);
    for plane in PLANES {
        let d = |v: &ClipVertex| plane.dot(v.clip);
        if poly.vertices().iter().all(|v| d(v) >= 0.0) {
            continue;
        }
        let input = poly.clone();
        poly.len = 0;
        let n = input.len;
        for i in 0..n {
            let (a, b) = (&input.vertices[i], &input.vertices[(i + 1) % n]);
            let (da, db) = (d(a), d(b));
            if da >= 0.0 {
                poly.vertices[poly.len] = *a;
                poly.len += 1;
            }
            if (da >= 0.0) != (db >= 0.0) {
                // Always from the inside vertex, so that the two triangles sharing this edge
                // compute the very same point and no crack opens along the cut.
                poly.vertices[poly.len] = if da >= 0.0 {
                    ClipVertex::lerp(a, b, da / (da - db))
                } else {
                    ClipVertex::lerp(b, a, db / (db - da))
                };
                poly.len += 1;
            }
        }
        if poly.len < 3 {
            poly.len = 0;
            break;
        }
    }
    // In exact arithmetic every vertex is now inside the band; in f32 a cut through an edge
    // with coordinates near f32::MAX can land far outside it (the lerp cancels catastrophically),
    // which would overflow the rasterizer's fixed-point edge functions. Clamping only corrects
    // that rounding: it moves no vertex that the clip left inside.
    for v in &mut poly.vertices[..poly.len] {
        let band = GUARD_BAND * v.clip.w.max(0.0);
        v.clip.x = v.clip.x.clamp(-band, band);
        v.clip.y = v.clip.y.clamp(-band, band);
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32, w: f32) -> ClipVertex {
        ClipVertex {
            clip: Vec4::new(x, y, z, w),
            world: Vec3::new(x, y, z),
            normal: Vec3::Z,
            uv0: Vec2::ZERO,
            uv1: Vec2::ZERO,
            color: Vec4::ONE,
            tangent: Vec4::ZERO,
        }
    }

    #[test]
    fn inside_triangles_pass_unchanged() {
        let tri = [v(0.0, 0.0, 0.5, 1.0), v(1.0, 0.0, 0.5, 1.0), v(0.0, 1.0, 0.5, 1.0)];
        assert_eq!(clip_triangle(tri).vertices(), &tri);
    }

    #[test]
    fn the_near_plane_cuts_and_interpolates() {
        // One vertex in front of the near plane (z > w): it is cut at z = w.
        let tri = [v(0.0, 0.0, 0.5, 1.0), v(1.0, 0.0, 0.5, 1.0), v(0.0, 0.0, 1.5, 1.0)];
        let poly = clip_triangle(tri);
        assert_eq!(poly.vertices().len(), 4);
        for p in poly.vertices() {
            assert!(p.clip.z <= p.clip.w + 1e-6);
        }
        // The cut point on the edge from (0,0,0.5) to (0,0,1.5) is halfway: z = 1, world z = 1.
        assert!(poly.vertices().iter().any(|p| (p.world.z - 1.0).abs() < 1e-6));
    }

    #[test]
    fn cuts_through_huge_coordinates_stay_in_the_band() {
        // A mutated file's triangle (bits flipped in POSITION): x near ±f32::MAX, so the cut at
        // x = ±64 w computed in f32 lands at x ≈ −1e31 without the final clamp.
        let tri = [
            v(-1.3581729e38, 3.3523376, 0.8065629, 1.8440645),
            v(1.3581731e38, 2.6158402, 0.8065629, 1.7237177),
            v(1.3581731e38, 2.5533967, 0.8065629, 1.6659244),
        ];
        let poly = clip_triangle(tri);
        assert!(!poly.vertices().is_empty());
        for p in poly.vertices() {
            assert!(p.clip.x.abs() <= GUARD_BAND * p.clip.w && p.clip.y.abs() <= GUARD_BAND * p.clip.w, "{p:?}");
        }
    }

    #[test]
    fn wholly_outside_is_empty() {
        let tri = [v(0.0, 0.0, -0.5, 1.0), v(1.0, 0.0, -0.5, 1.0), v(0.0, 1.0, -0.1, 1.0)];
        assert!(clip_triangle(tri).vertices().is_empty());
    }
}
