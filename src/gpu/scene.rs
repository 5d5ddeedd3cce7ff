//! The GPU-side scene: everything that stays the same from view to view, uploaded once.
//!
//! Each mesh has its own vertex and index buffer (so no single buffer has to hold the whole
//! scene and hit the adapter's buffer-size limit); instances, materials and lights are storage
//! buffers indexed in the shader, so the number of lights has no fixed maximum. The per-view
//! uniform lives here too, guarded so that two threads rendering the same scene cannot swap
//! each other's camera.

use std::sync::Mutex;

use glam::Vec3;
use wgpu::util::DeviceExt;

use super::pipeline::{Pipelines, Variant, VertexRaw};
use super::uniforms::{FrameRaw, InstanceRaw, LightRaw, MaterialRaw};
use super::{GpuContext, GpuError};
use crate::scene::{Light, Scene};

pub(crate) struct MeshBuffers {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
}

/// One draw call: a mesh with one instance's transform and the pipeline variant it needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Draw {
    pub variant: Variant,
    pub mesh: usize,
    pub instance: u32,
}

/// A scene uploaded to one renderer's device; render it with the [`super::GpuRenderer`] that
/// made it.
pub struct GpuScene {
    pub(crate) meshes: Vec<Option<MeshBuffers>>,
    /// In scene order; a pass switches pipelines only where the variant changes.
    pub(crate) draws: Vec<Draw>,
    _instances: wgpu::Buffer,
    _materials: wgpu::Buffer,
    lights: wgpu::Buffer,
    light_count: u32,
    pub(crate) frame_uniform: wgpu::Buffer,
    pub(crate) bind_group: wgpu::BindGroup,
    ambient: Vec3,
    /// Held from writing the frame uniform to submitting the pass that reads it.
    pub(crate) in_flight: Mutex<()>,
    triangles: usize,
}

fn storage_buffer(ctx: &GpuContext, label: &str, bytes: &[u8], min_size: usize) -> Result<wgpu::Buffer, GpuError> {
    let limit = ctx.device.limits().max_storage_buffer_binding_size;
    if bytes.len() as u64 > limit {
        return Err(GpuError::TooLarge(format!(
            "the scene's {label} need {} bytes, more than the adapter's storage-buffer limit of {limit} bytes",
            bytes.len()
        )));
    }
    // A binding may not be empty: pad to one element.
    let mut contents = bytes.to_vec();
    contents.resize(contents.len().max(min_size), 0);
    Ok(ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: &contents,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
    }))
}

fn light_buffer(ctx: &GpuContext, lights: &[Light]) -> Result<wgpu::Buffer, GpuError> {
    let raw: Vec<LightRaw> = lights.iter().map(LightRaw::from).collect();
    storage_buffer(ctx, "lights", bytemuck::cast_slice(&raw), size_of::<LightRaw>())
}

fn bind_group(
    ctx: &GpuContext,
    pipelines: &Pipelines,
    frame_uniform: &wgpu::Buffer,
    instances: &wgpu::Buffer,
    materials: &wgpu::Buffer,
    lights: &wgpu::Buffer,
) -> wgpu::BindGroup {
    fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry { binding, resource: buffer.as_entire_binding() }
    }
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("halfway scene"),
        layout: &pipelines.bind_group_layout,
        entries: &[entry(0, frame_uniform), entry(1, instances), entry(2, materials), entry(3, lights)],
    })
}

impl GpuScene {
    /// Uploads a validated scene.
    pub(crate) fn upload(ctx: &GpuContext, pipelines: &Pipelines, scene: &Scene) -> Result<Self, GpuError> {
        let device = &ctx.device;
        let meshes = scene
            .meshes
            .iter()
            .map(|mesh| {
                if mesh.indices.is_empty() {
                    return None;
                }
                let vertices: Vec<VertexRaw> = (0..mesh.positions.len())
                    .map(|i| VertexRaw {
                        position: mesh.positions[i].into(),
                        normal: mesh.normals[i].into(),
                        tex_coord: mesh.tex_coords.get(i).copied().unwrap_or_default().into(),
                    })
                    .collect();
                Some(MeshBuffers {
                    vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: mesh.name.as_deref(),
                        contents: bytemuck::cast_slice(&vertices),
                        usage: wgpu::BufferUsages::VERTEX,
                    }),
                    indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: mesh.name.as_deref(),
                        contents: bytemuck::cast_slice(&mesh.indices),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                    index_count: mesh.indices.len() as u32,
                })
            })
            .collect::<Vec<_>>();

        let instances_raw: Vec<InstanceRaw> = scene
            .instances
            .iter()
            .map(|inst| InstanceRaw::new(inst, scene.meshes[inst.mesh].material as u32))
            .collect();
        // Scene order, not sorted by pipeline: where two surfaces tie in depth, the first drawn
        // wins, and the CPU reference draws in the same order.
        let draws: Vec<Draw> = scene
            .instances
            .iter()
            .enumerate()
            .filter(|(_, inst)| meshes[inst.mesh].is_some())
            .map(|(i, inst)| {
                let material = &scene.materials[scene.meshes[inst.mesh].material];
                Draw {
                    variant: Variant { cull_back: !material.double_sided, mirrored: inst.is_mirrored() },
                    mesh: inst.mesh,
                    instance: i as u32,
                }
            })
            .collect();

        let materials_raw: Vec<MaterialRaw> = scene.materials.iter().map(MaterialRaw::from).collect();
        let instances =
            storage_buffer(ctx, "instances", bytemuck::cast_slice(&instances_raw), size_of::<InstanceRaw>())?;
        let materials =
            storage_buffer(ctx, "materials", bytemuck::cast_slice(&materials_raw), size_of::<MaterialRaw>())?;
        let lights = light_buffer(ctx, &scene.lights)?;
        let frame_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: size_of::<FrameRaw>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = bind_group(ctx, pipelines, &frame_uniform, &instances, &materials, &lights);
        Ok(GpuScene {
            meshes,
            draws,
            _instances: instances,
            _materials: materials,
            lights,
            light_count: scene.lights.len() as u32,
            frame_uniform,
            bind_group,
            ambient: scene.ambient,
            in_flight: Mutex::new(()),
            triangles: scene.triangle_count(),
        })
    }

    /// Replaces the lights (e.g. a headlight that follows the camera), without re-uploading
    /// the geometry.
    pub(crate) fn replace_lights(
        &mut self,
        ctx: &GpuContext,
        pipelines: &Pipelines,
        lights: &[Light],
    ) -> Result<(), GpuError> {
        let raw: Vec<LightRaw> = lights.iter().map(LightRaw::from).collect();
        let bytes: &[u8] = bytemuck::cast_slice(&raw);
        if bytes.len() as u64 <= self.lights.size() {
            ctx.queue.write_buffer(&self.lights, 0, bytes);
        } else {
            self.lights = light_buffer(ctx, lights)?;
            self.bind_group =
                bind_group(ctx, pipelines, &self.frame_uniform, &self._instances, &self._materials, &self.lights);
        }
        self.light_count = lights.len() as u32;
        Ok(())
    }

    /// The per-view uniform for `camera` on an image of `aspect`.
    pub(crate) fn frame_raw(&self, camera: &crate::Camera, aspect: f32) -> FrameRaw {
        FrameRaw::new(camera, aspect, self.light_count, self.ambient)
    }

    /// Sets I_La for the following views.
    pub fn set_ambient(&mut self, ambient: Vec3) {
        self.ambient = ambient;
    }

    /// The number of triangles drawn per view.
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }
}
