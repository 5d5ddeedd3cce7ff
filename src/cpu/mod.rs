//! The CPU reference renderer: an independent rasterizer for the same scenes and views.
//!
//! It shares `scene/` and `shading.rs` (the CPU twin of the WGSL) with the GPU path and nothing
//! of `gpu/`. Per view: vertices go to clip space, triangles are clipped (`clip.rs`), divided by
//! w, mapped to the framebuffer and snapped to the sub-pixel grid, culled by their winding, and
//! rasterized at pixel centres with the top-left rule (`raster.rs`). A first pass keeps, per
//! pixel, the nearest triangle by reversed-Z depth (`Greater` wins, ties keep the first drawn,
//! in scene order as on the GPU); a second pass shades each visible pixel once, with
//! perspective-correct attributes (`interpolate.rs`). Rows are split into bands over threads.
//!
//! Readable first, fast enough second: the suite renders hundreds of small frames with it.

mod clip;
#[cfg(debug_assertions)]
mod fault;
mod interpolate;
mod raster;

#[cfg(debug_assertions)]
pub use fault::Fault;

use glam::{DVec2, Mat3, Vec3, Vec4};

use crate::Error;
use crate::frame::{Color, ColorFormat, Frame};
use crate::render::{Renderer, View};
use crate::scene::{Light, Material, Scene};
use crate::shading::{self, srgb_encode};
use clip::{ClipVertex, clip_triangle};

/// An image side larger than this is refused (the GPU adapters seen allow 8192 to 16384).
pub const MAX_SIDE: u32 = 16384;

/// The CPU reference renderer.
#[derive(Clone, Debug)]
pub struct CpuRenderer {
    threads: usize,
    #[cfg(debug_assertions)]
    fault: Option<Fault>,
}

impl Default for CpuRenderer {
    fn default() -> Self {
        CpuRenderer::new()
    }
}

/// One instance, in world space.
#[derive(Clone, Debug)]
struct WorldMesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    indices: Vec<u32>,
    material: usize,
    cull_back: bool,
    mirrored: bool,
}

/// A scene prepared for the CPU renderer: every instance transformed to world space once.
#[derive(Clone, Debug)]
pub struct CpuScene {
    meshes: Vec<WorldMesh>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    ambient: Vec3,
}

impl CpuScene {
    /// Replaces the lights (validated).
    pub fn set_lights(&mut self, lights: &[Light]) -> Result<(), Error> {
        crate::scene::validate_lights(lights)?;
        self.lights = lights.to_vec();
        Ok(())
    }
}

/// Rows `y0..` of the frame, owned by one thread while it renders them.
struct Band<'a> {
    y0: usize,
    /// RGBA, linear, unclamped.
    color: &'a mut [f32],
    depth: &'a mut [f32],
}

/// A triangle after clipping, projection and setup.
struct ScreenTriangle {
    setup: raster::Setup,
    /// Framebuffer positions (unsnapped), in the setup's vertex order.
    fb: [DVec2; 3],
    z: [f32; 3],
    inv_w: [f32; 3],
    world: [Vec3; 3],
    normal: [Vec3; 3],
    material: u32,
    /// Front-facing, after the instance's mirroring.
    front: bool,
}

impl CpuRenderer {
    /// A renderer using every available core.
    pub fn new() -> Self {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        CpuRenderer::with_threads(threads)
    }

    /// A renderer using `threads` threads (at least 1).
    pub fn with_threads(threads: usize) -> Self {
        CpuRenderer {
            threads: threads.max(1),
            #[cfg(debug_assertions)]
            fault: None,
        }
    }

    /// The same renderer with a deliberate mistake, to prove that the verification suite notices
    /// it. Only in debug builds: a release build has neither this method nor the behaviour.
    #[cfg(debug_assertions)]
    pub fn with_fault(mut self, fault: Fault) -> Self {
        self.fault = Some(fault);
        self
    }

