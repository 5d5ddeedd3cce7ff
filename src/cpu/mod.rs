//! The CPU reference renderer: an independent rasterizer for the same scenes and views.
//!
//! It shares `scene/` and `shading.rs` (the CPU twin of the WGSL) with the GPU path and nothing
//! of `gpu/`. Per view: vertices go to clip space, points and line segments become two triangles
//! each on screen (`expand.rs`), triangles are clipped (`clip.rs`), divided by
//! w, mapped to the framebuffer and snapped to the sub-pixel grid, culled by their winding, and
//! rasterized with the top-left rule (`raster.rs`) at the pixel centers, or with 4 samples at
//! Vulkan's standard sample positions. A first pass keeps, per sample, the nearest opaque or
//! masked triangle by reversed-Z depth (`Greater` wins, ties keep the first drawn, in scene order
//! as on the GPU; a masked sample whose alpha is below the cutoff is no sample at all); a second
//! pass shades each pixel once per triangle visible at any of its samples, with
//! perspective-correct attributes at the pixel center (`interpolate.rs`; the GPU's default
//! interpolation, not centroid) and textures sampled as Vulkan does (`texture.rs`); a third
//! blends the BLEND instances back to front, testing depth without writing it. Samples are stored
//! in the output's 8 bits and resolved by averaging in linear light, as lavapipe resolves sRGB
//! targets. Rows are split into bands over threads.
//!
//! Texture derivatives come from the 2×2 pixel quad, as on a GPU: the attribute at the quad's
//! top-left, top-right and bottom-left pixels, evaluated on the triangle's own plane.
//!
//! Readable first, fast enough second: the suite renders hundreds of small frames with it.

mod clip;
mod expand;
#[cfg(feature = "fault-injection")]
mod fault;
mod interpolate;
mod probe;
mod raster;
mod rules;
mod shadow;
mod texture;

#[cfg(feature = "fault-injection")]
pub use fault::Fault;
pub use probe::{LightProbe, Probe};

use glam::{DVec2, Mat3, Vec2, Vec3, Vec4};

use crate::aov::{Aov, AovFrame, Moment, flow_from_moved, moved_positions};
use crate::color::{quantize, srgb_decode, srgb_encode};
use crate::error::Error;
use crate::frame::{Color, ColorFormat, Frame};
use crate::lens::Lens;
use crate::render::{Renderer, View, back_to_front};
use crate::scene::{AlphaMode, Light, Material, Scene, Texture, TextureRef, Topology};
use crate::shading::{self, ClearcoatCoefficients, Coefficients, SurfaceSamples, Terms};
use clip::{ClipVertex, clip_triangle};
use rules::Rules;
use shadow::ShadowMaps;

/// An image side larger than this is refused (the GPU adapters seen allow 8192 to 16384).
pub const MAX_SIDE: u32 = 16384;

/// The CPU reference renderer.
#[derive(Clone, Debug)]
pub struct CpuRenderer {
    threads: usize,
    /// [`Rules::STANDARD`], but for a deliberate fault (`fault.rs`).
    rules: Rules,
}

impl Default for CpuRenderer {
    fn default() -> Self {
        CpuRenderer::new()
    }
}

/// One instance, in world space, with every vertex attribute filled in.
#[derive(Clone, Debug)]
struct WorldMesh {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uv0: Vec<Vec2>,
    uv1: Vec<Vec2>,
    colors: Vec<Vec4>,
    /// World-space tangents, w the bitangent's sign times the instance's mirroring (±1).
    tangents: Vec<Vec4>,
    indices: Vec<u32>,
    topology: Topology,
    material: usize,
    /// The instance's index in the scene (the `instance` AOV).
    instance: u32,
    cull_back: bool,
    mirrored: bool,
    /// The center of the instance's world bounds (the blending order's key).
    center: Vec3,
}

/// What the equation takes at a surface point (the shading's inputs).
pub(crate) struct Surface {
    pub c: Coefficients,
    pub p: Vec3,
    pub n: Vec3,
    /// The interpolated normal (turned to the viewer on a back face) before any normal map:
    /// what a shadow map's bias moves P along.
    pub n_g: Vec3,
    pub v: Vec3,
    /// KHR_materials_clearcoat's coefficients and its normal N_c, for a lit material with a
    /// clearcoat.
    pub clearcoat: Option<(ClearcoatCoefficients, Vec3)>,
}

/// A scene prepared for the CPU renderer: every instance transformed to world space once.
#[derive(Clone, Debug)]
pub struct CpuScene {
    meshes: Vec<WorldMesh>,
    /// How many instances the scene has, hidden ones too (a flow's moment must have as many).
    instances: usize,
    pub(crate) materials: Vec<Material>,
    textures: Vec<Texture>,
    /// In shading order.
    pub(crate) lights: Vec<Light>,
    /// The index in the scene's lights of each of `lights` (the order a view's shadow options
    /// name them in).
    light_indices: Vec<usize>,
    /// What the shadow maps are made from (`shadow::Casters`).
    casters: crate::shadow::Casters,
    pub(crate) ambient: Vec3,
}

