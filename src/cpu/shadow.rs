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
/// texel, rows top to bottom (0 where nothing casts; `None`, all 0, for a face that no caster
/// reaches).
pub(crate) struct ShadowMaps {
    shadows: Shadows,
    lights: Vec<Option<(LightShadow, Vec<FaceDepth>)>>,
}

/// One face's depth per texel; `None` where no caster reaches the face.
type FaceDepth = Option<Vec<f32>>;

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
                    // A face that no caster reaches has no map (`LightShadow::unreached`).
                    let depths = shadow
                        .faces
                        .iter()
                        .enumerate()
                        .map(|(k, f)| {
                            let drawn = shadow.unreached & (1 << k) == 0;
                            drawn.then(|| face_depth(renderer, scene, f, &shadow.idle, shadows.map_size))
                        })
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
            depths[face].as_ref().map_or(0.0, |map| map[y as usize * size + x as usize])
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

#[cfg(test)]
mod tests {
    use glam::Mat4;

    use super::*;
    use crate::scene::{Attenuation, Light, Material, Scene, shapes};

    /// What the maps save is only what they would not hold: a face that no caster reaches,
    /// rasterized anyway, is the far plane (0) on every texel, whatever the light and with the
    /// floor (whose triangles are larger than any face's view of them) among the casters.
    #[test]
    fn a_face_no_caster_reaches_would_hold_nothing() {
        let mut scene = Scene::new();
        let material = scene.add_material(Material::default());
        let floor = scene.add_mesh(shapes::quad(3.0, 0.0, material));
        let turned =
            Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)) * Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        scene.add_instance(floor, turned);
        let sphere = scene.add_mesh(shapes::uv_sphere(0.8, 24, 12, material));
        scene.add_instance(sphere, Mat4::from_translation(Vec3::new(0.5, -0.2, 0.0)));
        let box_mesh = scene.add_mesh(shapes::cuboid(Vec3::new(-1.5, -0.5, 1.0), Vec3::splat(0.5), material));
        scene.add_instance(box_mesh, Mat4::IDENTITY);
        let renderer = CpuRenderer::new();
        let prepared = renderer.prepare(&scene).unwrap();
        let shadows = Shadows { map_size: 128, ..Shadows::of(crate::shadow::ShadowLights::All) };
        let mut unreached_faces = 0;
        for eye in
            [Vec3::new(2.5, 0.8, 0.4), Vec3::new(0.0, 4.0, 0.0), Vec3::new(-4.0, -0.9, 3.0), Vec3::new(0.2, -3.0, 0.1)]
        {
            let light = Light::point(eye, Vec3::ONE, Attenuation::new(1.0, 0.0, 0.0));
            let shadow = plan(&[light], &[true], &prepared.casters, &shadows)[0].clone().unwrap();
            // With nothing left out: the floor too may fall on a face.
            let unreached = prepared.casters.unreached(eye, &[]);
            for (k, face) in shadow.faces.iter().enumerate().filter(|(k, _)| unreached & (1 << k) != 0) {
                let depth = face_depth(&renderer, &prepared, face, &[], shadows.map_size);
                assert!(depth.iter().all(|&d| d == 0.0), "eye {eye}, face {k}");
                unreached_faces += 1;
            }
        }
        assert!(unreached_faces >= 6, "the lights leave faces unreached: {unreached_faces}");
    }
}