    /// Validates `scene` and transforms every instance to world space.
    pub fn upload(&self, scene: &Scene) -> Result<CpuScene, Error> {
        scene.validate()?;
        #[allow(unused_mut)]
        let mut scene_copy = std::borrow::Cow::Borrowed(scene);
        #[cfg(debug_assertions)]
        if let Some(fault) = self.fault {
            scene_copy = std::borrow::Cow::Owned(fault.perturb_scene(scene));
        }
        let scene = scene_copy.as_ref();
        let meshes = scene
            .instances
            .iter()
            .map(|inst| {
                let mesh = &scene.meshes[inst.mesh];
                let normal_from_model: Mat3 = inst.normal_from_model();
                WorldMesh {
                    positions: mesh.positions.iter().map(|&p| inst.world_from_model.transform_point3(p)).collect(),
                    normals: mesh.normals.iter().map(|&n| normal_from_model * n).collect(),
                    indices: mesh.indices.clone(),
                    material: mesh.material,
                    cull_back: !scene.materials[mesh.material].double_sided,
                    mirrored: inst.is_mirrored(),
                }
            })
            .collect();
        Ok(CpuScene {
            meshes,
            materials: scene.materials.clone(),
            lights: scene.lights.clone(),
            ambient: scene.ambient,
        })
    }

    fn reversed_fill_rule(&self) -> bool {
        #[cfg(debug_assertions)]
        if self.fault == Some(Fault::ReversedFillRule) {
            return true;
        }
        false
    }

    /// Clips, projects and sets up every triangle of the view.
    fn triangles(&self, scene: &CpuScene, view: &View) -> Vec<ScreenTriangle> {
        let clip_from_world = view.camera.clip_from_world(view.aspect());
        let (w, h) = (view.width as f64, view.height as f64);
        let reversed = self.reversed_fill_rule();
        let mut out = Vec::new();
        for mesh in &scene.meshes {
            let clip: Vec<Vec4> = mesh.positions.iter().map(|p| clip_from_world * p.extend(1.0)).collect();
            for tri in mesh.indices.chunks_exact(3) {
                let corner = |i: u32| ClipVertex {
                    clip: clip[i as usize],
                    world: mesh.positions[i as usize],
                    normal: mesh.normals[i as usize],
                };
                let polygon = clip_triangle([corner(tri[0]), corner(tri[1]), corner(tri[2])]);
                let vertices = polygon.vertices();
                for k in 1..vertices.len().saturating_sub(1) {
                    let fan = [vertices[0], vertices[k], vertices[k + 1]];
                    // Viewport: x right, y down, depth = z_ndc.
                    let fb = fan.map(|v| {
                        let ndc = v.clip.truncate() / v.clip.w;
                        [(ndc.x as f64 * 0.5 + 0.5) * w, (0.5 - ndc.y as f64 * 0.5) * h]
                    });
                    // Negative area with y down is counter-clockwise in NDC: the front face,
                    // unless the instance mirrors.
                    let ccw = raster::signed_area(fb) < 0;
                    let front = ccw != mesh.mirrored;
                    if mesh.cull_back && !front {
                        continue;
                    }
                    let Some(setup) = raster::setup(fb, reversed) else { continue };
                    // The setup's vertex order, which may have swapped the last two.
                    let order = if setup.swapped { [0, 2, 1] } else { [0, 1, 2] };
                    out.push(ScreenTriangle {
                        setup,
                        fb: order.map(|i| DVec2::new(fb[i][0], fb[i][1])),
                        z: order.map(|i| fan[i].clip.z / fan[i].clip.w),
                        inv_w: order.map(|i| 1.0 / fan[i].clip.w),
                        world: order.map(|i| fan[i].world),
                        normal: order.map(|i| fan[i].normal),
                        material: mesh.material as u32,
                        front,
                    });
                }
            }
        }
        out
    }

    /// Renders `view` of `scene`.
    pub fn render(&self, scene: &CpuScene, view: &View) -> Result<Frame, Error> {
        let (width, height) = (view.width, view.height);
        view.check_size(MAX_SIDE, "CPU renderer")?;
        crate::scene::validate_camera(&view.camera)?;
        let triangles = self.triangles(scene, view);
        let w = width as usize;
        let pixels = w * height as usize;
        let mut color = vec![0f32; pixels * 4];
        let mut depth = vec![0f32; pixels];

        // Bands of rows, dealt round-robin to the threads so that busy regions are shared.
        let band_rows = (height as usize).div_ceil(self.threads * 8).max(1);
        let bands = color.chunks_mut(band_rows * w * 4).zip(depth.chunks_mut(band_rows * w)).enumerate();
        let bands: Vec<Band> = bands.map(|(i, (color, depth))| Band { y0: i * band_rows, color, depth }).collect();
        let threads = self.threads.min(bands.len());
        let mut work: Vec<Vec<Band>> = (0..threads).map(|_| Vec::new()).collect();
        for (i, band) in bands.into_iter().enumerate() {
            work[i % threads].push(band);
        }
        std::thread::scope(|s| {
            for bands in work {
                let triangles = &triangles;
                s.spawn(move || {
                    for band in bands {
                        self.render_band(scene, view, triangles, band);
                    }
                });
            }
        });

        let color = match view.format {
            ColorFormat::LinearF32 => Color::LinearF32(color),
            ColorFormat::Linear8 => Color::Linear8(quantize(&color, |v| v)),
            ColorFormat::Srgb8 => Color::Srgb8(quantize(&color, srgb_encode)),
        };
        Ok(Frame { width, height, color, depth: view.depth.then_some(depth) })
    }

