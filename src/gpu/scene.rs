//! The GPU-side scene: everything that stays the same from view to view, uploaded once, and
//! what a pass asks of it.
//!
//! Its meshes are `mesh.rs`'s, its textures, uniform buffers and bind groups `resources.rs`'s;
//! this module holds the draws (one per instance, or per run of instances, in scene order, the
//! blended ones apart), the lights and what the baked tier bakes of them, and the per-view
//! uniform, guarded so that two threads rendering the same scene cannot swap each other's
//! camera. Instances, materials and lights (at most [`MAX_LIGHTS`], sorted by kind) are all
//! uniform buffers: lavapipe reads a storage buffer with a bounds check per lane, a uniform at
//! a draw's offset once. Each draw binds its instance's record with a dynamic offset and its
//! material's with its bind group.
//!
//! Its fields are its own: the pass encoder (`encode.rs`), the shadow maps (`shadow.rs`) and the
//! renderer (`mod.rs`) go through its methods, which say what they hand out, and the draws'
//! bindings are recorded here ([`GpuScene::record`]), with what a pass has bound ([`Bound`]).

use std::sync::{Arc, Mutex, MutexGuard};

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use super::mesh::{MeshBuffers, mesh_buffers};
use super::pipeline::{Feed, Fragment, PipelineKey, Pipelines, PlacementRaw, Variant, Vertex};
use super::resources::{
    UploadedTextures, bind_group, material_groups, material_slots, strided, uniform_records, uniform_stride,
};
use super::shadow::SceneShadows;
use super::specialize::{
    BakedLights, LightKey, MAX_BAKED_LIGHTS, MAX_BAKED_MATERIALS, MaterialKey, baked_block, bucket,
};
use super::tier::{Slots, Tiers};
use super::uniforms::{InstanceRaw, LightRaw, MAX_LIGHTS, MaterialRaw, PlainMaterialRaw, ViewUniforms};
use super::{GpuContext, GpuError};
use crate::aov::moved_positions;
use crate::error::Error;
use crate::render::{PoseError, View};
use crate::scene::{AlphaMode, Light, Scene, Topology, shading_order};

/// One draw call: a mesh with one instance's transform, the pipeline variant it needs and what
/// its shader is specialized for.
#[derive(Clone, Copy, Debug)]
pub(super) struct Draw {
    pub variant: Variant,
    pub key: MaterialKey,
    /// Its baked tier's baked room (`specialize::baked_block`), an index into
    /// [`GpuScene::blocks`]; `None` where it has nothing to bake (its baked pipeline would be
    /// the generic one).
    pub block: Option<u32>,
    pub mesh: usize,
    pub material: usize,
    /// Its instance's index in the scene: the first of its run.
    pub instance: usize,
    /// How many instances it draws: a run of `count` instances in a row from `instance` (one
    /// instanced draw, [`Feed::Run`]), or 1.
    pub count: u32,
    /// Where the instance's record starts in the instance buffer (the bind group's dynamic offset).
    pub instance_offset: u32,
    /// The inverse of the instance's transform, to take the eye into the mesh's space.
    pub model_from_world: Mat4,
}

/// A blended draw and the center of its instance's world bounds (its key in the per-view sort).
type BlendedDraw = (Draw, Vec3);

/// What a pass has bound so far ([`GpuScene::record`]), so that a draw binds only what changes:
/// each binding is work per draw for wgpu and the driver.
#[derive(Default)]
pub(super) struct Bound {
    material: Option<usize>,
    mesh: Option<usize>,
}

