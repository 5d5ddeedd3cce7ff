//! The GPU renderer: wgpu, headless, on any adapter (lavapipe where there is no GPU).
//!
//! [`GpuRenderer`] owns (or borrows) a device and the pipelines; [`GpuRenderer::prepare`] turns a
//! [`Scene`] into a [`GpuScene`] once; [`GpuRenderer::render`] draws a [`View`] of it and reads
//! the frame back, or [`GpuRenderer::render_into`] draws into an embedder's texture.
//!
//! This module is the renderer's API: its targets, submissions and readbacks. What one pass
//! records is `encode.rs`'s; the prepared scene is `scene.rs`'s (its meshes `mesh.rs`'s, its
//! textures and bind groups `resources.rs`'s, its shadow maps `shadow.rs`'s); the pipelines and
//! what they are specialized for are `pipeline.rs`, `specialize.rs` and `overrides.rs`'s, their
//! two tiers `tier.rs`'s.
//!
//! To see the WGSL a scene compiled to, set [`GpuOptions::dump_wgsl`] (or `HALFWAY_DUMP_WGSL`
//! in the environment, which is its default): every module the renderer compiles is written
//! there as `<label>-<hash>.wgsl`, the generic one (`blinn_phong-…`, the shader as written) and
//! each scene's baked one (`blinn_phong-baked-…`, with its lights, I_La and plain materials as
//! constants in its baked room, `shaders/baked.wgsl`).

mod cache;
mod context;
mod cull;
mod dump;
mod encode;
mod fields;
mod mesh;
mod overrides;
mod pipeline;
mod resources;
mod scene;
mod shader;
#[cfg(test)]
mod shader_tests;
mod shadow;
mod specialize;
mod specialized;
mod target;
mod tier;
mod uniforms;

pub use context::{
    AdapterSummary, Api, GpuContext, GpuOptions, LlvmpipeSampling, PipelineCache, choose_llvmpipe_sampling,
    keep_freed_memory, list_adapters,
};
pub use scene::GpuScene;
use target::texture_format;

use std::sync::{Arc, Mutex};

use crate::aov::{Aov, AovFrame, Moment, flow_from_moved};
use crate::error::Error;
use crate::frame::{Color, ColorFormat, Frame};
use crate::lens::Lens;
use crate::render::{Renderer, View};
use crate::scene::{Light, Scene};
use cache::DiskCache;
use encode::{Pass, PassEncoder, Targets};
use pipeline::Pipelines;
use target::{ColorTarget, DepthTarget, SamplesTarget};
use tier::Baker;
pub use tier::Tier;

