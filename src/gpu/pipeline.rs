//! The render pipelines: one shader, its entry points, fixed-function variants and
//! specializations.
//!
//! A pipeline is (color format, [`Variant`], [`Specialization`]). The variant is the
//! fixed-function state and the entry points: culling is per material (single-sided culls back
//! faces), the front face per instance (a mirroring transform turns counter-clockwise into
//! clockwise), blending and samples per draw and view, the entry points per path (full or
//! plain). The specialization is the shader's override constants and baked values
//! (`specialize.rs`). Pipelines are built on first use and kept, so a view never
//! rebuilds one, and a process that renders one kind of scene pays for a few.

use std::collections::HashMap;
use std::sync::Mutex;

use wgpu::{FrontFace, TextureFormat};

use super::specialize::Specialization;
use super::uniforms::InstanceRaw;

/// The WGSL source, validated by naga in the tests.
pub const SHADER_SOURCE: &str = include_str!("../../shaders/blinn_phong.wgsl");

/// The benchmarks' flat fragment shader.
#[cfg(feature = "bench")]
pub const FLAT_SHADER_SOURCE: &str = include_str!("../../shaders/flat.wgsl");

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

/// Which fixed-function state a draw needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Variant {
    /// Cull back faces (single-sided material).
    pub cull_back: bool,
    /// The instance mirrors, so clockwise is the front face.
    pub mirrored: bool,
    /// Alpha-blended over what is behind, without writing depth (BLEND materials).
    pub blend: bool,
    /// Which vertex entry point runs.
    pub vertex: Vertex,
    /// Which fragment entry point runs.
    pub fragment: Fragment,
    /// Samples per pixel of the targets (1 or 4).
    pub samples: u32,
}

/// The vertex stage of a variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Vertex {
    /// `vs_main`: every attribute, for materials with textures or vertex colors.
    Main,
    /// `vs_plain`: position and normal, for plain draws.
    Plain,
}

impl Vertex {
    fn entry_point(self) -> &'static str {
        match self {
            Vertex::Main => "vs_main",
            Vertex::Plain => "vs_plain",
        }
    }

    /// The stride of the vertices it reads: [`VertexRaw`] or [`PlainVertexRaw`].
    fn stride(self) -> u64 {
        match self {
            Vertex::Main => size_of::<VertexRaw>() as u64,
            Vertex::Plain => size_of::<PlainVertexRaw>() as u64,
        }
    }

    /// The attributes it reads.
    fn attributes(self) -> &'static [wgpu::VertexAttribute] {
        match self {
            Vertex::Main => &VERTEX_ATTRIBUTES,
            Vertex::Plain => &VERTEX_ATTRIBUTES[..2],
        }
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
    /// `fs_flat` of `shaders/flat.wgsl`: the benchmarks' floor, one flat color and no shading.
    #[cfg(feature = "bench")]
    Flat,
}

impl Fragment {
    fn entry_point(self) -> &'static str {
        match self {
            Fragment::Shaded => "fs_main",
            Fragment::Masked => "fs_mask",
            Fragment::Plain => "fs_plain",
            #[cfg(feature = "bench")]
            Fragment::Flat => "fs_flat",
        }
    }
}

/// The shader's modules: one per distinct `// #baked` block, each compiled on first use.
#[derive(Default)]
struct Modules {
    ids: HashMap<String, u32>,
    blocks: Vec<String>,
    built: Vec<Option<wgpu::ShaderModule>>,
}

/// The shader modules, layouts and the variants built so far.
pub struct Pipelines {
    modules: Mutex<Modules>,
    /// `shaders/flat.wgsl`, the benchmarks' floor.
    #[cfg(feature = "bench")]
    flat: wgpu::ShaderModule,
    /// Group 0: frame uniform, instances, lights.
    pub bind_group_layout: wgpu::BindGroupLayout,
    /// Group 1: one material's uniforms, its five textures and their samplers.
    pub material_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    built: Mutex<HashMap<(TextureFormat, Variant, Specialization), wgpu::RenderPipeline>>,
}

/// More pipelines than this and the cache starts again (a process that renders ever new kinds
/// of scenes must not grow without bound).
const MOST_PIPELINES: usize = 256;

