//! The render pipelines: one shader, its entry points, fixed-function variants and
//! specializations.
//!
//! A pipeline is a [`PipelineKey`]: color format, [`Variant`] and [`Specialization`]. The variant
//! is the fixed-function state and the entry points: culling is per material (single-sided culls
//! back faces), the front face per instance (a mirroring transform turns counter-clockwise into
//! clockwise), blending and samples per draw and view, the entry points per path (full or
//! plain). The specialization is the shader's override constants (`specialize.rs`): what the
//! draw's code needs to know of its structure, never a value it reads. Their values are put in
//! the code before the driver sees it, and the code they rule out taken away (`specialized.rs`):
//! each stage of a pipeline is a module of its own.
//!
//! Two tiers (see `tier.rs`): the generic pipelines, of the shader as written (every value read
//! from buffers), are built here on first use and kept for every scene of the same structure, so
//! a process meets a handful in its life; baked pipelines, whose module has a scene's values as
//! constants, are built by [`Pipelines::build`] for one scene and belong to it. A wgpu
//! [`wgpu::PipelineCache`] (`cache.rs`), where the adapter has one, carries what the driver
//! compiled from one process to the next.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use wgpu::{FrontFace, TextureFormat};

use super::dump::WgslDump;
use super::shader::SHADER_SOURCE;
use super::specialize::Specialization;
use super::specialized::{Code, Stage};
use super::uniforms::InstanceRaw;

/// The name the generic module is dumped under (`dump.rs`).
pub const GENERIC_LABEL: &str = "blinn_phong";

/// The name a baked module is dumped under.
pub const BAKED_LABEL: &str = "blinn_phong-baked";

/// Depth buffer format: 32-bit float, reversed Z (cleared to 0, `Greater` passes).
pub const DEPTH_FORMAT: TextureFormat = TextureFormat::Depth32Float;

/// The vertex layout: position, normal, two texture coordinates and a color, interleaved.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VertexRaw {
    /// Model-space position.
    pub position: [f32; 3],
    /// Model-space unit normal.
    pub normal: [f32; 3],
    /// TEXCOORD_0 (zero when the mesh has none).
    pub tex_coord0: [f32; 2],
    /// TEXCOORD_1 (zero when the mesh has none).
    pub tex_coord1: [f32; 2],
    /// COLOR_0, linear RGBA (white when the mesh has none).
    pub color: [f32; 4],
    /// TANGENT (zero when the mesh has none).
    pub tangent: [f32; 4],
}

/// The vertex layout of a plain mesh (one whose draws are all plain): what `vs_plain` reads,
/// and no more (a third of the bytes to fetch per vertex).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PlainVertexRaw {
    /// Model-space position.
    pub position: [f32; 3],
    /// Model-space unit normal.
    pub normal: [f32; 3],
}

const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x2, 4 => Float32x4, 5 => Float32x4
];

/// One instance of a run ([`Feed::Run`]): what the vertex stage reads of its
/// instance's uniform record otherwise, as per-instance vertex attributes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PlacementRaw {
    /// `world_from_model`, column-major.
    pub world_from_model: [[f32; 4]; 4],
    /// `normal_from_model`, column-major.
    pub normal_from_model: [[f32; 3]; 3],
    /// −1 where the instance mirrors, else 1.
    pub tangent_sign: f32,
}

const PLACEMENT_ATTRIBUTES: [wgpu::VertexAttribute; 8] = wgpu::vertex_attr_array![
    7 => Float32x4, 8 => Float32x4, 9 => Float32x4, 10 => Float32x4,
    11 => Float32x3, 12 => Float32x3, 13 => Float32x3, 14 => Float32
];

/// Which fixed-function state a draw needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Variant {
    /// Cull back faces (single-sided material).
    pub cull_back: bool,
    /// The instance mirrors, so clockwise is the front face.
    pub mirrored: bool,
    /// Alpha-blended over what is behind, without writing depth (BLEND materials).
    pub blend: bool,
    /// Which vertex entry point runs, and what it reads besides the mesh's vertices.
    pub vertex: Vertex,
    /// Which fragment entry point runs.
    pub fragment: Fragment,
    /// Samples per pixel of the targets (1 or 4).
    pub samples: u32,
}

