//! The reference's shadow maps: each casting light's faces (`shadow::plan`), rasterized from
//! the casters by the reference's own rules for a view — pixel centers, the top-left rule,
//! reversed depth with `Greater` winning, MASK materials kept by their cutoff — but both faces
//! of every triangle, and read by `shading::visibility`.

use glam::Vec3;

use super::{CpuRenderer, CpuScene, ViewTriangles, raster};
use crate::render::View;
use crate::scene::{AlphaMode, Camera, Topology};
use crate::shadow::{LightShadow, ShadowFace, Shadows, plan};

/// One render's maps: per light (in shading order), its faces and each face's depth per
/// texel, rows top to bottom (0 where nothing casts).
pub(crate) struct ShadowMaps {
    shadows: Shadows,
    lights: Vec<Option<(LightShadow, Vec<Vec<f32>>)>>,
}

impl ShadowMaps {
    /// The maps of `shadows` over `scene`, or `None` where no light casts.
    pub fn build(renderer: &CpuRenderer, scene: &CpuScene, shadows: &Shadows) -> Option<Self> {
        if !shadows.any() {
            return None;
        }
        let casts: Vec<bool> = scene
            .light_indices
            .iter()
            .zip(&scene.lights)
            .map(|(&index, light)| shadows.lights.casts(index, light))
            .collect();
        let plans = plan(&scene.lights, &casts, &scene.casters, shadows);
        let lights: Vec<_> = plans
            .into_iter()
            .map(|p| {
                p.map(|shadow| {
                    let depths = shadow
                        .faces
                        .iter()
                        .map(|f| face_depth(renderer, scene, f, &shadow.idle, shadows.map_size))
                        .collect();
                    (shadow, depths)
                })
            })
            .collect();
        lights.iter().any(Option::is_some).then(|| ShadowMaps { shadows: shadows.clone(), lights })
    }

    /// Whether light `j` has maps (it casts, and something can be shadowed by it).
    pub fn casts(&self, j: usize) -> bool {
        self.lights.get(j).is_some_and(Option::is_some)
    }

    /// V_j of light `j` at the point `p` with normal `n_g` and direction to the light `l`; 1 for
    /// a light with no maps.
    pub fn visibility(&self, j: usize, (p, n_g, l): (Vec3, Vec3, Vec3)) -> f32 {
        let Some(Some((shadow, depths))) = self.lights.get(j) else { return 1.0 };
        let size = self.shadows.map_size as usize;
        crate::shading::visibility(shadow, &self.shadows, (p, n_g, l), |face, x, y| {
            depths[face][y as usize * size + x as usize]
        })
    }
}

/// One face's depth per texel: the casters (but the `idle` instances) rasterized as a view of
/// `size × size` pixels through the face's projection, unculled.
fn face_depth(renderer: &CpuRenderer, scene: &CpuScene, face: &ShadowFace, idle: &[usize], size: u32) -> Vec<f32> {
    // The view only sizes the raster (points and lines, which use its sizes, do not cast).
    let camera = Camera::look_at(Vec3::Z, Vec3::ZERO, Vec3::Y, Camera::perspective(1.0, 0.1));
    let view = View::new(camera, size, size);
    let mut opaque = Vec::new();
    for mesh in &scene.meshes {
        let material = &scene.materials[mesh.material];
        let idle = idle.contains(&(mesh.instance as usize));
        if mesh.topology == Topology::Triangles && material.alpha_mode != AlphaMode::Blend && !idle {
            renderer.mesh_triangles(mesh, None, (face.clip_from_world, &view), false, &mut opaque);
        }
    }
    let triangles = ViewTriangles { opaque, blended: Vec::new() };
    // Bands of rows over the renderer's threads, as a view's.
    let rows = size as i64;
    let threads = renderer.threads.min(size as usize).max(1) as i64;
    let band = (rows + threads - 1) / threads;
    std::thread::scope(|s| {
        let bands: Vec<_> = (0..threads)
            .map(|t| {
                let triangles = &triangles;
                let (y0, y1) = (t * band, ((t + 1) * band).min(rows) - 1);
                s.spawn(move || {
                    if y0 > y1 {
                        return Vec::new();
                    }
                    renderer.visibility(scene, triangles, (size as usize, y0, y1), &raster::CENTER).1
                })
            })
            .collect();
        bands.into_iter().flat_map(|b| b.join().expect("a shadow map band panicked")).collect()
    })
}
