//! The device resources a scene is uploaded as, apart from its meshes (`mesh.rs`): uniform
//! buffers of records at the adapter's offset alignment, textures with their levels and
//! samplers, and the bind groups that tie them to the pipelines' layouts (`pipeline.rs`).
//! The baked tier's warm-up (`tier.rs`) makes groups of the same kinds with them.

use wgpu::util::DeviceExt;

use super::pipeline::Pipelines;
use super::tier::{SRGB_SLOTS, SlotState, Slots};
use super::uniforms::{InstanceRaw, MaterialRaw};
use super::{GpuContext, GpuError};
use crate::scene::{Filter, Sampler, Scene, Texture, TextureRef, Wrap, level_size};

/// A bind group entry of a whole buffer.
fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() }
}

/// Group 2 of a points or lines draw: the mesh's vertices and indices, and the moved positions.
pub(super) fn pulled_group(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    vertices: &wgpu::Buffer,
    indices: &wgpu::Buffer,
    moved: &wgpu::Buffer,
) -> wgpu::BindGroup {
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("halfway points and lines"),
        layout: &pipelines.pulled_layout,
        entries: &[entry(0, vertices), entry(1, indices), entry(2, moved)],
    })
}

/// One uniform buffer holding `records`, each at a multiple of `stride` (the adapter's uniform
/// offset alignment), for bindings that start at a record.
pub(super) fn uniform_records<T: bytemuck::Pod>(
    ctx: &GpuContext,
    label: &str,
    records: &[T],
    stride: u64,
) -> Result<wgpu::Buffer, GpuError> {
    let size = stride * records.len().max(1) as u64;
    let limit = ctx.device.limits().max_buffer_size;
    if size > limit {
        return Err(GpuError::OverLimit {
            what: format!("the uniforms of the scene's {} {label}", records.len()),
            needed: size,
            limit,
            unit: "bytes",
        });
    }
    Ok(ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: &strided(records, stride),
        // Written again by a new pose (the instances).
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
    }))
}

/// `records` at a multiple of `stride` each (at least one record's room).
pub(super) fn strided<T: bytemuck::Pod>(records: &[T], stride: u64) -> Vec<u8> {
    let mut contents = vec![0u8; stride as usize * records.len().max(1)];
    for (i, record) in records.iter().enumerate() {
        let at = i * stride as usize;
        contents[at..at + size_of::<T>()].copy_from_slice(bytemuck::bytes_of(record));
    }
    contents
}

/// The distance between records of `T` in a buffer of [`uniform_records`].
pub(super) fn uniform_stride<T>(ctx: &GpuContext) -> u64 {
    (size_of::<T>() as u64).next_multiple_of(ctx.device.limits().min_uniform_buffer_offset_alignment as u64)
}

/// Group 0: the view's uniform (`view`), the instances, the lights, and the shadow maps with
/// their records.
pub(super) fn bind_group(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    view: wgpu::BufferBinding<'_>,
    (instances, lights): (&wgpu::Buffer, &wgpu::Buffer),
    (maps, records): (&wgpu::TextureView, &wgpu::Buffer),
) -> wgpu::BindGroup {
    // One instance's record; each draw picks its own with a dynamic offset.
    let instance = wgpu::BindGroupEntry {
        binding: 1,
        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: instances,
            offset: 0,
            size: wgpu::BufferSize::new(size_of::<InstanceRaw>() as u64),
        }),
    };
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("halfway scene"),
        layout: &pipelines.bind_group_layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::Buffer(view) },
            instance,
            entry(2, lights),
            wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(maps) },
            entry(4, records),
            wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::Sampler(&pipelines.shadow_sampler) },
        ],
    })
}

/// A texture with all its levels, in sRGB or linear format.
fn upload_texture(ctx: &GpuContext, texture: &Texture) -> Result<wgpu::Texture, GpuError> {
    let limit = ctx.device.limits().max_texture_dimension_2d;
    if texture.width > limit || texture.height > limit {
        return Err(GpuError::OverLimit {
            what: format!("a texture of {}x{}", texture.width, texture.height),
            needed: texture.width.max(texture.height).into(),
            limit: limit.into(),
            unit: "texels per side",
        });
    }
    let format = if texture.srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
    let gpu = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: texture.name.as_deref(),
        size: wgpu::Extent3d { width: texture.width, height: texture.height, depth_or_array_layers: 1 },
        mip_level_count: texture.levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, data) in texture.levels.iter().enumerate() {
        let (width, height) = level_size(texture.width, texture.height, level);
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &gpu,
                mip_level: level as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(width * 4), rows_per_image: Some(height) },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
    }
    Ok(gpu)
}

fn sampler(ctx: &GpuContext, s: &Sampler) -> wgpu::Sampler {
    let address = |w: Wrap| match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    };
    let filter = |f: Filter| match f {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    };
    let mipmap = match s.mipmap_filter {
        Some(Filter::Linear) => wgpu::MipmapFilterMode::Linear,
        Some(Filter::Nearest) | None => wgpu::MipmapFilterMode::Nearest,
    };
    // Without a mipmap filter only level 0 is read. Clamping the LOD to 0.25 (not 0) keeps
    // Vulkan's magnification/minification choice, which is made on the clamped LOD.
    let lod_max_clamp = if s.mipmap_filter.is_none() { 0.25 } else { 32.0 };
    ctx.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("halfway"),
        address_mode_u: address(s.wrap_s),
        address_mode_v: address(s.wrap_t),
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: filter(s.mag_filter),
        min_filter: filter(s.min_filter),
        mipmap_filter: mipmap,
        lod_max_clamp,
        ..Default::default()
    })
}