/// A scene uploaded to one renderer's device; render it with the [`super::GpuRenderer`] that
/// made it.
pub struct GpuScene {
    meshes: Vec<Option<MeshBuffers>>,
    /// Opaque and masked draws, in scene order; a pass switches pipelines only where the
    /// variant changes.
    draws: Vec<Draw>,
    /// Blended draws and the centers of their instances' bounds, sorted per view.
    blended: Vec<BlendedDraw>,
    instances: wgpu::Buffer,
    instance_stride: u64,
    /// Each instance's transforms as a run's per-instance vertex buffer ([`PlacementRaw`]).
    placements: wgpu::Buffer,
    _materials: wgpu::Buffer,
    lights: wgpu::Buffer,
    /// What the shader is specialized for of the lights.
    light_key: LightKey,
    /// How many directional, point and spot lights the scene has (the key's are in buckets).
    light_counts: [u32; 3],
    /// The lights and I_La baked into the pipelines, while they are as uploaded.
    baked_lights: Option<Vec<LightRaw>>,
    baked_ambient: Option<[f32; 3]>,
    /// Each material's coefficients where its draws are plain, for baking.
    plain_raw: Vec<PlainMaterialRaw>,
    /// Whether plain draws bake their material in (a scene with only a few).
    bake_materials: bool,
    /// The distinct baked rooms (`specialize::baked_block`) of the draws' baked tier.
    blocks: Vec<Arc<str>>,
    /// Each material's texture slots, as the driver's compiled code depends on them.
    material_slots: Vec<Slots>,
    /// The baked tier: what the frames drew, what is ready.
    tiers: Tiers,
    view_uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    material_groups: Vec<wgpu::BindGroup>,
    _textures: Vec<wgpu::Texture>,
    ambient: Vec3,
    /// The mesh of each instance, to check that a new pose has the same shape.
    instance_meshes: Vec<usize>,
    /// Held from writing the frame uniform to submitting the pass that reads it.
    in_flight: Mutex<()>,
    /// The indices of the clusters a view draws, copied out of the meshes' index buffers per
    /// pass (grown as needed; used under `in_flight`).
    culled_indices: Mutex<Option<wgpu::Buffer>>,
    triangles: usize,
    /// What its shadow maps are made from, and the maps drawn so far.
    shadows: SceneShadows,
}

/// The light buffer's contents: the lights in shading order, each kind padded to its
/// [`bucket`] where the buckets fit the buffer (else as they are), then to [`MAX_LIGHTS`]; the
/// key of that layout, and how many lights of each kind the scene has.
fn light_records(lights: &[Light]) -> Result<(Vec<LightRaw>, LightKey, [u32; 3]), GpuError> {
    if lights.len() > MAX_LIGHTS {
        return Err(GpuError::TooManyLights { count: lights.len(), max: MAX_LIGHTS });
    }
    let sorted = shading_order(lights);
    let mut key = LightKey::of(&sorted);
    let counts = key.counts;
    let buckets = counts.map(bucket);
    if buckets.iter().sum::<u32>() as usize <= MAX_LIGHTS {
        key.counts = buckets;
    }
    let mut raw = Vec::with_capacity(MAX_LIGHTS);
    let mut next = sorted.iter();
    for (count, padded) in counts.iter().zip(key.counts) {
        raw.extend(next.by_ref().take(*count as usize).map(LightRaw::from));
        raw.extend((*count..padded).map(|_| LightRaw::padding()));
    }
    raw.resize(MAX_LIGHTS, bytemuck::Zeroable::zeroed());
    Ok((raw, key, counts))
}

/// `draws` with each run of instances that can be one instanced draw merged into one: draws in
/// a row (scene order, so nothing is drawn in another order) of the same mesh, pipeline and
/// material, of consecutive instances, where the mesh has no clusters to cull per instance.
fn runs(draws: Vec<Draw>, meshes: &[Option<MeshBuffers>]) -> Vec<Draw> {
    let mut out: Vec<Draw> = Vec::with_capacity(draws.len());
    for draw in draws {
        let single = meshes[draw.mesh].as_ref().is_none_or(MeshBuffers::has_clusters) || draw.variant.vertex.pulls();
        if let Some(run) = out.last_mut()
            && !single
            && run.mesh == draw.mesh
            && run.material == draw.material
            && run.key == draw.key
            && run.block == draw.block
            && (Variant { vertex: run.variant.vertex.single(), ..run.variant }) == draw.variant
            && run.instance + run.count as usize == draw.instance
        {
            run.count += 1;
            run.variant.vertex = run.variant.vertex.run();
            continue;
        }
        out.push(draw);
    }
    out
}

/// Each instance's transforms, as the vertex stage of a run reads them.
fn placements(scene: &Scene) -> Vec<PlacementRaw> {
    scene
        .instances
        .iter()
        .map(|inst| PlacementRaw {
            world_from_model: inst.world_from_model.to_cols_array_2d(),
            normal_from_model: inst.normal_from_model().to_cols_array_2d(),
            tangent_sign: if inst.is_mirrored() { -1.0 } else { 1.0 },
        })
        .collect()
}