/// What one render writes: the view, its AOV (`None` for the picture), and the shadow maps of
/// the lights that cast.
#[derive(Clone, Copy)]
struct Output<'a> {
    view: &'a View,
    aov: Option<Aov>,
    shadows: Option<&'a ShadowMaps>,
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
    uv0: [Vec2; 3],
    uv1: [Vec2; 3],
    color: [Vec4; 3],
    tangent: [Vec4; 3],
    material: u32,
    instance: u32,
    /// Front-facing, after the instance's mirroring.
    front: bool,
}

/// The triangles of one view: opaque and masked ones in scene order, blended instances back to
/// front.
struct ViewTriangles {
    opaque: Vec<ScreenTriangle>,
    blended: Vec<Vec<ScreenTriangle>>,
}

impl ScreenTriangle {
    /// Perspective-correct weights at a framebuffer point (which may lie outside the triangle:
    /// its plane extends, as for a GPU's helper pixels).
    fn weights(&self, x: f64, y: f64) -> [f32; 3] {
        let lambda = interpolate::barycentrics(&self.fb, DVec2::new(x, y));
        interpolate::perspective_weights(lambda, self.inv_w)
    }

    /// Depth at the point `offset` (1/256 of a pixel) into pixel (x, y).
    fn depth_at(&self, x: i64, y: i64, offset: [i64; 2]) -> f32 {
        let scale = (1 << raster::SUBPIXEL_BITS) as f64;
        let p = DVec2::new(x as f64 + offset[0] as f64 / scale, y as f64 + offset[1] as f64 / scale);
        interpolate::depth(interpolate::barycentrics(&self.fb, p), self.z)
    }
}

fn mix<T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T> + Copy>(v: &[T; 3], k: [f32; 3]) -> T {
    v[0] * k[0] + v[1] * k[1] + v[2] * k[2]
}

impl CpuRenderer {
    /// A renderer using every available core.
    pub fn new() -> Self {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        CpuRenderer::with_threads(threads)
    }

    /// A renderer using `threads` threads (at least 1).
    pub fn with_threads(threads: usize) -> Self {
        CpuRenderer { threads: threads.max(1), rules: Rules::STANDARD }
    }

    /// Validates `scene` and transforms every instance to world space.
    pub fn prepare(&self, scene: &Scene) -> Result<CpuScene, Error> {
        scene.validate()?;
        let scene = self.rules.scene(scene);
        let meshes = world_meshes(&scene);
        Ok(CpuScene {
            meshes,
            instances: scene.instances.len(),
            materials: scene.materials.clone(),
            textures: scene.textures.clone(),
            lights: crate::scene::shading_order(&scene.lights),
            light_indices: crate::scene::shading_order_indices(&scene.lights),
            casters: crate::shadow::Casters::of(&scene),
            ambient: scene.ambient,
        })
    }

    /// Clips, projects and sets up the triangles of one instance: its own, or the quads of its
    /// points and segments (`expand.rs`), of `view`'s sizes. Where `moved` is given (a flow's
    /// pass, `aov/flow.rs`), the triangles carry those world positions of their vertices instead
    /// of their own: they are rasterized where they are, P is where they moved.
    fn mesh_triangles(
        &self,
        mesh: &WorldMesh,
        moved: Option<&[Vec3]>,
        (clip_from_world, view): (glam::Mat4, &View),
        cull: bool,
        out: &mut Vec<ScreenTriangle>,
    ) {
        let clip: Vec<Vec4> = mesh.positions.iter().map(|p| clip_from_world * p.extend(1.0)).collect();
        let world = moved.unwrap_or(&mesh.positions);
        let corner = |i: u32| {
            let i = i as usize;
            ClipVertex {
                clip: clip[i],
                world: world[i],
                normal: mesh.normals[i],
                uv0: mesh.uv0[i],
                uv1: mesh.uv1[i],
                color: mesh.colors[i],
                tangent: mesh.tangents[i],
            }
        };
        let size = (view.width as f64, view.height as f64, self.rules.sample_offsets(view.samples));
        let viewport = glam::Vec2::new(view.width as f32, view.height as f32);
        match mesh.topology {
            Topology::Triangles => {
                for tri in mesh.indices.chunks_exact(3) {
                    let corners = [corner(tri[0]), corner(tri[1]), corner(tri[2])];
                    self.set_up(corners, mesh, (true, cull && mesh.cull_back), size, out);
                }
            }
            Topology::Points => {
                for &i in &mesh.indices {
                    let quad = expand::point_quad(corner(i), view.point_size, viewport);
                    for t in expand::QUAD_TRIANGLES {
                        self.set_up(t.map(|k| quad[k]), mesh, (false, false), size, out);
                    }
                }
            }
            Topology::Lines => {
                for segment in mesh.indices.chunks_exact(2) {
                    let (a, b) = (corner(segment[0]), corner(segment[1]));
                    let Some(quad) = expand::segment_quad(a, b, view.line_width, viewport) else { continue };
                    for t in expand::QUAD_TRIANGLES {
                        self.set_up(t.map(|k| quad[k]), mesh, (false, false), size, out);
                    }
                }
            }
        }
    }