/// What can go wrong on the GPU side. wgpu's own errors are kept as the source, so that a
/// caller can tell, say, out of memory ([`wgpu::Error::OutOfMemory`]) from a validation error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpuError {
    /// No adapter at all.
    #[error(
        "no graphics adapter found{}; install a Vulkan driver (on Debian: apt-get install mesa-vulkan-drivers, which provides lavapipe)",
        api.map(|a| format!(" for API {a}")).unwrap_or_default()
    )]
    NoAdapter {
        /// The API the search was restricted to.
        api: Option<Api>,
    },
    /// `--adapter NAME` matched none.
    #[error("no adapter matches '{wanted}'; available: {}", if available.is_empty() { "none".to_string() } else { available.join("; ") })]
    NoMatchingAdapter {
        /// The substring asked for.
        wanted: String,
        /// What there is.
        available: Vec<String>,
    },
    /// `--adapter-index N` is past the end of the list.
    #[error("no adapter at index {index}; available: {}", if available.is_empty() { "none".to_string() } else { available.join("; ") })]
    NoAdapterAt {
        /// The index asked for.
        index: usize,
        /// What there is, numbered as `halfway adapters` numbers it.
        available: Vec<String>,
    },
    /// Both a name and an index were given: one chooses the adapter.
    #[error("adapter '{wanted}' and adapter index {index}: give a name or an index, not both")]
    AdapterChoice {
        /// The substring asked for.
        wanted: String,
        /// The index asked for.
        index: usize,
    },
    /// The adapter refused to create a device.
    #[error("could not create a device on {adapter}: {source}")]
    RequestDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        source: wgpu::RequestDeviceError,
    },
    /// Something of the scene or view needs more than one of the adapter's limits allows.
    #[error("{what} needs {needed} {unit}, more than the adapter's limit of {limit}")]
    OverLimit {
        /// What needs it, e.g. "texture 2 (4096x16384)".
        what: String,
        /// How much it needs.
        needed: u64,
        /// How much the adapter allows.
        limit: u64,
        /// What is counted: "bytes", "texels per side", …
        unit: &'static str,
    },
    /// More lights than the GPU renderer's uniform array holds.
    #[error("the scene has {count} lights; the GPU renderer shades at most {max} (the CPU renderer has no limit)")]
    TooManyLights {
        /// The scene's lights.
        count: usize,
        /// [`GpuRenderer::MAX_LIGHTS`].
        max: usize,
    },
    /// The adapter cannot render frames of this format with several samples.
    #[error(
        "this adapter cannot render {format:?} frames with {samples} samples; render with 1 sample or an 8-bit frame"
    )]
    NoMultisampling {
        /// The view's format.
        format: ColorFormat,
        /// The view's samples.
        samples: u32,
    },
    /// The view is a float frame (a float picture, or any AOV), and the adapter cannot render
    /// into one.
    #[error(
        "this adapter cannot render into float (Rgba32Float) frames, which float pictures and every AOV need; render an 8-bit frame, or use the CPU reference"
    )]
    NoFloatTargets,
    /// The scene blends, the view is a float frame, and the adapter cannot blend into one.
    #[error(
        "the scene has BLEND materials, and this adapter cannot blend into float frames (FLOAT32_BLENDABLE); render an 8-bit frame"
    )]
    NoFloatBlending,
    /// wgpu reported an error for one of halfway's calls (validation, out of memory, internal).
    #[error("GPU error: {0}")]
    Wgpu(#[source] wgpu::Error),
    /// Mapping the readback buffer failed.
    #[error("reading the frame back failed: {0}")]
    Readback(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// A frame's color from its readback's bytes.
fn color_of(format: ColorFormat, bytes: Vec<u8>) -> Color {
    match format {
        ColorFormat::Srgb8 => Color::Srgb8(bytes),
        ColorFormat::Linear8 => Color::Linear8(bytes),
        ColorFormat::LinearF32 => Color::LinearF32(bytemuck::pod_collect_to_vec(&bytes)),
    }
}

/// The depth target in `slot`, made anew unless it fits.
fn fitting_depth<'a>(
    device: &wgpu::Device,
    slot: &'a mut Option<DepthTarget>,
    width: u32,
    height: u32,
    samples: u32,
) -> Result<&'a DepthTarget, GpuError> {
    if !slot.as_ref().is_some_and(|t| t.fits(width, height, samples)) {
        *slot = None;
        *slot = Some(DepthTarget::new(device, width, height, samples)?);
    }
    Ok(slot.as_ref().expect("set above"))
}

