//! The render pipelines: one shader, a few fixed-function variants.
//!
//! A variant is (color format, culling, front face). Culling is per material (single-sided
//! culls back faces); the front face is per instance (a mirroring transform turns
//! counter-clockwise into clockwise). Variants are built on first use and kept, so a view never
//! rebuilds a pipeline and a process that renders one format pays for one.

use std::collections::HashMap;
use std::sync::Mutex;

use wgpu::{FrontFace, TextureFormat};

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
    /// Which fragment entry point runs.
    pub fragment: Fragment,
    /// Samples per pixel of the targets (1 or 4).
    pub samples: u32,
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
    /// `fs_flat` of `shaders/flat.wgsl`: the benchmarks' floor, one flat color and no shading.
    #[cfg(feature = "bench")]
    Flat,
}

impl Fragment {
    fn entry_point(self) -> &'static str {
        match self {
            Fragment::Shaded => "fs_main",
            Fragment::Masked => "fs_mask",
            #[cfg(feature = "bench")]
            Fragment::Flat => "fs_flat",
        }
    }
}

/// The shader module, layouts and the variants built so far.
pub struct Pipelines {
    module: wgpu::ShaderModule,
    /// `shaders/flat.wgsl`, the benchmarks' floor.
    #[cfg(feature = "bench")]
    flat: wgpu::ShaderModule,
    /// Group 0: frame uniform, instances, lights.
    pub bind_group_layout: wgpu::BindGroupLayout,
    /// Group 1: one material's uniforms, its five textures and their samplers.
    pub material_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    built: Mutex<HashMap<(TextureFormat, Variant), wgpu::RenderPipeline>>,
}

impl Pipelines {
    /// Compiles the shader and makes the layouts.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blinn_phong.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER_SOURCE.into()),
        });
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
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(size_of::<InstanceRaw>() as u64),
            },
            count: None,
        };
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("halfway scene"),
            entries: &[buffer(0, uniform, both), instance, buffer(2, uniform, wgpu::ShaderStages::FRAGMENT)],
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
            module,
            #[cfg(feature = "bench")]
            flat,
            bind_group_layout,
            material_layout,
            layout,
            built: Mutex::new(HashMap::new()),
        }
    }

    /// The pipeline for `format` and `variant`, built on first use.
    pub fn get(&self, device: &wgpu::Device, format: TextureFormat, variant: Variant) -> wgpu::RenderPipeline {
        let mut built = self.built.lock().unwrap_or_else(|e| e.into_inner());
        built.entry((format, variant)).or_insert_with(|| self.build(device, format, variant)).clone()
    }

    fn fragment_module(&self, fragment: Fragment) -> &wgpu::ShaderModule {
        match fragment {
            Fragment::Shaded | Fragment::Masked => &self.module,
            #[cfg(feature = "bench")]
            Fragment::Flat => &self.flat,
        }
    }

    fn build(&self, device: &wgpu::Device, format: TextureFormat, variant: Variant) -> wgpu::RenderPipeline {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("halfway blinn-phong"),
            layout: Some(&self.layout),
            vertex: wgpu::VertexState {
                module: &self.module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<VertexRaw>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &VERTEX_ATTRIBUTES,
                })],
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
                module: self.fragment_module(variant.fragment),
                entry_point: Some(variant.fragment.entry_point()),
                compilation_options: Default::default(),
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