/// What a triangle draw's vertex stage reads besides its mesh's vertices: its second vertex
/// buffer, if any. One of the three: a run is never a flow's pass (a flow's pass draws its
/// instances one by one, each with its own moved vertices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Feed {
    /// One instance, its transforms read from its uniform record.
    One,
    /// A run: one draw of several instances of the mesh in a row, each instance's transforms
    /// read from a second, per-instance vertex buffer of [`PlacementRaw`] (`vs_instanced`,
    /// `vs_plain_instanced`).
    Run,
    /// A flow's pass: each vertex's world position at the other moment, from a second vertex
    /// buffer (`vs_moved`, `vs_plain_moved`; `aov/flow.rs`).
    Moved,
}

/// The vertex stage of a variant: each value one entry point of the shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Vertex {
    /// `vs_main` and its kin: every attribute, for materials with textures or vertex colors.
    Main(Feed),
    /// `vs_plain` and its kin: position and normal, for plain draws.
    Plain(Feed),
    /// `vs_points`: each point a square of two triangles, six vertices of a non-indexed draw,
    /// its vertex and index pulled from the mesh's buffers (group 2), with its moved positions
    /// there too for a flow's pass (`vs_points_moved`). Never a run.
    Points {
        /// A flow's pass.
        moved: bool,
    },
    /// `vs_lines`: each segment a rectangle of two triangles, as [`Vertex::Points`].
    Lines {
        /// A flow's pass.
        moved: bool,
    },
}

/// A flow pass's second vertex buffer: one world position per vertex.
const MOVED_ATTRIBUTES: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![6 => Float32x3];

impl Vertex {
    fn entry_point(self) -> &'static str {
        match self {
            Vertex::Points { moved: true } => "vs_points_moved",
            Vertex::Points { moved: false } => "vs_points",
            Vertex::Lines { moved: true } => "vs_lines_moved",
            Vertex::Lines { moved: false } => "vs_lines",
            Vertex::Main(Feed::Moved) => "vs_moved",
            Vertex::Main(Feed::Run) => "vs_instanced",
            Vertex::Main(Feed::One) => "vs_main",
            Vertex::Plain(Feed::Moved) => "vs_plain_moved",
            Vertex::Plain(Feed::Run) => "vs_plain_instanced",
            Vertex::Plain(Feed::One) => "vs_plain",
        }
    }

    /// Whether it pulls its vertices from storage buffers (group 2) instead of vertex buffers.
    pub fn pulls(self) -> bool {
        matches!(self, Vertex::Points { .. } | Vertex::Lines { .. })
    }

    /// Whether it draws a run of instances ([`Feed::Run`]).
    pub fn is_run(self) -> bool {
        matches!(self, Vertex::Main(Feed::Run) | Vertex::Plain(Feed::Run))
    }

    /// The same stage for one instance (a run's: each of its instances).
    pub fn single(self) -> Self {
        match self {
            Vertex::Main(Feed::Run) => Vertex::Main(Feed::One),
            Vertex::Plain(Feed::Run) => Vertex::Plain(Feed::One),
            other => other,
        }
    }

    /// The same stage for a run of instances; points and lines are never runs.
    pub fn run(self) -> Self {
        match self {
            Vertex::Main(_) => Vertex::Main(Feed::Run),
            Vertex::Plain(_) => Vertex::Plain(Feed::Run),
            pulled => pulled,
        }
    }

    /// The same stage in a flow's pass, reading the vertices' moved positions.
    pub fn moved(self) -> Self {
        match self {
            Vertex::Main(_) => Vertex::Main(Feed::Moved),
            Vertex::Plain(_) => Vertex::Plain(Feed::Moved),
            Vertex::Points { .. } => Vertex::Points { moved: true },
            Vertex::Lines { .. } => Vertex::Lines { moved: true },
        }
    }

    /// The vertex buffers it reads, with their strides and attributes: [`VertexRaw`] or
    /// [`PlainVertexRaw`], then the moved positions or the run's placements; none where it
    /// pulls.
    fn buffers(self) -> Vec<Option<wgpu::VertexBufferLayout<'static>>> {
        let (stride, attributes, feed) = match self {
            Vertex::Main(feed) => (size_of::<VertexRaw>(), &VERTEX_ATTRIBUTES[..], feed),
            Vertex::Plain(feed) => (size_of::<PlainVertexRaw>(), &VERTEX_ATTRIBUTES[..2], feed),
            // Points and lines pull theirs, moved positions too.
            Vertex::Points { .. } | Vertex::Lines { .. } => return vec![],
        };
        let vertices = wgpu::VertexBufferLayout {
            array_stride: stride as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes,
        };
        let second = match feed {
            Feed::One => return vec![Some(vertices)],
            Feed::Moved => wgpu::VertexBufferLayout {
                array_stride: size_of::<[f32; 3]>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &MOVED_ATTRIBUTES,
            },
            Feed::Run => wgpu::VertexBufferLayout {
                array_stride: size_of::<PlacementRaw>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &PLACEMENT_ATTRIBUTES,
            },
        };
        vec![Some(vertices), Some(second)]
    }
}