/// The wgpu renderer.
///
/// Its pipelines come in two tiers (`src/gpu/tier.rs`): every scene draws at once with the
/// generic pipelines of its structure, compiled once for all scenes like it (and kept on disk,
/// [`GpuOptions::cache`]); a scene rendered more than [`GpuOptions::bake_after`] times gets
/// pipelines of its own with its values as constants, compiled in the background and used once
/// ready. No frame waits for one, and the pictures are the same.
///
/// # Threads
///
/// A `GpuRenderer`, its [`GpuScene`]s and [`GpuContext`] are `Send + Sync` (asserted when the
/// crate compiles): one renderer can be shared by threads (in an `Arc`), its methods take
/// `&self`. What runs at the same time and what waits:
/// - [`prepare`](GpuRenderer::prepare) (uploads) runs concurrently with anything, on any thread;
/// - renders through one renderer ([`render`](GpuRenderer::render),
///   [`render_aov`](GpuRenderer::render_aov), [`render_into`](GpuRenderer::render_into)) run
///   one at a time, each whole (draw, submit and read back), because they share the renderer's
///   color and depth targets; a second thread's render waits for the first;
/// - changes to a prepared scene ([`update_pose`](GpuRenderer::update_pose),
///   [`set_lights`](GpuRenderer::set_lights)) take it `&mut`, so no render of it is under way;
/// - baking compiles on a thread of the renderer's own and never blocks a frame.
///
/// For frames in parallel, make one renderer per thread on one device
/// (`GpuRenderer::from_context(renderer.context().clone())`); a `GpuScene` is drawn by the
/// renderer that prepared it.
pub struct GpuRenderer {
    context: GpuContext,
    pipelines: Arc<Pipelines>,
    baker: Baker,
    /// Where the driver's pipeline cache is kept, and how many bytes it held when read.
    disk_cache: Option<(DiskCache, usize)>,
    /// What went wrong with the disk cache (it is then not used), for the caller to say.
    warnings: Vec<String>,
    color: Mutex<Option<ColorTarget>>,
    /// `render_views`'s two color targets, kept from one call to the next (a call of one view
    /// would otherwise make a target and its readback every time); a call that finds them taken
    /// by another thread's makes its own.
    view_targets: Mutex<[Option<ColorTarget>; 2]>,
    depth: Mutex<Option<DepthTarget>>,
    /// One-sample depth, for reading depth back from a multisampled view.
    depth_single: Mutex<Option<DepthTarget>>,
    /// The multisampled attachment of `render_into`.
    samples_into: Mutex<Option<SamplesTarget>>,
    /// Whether draws that cull back faces leave out the clusters that face away.
    cluster_culling: bool,
}

impl GpuRenderer {
    /// The most lights a scene may have on this renderer (one uniform array); the CPU reference
    /// has no limit.
    pub const MAX_LIGHTS: usize = uniforms::MAX_LIGHTS;

    /// Creates a device on the adapter `options` choose.
    pub fn new(options: &GpuOptions) -> Result<Self, GpuError> {
        GpuRenderer::with_options(GpuContext::new(options)?, options)
    }

    /// Uses an existing device (owned or an embedder's), with the default cache and baking.
    pub fn from_context(context: GpuContext) -> Result<Self, GpuError> {
        GpuRenderer::with_options(context, &GpuOptions::default())
    }