    /// Clips one triangle of `mesh`, projects it to a framebuffer of `(w, h)` pixels and sets it
    /// up for coverage; a back face is left out where `cull_back`. A triangle that does not
    /// `face` (a point's or a segment's) is always front-facing: its normal is never flipped.
    fn set_up(
        &self,
        tri: [ClipVertex; 3],
        mesh: &WorldMesh,
        (faces, cull_back): (bool, bool),
        (w, h, offsets): (f64, f64, &[[i64; 2]]),
        out: &mut Vec<ScreenTriangle>,
    ) {
        let polygon = clip_triangle(tri);
        let vertices = polygon.vertices();
        for k in 1..vertices.len().saturating_sub(1) {
            let fan = [vertices[0], vertices[k], vertices[k + 1]];
            // Viewport: x right, y down, depth = z_ndc.
            let fb = fan.map(|v| {
                let ndc = v.clip.truncate() / v.clip.w;
                [(ndc.x as f64 * 0.5 + 0.5) * w, (0.5 - ndc.y as f64 * 0.5) * h]
            });
            // Negative area with y down is counter-clockwise in NDC: the front face, unless
            // the instance mirrors.
            let ccw = raster::signed_area(fb) < 0;
            let front = !faces || ccw != mesh.mirrored;
            if cull_back && !front {
                continue;
            }
            let Some(setup) = raster::setup(fb, self.rules.reversed_fill_rule) else { continue };
            // A triangle that covers no sample of the target is kept by nothing: most of a
            // million-triangle model's at 128² (432 MB of triangles, to page in, otherwise).
            if !setup.may_cover((w as i64, h as i64), offsets) {
                continue;
            }
            // The setup's vertex order, which may have swapped the last two.
            let order = if setup.swapped { [0, 2, 1] } else { [0, 1, 2] };
            out.push(ScreenTriangle {
                setup,
                fb: order.map(|i| DVec2::new(fb[i][0], fb[i][1])),
                z: order.map(|i| fan[i].clip.z / fan[i].clip.w),
                inv_w: order.map(|i| 1.0 / fan[i].clip.w),
                world: order.map(|i| fan[i].world),
                normal: order.map(|i| fan[i].normal),
                uv0: order.map(|i| fan[i].uv0),
                uv1: order.map(|i| fan[i].uv1),
                color: order.map(|i| fan[i].color),
                tangent: order.map(|i| fan[i].tangent),
                material: mesh.material as u32,
                instance: mesh.instance,
                front,
            });
        }
    }

    /// The triangles of `view`. Where BLEND surfaces do not `blend` (the surface AOVs), the
    /// blended ones come (still back to front) after the opaque ones, as surfaces that hide what
    /// is behind them.
    /// `moved` (per instance of the scene) is a flow's ([`Self::mesh_triangles`]).
    fn triangles(&self, scene: &CpuScene, view: &View, blend: bool, moved: Option<&[Vec<Vec3>]>) -> ViewTriangles {
        let clip_from_world = view.camera.clip_from_world(view.aspect());
        let seen = (clip_from_world, view);
        let moved_of = |mesh: &WorldMesh| moved.map(|m| m[mesh.instance as usize].as_slice());
        let mut opaque = Vec::new();
        let mut blend_meshes = Vec::new();
        for mesh in &scene.meshes {
            if scene.materials[mesh.material].alpha_mode == AlphaMode::Blend {
                blend_meshes.push(mesh);
            } else {
                self.mesh_triangles(mesh, moved_of(mesh), seen, true, &mut opaque);
            }
        }
        let centers: Vec<Vec3> = blend_meshes.iter().map(|m| m.center).collect();
        let blended: Vec<Vec<ScreenTriangle>> = back_to_front(&centers, &view.camera)
            .into_iter()
            .map(|i| {
                let mut tris = Vec::new();
                self.mesh_triangles(blend_meshes[i], moved_of(blend_meshes[i]), seen, true, &mut tris);
                tris
            })
            .collect();
        if !blend {
            opaque.extend(blended.into_iter().flatten());
            return ViewTriangles { opaque, blended: Vec::new() };
        }
        ViewTriangles { opaque, blended }
    }