/// The clusters of each mesh that some draw culls back faces of, kept where the mesh has not
/// moved since they were built (a pose moves only skinned and morphed meshes).
fn cluster_meshes(scene: &Scene, meshes: &mut [Option<MeshBuffers>], draws: &[Draw], blended: &[BlendedDraw]) {
    let culled: std::collections::BTreeSet<usize> =
        draws.iter().chain(blended.iter().map(|(d, _)| d)).filter(|d| d.variant.cull_back).map(|d| d.mesh).collect();
    for (i, buffers) in meshes.iter_mut().enumerate() {
        if let Some(b) = buffers {
            b.cluster(&scene.meshes[i], culled.contains(&i));
        }
    }
}

/// The lights' records in shading order, unpadded: what a baked block holds.
fn baked_order(lights: &[Light]) -> Vec<LightRaw> {
    shading_order(lights).iter().map(LightRaw::from).collect()
}

/// Each instance's uniform record.
fn instance_records(scene: &Scene) -> Vec<InstanceRaw> {
    scene
        .instances
        .iter()
        .enumerate()
        .map(|(i, inst)| {
            let mesh = &scene.meshes[inst.mesh];
            let material = &scene.materials[mesh.material];
            let plain = MaterialKey::of(material, mesh).is_plain().then_some(material);
            InstanceRaw::new(inst, (i as u32, mesh.material as u32), plain)
        })
        .collect()
}

/// The draws of every instance whose mesh has triangles: opaque and masked ones in scene order,
/// blended ones apart with the centers of their bounds (they are sorted per view).
fn draws(
    scene: &Scene,
    meshes: &[Option<MeshBuffers>],
    instance_stride: u64,
) -> Result<(Vec<Draw>, Vec<BlendedDraw>), GpuError> {
    // Scene order, not sorted by pipeline: where two surfaces tie in depth, the first drawn
    // wins, and the CPU reference draws in the same order.
    let mut draws = Vec::new();
    let mut blended = Vec::new();
    for (i, inst) in scene.instances.iter().enumerate() {
        if meshes[inst.mesh].is_none() || inst.is_hidden() {
            continue;
        }
        let mesh = &scene.meshes[inst.mesh];
        let material = &scene.materials[mesh.material];
        let blend = material.alpha_mode == AlphaMode::Blend;
        let key = MaterialKey::of(material, mesh);
        // Points and lines take the full path: their vertex stage makes a full output.
        let pulled = match mesh.topology {
            Topology::Triangles => None,
            Topology::Points => Some(Vertex::Points { moved: false }),
            Topology::Lines => Some(Vertex::Lines { moved: false }),
        };
        let plain = key.is_plain() && pulled.is_none();
        let (vertex, fragment, key) = match material.alpha_mode {
            // A plain MASK draw has one alpha: below the cutoff it is never seen, else opaque.
            AlphaMode::Mask { cutoff } if plain && material.alpha < cutoff => continue,
            _ if plain => (Vertex::Plain(Feed::One), Fragment::Plain, key.plain(PlainMaterialRaw::from(material).n_s)),
            AlphaMode::Mask { .. } => (Vertex::Main(Feed::One), Fragment::Masked, key),
            _ => (Vertex::Main(Feed::One), Fragment::Shaded, key),
        };
        let draw = Draw {
            variant: Variant {
                // A point's or a segment's quad is never culled, and always faces the front.
                cull_back: !material.double_sided && pulled.is_none(),
                mirrored: inst.is_mirrored() && pulled.is_none(),
                blend,
                vertex: pulled.unwrap_or(vertex),
                fragment,
                samples: 1,
            },
            key,
            block: None,
            mesh: inst.mesh,
            material: mesh.material,
            instance: i,
            count: 1,
            instance_offset: u32::try_from(i as u64 * instance_stride).map_err(|_| GpuError::OverLimit {
                what: format!("addressing {} instances in one uniform buffer", scene.instances.len()),
                needed: i as u64 * instance_stride,
                limit: u32::MAX.into(),
                unit: "bytes of offset",
            })?,
            model_from_world: inst.world_from_model.inverse(),
        };
        if blend {
            let center = mesh.bounds().map_or(Vec3::ZERO, |b| b.transformed(inst.world_from_model).center());
            blended.push((draw, center));
        } else {
            draws.push(draw);
        }
    }
    Ok((draws, blended))
}

/// The draws of `run`'s instances one by one (itself, where it draws one).
fn singles_of(run: &Draw, stride: u64) -> impl Iterator<Item = Draw> + '_ {
    (0..run.count).map(move |k| Draw {
        variant: Variant { vertex: run.variant.vertex.single(), ..run.variant },
        instance: run.instance + k as usize,
        count: 1,
        instance_offset: run.instance_offset + k * stride as u32,
        ..*run
    })
}