    /// Uses an existing device, caching and baking as `options` say (their adapter choice is
    /// the context's already). Fails only where the device refuses halfway's layouts and
    /// shaders (out of memory, or a device lost).
    pub fn with_options(context: GpuContext, options: &GpuOptions) -> Result<Self, GpuError> {
        let scope = scopes(&context.device);
        let mut warnings = Vec::new();
        let can_cache = context.device.features().contains(wgpu::Features::PIPELINE_CACHE);
        let disk = context.adapter.as_ref().filter(|_| can_cache).and_then(|a| DiskCache::locate(&options.cache, a));
        let mut disk_cache = None;
        let cache = disk.map(|disk| {
            let data = disk.load().unwrap_or_else(|why| {
                warnings.push(format!("pipeline cache {why}"));
                None
            });
            let loaded = data.as_ref().map_or(0, Vec::len);
            disk_cache = Some((disk, loaded));
            // SAFETY: the data is what `get_data` returned for this adapter and driver (the file's
            // header and checksum say so; anything else was refused above), and wgpu checks its
            // own header again, falling back to an empty cache where it does not match.
            unsafe {
                context.device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                    label: Some("halfway"),
                    data: data.as_deref(),
                    fallback: true,
                })
            }
        });
        let dump = options.dump_wgsl.clone().map(dump::WgslDump::new);
        let pipelines = Arc::new(Pipelines::new(&context.device, cache).with_dump(dump));
        check(scope)?;
        let baker = Baker::new(&context, options.bake_after);
        Ok(GpuRenderer {
            context,
            pipelines,
            baker,
            disk_cache,
            warnings,
            color: Mutex::new(None),
            view_targets: Mutex::new([None, None]),
            depth: Mutex::new(None),
            depth_single: Mutex::new(None),
            samples_into: Mutex::new(None),
            cluster_culling: true,
        })
    }

    /// The same renderer, leaving out (the default) or drawing the clusters of triangles that
    /// all face away from the camera in draws that cull back faces. Either way the frame is the
    /// same, bit for bit: only the cost differs (on lavapipe, vertex processing and facing tests
    /// are serial, ahead of any pixel).
    pub fn with_cluster_culling(mut self, on: bool) -> Self {
        self.cluster_culling = on;
        self
    }

    /// The device, queue and adapter in use.
    pub fn context(&self) -> &GpuContext {
        &self.context
    }

    /// What went wrong reading the pipeline cache (a corrupt or foreign file, which is then
    /// ignored and replaced), for the caller to pass on.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Starts compiling `scene`'s baked pipelines now, in the background, for the views
    /// rendered of it so far and for `view` (whatever [`GpuOptions::bake_after`] says); frames
    /// draw with them once they are ready ([`GpuScene::wait_for_bake`] waits for that).
    pub fn bake(&self, scene: &GpuScene, view: &View) -> Result<(), Error> {
        self.check_view(scene, view, Pass::Draw)?;
        encode::want_baked(scene, view);
        self.baker.maybe_start(&self.context, &self.pipelines, scene.tiers(), true);
        Ok(())
    }

    /// Starts, without waiting, what the driver compiles once per process for frames of
    /// `format` with `samples` samples per pixel at `width`×`height`, so that it runs on the
    /// driver's thread while the caller imports, uploads and builds pipelines, rather than after
    /// the first frame's draws. On lavapipe that is the multisample resolve: Mesa's blitter
    /// compiles its shaders at the first resolve of a format in every process (they are never
    /// in its disk cache), LLVM work of the same order as the frame's own draws on two cores.
    /// Elsewhere it costs a clear and resolve of a pixel or three. Frames are the same with or
    /// without it.
    pub fn warm_up(&self, format: ColorFormat, samples: u32, (width, height): (u32, u32)) -> Result<(), GpuError> {
        if samples <= 1 || !self.context.can_multisample(format) {
            return Ok(());
        }
        // llvmpipe compiles a variant per power-of-two-ness of a texture's sides.
        let side = |n: u32| if n.is_power_of_two() { 1 } else { 3 };
        let scope = self.scopes();
        let size = (side(width), side(height));
        target::submit_resolve(&self.context.device, &self.context.queue, format, samples, size);
        self.check(scope)
    }

    /// How many generic pipelines the renderer holds now (bounded; scenes of one structure
    /// share theirs).
    pub fn generic_pipelines(&self) -> usize {
        self.pipelines.generic_count()
    }

    /// Validates `scene` and uploads it: its buffers, textures and bind groups, once.
    pub fn prepare(&self, scene: &Scene) -> Result<GpuScene, Error> {
        scene.validate()?;
        let scope = self.scopes();
        let uploaded = GpuScene::upload(&self.context, &self.pipelines, scene);
        self.check(scope)?;
        Ok(uploaded?)
    }

    /// Replaces a prepared scene's geometry and instance transforms with those of `scene`, a
    /// new pose of the scene it was prepared from (see [`crate::Motion::pose`]): vertex and
    /// instance buffers are written in place; textures, materials and pipelines stay.
    pub fn update_pose(&self, prepared: &mut GpuScene, scene: &Scene) -> Result<(), Error> {
        scene.validate()?;
        if !prepared.same_shape(scene) {
            return Err(crate::render::PoseError { what: "meshes and instances" }.into());
        }
        let scope = self.scopes();
        let result = prepared.replace_pose(&self.context, scene);
        self.check(scope)?;
        Ok(result?)
    }

    /// Sets I_La of a prepared scene for the following views.
    pub fn set_ambient(&self, scene: &mut GpuScene, ambient: glam::Vec3) -> Result<(), Error> {
        crate::scene::validate_ambient(ambient)?;
        scene.replace_ambient(ambient);
        Ok(())
    }

    /// Replaces a prepared scene's lights (e.g. a headlight that follows the camera), after
    /// validating them, without uploading the geometry again.
    pub fn set_lights(&self, scene: &mut GpuScene, lights: &[Light]) -> Result<(), Error> {
        crate::scene::validate_lights(lights)?;
        let scope = self.scopes();
        let result = scene.replace_lights(&self.context, lights);
        self.check(scope)?;
        Ok(result?)
    }

    fn check_view(&self, scene: &GpuScene, view: &View, pass: Pass) -> Result<(), Error> {
        view.check(self.context.device.limits().max_texture_dimension_2d, "adapter")?;
        view.shadows.check(scene.light_count()).map_err(crate::render::ViewError::from)?;
        scene.check_shadows(&self.context, view)?;
        crate::scene::validate_camera(&view.camera)?;
        if !self.context.can_render(view.format) {
            return Err(GpuError::NoFloatTargets.into());
        }
        if view.samples > 1 && !self.context.can_multisample(view.format) {
            return Err(GpuError::NoMultisampling { format: view.format, samples: view.samples }.into());
        }
        let blendable = self.context.device.features().contains(wgpu::Features::FLOAT32_BLENDABLE);
        let blends = scene.has_blending() && pass.aov().is_none_or(|aov| aov.is_term());
        if view.format == ColorFormat::LinearF32 && blends && !blendable {
            return Err(GpuError::NoFloatBlending.into());
        }
        Ok(())
    }

    /// Renders `view` of `scene` and reads the frame back.
    pub fn render(&self, scene: &GpuScene, view: &View) -> Result<Frame, Error> {
        if let Some(lens) = Lens::of(view, self.context.device.limits().max_texture_dimension_2d, "adapter")? {
            return Ok(lens.frame(&self.render(scene, &lens.wide)?));
        }
        self.render_pass(scene, view, Pass::Draw)
    }

    /// Renders one AOV of `view` of `scene` (see [`Aov`]) and reads it back; the flows are
    /// [`Self::render_flow`]'s.
    pub fn render_aov(&self, scene: &GpuScene, view: &View, aov: Aov) -> Result<AovFrame, Error> {
        if aov.is_flow() {
            return Err(crate::render::ViewError::FlowMoment { aov }.into());
        }
        if let Some(lens) = Lens::of(view, self.context.device.limits().max_texture_dimension_2d, "adapter")? {
            return Ok(lens.aov(&self.render_aov(scene, &lens.wide, aov)?));
        }
        if aov == Aov::Distance {
            let depth = self.render_aov(scene, view, Aov::Depth)?;
            return Ok(crate::aov::distance_from_depth(&depth, &view.camera));
        }
        let frame = self.render_pass(scene, &view.for_aov(aov), Pass::Aov(aov))?;
        Ok(AovFrame::from_frame(aov, &frame))
    }

    /// Renders a flow AOV of `view` of `scene` to the moment `to` (see [`Renderer::render_flow`])
    /// and reads it back: the position AOV of the triangles as they are, each vertex carrying
    /// where it is at `to` (a vertex buffer per instance, made for the call), projected by
    /// `to`'s camera (`aov/flow.rs`).
    pub fn render_flow(&self, scene: &GpuScene, view: &View, aov: Aov, to: Moment<'_>) -> Result<AovFrame, Error> {
        if let Some(lens) = Lens::of(view, self.context.device.limits().max_texture_dimension_2d, "adapter")? {
            let camera = lens.moment_camera(view, &to)?;
            let wide = self.render_flow(scene, &lens.wide, aov, Moment { camera: &camera, ..to })?;
            return Ok(lens.flow(&wide));
        }
        let clip_from_world = view.flow_target(aov, &to)?;
        let scope = self.scopes();
        let moved = scene.moved_buffers(&self.context, to.scene);
        self.check(scope)?;
        let frame = self.render_pass(scene, &view.for_aov(aov), Pass::Moved(&moved?))?;
        Ok(flow_from_moved(aov, &frame, clip_from_world))
    }

    /// Renders `views` of `scene` in order and reads each back, the same frames as
    /// [`Self::render`] of each, with view i + 1 drawn while view i is copied out (two color
    /// targets of the call's own, one in flight while the other is read): for many views in a
    /// row, a dataset's or a turntable's. A view that reads depth back, or has lens distortion,
    /// is drawn on its own.
    pub fn render_views(&self, scene: &GpuScene, views: &[View]) -> Result<Vec<Frame>, Error> {
        let device = &self.context.device;
        let mut targets = std::mem::take(&mut *self.view_targets.lock().unwrap_or_else(|e| e.into_inner()));
        // The view drawn last, not read yet: its index, its target and its submission.
        let mut pending: Option<(usize, usize, wgpu::SubmissionIndex)> = None;
        let mut frames = Vec::with_capacity(views.len());
        for (i, view) in views.iter().enumerate() {
            // A view that reads depth back, or that a lens resamples, is drawn on its own.
            if view.read_depth || view.is_distorted() {
                if let Some((v, t, index)) = pending.take() {
                    frames.push(self.read_picture(&views[v], targets[t].as_ref().expect("drawn into"), Some(index))?);
                }
                frames.push(self.render(scene, view)?);
                continue;
            }
            self.check_view(scene, view, Pass::Draw)?;
            let t = pending.as_ref().map_or(0, |&(_, t, _)| 1 - t);
            let (w, h) = (view.width, view.height);
            if !targets[t].as_ref().is_some_and(|c| c.fits(w, h, view.format, view.samples)) {
                let scope = self.scopes();
                targets[t] = None;
                let made = ColorTarget::new(device, w, h, view.format, view.samples);
                self.check(scope)?;
                targets[t] = Some(made?);
            }
            let index = self.submit_picture(scene, view, Pass::Draw, targets[t].as_ref().expect("set above"))?;
            if let Some((v, u, before)) = pending.replace((i, t, index)) {
                frames.push(self.read_picture(&views[v], targets[u].as_ref().expect("drawn into"), Some(before))?);
            }
        }
        if let Some((v, t, index)) = pending {
            frames.push(self.read_picture(&views[v], targets[t].as_ref().expect("drawn into"), Some(index))?);
        }
        *self.view_targets.lock().unwrap_or_else(|e| e.into_inner()) = targets;
        Ok(frames)
    }

    /// Draws `view` (which reads no depth back) into `color` and submits it with the copy into
    /// its readback; the submission's index.
    fn submit_picture(
        &self,
        scene: &GpuScene,
        view: &View,
        pass: Pass,
        color: &ColorTarget,
    ) -> Result<wgpu::SubmissionIndex, Error> {
        let device = &self.context.device;
        let mut depth_slot = self.depth.lock().unwrap_or_else(|e| e.into_inner());
        let scope = self.scopes();
        let depth = fitting_depth(device, &mut depth_slot, view.width, view.height, view.samples);
        let depth = match depth {
            Ok(depth) => depth,
            Err(e) => {
                self.check(scope)?;
                return Err(e.into());
            }
        };
        let mut encoder = device.create_command_encoder(&Default::default());
        let guard = scene.in_flight();
        let (attachment, resolve) = color.attachments();
        let format = texture_format(view.format);
        let targets = Targets { color: attachment, resolve, format, depth: &depth.view, samples: view.samples };
        self.encoder().encode(&mut encoder, scene, view, targets, pass);
        color.readback.copy_from(&mut encoder, &color.texture, wgpu::TextureAspect::All);
        let index = self.context.queue.submit([encoder.finish()]);
        drop(guard);
        self.check(scope)?;
        self.baker.maybe_start(&self.context, &self.pipelines, scene.tiers(), false);
        Ok(index)
    }

    /// The frame of `view` in `color`'s readback, after submission `after`.
    fn read_picture(
        &self,
        view: &View,
        color: &ColorTarget,
        after: Option<wgpu::SubmissionIndex>,
    ) -> Result<Frame, Error> {
        let scope = self.scopes();
        let bytes = color.readback.read(&self.context.device, after);
        self.check(scope)?;
        Ok(Frame { width: view.width, height: view.height, color: color_of(view.format, bytes?), depth: None })
    }

    fn render_pass(&self, scene: &GpuScene, view: &View, pass: Pass) -> Result<Frame, Error> {
        self.check_view(scene, view, pass)?;
        let device = &self.context.device;
        let (w, h, samples) = (view.width, view.height, view.samples);
        let mut color_slot = self.color.lock().unwrap_or_else(|e| e.into_inner());
        let mut depth_slot = self.depth.lock().unwrap_or_else(|e| e.into_inner());
        let mut single_slot = self.depth_single.lock().unwrap_or_else(|e| e.into_inner());
        let scope = self.scopes();
        if !color_slot.as_ref().is_some_and(|t| t.fits(w, h, view.format, samples)) {
            *color_slot = None; // free the old one before allocating
            *color_slot = Some(ColorTarget::new(device, w, h, view.format, samples)?);
        }
        let depth = fitting_depth(device, &mut depth_slot, w, h, samples)?;
        let color = color_slot.as_ref().expect("set above");
        let format = texture_format(view.format);

        let mut encoder = device.create_command_encoder(&Default::default());
        let guard = scene.in_flight();
        // Depth with several samples cannot be copied out: it comes from a pass of one sample,
        // at pixel centers, drawn first (its color is then overwritten by the resolve).
        let single = if view.read_depth && samples > 1 {
            let single = fitting_depth(device, &mut single_slot, w, h, 1)?;
            let targets = Targets { color: &color.view, resolve: None, format, depth: &single.view, samples: 1 };
            self.encoder().encode(&mut encoder, scene, view, targets, pass);
            Some(single)
        } else {
            None
        };
        let (attachment, resolve) = color.attachments();
        let targets = Targets { color: attachment, resolve, format, depth: &depth.view, samples };
        self.encoder().encode(&mut encoder, scene, view, targets, pass);
        color.readback.copy_from(&mut encoder, &color.texture, wgpu::TextureAspect::All);
        let depth_readback = if view.read_depth {
            let target = single.unwrap_or(depth);
            let readback = target.readback.as_ref().expect("a one-sample depth target has a readback");
            readback.copy_from(&mut encoder, &target.texture, wgpu::TextureAspect::DepthOnly);
            Some(readback)
        } else {
            None
        };
        self.context.queue.submit([encoder.finish()]);
        drop(guard);
        self.check(scope)?;
        self.baker.maybe_start(&self.context, &self.pipelines, scene.tiers(), false);

        let scope = self.scopes();
        let bytes = color.readback.read(device, None);
        let depth_bytes = depth_readback.map(|r| r.read(device, None)).transpose();
        self.check(scope)?;
        let depth_data = depth_bytes?.map(|b| bytemuck::pod_collect_to_vec(&b));
        Ok(Frame { width: view.width, height: view.height, color: color_of(view.format, bytes?), depth: depth_data })
    }

    /// Renders `view` of `scene` into `target`, a texture view of this renderer's device of
    /// `format` (any renderable color format) and of the view's size. With `view.samples` above
    /// 1, halfway draws into its own multisampled texture and resolves into `target`. Nothing is
    /// read back; `view.format` and `view.read_depth` are ignored.
    pub fn render_into(
        &self,
        scene: &GpuScene,
        view: &View,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
    ) -> Result<(), Error> {
        if view.is_distorted() {
            return Err(crate::render::ViewError::LensInto.into());
        }
        self.check_view(scene, view, Pass::Draw)?;
        let device = &self.context.device;
        let (w, h, samples) = (view.width, view.height, view.samples);
        let mut depth_slot = self.depth.lock().unwrap_or_else(|e| e.into_inner());
        let mut samples_slot = self.samples_into.lock().unwrap_or_else(|e| e.into_inner());
        let scope = self.scopes();
        let depth = fitting_depth(device, &mut depth_slot, w, h, samples)?;
        let (color, resolve) = if samples > 1 {
            if !samples_slot.as_ref().is_some_and(|t| t.fits(w, h, format, samples)) {
                *samples_slot = None;
                *samples_slot = Some(SamplesTarget::new(device, w, h, format, samples));
            }
            (&samples_slot.as_ref().expect("set above").view, Some(target))
        } else {
            (target, None)
        };
        let mut encoder = device.create_command_encoder(&Default::default());
        let guard = scene.in_flight();
        let targets = Targets { color, resolve, format, depth: &depth.view, samples };
        self.encoder().encode(&mut encoder, scene, view, targets, Pass::Draw);
        self.context.queue.submit([encoder.finish()]);
        drop(guard);
        self.check(scope)?;
        self.baker.maybe_start(&self.context, &self.pipelines, scene.tiers(), false);
        Ok(())
    }

    /// What records its passes: its device, pipelines and culling.
    fn encoder(&self) -> PassEncoder<'_> {
        PassEncoder { context: &self.context, pipelines: &self.pipelines, cluster_culling: self.cluster_culling }
    }

    /// Opens error scopes for every kind of wgpu error; [`GpuRenderer::check`] closes them.
    /// Every call halfway makes on the device runs inside one, so that nothing of its own
    /// reaches the device's uncaptured-error handler (an embedder's, on a borrowed device).
    fn scopes(&self) -> Scopes {
        scopes(&self.context.device)
    }

    fn check(&self, scopes: Scopes) -> Result<(), GpuError> {
        check(scopes)
    }
}