    /// Replaces a prepared scene's geometry and instance transforms with those of `scene`, a
    /// new pose of the scene it was prepared from (see [`crate::Motion::pose`]).
    pub fn update_pose(&self, prepared: &mut CpuScene, scene: &Scene) -> Result<(), Error> {
        scene.validate()?;
        if scene.materials.len() != prepared.materials.len() {
            return Err(crate::render::PoseError { what: "materials" }.into());
        }
        let ruled = self.rules.scene(scene);
        prepared.meshes = world_meshes(&ruled);
        prepared.instances = scene.instances.len();
        prepared.casters = crate::shadow::Casters::of(&ruled);
        Ok(())
    }

    /// Replaces a prepared scene's lights, after validating them.
    pub fn set_lights(&self, scene: &mut CpuScene, lights: &[Light]) -> Result<(), Error> {
        crate::scene::validate_lights(lights)?;
        scene.lights = crate::scene::shading_order(lights);
        scene.light_indices = crate::scene::shading_order_indices(lights);
        Ok(())
    }

    /// Sets I_La of a prepared scene for the following views.
    pub fn set_ambient(&self, scene: &mut CpuScene, ambient: Vec3) -> Result<(), Error> {
        crate::scene::validate_ambient(ambient)?;
        scene.ambient = ambient;
        Ok(())
    }

    /// Renders `view` of `scene`.
    pub fn render(&self, scene: &CpuScene, view: &View) -> Result<Frame, Error> {
        if let Some(lens) = Lens::of(view, MAX_SIDE, "CPU renderer")? {
            return Ok(lens.frame(&self.render(scene, &lens.wide)?));
        }
        self.render_output(scene, view, None, None)
    }

    /// Renders one AOV of `view` of `scene` (see [`Aov`]); the flows are
    /// [`Self::render_flow`]'s.
    pub fn render_aov(&self, scene: &CpuScene, view: &View, aov: Aov) -> Result<AovFrame, Error> {
        if aov.is_flow() {
            return Err(crate::render::ViewError::FlowMoment { aov }.into());
        }
        if let Some(lens) = Lens::of(view, MAX_SIDE, "CPU renderer")? {
            return Ok(lens.aov(&self.render_aov(scene, &lens.wide, aov)?));
        }
        if aov == Aov::Distance {
            let depth = self.render_aov(scene, view, Aov::Depth)?;
            return Ok(crate::aov::distance_from_depth(&depth, &view.camera));
        }
        let frame = self.render_output(scene, &view.for_aov(aov), Some(aov), None)?;
        Ok(AovFrame::from_frame(aov, &frame))
    }

    /// Renders a flow AOV of `view` of `scene` to the moment `to` (see [`Renderer::render_flow`]):
    /// the position AOV of the triangles as they are, each carrying where its vertices are at
    /// `to`, projected by `to`'s camera (`aov/flow.rs`).
    pub fn render_flow(&self, scene: &CpuScene, view: &View, aov: Aov, to: Moment<'_>) -> Result<AovFrame, Error> {
        if let Some(lens) = Lens::of(view, MAX_SIDE, "CPU renderer")? {
            let camera = lens.moment_camera(view, &to)?;
            let wide = self.render_flow(scene, &lens.wide, aov, Moment { camera: &camera, ..to })?;
            return Ok(lens.flow(&wide));
        }
        let clip_from_world = view.flow_target(aov, &to)?;
        let moved = moved_positions(to.scene);
        let fits = |m: &WorldMesh| moved.get(m.instance as usize).is_some_and(|p| p.len() == m.positions.len());
        if moved.len() != scene.instances || !scene.meshes.iter().all(fits) {
            return Err(crate::render::PoseError { what: "meshes and instances" }.into());
        }
        let frame = self.render_output(scene, &view.for_aov(aov), Some(Aov::Position), Some(&moved))?;
        Ok(flow_from_moved(aov, &frame, clip_from_world))
    }