    fn render_band(&self, scene: &CpuScene, view: &View, triangles: &[ScreenTriangle], band: Band) {
        let Band { y0, color, depth } = band;
        let w = view.width as usize;
        let rows = depth.len() / w;
        let (y0, y1) = (y0 as i64, (y0 + rows) as i64 - 1);
        // Visibility: the nearest triangle per pixel (reversed Z: greater is nearer).
        let mut visible = vec![u32::MAX; depth.len()];
        depth.fill(0.0);
        for (t, tri) in triangles.iter().enumerate() {
            let [bx0, by0, bx1, by1] = tri.setup.bounds;
            let (ys, ye) = (by0.max(y0), by1.min(y1));
            let (xs, xe) = (bx0.max(0), bx1.min(w as i64 - 1));
            for y in ys..=ye {
                for x in xs..=xe {
                    if !tri.setup.covers(x, y) {
                        continue;
                    }
                    let lambda = interpolate::barycentrics(&tri.fb, DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
                    let z = interpolate::depth(lambda, tri.z);
                    let i = (y - y0) as usize * w + x as usize;
                    if z > depth[i] {
                        depth[i] = z;
                        visible[i] = t as u32;
                    }
                }
            }
        }
        // Shading: each visible pixel once.
        let background = view.background;
        for (i, &t) in visible.iter().enumerate() {
            let out = &mut color[i * 4..i * 4 + 4];
            if t == u32::MAX {
                out.copy_from_slice(&background);
                continue;
            }
            let tri = &triangles[t as usize];
            let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + y0 as f64 + 0.5);
            let lambda = interpolate::barycentrics(&tri.fb, DVec2::new(x, y));
            let k = interpolate::perspective_weights(lambda, tri.inv_w);
            let p = tri.world[0] * k[0] + tri.world[1] * k[1] + tri.world[2] * k[2];
            let mut n = (tri.normal[0] * k[0] + tri.normal[1] * k[1] + tri.normal[2] * k[2]).normalize();
            // Only double-sided materials get here with a back face: turn N to the viewer.
            if !tri.front {
                n = -n;
            }
            let v = shading::view_direction(&view.camera, p);
            let material = &scene.materials[tri.material as usize];
            let colour = self.shade(material, n, v, p, &scene.lights, scene.ambient);
            out.copy_from_slice(&[colour.x, colour.y, colour.z, 1.0]);
        }
    }

    fn shade(&self, material: &Material, n: Vec3, v: Vec3, p: Vec3, lights: &[Light], i_la: Vec3) -> Vec3 {
        #[cfg(debug_assertions)]
        if self.fault == Some(Fault::NoBTerm) {
            return fault::shade_without_b(material, n, v, p, lights, i_la);
        }
        shading::shade(material, n, v, p, lights, i_la)
    }
}

/// clamp(encode(v), 0, 1) to bytes, rounding to nearest (as unorm conversion does); alpha is
/// never encoded.
fn quantize(linear: &[f32], encode: impl Fn(f32) -> f32) -> Vec<u8> {
    let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    linear
        .chunks_exact(4)
        .flat_map(|p| [byte(encode(p[0])), byte(encode(p[1])), byte(encode(p[2])), byte(p[3])])
        .collect()
}

impl Renderer for CpuRenderer {
    type Prepared = CpuScene;

    fn prepare(&self, scene: &Scene) -> Result<CpuScene, Error> {
        self.upload(scene)
    }

    fn render(&self, prepared: &CpuScene, view: &View) -> Result<Frame, Error> {
        CpuRenderer::render(self, prepared, view)
    }
}