impl Pipelines {
    /// Compiles the shader and makes the layouts.
    pub fn new(device: &wgpu::Device) -> Self {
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
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("halfway scene"),
            entries: &[buffer(0, uniform, both), instance, buffer(2, uniform, fragment)],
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
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("halfway"),
            bind_group_layouts: &[Some(&bind_group_layout), Some(&material_layout)],
            immediate_size: 0,
        });

        #[cfg(feature = "bench")]
        let flat = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("flat.wgsl"),
            source: wgpu::ShaderSource::Wgsl(FLAT_SHADER_SOURCE.into()),
        });
        Pipelines {
            modules: Mutex::new(Modules::default()),
            #[cfg(feature = "bench")]
            flat,
            bind_group_layout,
            material_layout,
            layout,
            built: Mutex::new(HashMap::new()),
        }
    }

    /// The pipeline for `format`, `variant` and `specialization`, built on first use.
    pub fn get(
        &self,
        device: &wgpu::Device,
        format: TextureFormat,
        variant: Variant,
        specialization: Specialization,
    ) -> wgpu::RenderPipeline {
        let mut built = self.built.lock().unwrap_or_else(|e| e.into_inner());
        if built.len() >= MOST_PIPELINES && !built.contains_key(&(format, variant, specialization)) {
            built.clear();
        }
        built
            .entry((format, variant, specialization))
            .or_insert_with(|| self.build(device, format, variant, specialization))
            .clone()
    }

    /// The id of the module with `block` as its `// #baked` block (made on first use).
    pub fn module_id(&self, block: String) -> u32 {
        let mut modules = self.modules.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(&id) = modules.ids.get(&block) {
            return id;
        }
        let id = modules.blocks.len() as u32;
        modules.ids.insert(block.clone(), id);
        modules.blocks.push(block);
        modules.built.push(None);
        // A long-lived renderer that prepares many scenes would keep a compiled module per
        // distinct baked block: past a bound, the compiled ones are dropped (and compiled again
        // if a live scene draws with one); the blocks themselves are a few KB each.
        if modules.built.iter().filter(|m| m.is_some()).count() >= MOST_PIPELINES {
            modules.built.iter_mut().for_each(|m| *m = None);
        }
        id
    }

    /// Module `id`, compiled on first use.
    fn module(&self, device: &wgpu::Device, id: u32) -> wgpu::ShaderModule {
        let mut modules = self.modules.lock().unwrap_or_else(|e| e.into_inner());
        let Modules { blocks, built, .. } = &mut *modules;
        built[id as usize]
            .get_or_insert_with(|| {
                let source = super::specialize::with_baked(SHADER_SOURCE, &blocks[id as usize]);
                device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("blinn_phong.wgsl"),
                    source: wgpu::ShaderSource::Wgsl(source.into()),
                })
            })
            .clone()
    }

    /// The module of `fragment`: blinn_phong.wgsl's (`main`), or the benchmarks' flat one.
    fn fragment_module(&self, fragment: Fragment, main: &wgpu::ShaderModule) -> (wgpu::ShaderModule, bool) {
        match fragment {
            Fragment::Shaded | Fragment::Masked | Fragment::Plain => (main.clone(), true),
            #[cfg(feature = "bench")]
            Fragment::Flat => (self.flat.clone(), false),
        }
    }

    fn build(
        &self,
        device: &wgpu::Device,
        format: TextureFormat,
        variant: Variant,
        specialization: Specialization,
    ) -> wgpu::RenderPipeline {
        let constants = specialization.constants();
        let module = self.module(device, specialization.module);
        let (fragment_module, main) = self.fragment_module(variant.fragment, &module);
        let compilation_options =
            || wgpu::PipelineCompilationOptions { constants: &constants, zero_initialize_workgroup_memory: false };
        let vertex_buffer = wgpu::VertexBufferLayout {
            array_stride: variant.vertex.stride(),
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: variant.vertex.attributes(),
        };
        let buffers = [Some(vertex_buffer)];
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("halfway blinn-phong"),
            layout: Some(&self.layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some(variant.vertex.entry_point()),
                compilation_options: compilation_options(),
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
            fragment: Some(wgpu::FragmentState {
                module: &fragment_module,
                entry_point: Some(variant.fragment.entry_point()),
                compilation_options: if main { compilation_options() } else { Default::default() },
                // BLEND: color = src · a + dst · (1 − a), alpha = a + dst.a · (1 − a).
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: variant.blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}