/// Every texture with its levels and sampler, and two white 1×1 stand-ins (sRGB, linear) for a
/// material's absent ones.
pub(super) struct UploadedTextures {
    textures: Vec<wgpu::Texture>,
    views: Vec<wgpu::TextureView>,
    samplers: Vec<wgpu::Sampler>,
    white_srgb: wgpu::TextureView,
    white_linear: wgpu::TextureView,
    default_sampler: wgpu::Sampler,
}

impl UploadedTextures {
    pub fn new(ctx: &GpuContext, scene: &Scene) -> Result<Self, GpuError> {
        let mut textures = scene.textures.iter().map(|t| upload_texture(ctx, t)).collect::<Result<Vec<_>, _>>()?;
        let views = textures.iter().map(|t| t.create_view(&Default::default())).collect();
        let samplers = scene.textures.iter().map(|t| sampler(ctx, &t.sampler)).collect();
        let white = |srgb| upload_texture(ctx, &Texture::new(1, 1, vec![255; 4], srgb, Sampler::default()));
        let (white_srgb, white_linear) = (white(true)?, white(false)?);
        let (srgb_view, linear_view) =
            (white_srgb.create_view(&Default::default()), white_linear.create_view(&Default::default()));
        textures.extend([white_srgb, white_linear]);
        Ok(UploadedTextures {
            textures,
            views,
            samplers,
            white_srgb: srgb_view,
            white_linear: linear_view,
            default_sampler: sampler(ctx, &Sampler::default()),
        })
    }

    /// The textures, to be kept as long as the bind groups that bind them.
    pub fn into_textures(self) -> Vec<wgpu::Texture> {
        self.textures
    }

    /// The view and sampler a material's slot binds: its texture, or the white stand-in.
    fn slot(&self, r: Option<TextureRef>, srgb: bool) -> (&wgpu::TextureView, &wgpu::Sampler) {
        match r {
            Some(r) => (&self.views[r.texture], &self.samplers[r.texture]),
            None => (if srgb { &self.white_srgb } else { &self.white_linear }, &self.default_sampler),
        }
    }
}

/// A material's bind group: its record at `offset` in `materials` and its five textures
/// (view and sampler each).
pub(super) fn material_group(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    label: Option<&str>,
    materials: &wgpu::Buffer,
    offset: u64,
    slots: &[(&wgpu::TextureView, &wgpu::Sampler)],
) -> wgpu::BindGroup {
    let mut entries = vec![wgpu::BindGroupEntry {
        binding: 0,
        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: materials,
            offset,
            size: wgpu::BufferSize::new(size_of::<MaterialRaw>() as u64),
        }),
    }];
    for (k, (view, sampler)) in slots.iter().enumerate() {
        let binding = 1 + 2 * k as u32;
        entries.push(wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(view) });
        entries.push(wgpu::BindGroupEntry { binding: binding + 1, resource: wgpu::BindingResource::Sampler(sampler) });
    }
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label,
        layout: &pipelines.material_layout,
        entries: &entries,
    })
}

/// Each material's bind group: its record in `materials` and its five textures.
pub(super) fn material_groups(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    scene: &Scene,
    materials: &wgpu::Buffer,
    stride: u64,
    textures: &UploadedTextures,
) -> Vec<wgpu::BindGroup> {
    let group = |(i, m): (usize, &crate::scene::Material)| {
        let slots: Vec<_> =
            m.textures.slots().into_iter().zip(SRGB_SLOTS).map(|(r, srgb)| textures.slot(r, srgb)).collect();
        material_group(ctx, pipelines, m.name.as_deref(), materials, i as u64 * stride, &slots)
    };
    scene.materials.iter().enumerate().map(group).collect()
}

/// Each material's texture slots, as the driver's compiled code depends on them.
pub(super) fn material_slots(scene: &Scene) -> Vec<Slots> {
    let state = |r: Option<TextureRef>| {
        r.map(|r| {
            let t = &scene.textures[r.texture];
            SlotState {
                width: t.width,
                height: t.height,
                levels: t.levels.len() as u32,
                srgb: t.srgb,
                sampler: t.sampler,
            }
        })
    };
    scene.materials.iter().map(|m| m.textures.slots().map(state)).collect()
}

/// A texture of `slot`'s kind (its size, levels, format and sampler) with no content, or the
/// white 1×1 stand-in of an empty slot: what the baked tier's warm-up draws bind.
pub(super) fn blank_texture(
    ctx: &GpuContext,
    slot: Option<SlotState>,
    srgb: bool,
) -> (wgpu::TextureView, wgpu::Sampler) {
    let state = slot.unwrap_or(SlotState { width: 1, height: 1, levels: 1, srgb, sampler: Sampler::default() });
    let format = if state.srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("warm-up"),
        size: wgpu::Extent3d { width: state.width, height: state.height, depth_or_array_layers: 1 },
        mip_level_count: state.levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    (texture.create_view(&Default::default()), sampler(ctx, &state.sampler))
}
