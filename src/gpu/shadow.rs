//! The GPU's shadow maps: each casting light's faces (`shadow::plan`) drawn by a pass of depth
//! alone per face into one layer of a depth texture array, with the scene's own vertex stages
//! (the face's projection in the view's place) and, for MASK casters, `fs_shadow_mask`; then
//! read by the WGSL's `visibility`, a twin of `shading::visibility`.
//!
//! A prepared scene keeps its maps while nothing they see moves: a pass draws them again only
//! where the plan (the lights' faces, the map size) or the pose changed since they were drawn,
//! so a turntable, or many views of one pose, draws each light's maps once.

use std::sync::Mutex;

use wgpu::util::DeviceExt;

use super::GpuContext;
use super::GpuError;
use super::pipeline::{self, Fragment, Pipelines, Variant};
use super::scene::{Draw, GpuScene};
use super::specialize::{LightKey, Specialization, ViewKey};
use super::tier::MapsKind;
use super::uniforms::{MAX_SHADOW_FACES, ONE_FACE_MAP, ShadowFaceRaw, ShadowLightRaw, ShadowsRaw, ViewUniforms};
use crate::render::View;
use crate::scene::Light;
use crate::shadow::{Casters, LightShadow, Shadows, plan};

/// The most bytes a pass's maps may take (every face's depth, 4 bytes a texel): 2 GiB, which
/// the peers' benchmark (five lights, four of them cubes, 25 faces of 2048²: 400 MiB) stays well
/// within.
pub const MAX_SHADOW_BYTES: u64 = 2 << 30;

/// What a prepared scene keeps for its shadows: what the plan is made from, and the maps.
pub(crate) struct SceneShadows {
    /// The lights in shading order, as uploaded or set.
    lights: Vec<Light>,
    /// Each of `lights`' index in the scene's lights (what a view's options name).
    light_indices: Vec<usize>,
    /// What the maps are made from.
    casters: Casters,
    /// Bumped by each new pose: maps drawn before it show what was.
    pose: u64,
    /// A 1×1 map with no caster, and records of no shadows: what a pass without shadows binds,
    /// and a map's own pass (which may not read the array it draws into). The scene's own
    /// group 0 (`scene.rs`) and the warm-up's (`tier.rs`) bind them.
    pub(super) blank_maps: wgpu::TextureView,
    pub(super) blank_records: wgpu::Buffer,
    maps: Mutex<Option<Maps>>,
}

/// One set of drawn maps.
struct Maps {
    /// What they were drawn for: the plan, the map size and the pose.
    plan: Vec<Option<LightShadow>>,
    size: u32,
    pose: u64,
    /// Every face's layer, to draw into, and the whole array, to read.
    _layers: Vec<wgpu::TextureView>,
    _array: wgpu::TextureView,
    /// The records the passes read (rewritten per pass: the bias is the view's).
    records: wgpu::Buffer,
    /// Group 0 of a shadowed pass: the scene's, with the maps and their records.
    group: wgpu::BindGroup,
    /// Group 0 of each face's pass: its projection as the view uniform.
    _face_groups: Vec<wgpu::BindGroup>,
    /// Their view uniforms.
    _faces: wgpu::Buffer,
    _texture: wgpu::Texture,
}

impl SceneShadows {
    /// A scene's shadow state, before any map is drawn.
    pub fn new(ctx: &GpuContext, scene: &crate::scene::Scene) -> Self {
        let blank_maps = blank_maps(ctx, MapsKind::BLANK);
        SceneShadows {
            lights: crate::scene::shading_order(&scene.lights),
            light_indices: crate::scene::shading_order_indices(&scene.lights),
            casters: Casters::of(scene),
            pose: 0,
            blank_maps,
            blank_records: records_buffer(ctx),
            maps: Mutex::new(None),
        }
    }

    /// A new pose: what the maps are made from anew, and every map drawn before out of date.
    pub fn posed(&mut self, scene: &crate::scene::Scene) {
        self.casters = Casters::of(scene);
        self.pose += 1;
    }