/// The fragment stage of a variant. Only MASK materials get the entry point with `discard`: a
/// shader that may discard cannot have its depth test done early, and on lavapipe it then
/// shades every fragment, hidden or not (about 1.4x the cost of a frame of 1M triangles).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Fragment {
    /// `fs_main`: OPAQUE and BLEND materials.
    Shaded,
    /// `fs_mask`: MASK materials, discarding below the cutoff.
    Masked,
    /// `fs_plain`: plain draws.
    Plain,
    /// A shadow map's opaque caster: depth only, no fragment stage.
    Shadow,
    /// A shadow map's MASK caster: `fs_shadow_mask`, depth only, discarding below the cutoff.
    ShadowMasked,
}

impl Fragment {
    /// Its entry point; `None` for a pass of depth alone.
    fn entry_point(self) -> Option<&'static str> {
        match self {
            Fragment::Shaded => Some("fs_main"),
            Fragment::Masked => Some("fs_mask"),
            Fragment::Plain => Some("fs_plain"),
            Fragment::Shadow => None,
            Fragment::ShadowMasked => Some("fs_shadow_mask"),
        }
    }

    /// Whether it draws a shadow map (depth only, no color target).
    pub fn is_shadow(self) -> bool {
        matches!(self, Fragment::Shadow | Fragment::ShadowMasked)
    }
}

/// Which pipeline: the target's format, the draw's fixed-function state, its specialization.
pub type PipelineKey = (TextureFormat, Variant, Specialization);

/// The generic pipelines built so far, each with when it was last used.
#[derive(Default)]
struct Generic {
    code: Option<Arc<Code>>,
    built: HashMap<PipelineKey, (wgpu::RenderPipeline, u64)>,
    clock: u64,
}

/// The layouts, the generic shader module and its pipelines.
pub struct Pipelines {
    generic: Mutex<Generic>,
    /// What the driver compiled, kept across processes where the adapter can (`cache.rs`).
    cache: Option<wgpu::PipelineCache>,
    /// Where each module compiled is written, to be read (`dump.rs`).
    dump: Option<WgslDump>,
    /// Group 0: frame uniform, instances, lights.
    pub bind_group_layout: wgpu::BindGroupLayout,
    /// Group 1: one material's uniforms, its five textures and their samplers.
    pub material_layout: wgpu::BindGroupLayout,
    /// Group 0's sampler of the shadow maps: nearest, clamped to the edge.
    pub shadow_sampler: wgpu::Sampler,
    /// Group 2 of points and lines: the mesh's vertices, indices and a flow's moved positions,
    /// as storage buffers.
    pub pulled_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    /// The layout of the pipelines that pull ([`Vertex::pulls`]): groups 0, 1 and 2.
    pulling_layout: wgpu::PipelineLayout,
}