    /// Renders the picture of `view` (`aov` = `None`) or one of its AOVs; `moved` is a flow's
    /// ([`Self::mesh_triangles`]).
    fn render_output(
        &self,
        scene: &CpuScene,
        view: &View,
        aov: Option<Aov>,
        moved: Option<&[Vec<Vec3>]>,
    ) -> Result<Frame, Error> {
        let (width, height) = (view.width, view.height);
        view.check(MAX_SIDE, "CPU renderer")?;
        crate::scene::validate_camera(&view.camera)?;
        view.shadows.check(scene.lights.len()).map_err(crate::render::ViewError::from)?;
        let triangles = self.triangles(scene, view, aov.is_none_or(|a| a.is_term()), moved);
        let shadows = ShadowMaps::build(self, scene, &view.shadows);
        let output = Output { view, aov, shadows: shadows.as_ref() };
        let w = width as usize;
        let pixels = w * height as usize;
        let mut color = vec![0f32; pixels * 4];
        let mut depth = vec![0f32; pixels];

        // Bands of rows (even, so that pixel quads never straddle two), dealt round-robin to the
        // threads so that busy regions are shared.
        let band_rows = ((height as usize).div_ceil(self.threads * 8).max(1) + 1) & !1;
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
                        self.render_band(scene, output, triangles, band);
                    }
                });
            }
        });

        let color = match view.format {
            ColorFormat::LinearF32 => Color::LinearF32(color),
            ColorFormat::Linear8 => Color::Linear8(to_bytes(&color, |v| v)),
            ColorFormat::Srgb8 => Color::Srgb8(to_bytes(&color, srgb_encode)),
        };
        Ok(Frame { width, height, color, depth: view.read_depth.then_some(depth) })
    }

    /// What the material's textures and the vertex color say at pixel (x, y) of `tri`.
    fn surface_samples(&self, scene: &CpuScene, tri: &ScreenTriangle, x: i64, y: i64) -> SurfaceSamples {
        let material = &scene.materials[tri.material as usize];
        let center = tri.weights(x as f64 + 0.5, y as f64 + 0.5);
        let mut samples = SurfaceSamples { base: mix(&tri.color, center), ..SurfaceSamples::NONE };
        let t = &material.textures;
        if t.slots().iter().all(Option::is_none) {
            return samples;
        }
        // The quad's top-left, top-right and bottom-left pixel centers, for the derivatives.
        let (qx, qy) = ((x & !1) as f64 + 0.5, (y & !1) as f64 + 0.5);
        let quad = [tri.weights(qx, qy), tri.weights(qx + 1.0, qy), tri.weights(qx, qy + 1.0)];
        let sample = |r: &TextureRef| {
            let uvs = if r.tex_coord == 1 { &tri.uv1 } else { &tri.uv0 };
            let at = |k: [f32; 3]| r.transform.transform_point2(mix(uvs, k));
            let (q0, q1, q2) = (at(quad[0]), at(quad[1]), at(quad[2]));
            texture::sample(&scene.textures[r.texture], at(center), q1 - q0, q2 - q0)
        };
        if let Some(r) = &t.base_color {
            samples.base *= sample(r);
        }
        if let Some(r) = &t.metallic_roughness {
            let mr = sample(r);
            samples.roughness_metallic = Vec2::new(mr.y, mr.z);
            samples.specular_glossiness = mr;
        }
        if let Some(r) = &t.emissive {
            samples.emissive = sample(r).truncate();
        }
        if let Some(r) = &t.normal {
            samples.normal = sample(r).truncate();
        }
        if let Some(r) = &t.occlusion {
            samples.occlusion = sample(r).x;
        }
        if let Some(r) = &t.clearcoat {
            samples.clearcoat = sample(r).x;
        }
        if let Some(r) = &t.clearcoat_roughness {
            samples.clearcoat_roughness = sample(r).y;
        }
        if let Some(r) = &t.clearcoat_normal {
            samples.clearcoat_normal = sample(r).truncate();
        }
        if let Some(r) = &t.specular {
            samples.specular = sample(r).w;
        }
        if let Some(r) = &t.specular_color {
            samples.specular_color = sample(r).truncate();
        }
        samples
    }

    /// What `tri` writes at pixel (x, y): its shaded color and coverage, or the AOV `aov`.
    fn fragment(
        &self,
        scene: &CpuScene,
        Output { view, aov, shadows }: Output,
        tri: &ScreenTriangle,
        x: i64,
        y: i64,
    ) -> Vec4 {
        let material = &scene.materials[tri.material as usize];
        let Surface { c, p, n, n_g, v, clearcoat } = self.surface(scene, view, tri, x, y);
        let keep = Terms::of(aov).and(self.rules.terms);
        let v_j = |j: usize, l: Vec3| shadows.map_or(1.0, |maps| maps.visibility(j, (p, n_g, l)));
        if aov == Some(Aov::Shadow) {
            let casts = |j: usize| shadows.is_some_and(|maps| maps.casts(j));
            let share = if material.unlit { 1.0 } else { shading::shadow_share(n, p, &scene.lights, &casts, &v_j) };
            return Vec4::new(share, 0.0, 0.0, 1.0);
        }
        let mut color = shading::shade(&c, material.model, n, v, p, &scene.lights, scene.ambient, keep, &v_j);
        if let Some((cc, n_c)) = clearcoat {
            color += shading::clearcoat_sum(&cc, (n_c, v, p), &scene.lights, keep, &v_j);
        }
        let color = shading::output(color, aov, view.exposure.exp2(), view.tonemap);
        // Opaque and masked surfaces write alpha 1; blended ones their coverage.
        let color = color.extend(if material.alpha_mode == AlphaMode::Blend { c.alpha } else { 1.0 });
        let point = shading::SurfacePoint { p, n, instance: tri.instance, material: tri.material };
        shading::written(color, aov, &point, &view.camera)
    }

    /// The surface of `tri` at the center of pixel (x, y): what the equation takes there.
    fn surface(&self, scene: &CpuScene, view: &View, tri: &ScreenTriangle, x: i64, y: i64) -> Surface {
        let material = &scene.materials[tri.material as usize];
        let samples = self.surface_samples(scene, tri, x, y);
        let c = self.rules.coefficients(material, &samples);
        let k = tri.weights(x as f64 + 0.5, y as f64 + 0.5);
        let p = mix(&tri.world, k);
        let n_g = mix(&tri.normal, k).normalize();
        let mut n = n_g;
        if material.textures.normal.is_some() {
            n = shading::mapped_normal(n, mix(&tri.tangent, k), samples.normal, material.normal_scale);
        }
        // Only double-sided materials get here with a back face: turn N to the viewer (the
        // mapped N whole, as if its whole tangent frame were flipped).
        if !tri.front {
            n = -n;
        }
        // The clearcoat's own normal: its normal texture's, else the interpolated one (not the
        // base layer's normal map), turned as N is.
        let clearcoat = material.clearcoat.filter(|_| !material.unlit).map(|cc| {
            let mut n_c = n_g;
            if material.textures.clearcoat_normal.is_some() {
                n_c = shading::mapped_normal(n_g, mix(&tri.tangent, k), samples.clearcoat_normal, cc.normal_scale);
            }
            if !tri.front {
                n_c = -n_c;
            }
            (shading::clearcoat_coefficients(&cc, &samples), n_c)
        });
        let v = shading::view_direction(&view.camera, p);
        let n_g = if tri.front { n_g } else { -n_g };
        Surface { c, p, n, n_g, v, clearcoat }
    }

    /// The nearest surface at the center of pixel (x, y) of `view`, of any alpha mode (as the
    /// surface AOVs see it), for [`crate::probe`]: its instance and material, and the surface
    /// point. `None` where nothing is drawn.
    pub(crate) fn surface_at(&self, scene: &CpuScene, view: &View, x: u32, y: u32) -> Option<(u32, u32, Surface)> {
        let triangles = self.triangles(scene, view, false, None);
        let (w, y) = (view.width as usize, y as i64);
        let (visible, _) = self.visibility(scene, &triangles, (w, y, y), &raster::CENTER);
        let tri = triangles.opaque.get(visible[x as usize] as usize)?;
        Some((tri.instance, tri.material, self.surface(scene, view, tri, x as i64, y)))
    }

    /// Whether a masked material keeps the sample at (x, y): alpha at or above the cutoff.
    fn kept(&self, scene: &CpuScene, tri: &ScreenTriangle, x: i64, y: i64) -> bool {
        let material = &scene.materials[tri.material as usize];
        match material.alpha_mode {
            AlphaMode::Mask { cutoff } => {
                self.rules.coefficients(material, &self.surface_samples(scene, tri, x, y)).alpha >= cutoff
            }
            _ => true,
        }
    }

    /// The nearest opaque or kept masked triangle at each of `offsets` in each pixel of rows
    /// `y0..=y1` (`u32::MAX` for none), and its depth there (0 where none): reversed Z, `Greater`
    /// wins, ties keep the first drawn. A masked fragment is kept or discarded whole, by its
    /// alpha at the pixel center, as the GPU's fragment shader discards.
    fn visibility(
        &self,
        scene: &CpuScene,
        triangles: &ViewTriangles,
        (w, y0, y1): (usize, i64, i64),
        offsets: &[[i64; 2]],
    ) -> (Vec<u32>, Vec<f32>) {
        let s = offsets.len();
        let pixels = w * (y1 - y0 + 1) as usize;
        let (mut visible, mut depth) = (vec![u32::MAX; pixels * s], vec![0f32; pixels * s]);
        for (t, tri) in triangles.opaque.iter().enumerate() {
            for (x, y, mask) in covered(tri, y0, y1, w, offsets) {
                let i = ((y - y0) as usize * w + x as usize) * s;
                let mut kept = None;
                for (k, &offset) in offsets.iter().enumerate().filter(|&(k, _)| mask & (1 << k) != 0) {
                    let z = tri.depth_at(x, y, offset);
                    if z > depth[i + k] && *kept.get_or_insert_with(|| self.kept(scene, tri, x, y)) {
                        depth[i + k] = z;
                        visible[i + k] = t as u32;
                    }
                }
            }
        }
        (visible, depth)
    }

    fn render_band(&self, scene: &CpuScene, output: Output, triangles: &ViewTriangles, band: Band) {
        let view = output.view;
        let Band { y0, color, depth } = band;
        let w = view.width as usize;
        let rows = depth.len() / w;
        let (y0, y1) = (y0 as i64, (y0 + rows) as i64 - 1);
        let offsets = self.rules.sample_offsets(view.samples);
        let s = offsets.len();
        let (visible, sample_depth) = self.visibility(scene, triangles, (w, y0, y1), offsets);
        // Depth is read back at the pixel centers, from one sample, as on the GPU.
        if s == 1 {
            depth.copy_from_slice(&sample_depth);
        } else if view.read_depth {
            depth.copy_from_slice(&self.visibility(scene, triangles, (w, y0, y1), &raster::CENTER).1);
        }
        // Shading: each pixel once per triangle visible at any of its samples, at the pixel
        // center (the GPU's interpolation, not centroid); each sample takes its triangle's color.
        let mut samples = vec![Vec4::ZERO; w * rows * s];
        let background = Vec4::from_array(view.background);
        for p in 0..w * rows {
            let (x, y) = ((p % w) as i64, (p / w) as i64 + y0);
            let mut shaded: [(u32, Vec4); 4] = [(u32::MAX, background); 4];
            for k in 0..s {
                let t = visible[p * s + k];
                samples[p * s + k] = match shaded.iter().find(|(u, _)| *u == t) {
                    Some(&(_, c)) => c,
                    None => {
                        let c = self.fragment(scene, output, &triangles.opaque[t as usize], x, y);
                        shaded[k] = (t, c);
                        c
                    }
                };
            }
        }
        // An 8-bit target stores each sample in 8 bits: blending starts from what it stored,
        // and the resolve averages what it stored.
        let quantized = view.format != ColorFormat::LinearF32 && (s > 1 || !triangles.blended.is_empty());
        if quantized {
            samples.iter_mut().for_each(|v| *v = stored_value(view.format, *v));
        }
        // Blending, back to front, testing each sample's depth without writing it; the fragment
        // is shaded once per pixel.
        for tri in triangles.blended.iter().flatten() {
            for (x, y, mask) in covered(tri, y0, y1, w, offsets) {
                let p = (y - y0) as usize * w + x as usize;
                let mut src = None;
                for (k, &offset) in offsets.iter().enumerate().filter(|&(k, _)| mask & (1 << k) != 0) {
                    if tri.depth_at(x, y, offset) <= sample_depth[p * s + k] {
                        continue;
                    }
                    let src = *src.get_or_insert_with(|| self.fragment(scene, output, tri, x, y));
                    let dst = samples[p * s + k];
                    let a = src.w;
                    let rgb = src.truncate() * a + dst.truncate() * (1.0 - a);
                    samples[p * s + k] = stored_value(view.format, rgb.extend(a + dst.w * (1.0 - a)));
                }
            }
        }
        // The resolve: the mean of the samples, in linear light (lavapipe's, measured: 2 black and
        // 2 white samples of an sRGB target resolve to sRGB 187/188, linear 0.5, not 128).
        for p in 0..w * rows {
            let mean = samples[p * s..(p + 1) * s].iter().copied().sum::<Vec4>() / s as f32;
            color[p * 4..p * 4 + 4].copy_from_slice(&mean.to_array());
        }
    }
}