    /// New lights: where one that casts moved, every map is drawn again at the next frame.
    pub fn relit(&mut self, lights: &[Light]) {
        self.lights = crate::scene::shading_order(lights);
        self.light_indices = crate::scene::shading_order_indices(lights);
    }

    /// The maps of each light (in shading order) for `shadows`; `None` where none casts.
    pub fn plan(&self, shadows: &Shadows) -> Option<Vec<Option<LightShadow>>> {
        if !shadows.any() {
            return None;
        }
        let casts: Vec<bool> =
            self.light_indices.iter().zip(&self.lights).map(|(&i, light)| shadows.lights.casts(i, light)).collect();
        let plan = plan(&self.lights, &casts, &self.casters, shadows);
        plan.iter().any(Option::is_some).then_some(plan)
    }

    /// Checks that `view`'s maps fit the adapter: their faces its texture array, their bytes
    /// [`MAX_SHADOW_BYTES`].
    pub fn check(&self, ctx: &GpuContext, view: &View) -> Result<(), GpuError> {
        let Some(plan) = self.plan(&view.shadows) else { return Ok(()) };
        let faces: usize = plan.iter().flatten().map(|l| l.drawn().count()).sum();
        let limit = (ctx.device.limits().max_texture_array_layers as usize).min(MAX_SHADOW_FACES);
        if faces > limit {
            return Err(GpuError::OverLimit {
                what: "the lights' shadow maps (a cube is six)".into(),
                needed: faces as u64,
                limit: limit as u64,
                unit: "faces",
            });
        }
        let size = u64::from(view.shadows.map_size);
        let bytes = faces as u64 * size * size * 4;
        if bytes > MAX_SHADOW_BYTES {
            return Err(GpuError::OverLimit {
                what: format!("{faces} shadow map faces of {size}x{size} (make --shadow-map-size smaller)"),
                needed: bytes,
                limit: MAX_SHADOW_BYTES,
                unit: "bytes",
            });
        }
        Ok(())
    }
}

/// An array of maps of the kind `kind` with no caster: what a pass without shadows binds
/// ([`MapsKind::BLANK`]), and what a bake's warm-up draw binds for a shadowed pass's draw (the
/// kind of its maps: `tier::DrawResources`).
pub(super) fn blank_maps(ctx: &GpuContext, kind: MapsKind) -> wgpu::TextureView {
    let blank = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("no shadow maps"),
        size: wgpu::Extent3d {
            width: kind.blank_side(),
            height: kind.blank_side(),
            depth_or_array_layers: kind.layers,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: pipeline::DEPTH_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    blank.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    })
}

/// The kind of the maps of `plan`, `size` texels a side: a layer per drawn face.
fn maps_kind(plan: &[Option<LightShadow>], size: u32) -> MapsKind {
    MapsKind::of(size, plan.iter().flatten().map(|l| l.drawn().count() as u32).sum())
}

/// A buffer of [`ShadowsRaw`], zero: no light has maps.
pub(super) fn records_buffer(ctx: &GpuContext) -> wgpu::Buffer {
    let zero: ShadowsRaw = bytemuck::Zeroable::zeroed();
    ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("shadow records"),
        contents: bytemuck::bytes_of(&zero),
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
    })
}