/// The most generic pipelines kept: past it the least recently used one goes (a process that
/// renders ever new kinds of scenes holds what it uses, not all it has met). Scenes of one
/// structure share theirs, so a batch uses a handful (the 38 cases of the golden suite: 23).
const MOST_GENERIC: usize = 48;

impl Pipelines {
    /// Makes the layouts; the shader is compiled on first use. `cache` is handed to every
    /// pipeline built.
    pub fn new(device: &wgpu::Device, cache: Option<wgpu::PipelineCache>) -> Self {
        let buffer = |binding, ty, visibility| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        };
        let uniform = wgpu::BufferBindingType::Uniform;
        let both = wgpu::ShaderStages::VERTEX_FRAGMENT;
        // The instance's record, at a dynamic offset per draw.
        let instance = wgpu::BindGroupLayoutEntry {
            binding: 1,
            // The fragment stage of a plain draw reads its material's coefficients there.
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(size_of::<InstanceRaw>() as u64),
            },
            count: None,
        };
        let fragment = wgpu::ShaderStages::FRAGMENT;
        // The lights' shadow maps, read by textureGather with a nearest sampler: depth, not
        // filtered.
        let shadow_maps = wgpu::BindGroupLayoutEntry {
            binding: 3,
            visibility: fragment,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            count: None,
        };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("halfway scene"),
            entries: &[
                buffer(0, uniform, both),
                instance,
                buffer(2, uniform, fragment),
                shadow_maps,
                buffer(4, uniform, fragment),
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: fragment,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                    count: None,
                },
            ],
        });
        let texture = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let sampler = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        };
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("halfway material"),
            entries: &[
                buffer(0, uniform, both),
                texture(1),
                sampler(2),
                texture(3),
                sampler(4),
                texture(5),
                sampler(6),
                texture(7),
                sampler(8),
                texture(9),
                sampler(10),
                texture(11),
                sampler(12),
                texture(13),
                sampler(14),
                texture(15),
                sampler(16),
                texture(17),
                sampler(18),
                texture(19),
                sampler(20),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("halfway"),
            bind_group_layouts: &[Some(&bind_group_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        let vertex = wgpu::ShaderStages::VERTEX;
        let pulled_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("halfway points and lines"),
            entries: &[buffer(0, storage, vertex), buffer(1, storage, vertex), buffer(2, storage, vertex)],
        });
        let pulling_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("halfway points and lines"),
            bind_group_layouts: &[Some(&bind_group_layout), Some(&material_layout), Some(&pulled_layout)],
            immediate_size: 0,
        });
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("halfway shadow maps"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Nearest,
            min_filter: wgpu::FilterMode::Nearest,
            ..Default::default()
        });
        Pipelines {
            generic: Mutex::new(Generic::default()),
            cache,
            dump: None,
            bind_group_layout,
            material_layout,
            shadow_sampler,
            pulled_layout,
            layout,
            pulling_layout,
        }
    }

    /// The same pipelines, writing each module they compile to `dump` (`None`: none).
    pub fn with_dump(mut self, dump: Option<WgslDump>) -> Self {
        self.dump = dump;
        self
    }

    /// The code of `source` (the rooms of `shaders/` joined, `shader.rs`, perhaps with a
    /// scene's baked room), labelled and dumped as `label` where the pipelines dump, from which
    /// each pipeline's stages are made (`specialized.rs`). wgpu reports an error of its text
    /// through the caller's error scopes, where `check` names the rooms' positions
    /// (`shader::located`).
    pub fn code(&self, device: &wgpu::Device, label: &str, source: String) -> Code {
        if let Some(dump) = &self.dump {
            dump.write(label, &source);
        }
        Code::new(device, label, source)
    }

    /// The generic pipelines of `keys`, in their order, those not built yet built side by side
    /// on as many threads as there are cores (a frame's first draws need several at once, and
    /// naga's translation and the driver's share of each are work of one core).
    ///
    /// The lock is held throughout, as one build at a time did: a second caller waits for these
    /// rather than building them twice.
    pub fn generics(&self, device: &wgpu::Device, keys: &[PipelineKey]) -> Vec<wgpu::RenderPipeline> {
        let mut generic = self.generic.lock().unwrap_or_else(|e| e.into_inner());
        let mut missing: Vec<PipelineKey> = Vec::new();
        for key in keys {
            if !generic.built.contains_key(key) && !missing.contains(key) {
                missing.push(*key);
            }
        }
        if !missing.is_empty() {
            let code = generic
                .code
                .get_or_insert_with(|| Arc::new(self.code(device, GENERIC_LABEL, SHADER_SOURCE.to_string())))
                .clone();
            for (key, pipeline) in missing.iter().zip(self.build_all(device, &missing, &code)) {
                // Built, not yet used: the oldest of all until a frame draws with it below.
                generic.built.insert(*key, (pipeline, 0));
            }
        }
        let mut out = Vec::with_capacity(keys.len());
        for key in keys {
            generic.clock += 1;
            let now = generic.clock;
            let (pipeline, used) = generic.built.get_mut(key).expect("built above");
            *used = now;
            out.push(pipeline.clone());
        }
        // The least recently used go past the bound, never one of these (used last).
        while generic.built.len() > MOST_GENERIC.max(keys.len()) {
            let oldest = generic.built.iter().min_by_key(|(_, (_, used))| *used).map(|(k, _)| *k);
            generic.built.remove(&oldest.expect("more than none"));
        }
        out
    }

    /// The pipelines of `keys` with `code`, in their order, built on up to one thread per core.
    ///
    /// wgpu's error scopes are the calling thread's: a build that fails on another thread is
    /// built again on this one, inside the caller's scopes, so that its error reaches the caller
    /// as a build on this thread's would (and never a device's uncaptured-error handler).
    pub fn build_all(&self, device: &wgpu::Device, keys: &[PipelineKey], code: &Code) -> Vec<wgpu::RenderPipeline> {
        let cores = std::thread::available_parallelism().map_or(1, usize::from);
        let threads = cores.min(keys.len());
        if threads <= 1 {
            return keys.iter().map(|&key| self.build(device, key, code)).collect();
        }
        // Each thread takes the next key not taken: the builds differ in cost by a few times.
        let next = std::sync::atomic::AtomicUsize::new(0);
        let built: Mutex<Vec<Option<wgpu::RenderPipeline>>> = Mutex::new(vec![None; keys.len()]);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(&key) = keys.get(i) else { break };
                        let scopes = super::scopes(device);
                        let pipeline = self.build(device, key, code);
                        if super::check(scopes).is_ok() {
                            built.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(pipeline);
                        }
                    }
                });
            }
        });
        let built = built.into_inner().unwrap_or_else(|e| e.into_inner());
        keys.iter().zip(built).map(|(&key, p)| p.unwrap_or_else(|| self.build(device, key, code))).collect()
    }

    /// How many generic pipelines are kept now.
    pub fn generic_count(&self) -> usize {
        self.generic.lock().unwrap_or_else(|e| e.into_inner()).built.len()
    }

    /// What the driver's pipeline cache holds now, to keep for the next process.
    pub fn cache_data(&self) -> Option<Vec<u8>> {
        self.cache.as_ref()?.get_data()
    }

    /// The pipeline of `key` with `code` (the generic shader, or a scene's baked one): each
    /// stage a module of its entry point with the key's constants in it.
    pub fn build(&self, device: &wgpu::Device, key: PipelineKey, code: &Code) -> wgpu::RenderPipeline {
        let (format, variant, specialization) = key;
        let constants = specialization.constants();
        let vertex = code.stage(device, wgpu::naga::ShaderStage::Vertex, variant.vertex.entry_point(), &constants);
        let fragment = variant
            .fragment
            .entry_point()
            .map(|entry| (entry, code.stage(device, wgpu::naga::ShaderStage::Fragment, entry, &constants)));
        // A stage whose module has its constants in its code is given none.
        let compilation_options = |stage: &Stage| wgpu::PipelineCompilationOptions {
            constants: if stage.resolved { &[] } else { &constants },
            zero_initialize_workgroup_memory: false,
        };
        let buffers = variant.vertex.buffers();
        let color_target = [Some(wgpu::ColorTargetState {
            format,
            blend: variant.blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
            write_mask: wgpu::ColorWrites::ALL,
        })];
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("halfway blinn-phong"),
            layout: Some(if variant.vertex.pulls() { &self.pulling_layout } else { &self.layout }),
            vertex: wgpu::VertexState {
                module: &vertex.module,
                entry_point: Some(variant.vertex.entry_point()),
                compilation_options: compilation_options(&vertex),
                buffers: &buffers,
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: if variant.mirrored { FrontFace::Cw } else { FrontFace::Ccw },
                cull_mode: variant.cull_back.then_some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(!variant.blend),
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState { count: variant.samples, ..Default::default() },
            // BLEND: color = src · a + dst · (1 − a), alpha = a + dst.a · (1 − a). A shadow map
            // has no color target.
            fragment: fragment.as_ref().map(|(entry_point, stage)| wgpu::FragmentState {
                module: &stage.module,
                entry_point: Some(entry_point),
                compilation_options: compilation_options(stage),
                targets: if variant.fragment.is_shadow() { &[] } else { &color_target },
            }),
            multiview_mask: None,
            cache: self.cache.as_ref(),
        })
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;
    use crate::gpu::specialize::{LightKey, MaterialKey, ViewKey};
    use crate::gpu::{GpuContext, GpuOptions, PipelineCache};
    use crate::render::View;

    /// A key of the first sphere of assets/spheres.gltf, of `samples` samples, culling back
    /// faces or not.
    fn key(samples: u32, cull_back: bool) -> PipelineKey {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/spheres.gltf");
        let scene = crate::scene::gltf::load_gltf(path, &Default::default()).unwrap().scene;
        let specialization = Specialization {
            lights: LightKey::of(&scene.lights),
            material: MaterialKey::of(&scene.materials[0], &scene.meshes[0]),
            view: ViewKey::of(&View::new(scene.cameras[0].clone(), 8, 8), None, false),
        };
        let variant = Variant {
            cull_back,
            mirrored: false,
            blend: false,
            vertex: Vertex::Main(Feed::One),
            fragment: Fragment::Shaded,
            samples,
        };
        (TextureFormat::Rgba8UnormSrgb, variant, specialization)
    }

    /// Every vertex stage a variant can name.
    const STAGES: [Vertex; 10] = [
        Vertex::Main(Feed::One),
        Vertex::Main(Feed::Run),
        Vertex::Main(Feed::Moved),
        Vertex::Plain(Feed::One),
        Vertex::Plain(Feed::Run),
        Vertex::Plain(Feed::Moved),
        Vertex::Points { moved: false },
        Vertex::Points { moved: true },
        Vertex::Lines { moved: false },
        Vertex::Lines { moved: true },
    ];

    #[test]
    fn each_vertex_stage_is_one_entry_point_of_the_shader_with_its_buffers() {
        let module = naga::front::wgsl::parse_str(SHADER_SOURCE).expect("the shader parses");
        let vertex_entries: Vec<&str> = (module.entry_points.iter())
            .filter(|e| e.stage == naga::ShaderStage::Vertex)
            .map(|e| e.name.as_str())
            .collect();
        let mut named: Vec<&str> = STAGES.iter().map(|v| v.entry_point()).collect();
        named.sort();
        named.dedup();
        // One value per entry point, and every vertex entry point of the shader has one.
        assert_eq!(named.len(), STAGES.len(), "two stages share an entry point");
        let mut shader = vertex_entries.clone();
        shader.sort();
        assert_eq!(named, shader);
        for v in STAGES {
            let buffers = v.buffers();
            let expected = match v {
                Vertex::Points { .. } | Vertex::Lines { .. } => 0,
                Vertex::Main(Feed::One) | Vertex::Plain(Feed::One) => 1,
                _ => 2,
            };
            assert_eq!(buffers.len(), expected, "{v:?}");
            // A run's second buffer steps per instance, a flow's per vertex.
            if let Some(Some(second)) = buffers.get(1) {
                let per_instance = second.step_mode == wgpu::VertexStepMode::Instance;
                assert_eq!(per_instance, v.is_run(), "{v:?}");
            }
            // The moves between them: a run's instance alone, a stage in a flow's pass.
            assert!(!v.single().is_run());
            assert_eq!(v.run().is_run(), !v.pulls(), "{v:?}: only triangles draw runs");
            assert!(v.moved().entry_point().ends_with("_moved"), "{v:?}");
            assert_eq!(v.moved().pulls(), v.pulls());
        }
    }

    #[test]
    fn pipelines_built_side_by_side_come_back_in_order_once_each_and_their_errors_on_the_callers_thread() {
        let options = GpuOptions::default().with_cache(PipelineCache::Off);
        let context = GpuContext::new(&options).expect("a wgpu adapter");
        let device = &context.device;
        // Anything that escapes the caller's error scopes counts here.
        let escaped = Arc::new(AtomicUsize::new(0));
        let counter = escaped.clone();
        device.on_uncaptured_error(Arc::new(move |_| {
            counter.fetch_add(1, Ordering::Relaxed);
        }));
        let pipelines = Pipelines::new(device, None);
        let (a, b) = (key(1, true), key(1, false));
        let scopes = super::super::scopes(device);
        let built = pipelines.generics(device, &[a, b, a]);
        assert!(super::super::check(scopes).is_ok());
        assert_eq!(built.len(), 3);
        assert!(built[0] == built[2] && built[0] != built[1], "one pipeline per key, in the keys' order");
        assert_eq!(pipelines.generic_count(), 2);
        // Kept: asked again, in another order, the same pipelines, nothing built.
        let again = pipelines.generics(device, &[b, a]);
        assert!(again[0] == built[1] && again[1] == built[0]);
        assert_eq!(pipelines.generic_count(), 2);

        // 3 samples per pixel is a validation error of the build: caught by this thread's scope,
        // as a build on this thread's own would be, while the good key beside it builds.
        let code = pipelines.code(device, GENERIC_LABEL, SHADER_SOURCE.to_string());
        let scopes = super::super::scopes(device);
        let built = pipelines.build_all(device, &[key(3, true), key(4, true)], &code);
        assert_eq!(built.len(), 2);
        assert!(super::super::check(scopes).is_err(), "the bad build's error reached the caller");
        assert_eq!(escaped.load(Ordering::Relaxed), 0, "an error escaped to the uncaptured-error handler");
    }

    #[test]
    fn a_modules_error_names_the_room_file_and_line() {
        // A bad copy of one line of a room, compiled by the device as the pipelines compile a
        // module: the error the caller's scopes catch names the room's line, not the joined
        // module's. A parse error, and a validation error (a call with an argument too many).
        let options = GpuOptions::default().with_cache(PipelineCache::Off);
        let context = GpuContext::new(&options).expect("a wgpu adapter");
        let device = &context.device;
        let pipelines = Pipelines::new(device, None);
        use crate::gpu::shader::{ROOMS, joined_with};
        for (file, line, bad, label) in [
            ("shading.wgsl", "    return k_d * n_dot_l;", "    return k_d * n_dot_l * no_such_value;", GENERIC_LABEL),
            ("fragment.wgsl", "    let samples = surface(in);", "    let samples = surface(in, 1u);", BAKED_LABEL),
        ] {
            let room = ROOMS.iter().find(|r| r.file == file).unwrap();
            let at = room.text.lines().position(|l| l == line).expect("the line to break") + 1;
            let column = bad.find(if file == "shading.wgsl" { "no_such_value" } else { "surface(" }).unwrap() + 1;
            let scopes = super::super::scopes(device);
            pipelines.code(device, label, joined_with(file, &room.text.replacen(line, bad, 1)));
            let error = super::super::check(scopes).expect_err("the bad copy is an error").to_string();
            assert!(error.contains(&format!("shaders/{file}:{at}:{column}")), "{file}:{at}:{column}:\n{error}");
            // The quoted line too, by its number in the room.
            assert!(error.contains(&format!("{at} │ {bad}")), "{file}:{at}:\n{error}");
        }
    }
}