impl GpuScene {
    /// Uploads a validated scene: meshes, draws, the uniform records of instances, materials and
    /// lights, textures, and the bind groups that tie them together.
    pub(super) fn upload(ctx: &GpuContext, pipelines: &Pipelines, scene: &Scene) -> Result<Self, GpuError> {
        let device = &ctx.device;
        let mut meshes = mesh_buffers(ctx, pipelines, scene)?;
        let instance_stride = uniform_stride::<InstanceRaw>(ctx);
        let (draws, blended) = draws(scene, &meshes, instance_stride)?;
        cluster_meshes(scene, &mut meshes, &draws, &blended);
        let draws = runs(draws, &meshes);
        let placements = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("placements"),
            contents: bytemuck::cast_slice(&placements(scene)),
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        });

        let instances = uniform_records(ctx, "instances", &instance_records(scene), instance_stride)?;
        let material_stride = uniform_stride::<MaterialRaw>(ctx);
        let materials_raw: Vec<MaterialRaw> = scene.materials.iter().map(MaterialRaw::from).collect();
        let materials = uniform_records(ctx, "materials", &materials_raw, material_stride)?;
        let plain_raw: Vec<PlainMaterialRaw> = scene.materials.iter().map(PlainMaterialRaw::from).collect();
        let (lights_raw, light_key, light_counts) = light_records(&scene.lights)?;
        let mut plain_materials_used: Vec<usize> = draws
            .iter()
            .chain(blended.iter().map(|(d, _)| d))
            .filter(|d| d.variant.fragment == Fragment::Plain)
            .map(|d| d.material)
            .collect();
        plain_materials_used.sort_unstable();
        plain_materials_used.dedup();
        let lights = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lights"),
            contents: bytemuck::cast_slice(&lights_raw),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let view_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view uniforms"),
            size: size_of::<ViewUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let shadows = SceneShadows::new(ctx, scene);
        let bind_group = bind_group(
            ctx,
            pipelines,
            view_uniform.as_entire_buffer_binding(),
            (&instances, &lights),
            (&shadows.blank_maps, &shadows.blank_records),
        );

        let textures = UploadedTextures::new(ctx, scene)?;
        let material_groups = material_groups(ctx, pipelines, scene, &materials, material_stride, &textures);
        let mut uploaded = GpuScene {
            meshes,
            draws,
            blended,
            instances,
            instance_stride,
            placements,
            _materials: materials,
            lights,
            light_key,
            light_counts,
            baked_lights: (scene.lights.len() <= MAX_BAKED_LIGHTS).then(|| baked_order(&scene.lights)),
            baked_ambient: Some(scene.ambient.into()),
            plain_raw,
            bake_materials: plain_materials_used.len() <= MAX_BAKED_MATERIALS,
            blocks: Vec::new(),
            material_slots: material_slots(scene),
            tiers: Tiers::default(),
            view_uniform,
            bind_group,
            material_groups,
            _textures: textures.into_textures(),
            ambient: scene.ambient,
            instance_meshes: scene.instances.iter().map(|i| i.mesh).collect(),
            in_flight: Mutex::new(()),
            culled_indices: Mutex::new(None),
            triangles: scene.triangle_count(),
            shadows,
        };
        uploaded.assign_blocks();
        Ok(uploaded)
    }

    /// Each draw's baked block, by what it bakes in: the lights and I_La while baked, and a
    /// plain draw's coefficients in a scene of few plain materials. Where the blocks change,
    /// what the scene had baked is dropped.
    fn assign_blocks(&mut self) {
        let buffer = self.light_key.counts;
        let lights =
            self.baked_lights.as_deref().map(|lights| BakedLights { lights, counts: self.light_counts, buffer });
        let ambient = self.baked_ambient;
        let generic = baked_block(None, None, None, false);
        let mut blocks: Vec<Arc<str>> = Vec::new();
        let mut block_of = |d: &Draw| {
            // Points and lines draw with the generic pipelines: the baked tier's warm-up draws
            // from vertex buffers.
            if d.variant.vertex.pulls() {
                return None;
            }
            let baked =
                (self.bake_materials && d.variant.fragment == Fragment::Plain).then(|| &self.plain_raw[d.material]);
            // A clearcoat's lobe is baked with the lights it sums (specialize.rs).
            let block = baked_block(lights, ambient, baked, d.key.clearcoat);
            if block == generic {
                return None;
            }
            let i = blocks.iter().position(|b| **b == *block).unwrap_or_else(|| {
                blocks.push(block.into());
                blocks.len() - 1
            });
            Some(i as u32)
        };
        let draws: Vec<Option<u32>> = self.draws.iter().map(&mut block_of).collect();
        let blended: Vec<Option<u32>> = self.blended.iter().map(|(d, _)| block_of(d)).collect();
        for (d, b) in self.draws.iter_mut().zip(draws) {
            d.block = b;
        }
        for ((d, _), b) in self.blended.iter_mut().zip(blended) {
            d.block = b;
        }
        if blocks != self.blocks {
            self.tiers.reset();
            self.blocks = blocks;
        }
    }

    /// Replaces the lights (e.g. a headlight that follows the camera), without re-uploading
    /// the geometry.
    pub(super) fn replace_lights(&mut self, ctx: &GpuContext, lights: &[Light]) -> Result<(), GpuError> {
        let (raw, key, counts) = light_records(lights)?;
        ctx.queue.write_buffer(&self.lights, 0, bytemuck::cast_slice(&raw));
        self.light_key = key;
        self.light_counts = counts;
        self.shadows.relit(lights);
        // Lights that change are read from the buffer from now on: baking them would compile
        // pipelines per change.
        if self.baked_lights.take().is_some() {
            self.assign_blocks();
        }
        Ok(())
    }

    /// Whether `scene` has this scene's shape: the same meshes (vertex and index counts),
    /// instances of the same meshes, and as many materials.
    pub(super) fn same_shape(&self, scene: &Scene) -> bool {
        let meshes = self.meshes.len() == scene.meshes.len()
            && self.meshes.iter().zip(&scene.meshes).all(|(b, m)| match b {
                Some(b) => b.fits(m),
                None => m.indices.is_empty(),
            });
        meshes
            && self.instance_meshes == scene.instances.iter().map(|i| i.mesh).collect::<Vec<_>>()
            && self.plain_raw.len() == scene.materials.len()
    }

    /// Writes a new pose of the scene (same shape, see [`Self::same_shape`]): every mesh's
    /// vertices and every instance's transform; the draws follow what is hidden or mirrored now.
    pub(super) fn replace_pose(&mut self, ctx: &GpuContext, scene: &Scene) -> Result<(), GpuError> {
        for (buffers, mesh) in self.meshes.iter().zip(&scene.meshes) {
            if let Some(b) = buffers {
                b.write_pose(&ctx.queue, scene, mesh);
            }
        }
        ctx.queue.write_buffer(&self.instances, 0, &strided(&instance_records(scene), self.instance_stride));
        ctx.queue.write_buffer(&self.placements, 0, bytemuck::cast_slice(&placements(scene)));
        let (draws, blended) = draws(scene, &self.meshes, self.instance_stride)?;
        // New cones and bounds where the pose moved a mesh.
        cluster_meshes(scene, &mut self.meshes, &draws, &blended);
        self.draws = runs(draws, &self.meshes);
        self.blended = blended;
        self.shadows.posed(scene);
        self.triangles = scene.triangle_count();
        self.assign_blocks();
        Ok(())
    }

    /// Each instance's vertices at the moment of `scene` (a pose of this scene), in world space,
    /// as a vertex buffer for a flow's pass (`aov/flow.rs`); `None` for an instance that is not
    /// drawn. A scene of another shape is a [`PoseError`].
    pub(super) fn moved_buffers(&self, ctx: &GpuContext, scene: &Scene) -> Result<Vec<Option<wgpu::Buffer>>, Error> {
        let fits = self.instance_meshes.len() == scene.instances.len()
            && self.instance_meshes.iter().zip(&scene.instances).all(|(&m, inst)| {
                inst.mesh == m
                    && self.meshes[m].as_ref().is_none_or(|b| b.vertex_count() == scene.meshes[m].positions.len())
            });
        if !fits {
            return Err(PoseError { what: "meshes and instances" }.into());
        }
        let moved = moved_positions(scene);
        let drawn: Vec<bool> = self.instance_meshes.iter().map(|&m| self.meshes[m].is_some()).collect();
        Ok(moved
            .iter()
            .zip(drawn)
            .map(|(positions, drawn)| {
                drawn.then(|| {
                    ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("moved positions"),
                        contents: bytemuck::cast_slice(positions),
                        // Points and lines pull theirs.
                        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
                    })
                })
            })
            .collect())
    }

    /// Sets I_La; read from the view uniform from now on.
    pub(super) fn replace_ambient(&mut self, ambient: Vec3) {
        self.ambient = ambient;
        if self.baked_ambient.take().is_some() {
            self.assign_blocks();
        }
    }

    /// How many lights the scene has.
    pub(super) fn light_count(&self) -> usize {
        self.light_counts.iter().sum::<u32>() as usize
    }

    /// Where light `i` of shading order is in the light buffer (each kind padded to its
    /// bucket): its index in the shadow records.
    pub(super) fn buffer_index(&self, i: usize) -> usize {
        let [d, p, _] = self.light_counts.map(|c| c as usize);
        let [bd, bp, _] = self.light_key.counts.map(|c| c as usize);
        if i < d {
            i
        } else if i < d + p {
            bd + i - d
        } else {
            bd + bp + i - d - p
        }
    }

    /// Group 0 with `view` as the view's uniform and `maps` with their `records` (the scene's
    /// instances and lights as ever).
    pub(super) fn scene_group(
        &self,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        view: wgpu::BufferBinding<'_>,
        (maps, records): (&wgpu::TextureView, &wgpu::Buffer),
    ) -> wgpu::BindGroup {
        bind_group(ctx, pipelines, view, (&self.instances, &self.lights), (maps, records))
    }

    /// Writes the per-view uniform of `view` (the caller holds [`Self::in_flight`] until the
    /// pass that reads it is submitted).
    pub(super) fn write_view_uniforms(&self, queue: &wgpu::Queue, view: &View) {
        let uniforms = ViewUniforms::new(view, self.ambient);
        queue.write_buffer(&self.view_uniform, 0, bytemuck::bytes_of(&uniforms));
    }

    /// The view uniform as group 0 binds it.
    pub(super) fn view_binding(&self) -> wgpu::BufferBinding<'_> {
        self.view_uniform.as_entire_buffer_binding()
    }

    /// Held from writing the view uniform to submitting the pass that reads it: two threads
    /// rendering the scene cannot swap each other's camera.
    pub(super) fn in_flight(&self) -> MutexGuard<'_, ()> {
        self.in_flight.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The buffer a pass copies the indices of its visible clusters into (grown as needed), to
    /// be used under [`Self::in_flight`].
    pub(super) fn culled_indices(&self) -> MutexGuard<'_, Option<wgpu::Buffer>> {
        self.culled_indices.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Group 0 of a pass without shadows.
    pub(super) fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// What the shader is specialized for of the lights.
    pub(super) fn light_key(&self) -> LightKey {
        self.light_key
    }

    /// Mesh `i`'s buffers; `None` for a mesh with no primitives.
    pub(super) fn mesh(&self, i: usize) -> Option<&MeshBuffers> {
        self.meshes[i].as_ref()
    }

    /// The draws of a pass of `view`: the opaque and masked ones in scene order, each run one
    /// draw per instance where the pass draws them `one_by_one`, then the blended ones back to
    /// front.
    pub(super) fn pass_draws(&self, view: &View, one_by_one: bool) -> Vec<Draw> {
        let centers: Vec<Vec3> = self.blended.iter().map(|(_, c)| *c).collect();
        let blended = crate::render::back_to_front(&centers, &view.camera).into_iter().map(|i| self.blended[i].0);
        if one_by_one && self.draws.iter().any(|d| d.count > 1) {
            self.draws.iter().flat_map(|d| singles_of(d, self.instance_stride)).chain(blended).collect()
        } else {
            self.draws.iter().copied().chain(blended).collect()
        }
    }

    /// The scene's baked tier.
    pub(super) fn tiers(&self) -> &Tiers {
        &self.tiers
    }

    /// The baked pipeline of `draw` with `key` where it has one and it is ready; else `None`
    /// (it draws with its generic pipeline), and where it has one, it is wanted for the next
    /// bake.
    pub(super) fn baked_pipeline(
        &self,
        frame: &mut super::tier::Frame<'_>,
        key: PipelineKey,
        draw: &Draw,
    ) -> Option<wgpu::RenderPipeline> {
        let block = &self.blocks[draw.block? as usize];
        frame.baked(key, block, &self.material_slots[draw.material])
    }

    /// Marks the baked pipeline of each draw that has one as wanted by the next bake, `key`
    /// giving each draw's pipeline, in a pass that binds shadow maps of the kind `maps`.
    pub(super) fn want_baked(&self, maps: super::tier::MapsKind, key: impl Fn(&Draw) -> PipelineKey) {
        let mut frame = self.tiers.frame(maps);
        for draw in self.draws.iter().chain(self.blended.iter().map(|(d, _)| d)) {
            if let Some(b) = draw.block {
                frame.baked(key(draw), &self.blocks[b as usize], &self.material_slots[draw.material]);
            }
        }
    }

    /// Checks that the shadow maps of `view` fit the adapter.
    pub(super) fn check_shadows(&self, ctx: &GpuContext, view: &View) -> Result<(), GpuError> {
        self.shadows.check(ctx, view)
    }

    /// Whether some light of the scene casts in `view`.
    pub(super) fn casts_shadows(&self, view: &View) -> bool {
        self.shadows.plan(&view.shadows).is_some()
    }

    /// Group 0 for a pass of `view`: with its lights' shadow maps, drawn first into `encoder`
    /// where they are out of date; `None` (use [`Self::bind_group`]) where none casts or the
    /// pass `reads_light` not (`shadow.rs`).
    pub(super) fn shadowed_group(
        &self,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        encoder: &mut wgpu::CommandEncoder,
        view: &View,
        reads_light: bool,
    ) -> Option<(wgpu::BindGroup, super::tier::MapsKind)> {
        self.shadows.group(self, ctx, pipelines, encoder, view, reads_light)
    }

    /// The kind of shadow maps a color pass of `view` binds (`shadow.rs`).
    pub(super) fn maps_kind(&self, view: &View) -> super::tier::MapsKind {
        self.shadows.maps_kind(view)
    }

    /// The pipelines of the maps that a pass of `view` draws first where it is the scene's
    /// first shadowed pass (`shadow.rs`).
    pub(super) fn first_maps_pipelines(&self, view: &View, reads_light: bool) -> Vec<super::pipeline::PipelineKey> {
        self.shadows.first_maps_pipelines(self, view, reads_light)
    }

    /// Records `draw` into `pass`, whose pipeline is set: group 0 (`group`) at its instance's
    /// offset, its material and its mesh's buffers where they change since `bound`, then the
    /// draw, of its `culled` indices (a slice and their count) where some clusters are left
    /// out. A flow's pass binds the draw's instance's `moved` positions (points and lines as
    /// group 2, triangles as the second vertex buffer); an instance with none is not drawn.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record(
        &self,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        pass: &mut wgpu::RenderPass<'_>,
        group: &wgpu::BindGroup,
        draw: &Draw,
        culled: Option<(wgpu::BufferSlice<'_>, u32)>,
        moved: Option<&[Option<wgpu::Buffer>]>,
        bound: &mut Bound,
    ) {
        pass.set_bind_group(0, group, &[draw.instance_offset]);
        if bound.material != Some(draw.material) {
            pass.set_bind_group(1, &self.material_groups[draw.material], &[]);
            bound.material = Some(draw.material);
        }
        let Some(mesh) = &self.meshes[draw.mesh] else { return };
        let moved = match moved.map(|m| m[draw.instance].as_ref()) {
            Some(None) => return,
            Some(buffer) => buffer,
            None => None,
        };
        // Instances of one mesh in a row (EXT_mesh_gpu_instancing's, a scene's copies) bind
        // its buffers once.
        let rebind = bound.mesh != Some(draw.mesh) || culled.is_some();
        let whole = culled.is_none();
        let placements = (draw.count > 1).then(|| self.placements_of(draw));
        if mesh.record(ctx, pipelines, pass, draw.count, moved, placements, culled, rebind) {
            bound.mesh = whole.then_some(draw.mesh);
        }
    }

    /// The draws that cast shadows: every draw of triangles that is not blended.
    pub(super) fn casters(&self) -> Vec<&Draw> {
        // Points and lines do not cast.
        let triangles = |d: &&Draw| self.meshes[d.mesh].as_ref().is_some_and(|m| !m.pulls());
        self.draws.iter().filter(triangles).collect()
    }

    /// Records caster `draw` (of [`Self::casters`]) into a shadow map's pass, whose pipeline is
    /// set: group 0 (`group`, the face's), its material, its mesh whole.
    pub(super) fn record_caster(&self, pass: &mut wgpu::RenderPass<'_>, group: &wgpu::BindGroup, draw: &Draw) {
        let mesh = self.meshes[draw.mesh].as_ref().expect("a caster has triangles");
        pass.set_bind_group(0, group, &[draw.instance_offset]);
        pass.set_bind_group(1, &self.material_groups[draw.material], &[]);
        mesh.record_whole(pass, draw.count, (draw.count > 1).then(|| self.placements_of(draw)));
    }

    /// The placements of a run's instances, from its first.
    fn placements_of(&self, draw: &Draw) -> wgpu::BufferSlice<'_> {
        let first = draw.instance as u64 * size_of::<PlacementRaw>() as u64;
        self.placements.slice(first..)
    }

    /// The number of triangles drawn per view.
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// The draw calls a picture of it takes: one per instance, but one per run of instances of
    /// the same mesh in a row, drawn as one instanced draw (EXT_mesh_gpu_instancing's, or a
    /// scene's copies); back-face culling may leave some out.
    pub fn draw_calls(&self) -> usize {
        self.draws.len() + self.blended.len()
    }

    /// Whether any draw blends.
    pub fn has_blending(&self) -> bool {
        !self.blended.is_empty()
    }

    /// Which tier of pipelines drew the last frame of the scene: the generic ones of its
    /// structure (its first frames), its own baked ones, or some of each.
    pub fn tier(&self) -> super::Tier {
        self.tiers.last()
    }

    /// How many baked pipelines of its own the scene holds.
    pub fn baked_pipelines(&self) -> usize {
        self.tiers.baked_count()
    }

    /// Waits until no bake of the scene's pipelines is under way (they are then used from the
    /// next frame on).
    pub fn wait_for_bake(&self) {
        self.tiers.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::{GpuOptions, PipelineCache};
    use crate::scene::{Camera, Material, shapes};

    #[test]
    fn a_pass_draws_a_run_whole_or_one_by_one_then_the_blended_back_to_front() {
        let options = GpuOptions::default().with_cache(PipelineCache::Off);
        let context = GpuContext::new(&options).expect("a wgpu adapter");
        let pipelines = Pipelines::new(&context.device, None);
        let mut scene = Scene::new();
        // Double-sided: no back faces to cull, so the three copies are one run.
        let opaque = scene.add_material(Material { double_sided: true, ..Material::plastic(Vec3::ONE) });
        let glass = Material { alpha_mode: AlphaMode::Blend, alpha: 0.5, ..Material::plastic(Vec3::ONE) };
        let glass = scene.add_material(Material { double_sided: true, ..glass });
        let quad = scene.add_mesh(shapes::quad(0.5, 0.0, opaque));
        let pane = scene.add_mesh(shapes::quad(0.5, 0.0, glass));
        for x in [-2.0, 0.0, 2.0] {
            scene.add_instance(quad, Mat4::from_translation(Vec3::new(x, 0.0, 0.0)));
        }
        // The nearer pane first in the scene: drawn last.
        scene.add_instance(pane, Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)));
        scene.add_instance(pane, Mat4::from_translation(Vec3::new(0.0, 0.0, -1.0)));
        let uploaded = GpuScene::upload(&context, &pipelines, &scene).expect("uploaded");
        let camera = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, Camera::perspective(0.8, 0.01));
        let view = View::new(camera, 8, 8);

        let whole = uploaded.pass_draws(&view, false);
        let runs: Vec<(usize, u32, bool)> =
            whole.iter().map(|d| (d.instance, d.count, d.variant.vertex.is_run())).collect();
        assert_eq!(runs, [(0, 3, true), (4, 1, false), (3, 1, false)], "one run, then the far pane, then the near");

        let singles = uploaded.pass_draws(&view, true);
        let stride = uploaded.instance_stride as u32;
        let one: Vec<(usize, u32, u32, bool)> = (singles.iter().take(3))
            .map(|d| (d.instance, d.count, d.instance_offset, d.variant.vertex.is_run()))
            .collect();
        assert_eq!(one, [(0, 1, 0, false), (1, 1, stride, false), (2, 1, 2 * stride, false)]);
        assert_eq!(singles.len(), 5);
        // Each single is the run's draw but for its instance: the same pipeline otherwise.
        assert!(
            singles[..3]
                .iter()
                .all(|d| Variant { vertex: whole[0].variant.vertex.single(), ..whole[0].variant } == d.variant)
        );
    }
}