/// The records of `plan` for `shadows`, each light at its place in the light buffer
/// (`buffer_index` of its place in shading order), its drawn faces in order, layers in order.
fn records(plan: &[Option<LightShadow>], shadows: &Shadows, buffer_index: impl Fn(usize) -> usize) -> Box<ShadowsRaw> {
    let mut raw: Box<ShadowsRaw> = bytemuck::allocation::zeroed_box();
    raw.bias_constant = shadows.bias.constant;
    raw.bias_slope = shadows.bias.slope;
    raw.bias_normal = shadows.bias.normal;
    raw.map_size = shadows.map_size as f32;
    let mut layer = 0u32;
    for (i, light) in plan.iter().enumerate() {
        let Some(light) = light else { continue };
        let (cube_depth, cube_texel) = light.cube.map_or(([0.0; 2], 0.0), |c| ([c.a, c.b], light.faces[0].texel));
        raw.lights[buffer_index(i)] = ShadowLightRaw {
            eye: light.eye.into(),
            first_face: layer,
            cube_depth,
            cube_texel,
            faces: if light.cube.is_some() { u32::from(!light.unreached & 0b11_1111) } else { ONE_FACE_MAP },
        };
        for (_, face) in light.drawn() {
            raw.faces[layer as usize] = ShadowFaceRaw::new(face, layer);
            layer += 1;
        }
    }
    raw
}

impl SceneShadows {
    /// The kind of maps a pass of `view` that reads light binds: the blank map where no light
    /// casts.
    pub fn maps_kind(&self, view: &View) -> MapsKind {
        self.plan(&view.shadows).map_or(MapsKind::BLANK, |plan| maps_kind(&plan, view.shadows.map_size))
    }

    /// Group 0 for a pass of `view` of `scene` (whose shadows these are), with the kind of the
    /// maps it binds: its lights' maps, drawn first into `encoder` where they are out of
    /// date; `None` (the scene's own group, no shadows) where none casts or the pass
    /// `reads_light` not (a surface AOV).
    pub fn group(
        &self,
        scene: &GpuScene,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        encoder: &mut wgpu::CommandEncoder,
        view: &View,
        reads_light: bool,
    ) -> Option<(wgpu::BindGroup, MapsKind)> {
        let plan = self.plan(&view.shadows).filter(|_| reads_light)?;
        let mut maps = self.maps.lock().unwrap_or_else(|e| e.into_inner());
        let size = view.shadows.map_size;
        let fresh = maps.as_ref().is_some_and(|m| m.plan == plan && m.size == size && m.pose == self.pose);
        if !fresh {
            *maps = None; // free the old maps before making new ones
            let made = self.draw_maps(scene, ctx, pipelines, encoder, plan, size);
            *maps = Some(made);
        }
        let m = maps.as_ref().expect("set above");
        let raw = records(&m.plan, &view.shadows, |i| scene.buffer_index(i));
        ctx.queue.write_buffer(&m.records, 0, bytemuck::bytes_of(&*raw));
        Some((m.group.clone(), maps_kind(&m.plan, m.size)))
    }

    /// The pipelines of the maps that a pass of `view` of `scene` draws first, where it is the
    /// scene's first shadowed pass (none where it is not, none casts, or the pass `reads_light`
    /// not), so that they are built beside the pass's own: alone, one pipeline keeps one core.
    pub fn first_maps_pipelines(&self, scene: &GpuScene, view: &View, reads_light: bool) -> Vec<pipeline::PipelineKey> {
        let drawn_before = self.maps.lock().unwrap_or_else(|e| e.into_inner()).is_some();
        if drawn_before || !reads_light {
            return Vec::new();
        }
        let Some(plan) = self.plan(&view.shadows) else { return Vec::new() };
        plan.iter().flatten().flat_map(|light| caster_draws(scene, &light.idle)).map(caster_key).collect()
    }