/// Every instance not hidden, transformed to world space, in scene order.
fn world_meshes(scene: &Scene) -> Vec<WorldMesh> {
    scene
        .instances
        .iter()
        .enumerate()
        .filter(|(_, inst)| !inst.is_hidden())
        .map(|(i, inst)| {
            let mesh = &scene.meshes[inst.mesh];
            let normal_from_model: Mat3 = inst.normal_from_model();
            let n = mesh.positions.len();
            let or = |v: &Vec<Vec2>| if v.is_empty() { vec![Vec2::ZERO; n] } else { v.clone() };
            WorldMesh {
                positions: mesh.positions.iter().map(|&p| inst.world_from_model.transform_point3(p)).collect(),
                normals: mesh.normals.iter().map(|&n| normal_from_model * n).collect(),
                uv0: or(&mesh.tex_coords),
                uv1: or(&mesh.tex_coords1),
                colors: if mesh.colors.is_empty() { vec![Vec4::ONE; n] } else { mesh.colors.clone() },
                tangents: world_tangents(mesh, inst),
                indices: mesh.indices.clone(),
                topology: mesh.topology,
                material: mesh.material,
                instance: i as u32,
                cull_back: !scene.materials[mesh.material].double_sided,
                mirrored: inst.is_mirrored(),
                center: mesh.bounds().map_or(Vec3::ZERO, |b| b.transformed(inst.world_from_model).center()),
            }
        })
        .collect()
}