/// A pushed scope per [`wgpu::ErrorFilter`], innermost last.
type Scopes = [wgpu::ErrorScopeGuard; 3];

fn scopes(device: &wgpu::Device) -> Scopes {
    [
        device.push_error_scope(wgpu::ErrorFilter::Internal),
        device.push_error_scope(wgpu::ErrorFilter::OutOfMemory),
        device.push_error_scope(wgpu::ErrorFilter::Validation),
    ]
}

/// Pops `scopes` (innermost first, as wgpu requires) and returns the first error caught.
fn check(scopes: Scopes) -> Result<(), GpuError> {
    let [internal, oom, validation] = scopes;
    let validation = pollster::block_on(validation.pop());
    let oom = pollster::block_on(oom.pop());
    let internal = pollster::block_on(internal.pop());
    match validation.or(oom).or(internal) {
        Some(wgpu::Error::Validation { source, description }) => {
            // naga's positions in a module of the shader's rooms, as the rooms' own.
            let description = shader::located(&description, &[pipeline::GENERIC_LABEL, pipeline::BAKED_LABEL]);
            Err(GpuError::Wgpu(wgpu::Error::Validation { source, description }))
        }
        Some(e) => Err(GpuError::Wgpu(e)),
        None => Ok(()),
    }
}

impl Drop for GpuRenderer {
    /// Keeps what the driver compiled for the next process, where it grew (written atomically:
    /// a failure leaves the old file, and is not worth a panic in a destructor).
    fn drop(&mut self) {
        if let Some((disk, loaded)) = &self.disk_cache
            && let Some(data) = self.pipelines.cache_data()
            && data.len() != *loaded
        {
            let _ = disk.store(&data);
        }
    }
}