    /// Makes the maps of `plan` (`size` texels a side) and records their passes into `encoder`.
    fn draw_maps(
        &self,
        scene: &GpuScene,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        encoder: &mut wgpu::CommandEncoder,
        plan: Vec<Option<LightShadow>>,
        size: u32,
    ) -> Maps {
        let device = &ctx.device;
        // The drawn faces, each light's in order: layer k is the k-th.
        let faces: Vec<&crate::shadow::ShadowFace> =
            plan.iter().flatten().flat_map(|l| l.drawn().map(|(_, face)| face)).collect();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: faces.len() as u32 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: pipeline::DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let layers: Vec<wgpu::TextureView> = (0..faces.len() as u32)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        // Each face's projection in a view uniform of its own, at the adapter's alignment.
        let stride = (size_of::<ViewUniforms>() as u64)
            .next_multiple_of(device.limits().min_uniform_buffer_offset_alignment.into());
        let mut contents = vec![0u8; stride as usize * faces.len().max(1)];
        for (k, face) in faces.iter().enumerate() {
            let mut uniforms: ViewUniforms = bytemuck::Zeroable::zeroed();
            uniforms.clip_from_world = face.clip_from_world.to_cols_array_2d();
            let at = k * stride as usize;
            contents[at..at + size_of::<ViewUniforms>()].copy_from_slice(bytemuck::bytes_of(&uniforms));
        }
        let face_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("shadow map views"),
            contents: &contents,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let face_groups: Vec<wgpu::BindGroup> = (0..faces.len() as u64)
            .map(|k| {
                let view = wgpu::BufferBinding {
                    buffer: &face_buffer,
                    offset: k * stride,
                    size: wgpu::BufferSize::new(size_of::<ViewUniforms>() as u64),
                };
                scene.scene_group(ctx, pipelines, view, (&self.blank_maps, &self.blank_records))
            })
            .collect();
        // Each face's light's idle casters, which its pass leaves out.
        let idle: Vec<&[usize]> = plan.iter().flatten().flat_map(|l| l.drawn().map(|_| l.idle.as_slice())).collect();
        for ((layer, group), idle) in layers.iter().zip(&face_groups).zip(idle) {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("halfway shadow map"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: layer,
                    // Reversed depth: 0 is the far plane, no caster.
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            draw_casters(scene, ctx, pipelines, &mut pass, group, idle);
        }
        let records = records_buffer(ctx);
        let group = scene.scene_group(ctx, pipelines, scene.view_binding(), (&array, &records));
        Maps {
            plan,
            size,
            pose: self.pose,
            _layers: layers,
            _array: array,
            records,
            group,
            _face_groups: face_groups,
            _faces: face_buffer,
            _texture: texture,
        }
    }
}

/// Records the casters of `scene` into a map's pass: every draw of triangles that is not
/// blended, both faces, depth only (MASK ones with their cutoff), with generic pipelines; but
/// draws whose instances are all `idle`.
fn draw_casters(
    scene: &GpuScene,
    ctx: &GpuContext,
    pipelines: &Pipelines,
    pass: &mut wgpu::RenderPass<'_>,
    group: &wgpu::BindGroup,
    idle: &[usize],
) {
    let casters = caster_draws(scene, idle);
    let keys: Vec<_> = casters.iter().map(|draw| caster_key(draw)).collect();
    let built = pipelines.generics(&ctx.device, &keys);
    for (draw, pipeline) in casters.into_iter().zip(&built) {
        pass.set_pipeline(pipeline);
        scene.record_caster(pass, group, draw);
    }
}

/// The draws of `scene` that a map's pass records: its casters' but those whose instances are
/// all `idle`.
fn caster_draws<'s>(scene: &'s GpuScene, idle: &[usize]) -> Vec<&'s Draw> {
    let busy = |draw: &&Draw| (draw.instance..draw.instance + draw.count as usize).any(|i| !idle.contains(&i));
    scene.casters().into_iter().filter(busy).collect()
}

/// The pipeline a caster `draw` takes in a map's pass: its vertex stage, depth only, unculled;
/// MASK draws keep their material's specialization for `fs_shadow_mask`, opaque ones share one.
fn caster_key(draw: &Draw) -> pipeline::PipelineKey {
    let masked = draw.variant.fragment == Fragment::Masked;
    let variant = Variant {
        cull_back: false,
        mirrored: false,
        blend: false,
        fragment: if masked { Fragment::ShadowMasked } else { Fragment::Shadow },
        samples: 1,
        ..draw.variant
    };
    let view = ViewKey::default();
    let material = draw.key;
    (pipeline::DEPTH_FORMAT, variant, Specialization { lights: LightKey::default(), material, view })
}