/// An instance's tangents in world space: xyz through the model matrix (a tangent is a
/// direction along the surface, not a normal), w times the sign of the matrix's determinant, so
/// that B = cross(N, T) · w still follows the texture's +v on a mirroring instance. Zero where the
/// mesh has none (a mesh without a normal texture never reads them).
fn world_tangents(mesh: &crate::scene::Mesh, instance: &crate::scene::Instance) -> Vec<Vec4> {
    if mesh.tangents.is_empty() {
        return vec![Vec4::ZERO; mesh.positions.len()];
    }
    let sign = if instance.is_mirrored() { -1.0 } else { 1.0 };
    let m = Mat3::from_mat4(instance.world_from_model);
    mesh.tangents.iter().map(|t| (m * t.truncate()).extend(t.w * sign)).collect()
}

/// The pixels of rows `y0..=y1` (clamped to the width `w`) where `tri` covers any of `offsets`,
/// with the bit mask of the samples it covers there.
fn covered<'a>(
    tri: &'a ScreenTriangle,
    y0: i64,
    y1: i64,
    w: usize,
    offsets: &'a [[i64; 2]],
) -> impl Iterator<Item = (i64, i64, u32)> + 'a {
    // The setup's bounds hold the pixel centers it may cover; a sample off the center may lie
    // one pixel further.
    let margin = i64::from(offsets.len() > 1);
    let [bx0, by0, bx1, by1] = tri.setup.bounds;
    let (ys, ye) = ((by0 - margin).max(y0), (by1 + margin).min(y1));
    let (xs, xe) = ((bx0 - margin).max(0), (bx1 + margin).min(w as i64 - 1));
    (ys..=ye).flat_map(move |y| (xs..=xe).map(move |x| (x, y))).filter_map(move |(x, y)| {
        let mask = offsets
            .iter()
            .enumerate()
            .filter(|(_, o)| tri.setup.covers_at(x, y, **o))
            .fold(0u32, |m, (k, _)| m | 1 << k);
        (mask != 0).then_some((x, y, mask))
    })
}

