//! Cluster back-face culling: skipping, before the draw, runs of triangles that the pipeline
//! would cull anyway.
//!
//! On lavapipe every vertex is shaded, clipped and tested for facing on one thread before any
//! pixel is drawn, so a mesh seen from outside pays for its far half too (on the 1 M-triangle
//! sphere of the peer turntable, 18% of the frame). A mesh's index buffer is cut, in its own
//! order, into clusters of [`CLUSTER_TRIANGLES`] consecutive triangles; each cluster has a
//! bounding sphere and a cone that holds its triangles' normals. Per view, a cluster whose
//! every triangle faces away from the eye is left out of the draw, and the rest are drawn in
//! the same order as before: the frame is the same, bit for bit.
//!
//! The test is done in the model's own space, with the eye (or, for an orthographic camera,
//! the view direction) taken there by the inverse of the instance's transform. Facing is
//! affine-invariant: a triangle with winding normal N at point P faces away from the eye E iff
//! N·(E − P) < 0 (through a mirroring transform, the pipeline swaps its front face, and the test
//! stays the same).

use glam::{Mat3, Mat4, Vec3};

/// Triangles per cluster: small enough for a narrow cone on finely tessellated meshes, large
/// enough that the per-view test is a small fraction of the draw.
pub const CLUSTER_TRIANGLES: usize = 32;

/// The fewest clusters a mesh needs to be culled at all; below it the draw is too cheap for
/// the copies to pay.
const FEWEST_CLUSTERS: usize = 8;

/// An angle, in radians, added to every cone. A triangle is left out only where the eye sees it
/// from behind by more than this, so that no nearly edge-on triangle, whose facing the rasterizer
/// decides on snapped coordinates, is ever left out by a rounding of ours.
const MARGIN: f32 = 0.05;

/// Where the view is seen from, in a model's space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Viewpoint {
    /// A perspective camera's eye.
    Eye(Vec3),
    /// An orthographic camera's direction of view (unit).
    Direction(Vec3),
}

impl Viewpoint {
    /// The camera's viewpoint in the space of a model drawn with `model_from_world`, or `None`
    /// where the test does not apply: a camera that mirrors the image (it swaps what the
    /// rasterizer sees as front) or a transform that is not invertible.
    pub fn of(camera: &crate::scene::Camera, model_from_world: Mat4) -> Option<Viewpoint> {
        if Mat3::from_mat4(camera.world_from_view).determinant() <= 0.0 || !model_from_world.is_finite() {
            return None;
        }
        let point = if camera.is_orthographic() {
            Viewpoint::Direction(model_from_world.transform_vector3(camera.forward()).try_normalize()?)
        } else {
            Viewpoint::Eye(model_from_world.transform_point3(camera.eye()))
        };
        Some(point)
    }
}

/// One cluster: its triangles' indices, a sphere around their vertices and a cone around their
/// normals (widened by [`MARGIN`]).
#[derive(Clone, Copy, Debug)]
struct Cluster {
    count: u32,
    center: Vec3,
    radius: f32,
    axis: Vec3,
    cos_spread: f32,
    sin_spread: f32,
}