impl Renderer for GpuRenderer {
    type Prepared = GpuScene;

    fn prepare(&self, scene: &Scene) -> Result<GpuScene, Error> {
        GpuRenderer::prepare(self, scene)
    }

    fn set_lights(&self, prepared: &mut GpuScene, lights: &[Light]) -> Result<(), Error> {
        GpuRenderer::set_lights(self, prepared, lights)
    }

    fn set_ambient(&self, prepared: &mut GpuScene, ambient: glam::Vec3) -> Result<(), Error> {
        GpuRenderer::set_ambient(self, prepared, ambient)
    }

    fn update_pose(&self, prepared: &mut GpuScene, scene: &Scene) -> Result<(), Error> {
        GpuRenderer::update_pose(self, prepared, scene)
    }

    fn render(&self, prepared: &GpuScene, view: &View) -> Result<Frame, Error> {
        GpuRenderer::render(self, prepared, view)
    }

    fn render_views(&self, prepared: &GpuScene, views: &[View]) -> Result<Vec<Frame>, Error> {
        GpuRenderer::render_views(self, prepared, views)
    }

    fn render_aov(&self, prepared: &GpuScene, view: &View, aov: Aov) -> Result<AovFrame, Error> {
        GpuRenderer::render_aov(self, prepared, view, aov)
    }

    fn render_flow(&self, prepared: &GpuScene, view: &View, aov: Aov, to: Moment<'_>) -> Result<AovFrame, Error> {
        GpuRenderer::render_flow(self, prepared, view, aov, to)
    }
}