/// What an 8-bit target holds after writing `v` (linear), read back as linear: the value
/// blending starts from. Float targets hold `v` itself.
fn stored_value(format: ColorFormat, v: Vec4) -> Vec4 {
    let byte = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() / 255.0;
    match format {
        ColorFormat::LinearF32 => v,
        ColorFormat::Linear8 => Vec4::new(byte(v.x), byte(v.y), byte(v.z), byte(v.w)),
        ColorFormat::Srgb8 => {
            let c = |x: f32| srgb_decode(byte(srgb_encode(x)));
            Vec4::new(c(v.x), c(v.y), c(v.z), byte(v.w))
        }
    }
}

/// clamp(encode(v), 0, 1) to bytes, rounding to nearest (as unorm conversion does); alpha is
/// never encoded.
fn to_bytes(linear: &[f32], encode: impl Fn(f32) -> f32) -> Vec<u8> {
    let byte = quantize;
    linear
        .chunks_exact(4)
        .flat_map(|p| [byte(encode(p[0])), byte(encode(p[1])), byte(encode(p[2])), byte(p[3])])
        .collect()
}

impl Renderer for CpuRenderer {
    type Prepared = CpuScene;

    fn prepare(&self, scene: &Scene) -> Result<CpuScene, Error> {
        CpuRenderer::prepare(self, scene)
    }

    fn set_lights(&self, prepared: &mut CpuScene, lights: &[Light]) -> Result<(), Error> {
        CpuRenderer::set_lights(self, prepared, lights)
    }

    fn set_ambient(&self, prepared: &mut CpuScene, ambient: Vec3) -> Result<(), Error> {
        CpuRenderer::set_ambient(self, prepared, ambient)
    }

    fn update_pose(&self, prepared: &mut CpuScene, scene: &Scene) -> Result<(), Error> {
        CpuRenderer::update_pose(self, prepared, scene)
    }

    fn render(&self, prepared: &CpuScene, view: &View) -> Result<Frame, Error> {
        CpuRenderer::render(self, prepared, view)
    }

    fn render_aov(&self, prepared: &CpuScene, view: &View, aov: Aov) -> Result<AovFrame, Error> {
        CpuRenderer::render_aov(self, prepared, view, aov)
    }

    fn render_flow(&self, prepared: &CpuScene, view: &View, aov: Aov, to: Moment<'_>) -> Result<AovFrame, Error> {
        CpuRenderer::render_flow(self, prepared, view, aov, to)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Material, Sampler, Texture, shapes};

    #[test]
    fn a_prepared_scene_reads_the_scenes_own_texels() {
        let mut scene = Scene::new();
        scene.textures.push(Texture::new(4, 4, vec![200; 64], true, Sampler::default()).with_mips());
        let material = scene.add_material(Material::default());
        let mesh = scene.add_mesh(shapes::quad(1.0, 0.0, material));
        scene.add_instance(mesh, glam::Mat4::IDENTITY);
        let prepared = CpuRenderer::new().prepare(&scene).unwrap();
        // Shared, not copied: a textured model's mips are most of its bytes.
        assert_eq!(prepared.textures[0].levels[0].as_ptr(), scene.textures[0].levels[0].as_ptr());
    }
}