impl Cluster {
    /// The cluster of `triangles` (three indices each, at most [`CLUSTER_TRIANGLES`]), or `None`
    /// where its normals are not all within 90° of one axis, or some triangle is too thin for
    /// its normal to be trusted: such a cluster is always drawn.
    fn of(positions: &[Vec3], triangles: &[u32]) -> Option<Cluster> {
        let mut normals = [Vec3::ZERO; CLUSTER_TRIANGLES];
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for (t, normal) in triangles.chunks_exact(3).zip(&mut normals) {
            let corner = |k: usize| positions.get(t[k] as usize).copied();
            let p = [corner(0)?, corner(1)?, corner(2)?];
            let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
            let n = e1.cross(e2);
            // |e1 × e2| = |e1| |e2| sin(angle): below 1e-4 the triangle is a sliver whose
            // normal (and whose facing to the rasterizer) rounding may turn.
            if !n.is_finite() || n.length_squared() <= 1e-8 * e1.length_squared() * e2.length_squared() {
                return None;
            }
            *normal = n.normalize();
            for q in p {
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
        let normals = &normals[..triangles.len() / 3];
        let axis = normals.iter().copied().sum::<Vec3>().try_normalize()?;
        let cos_cone = normals.iter().map(|n| n.dot(axis)).fold(1.0f32, f32::min);
        let spread = cos_cone.clamp(-1.0, 1.0).acos() + MARGIN;
        if spread.is_nan() || spread >= std::f32::consts::FRAC_PI_2 {
            return None;
        }
        let center = 0.5 * (lo + hi);
        let radius =
            triangles.iter().map(|&i| positions[i as usize].distance_squared(center)).fold(0.0f32, f32::max).sqrt();
        Some(Cluster {
            count: triangles.len() as u32,
            center,
            // Rounding of the distances above, and of the test's own arithmetic.
            radius: radius * (1.0 + 1e-4) + 1e-6 * center.abs().max_element(),
            axis,
            cos_spread: spread.cos(),
            sin_spread: spread.sin(),
        })
    }

    /// Whether every triangle faces away from `viewpoint`.
    ///
    /// A triangle faces away from eye E iff N·(E − P) < 0. With V = E − C, d = |V| and P within
    /// R of C, N·(E − P) ≤ N·V + R; over the normals within θ of the axis A, N·V is largest at
    /// d cos(φ − θ), φ the angle between A and V. So with ψ = π − φ, the angle between A and
    /// C − E, all face away where ψ + θ < acos(R / d): cos ψ > (R/d) cos θ + √(1 − (R/d)²) sin θ,
    /// given R/d < cos θ. For a direction of view D, all face away where N·D > 0 for every N:
    /// the angle between A and D below 90° − θ, cos > sin θ.
    fn faces_away(&self, viewpoint: Viewpoint) -> bool {
        match viewpoint {
            Viewpoint::Eye(eye) => {
                let to_center = self.center - eye;
                let d = to_center.length();
                let ratio = self.radius / d;
                if !ratio.is_finite() || ratio >= self.cos_spread {
                    return false;
                }
                let cos_psi = self.axis.dot(to_center) / d;
                cos_psi > ratio * self.cos_spread + (1.0 - ratio * ratio).sqrt() * self.sin_spread
            }
            Viewpoint::Direction(direction) => self.axis.dot(direction) > self.sin_spread,
        }
    }
}

/// A mesh's clusters (only where some are cullable).
#[derive(Clone, Debug)]
pub struct Clusters {
    clusters: Vec<Option<Cluster>>,
    index_count: u32,
    /// The positions they were built from, so that a new pose rebuilds them only where the
    /// mesh moved.
    positions: Vec<Vec3>,
}

impl Clusters {
    /// The clusters of a mesh of `positions` and `indices` (three per triangle), or `None` for a
    /// mesh too small to be worth it or with no cluster that could ever be left out.
    pub fn of(positions: &[Vec3], indices: &[u32]) -> Option<Clusters> {
        let per = 3 * CLUSTER_TRIANGLES;
        if indices.len() < FEWEST_CLUSTERS * per {
            return None;
        }
        // Built on every core: on a 1 M-triangle mesh this is most of the upload.
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
        let share = indices.len().div_ceil(per).div_ceil(threads) * per;
        let clusters: Vec<Option<Cluster>> = std::thread::scope(|scope| {
            let parts: Vec<_> = indices
                .chunks(share)
                .map(|part| {
                    scope.spawn(move || part.chunks(per).map(|t| Cluster::of(positions, t)).collect::<Vec<_>>())
                })
                .collect();
            parts.into_iter().flat_map(|p| p.join().expect("building clusters does not panic")).collect()
        });
        clusters.iter().any(Option::is_some).then(|| Clusters {
            clusters,
            index_count: indices.len() as u32,
            positions: positions.to_vec(),
        })
    }

    /// The runs of indices (first, count) to draw from `viewpoint`, in order, adjacent clusters
    /// merged, into `runs` (cleared first); returns how many indices they hold.
    pub fn visible_runs(&self, viewpoint: Viewpoint, runs: &mut Vec<(u32, u32)>) -> u32 {
        runs.clear();
        let per = (3 * CLUSTER_TRIANGLES) as u32;
        let mut total = 0;
        for (i, cluster) in self.clusters.iter().enumerate() {
            if cluster.is_some_and(|c| c.faces_away(viewpoint)) {
                continue;
            }
            let first = i as u32 * per;
            let count = cluster.map_or_else(|| per.min(self.index_count - first), |c| c.count);
            total += count;
            match runs.last_mut() {
                Some((start, n)) if *start + *n == first => *n += count,
                _ => runs.push((first, count)),
            }
        }
        total
    }

    /// Whether these are the clusters of a mesh at `positions` (the same indices): true where a
    /// pose left the mesh where it was.
    pub fn built_from(&self, positions: &[Vec3]) -> bool {
        self.positions == positions
    }

    /// The number of indices of the whole mesh.
    pub fn index_count(&self) -> u32 {
        self.index_count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere of radius 1: `lat` bands of `lon` quads, two triangles each, wound
    /// counter-clockwise seen from outside.
    fn sphere(lat: u32, lon: u32) -> (Vec<Vec3>, Vec<u32>) {
        let mut positions = Vec::new();
        for i in 0..=lat {
            let theta = std::f32::consts::PI * i as f32 / lat as f32;
            for j in 0..=lon {
                let phi = std::f32::consts::TAU * j as f32 / lon as f32;
                positions.push(Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin()));
            }
        }
        let at = |i: u32, j: u32| i * (lon + 1) + j;
        let mut indices = Vec::new();
        for i in 0..lat {
            for j in 0..lon {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                if i + 1 < lat {
                    indices.extend([a, b, c]);
                }
                if i > 0 {
                    indices.extend([a, c, d]);
                }
            }
        }
        (positions, indices)
    }

    fn faces_away(positions: &[Vec3], t: &[u32], viewpoint: Viewpoint) -> bool {
        let (a, b, c) = (positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]);
        let n = (b - a).cross(c - a);
        match viewpoint {
            Viewpoint::Eye(eye) => n.dot(eye - a) < 0.0,
            Viewpoint::Direction(d) => n.dot(d) > 0.0,
        }
    }

    #[test]
    fn only_triangles_that_face_away_are_left_out_and_most_of_them_are() {
        let (positions, indices) = sphere(100, 200);
        let clusters = Clusters::of(&positions, &indices).expect("a fine sphere has cullable clusters");
        let mut runs = Vec::new();
        let viewpoints = [
            Viewpoint::Eye(Vec3::new(0.0, 0.6, 3.5)),
            Viewpoint::Eye(Vec3::new(-2.0, -1.0, 1.2)),
            Viewpoint::Eye(Vec3::new(0.0, 0.0, 1.05)),
            Viewpoint::Direction(Vec3::new(0.3, -0.5, -0.8).normalize()),
        ];
        for viewpoint in viewpoints {
            let total = clusters.visible_runs(viewpoint, &mut runs);
            let mut drawn = vec![false; indices.len() / 3];
            for &(first, count) in &runs {
                assert_eq!(first % 3, 0);
                for t in first / 3..(first + count) / 3 {
                    drawn[t as usize] = true;
                }
            }
            assert_eq!(total, runs.iter().map(|r| r.1).sum::<u32>());
            assert!(runs.windows(2).all(|w| w[0].0 + w[0].1 < w[1].0), "runs in order, merged");
            let (mut away, mut left_out) = (0, 0);
            for (t, triangle) in indices.chunks(3).enumerate() {
                let is_away = faces_away(&positions, triangle, viewpoint);
                assert!(drawn[t] || is_away, "{viewpoint:?}: triangle {t} faces the eye but was left out");
                away += usize::from(is_away);
                left_out += usize::from(!drawn[t]);
            }
            // The cones are conservative: not all of what faces away goes, but at least half.
            assert!(left_out * 2 > away, "{viewpoint:?}: left out {left_out} of the {away} facing away");
        }
    }

    #[test]
    fn from_inside_everything_faces_away_and_a_small_mesh_has_no_clusters() {
        let (positions, indices) = sphere(100, 200);
        let clusters = Clusters::of(&positions, &indices).unwrap();
        let mut runs = Vec::new();
        assert_eq!(clusters.visible_runs(Viewpoint::Eye(Vec3::ZERO), &mut runs), 0);
        assert!(runs.is_empty());
        // On the surface, the clusters around the eye hold it within their bounds: drawn.
        let on = clusters.visible_runs(Viewpoint::Eye(Vec3::X), &mut runs);
        assert!(on > 0 && on < clusters.index_count() / 2, "{on}");
        let (positions, indices) = sphere(4, 8);
        assert!(Clusters::of(&positions, &indices).is_none());
    }

    #[test]
    fn a_flat_sheet_is_culled_from_behind_and_drawn_from_the_front() {
        // 40 x 40 quads in the z = 0 plane facing +z.
        let n = 40u32;
        let positions: Vec<Vec3> =
            (0..=n).flat_map(|y| (0..=n).map(move |x| Vec3::new(x as f32, y as f32, 0.0))).collect();
        let at = |x: u32, y: u32| y * (n + 1) + x;
        let indices: Vec<u32> = (0..n)
            .flat_map(|y| {
                (0..n).flat_map(move |x| {
                    [at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y), at(x + 1, y + 1), at(x, y + 1)]
                })
            })
            .collect();
        let clusters = Clusters::of(&positions, &indices).unwrap();
        let mut runs = Vec::new();
        let all = indices.len() as u32;
        assert_eq!(clusters.visible_runs(Viewpoint::Eye(Vec3::new(20.0, 20.0, 30.0)), &mut runs), all);
        assert_eq!(clusters.visible_runs(Viewpoint::Eye(Vec3::new(20.0, 20.0, -300.0)), &mut runs), 0);
        assert_eq!(clusters.visible_runs(Viewpoint::Direction(Vec3::Z), &mut runs), 0);
        assert_eq!(clusters.visible_runs(Viewpoint::Direction(Vec3::NEG_Z), &mut runs), all);
        // Nearly edge-on from behind (within the margin): drawn.
        let grazing = Vec3::new(1.0, 0.0, 0.01).normalize();
        assert_eq!(clusters.visible_runs(Viewpoint::Direction(grazing), &mut runs), all);
    }
}
