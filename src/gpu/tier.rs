//! The two tiers of pipelines, the GPU renderer's business alone.
//!
//! A prepared scene draws at once with the **generic** pipelines of its structure
//! (`pipeline.rs`): the shader as written, its lights and coefficients read from buffers,
//! compiled once per structure for the renderer's life, so a new scene of a known structure
//! costs no compile at all. A scene rendered on and on also gets **baked** pipelines of its own,
//! whose shader has its lights, I_La and plain coefficients as constants (`specialize.rs`):
//! after [`GpuOptions::bake_after`](super::GpuOptions::bake_after) frames of it, or when asked
//! ([`super::GpuRenderer::bake`]), a thread compiles them in the background, and each draw
//! switches to its baked pipeline once that is ready. No frame waits for a baked compile, and
//! the pictures are the same either way, byte for byte (`specialize.rs` says how; the tests
//! hold the tiers equal), so a frame's bytes do not depend on when a bake finished.
//!
//! Where the driver compiles when a pipeline is made (a GPU's), the thread makes the pipelines,
//! and that is all. llvmpipe compiles at a pipeline's first draw, on its queue's one thread,
//! where a compile would hold up every frame behind it; so on a software adapter the thread
//! also draws each baked pipeline once on a device of its own (the same adapter, through an
//! instance of its own), with the same fixed-function state and resources of the same kinds (the
//! size, levels, format and sampler of each texture, and the kind of array of shadow maps:
//! llvmpipe compiles a variant per such set; [`DrawResources`]).
//! The driver writes what it compiled to its disk cache (Mesa's), flushed when that instance
//! goes, and the renderer's own first draw with the pipeline finds it there instead of
//! compiling. Without Mesa's disk cache (`MESA_SHADER_CACHE_DISABLE`) that first draw would
//! compile, so a software adapter then bakes only when asked.

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

use wgpu::util::DeviceExt;

use super::GpuContext;
use super::pipeline::{self, PipelineKey, Pipelines, PlacementRaw, PlainVertexRaw, Variant, Vertex, VertexRaw};
use super::specialized::Code;
use super::uniforms::{InstanceRaw, LightRaw, MAX_LIGHTS, MaterialRaw, ViewUniforms};
use crate::scene::{Sampler, TEXTURE_SLOTS};

/// What the driver's compiled code depends on of one texture of a draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct SlotState {
    pub width: u32,
    pub height: u32,
    pub levels: u32,
    pub srgb: bool,
    pub sampler: Sampler,
}

/// A material's texture slots (base color, metallic-roughness, emissive, normal, occlusion, and
/// the clearcoat's three, KHR_materials_specular's two: `MaterialTextures::slots`), as
/// [`SlotState`]s; `None` where the slot holds the white stand-in.
pub(crate) type Slots = [Option<SlotState>; TEXTURE_SLOTS];

/// The kind of array of shadow maps a pass binds: whether its side is a power of two, and its
/// layers. llvmpipe compiles a variant per kind (an array of one layer apart from one of
/// several, a side that is a power of two apart from one that is not; not per side), so the
/// bake's warm-up binds blank maps of the same kind: with the blank one-layer map in place of a
/// shadowed pass's five maps (`assets/spheres.gltf`), the first baked frame compiled on the
/// render thread, 0.9–1.4 s of a 24-view render with every shader new.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct MapsKind {
    pub power_of_two: bool,
    pub layers: u32,
}

impl MapsKind {
    /// The blank 1×1 map of one layer that a pass without shadows binds.
    pub const BLANK: MapsKind = MapsKind { power_of_two: true, layers: 1 };

    /// The kind of `layers` maps of `side` texels.
    pub fn of(side: u32, layers: u32) -> MapsKind {
        MapsKind { power_of_two: side.is_power_of_two(), layers }
    }

    /// The side of the blank maps of this kind: the smallest of the kind (maps of 2048² for the
    /// warm-up held 80 MB more for nothing).
    pub fn blank_side(self) -> u32 {
        if self.power_of_two { 1 } else { 3 }
    }
}

/// What the driver's compiled code depends on of one draw's resources: its material's texture
/// slots and the kind of shadow maps its pass binds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct DrawResources {
    pub slots: Slots,
    pub maps: MapsKind,
}

/// Which slots are sRGB: base color, emissive and specular color.
pub(crate) const SRGB_SLOTS: [bool; TEXTURE_SLOTS] =
    [true, false, true, false, false, false, false, false, false, true];

/// One baked pipeline: its key and the baked room of its module (`specialize::baked_block`).
type BakedKey = (PipelineKey, Arc<str>);

/// Which tier drew a frame's draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tier {
    /// Every draw with its structure's generic pipeline (a scene's first frames).
    #[default]
    Generic,
    /// Every draw that has values to bake, with the scene's own baked pipeline.
    Baked,
    /// Some of each (a bake under way for a new kind of view).
    Mixed,
}

#[derive(Default)]
struct State {
    /// Frames rendered of the scene.
    frames: u32,
    /// Drawn generic where a baked pipeline would do, with the resources of each draw.
    wanted: HashMap<BakedKey, HashSet<DrawResources>>,
    ready: HashMap<BakedKey, wgpu::RenderPipeline>,
    baking: bool,
    /// A bake was asked for: what is wanted meanwhile is baked right after.
    asked: bool,
    /// Bumped when the scene's baked blocks change: a bake begun before is not used.
    generation: u64,
    /// How the last frame's draws were drawn: (generic where a baked one could be, baked).
    last: (usize, usize),
}

/// A prepared scene's baked tier: what its frames drew, what is ready, what is being baked.
#[derive(Clone, Default)]
pub(crate) struct Tiers {
    shared: Arc<(Mutex<State>, Condvar)>,
}

/// One pass's view of a scene's tiers, held while its draws are recorded.
pub(crate) struct Frame<'t> {
    state: MutexGuard<'t, State>,
    counts: (usize, usize),
    /// The shadow maps the pass binds.
    maps: MapsKind,
}

impl Frame<'_> {
    /// The baked pipeline of a draw with `key`, `block` and `slots` where it is ready; else
    /// `None` (the draw takes its generic pipeline), and the draw is wanted for the next bake.
    pub fn baked(&mut self, key: PipelineKey, block: &Arc<str>, slots: &Slots) -> Option<wgpu::RenderPipeline> {
        let baked_key = (key, block.clone());
        if let Some(p) = self.state.ready.get(&baked_key) {
            self.counts.1 += 1;
            return Some(p.clone());
        }
        self.counts.0 += 1;
        let resources = DrawResources { slots: *slots, maps: self.maps };
        self.state.wanted.entry(baked_key).or_default().insert(resources);
        None
    }

    /// Ends the pass: one more frame of the scene.
    pub fn finish(mut self) {
        self.state.frames += 1;
        self.state.last = self.counts;
    }
}

impl Tiers {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.shared.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The scene's tiers for one pass, which binds shadow maps of the kind `maps`.
    pub fn frame(&self, maps: MapsKind) -> Frame<'_> {
        Frame { state: self.lock(), counts: (0, 0), maps }
    }

    /// The scene's baked blocks changed (new lights, a new I_La): what was baked is dropped, and
    /// a bake under way is not used.
    pub fn reset(&self) {
        let mut state = self.lock();
        state.generation += 1;
        state.ready.clear();
        state.wanted.clear();
    }

    /// Which tier drew the last frame.
    pub fn last(&self) -> Tier {
        match self.lock().last {
            (_, 0) => Tier::Generic,
            (0, _) => Tier::Baked,
            _ => Tier::Mixed,
        }
    }

    /// How many baked pipelines the scene holds.
    pub fn baked_count(&self) -> usize {
        self.lock().ready.len()
    }

    /// Ends the scene's bake without using anything more: no bake is under way after.
    fn release(&self) {
        let mut state = self.lock();
        state.baking = false;
        state.asked = false;
        self.shared.1.notify_all();
    }

    /// Waits until no bake of the scene is under way.
    pub fn wait(&self) {
        let (lock, done) = &*self.shared;
        let mut state = lock.lock().unwrap_or_else(|e| e.into_inner());
        while state.baking {
            state = done.wait(state).unwrap_or_else(|e| e.into_inner());
        }
    }

    /// What to bake now, if anything: the wanted pipelines, where no bake is under way and
    /// the scene has had `after` frames (`None`: whatever the frames, as when asked; what is
    /// wanted while a bake is under way then follows it).
    fn take(&self, after: Option<u32>) -> Option<Job> {
        let mut state = self.lock();
        state.asked |= after.is_none();
        let due = after.is_none_or(|n| state.frames >= n);
        if state.baking || state.wanted.is_empty() || !due {
            return None;
        }
        state.baking = true;
        Some(State::job(&mut state))
    }

    /// A bake ended: its pipelines are used where the scene's blocks are still those it baked.
    /// The next job where a bake was asked for and more is wanted (the bake goes on), else none.
    fn finish(&self, generation: u64, baked: Vec<(BakedKey, wgpu::RenderPipeline)>) -> Option<Job> {
        let mut state = self.lock();
        if generation == state.generation {
            state.ready.extend(baked);
        }
        if state.asked && !state.wanted.is_empty() {
            return Some(State::job(&mut state));
        }
        state.baking = false;
        state.asked = false;
        self.shared.1.notify_all();
        None
    }
}

impl State {
    fn job(state: &mut MutexGuard<'_, State>) -> Job {
        let wanted = std::mem::take(&mut state.wanted).into_iter().collect();
        Job { generation: state.generation, wanted }
    }
}

/// The pipelines one bake builds, and the resources each is drawn with.
struct Job {
    generation: u64,
    wanted: Vec<(BakedKey, HashSet<DrawResources>)>,
}

/// How baked pipelines are made ready on this adapter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum WarmUp {
    /// Making the pipeline compiles it (a GPU's driver).
    NotNeeded,
    /// A first draw compiles it (llvmpipe), done on a device of the bake's own, whose compiled
    /// code the driver's disk cache hands on.
    OnTwin,
    /// As `OnTwin`, but the driver keeps no disk cache: the renderer's own first draw compiles.
    Impossible,
}

/// Whether Mesa's shader disk cache is switched off in the environment.
fn mesa_cache_disabled() -> bool {
    ["MESA_SHADER_CACHE_DISABLE", "MESA_GLSL_CACHE_DISABLE"].iter().any(|name| {
        std::env::var(name).is_ok_and(|v| matches!(v.to_ascii_lowercase().as_str(), "1" | "true" | "yes" | "y"))
    })
}

/// The renderer's side of baking: when to bake, how, and the threads doing it.
pub(crate) struct Baker {
    after: Option<u32>,
    warm_up: WarmUp,
    threads: Mutex<Vec<JoinHandle<()>>>,
    stop: Arc<AtomicBool>,
}

impl Baker {
    /// Baking after `after` frames of a scene (`None`: only when asked) on `context`'s adapter.
    pub fn new(context: &GpuContext, after: Option<u32>) -> Self {
        let warm_up = match (context.is_software(), mesa_cache_disabled()) {
            (false, _) => WarmUp::NotNeeded,
            (true, false) => WarmUp::OnTwin,
            (true, true) => WarmUp::Impossible,
        };
        let after = if warm_up == WarmUp::Impossible { None } else { after };
        Baker { after, warm_up, threads: Mutex::new(Vec::new()), stop: Arc::new(AtomicBool::new(false)) }
    }

    /// Starts a bake of what `tiers` wants, where it is due (`now`: whatever the frames, as
    /// when asked); whether one started.
    pub fn maybe_start(&self, context: &GpuContext, pipelines: &Arc<Pipelines>, tiers: &Tiers, now: bool) -> bool {
        let after = if now { None } else { self.after };
        if !now && after.is_none() {
            return false;
        }
        let Some(job) = tiers.take(after) else { return false };
        let (context, pipelines, shared) = (context.clone(), pipelines.clone(), tiers.clone());
        let (stop, warm_up) = (self.stop.clone(), self.warm_up);
        let thread = std::thread::Builder::new().name("halfway-bake".into()).spawn(move || {
            let mut job = job;
            loop {
                let baked = bake(&context, &pipelines, &job, warm_up, &stop);
                match shared.finish(job.generation, baked) {
                    Some(next) if !stop.load(Ordering::Relaxed) => job = next,
                    // Stopping (the renderer is going): nothing more is baked.
                    Some(_) => break shared.release(),
                    None => break,
                }
            }
        });
        match thread {
            Ok(handle) => {
                let mut threads = self.threads.lock().unwrap_or_else(|e| e.into_inner());
                threads.retain(|t| !t.is_finished());
                threads.push(handle);
                true
            }
            // No thread: the scene stays generic, as it would without baking.
            Err(_) => {
                tiers.release();
                false
            }
        }
    }
}

impl Drop for Baker {
    /// Bakes under way end before the renderer does (they use its device); one that has not
    /// begun compiling stops.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        let threads = std::mem::take(self.threads.get_mut().unwrap_or_else(|e| e.into_inner()));
        for thread in threads {
            let _ = thread.join();
        }
    }
}

/// The module of a baked `block`: the shader with it for its baked room.
fn baked_source(block: &str) -> String {
    super::shader::baked_source(block)
}

/// Builds the pipelines of `job` on `context` (and warms them where the adapter needs it). A
/// pipeline that fails validation is left out: its draws stay generic.
fn bake(
    context: &GpuContext,
    pipelines: &Pipelines,
    job: &Job,
    warm_up: WarmUp,
    stop: &AtomicBool,
) -> Vec<(BakedKey, wgpu::RenderPipeline)> {
    let device = &context.device;
    let mut codes: HashMap<Arc<str>, Code> = HashMap::new();
    let mut baked = Vec::new();
    for ((key, block), _) in &job.wanted {
        if stop.load(Ordering::Relaxed) {
            return Vec::new();
        }
        // Every kind of error caught here, on the bake's own thread: an embedder's device
        // must not hear of halfway's pipelines through its uncaptured-error handler.
        let scope = super::scopes(device);
        let code = codes
            .entry(block.clone())
            .or_insert_with(|| pipelines.code(device, pipeline::BAKED_LABEL, baked_source(block)));
        let built = pipelines.build(device, *key, code);
        if super::check(scope).is_ok() {
            baked.push(((*key, block.clone()), built));
        }
    }
    if warm_up == WarmUp::OnTwin
        && !stop.load(Ordering::Relaxed)
        && let Some(twin) = context.twin()
    {
        warm(&twin, &job.wanted);
    }
    baked
}

/// One warm-up draw: a pipeline, its vertex stage, the resources it is drawn with.
type WarmDraw<'a> = (wgpu::RenderPipeline, Variant, &'a HashSet<DrawResources>);

/// Draws each of `wanted` once, with each of its resources, on `twin` (a device of the bake's
/// own), so that its driver compiles them and keeps the code in its disk cache. The draws are
/// degenerate (every uniform zero, every map blank): what the driver compiles depends on the
/// pipeline's state and the resources' kinds, not on what is drawn.
fn warm(twin: &GpuContext, wanted: &[(BakedKey, HashSet<DrawResources>)]) {
    let device = &twin.device;
    // Not dumped: the modules are the bake's own, dumped where it made them.
    let pipelines = Pipelines::new(device, None);
    let buffer = |label, size: usize, usage| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size as u64,
            usage,
            mapped_at_creation: false,
        })
    };
    let uniform = wgpu::BufferUsages::UNIFORM;
    let view = buffer("view", size_of::<ViewUniforms>(), uniform);
    let instances = buffer("instances", size_of::<InstanceRaw>(), uniform);
    let lights = buffer("lights", size_of::<LightRaw>() * MAX_LIGHTS, uniform);
    let material = buffer("material", size_of::<MaterialRaw>(), uniform);
    let no_records = super::shadow::records_buffer(twin);
    // Group 0 for each kind of maps drawn with: blank maps of that kind.
    let mut scene_groups: HashMap<MapsKind, wgpu::BindGroup> = HashMap::new();
    for kind in wanted.iter().flat_map(|(_, r)| r).map(|r| r.maps) {
        scene_groups.entry(kind).or_insert_with(|| {
            let maps = super::shadow::blank_maps(twin, kind);
            let view = view.as_entire_buffer_binding();
            super::resources::bind_group(twin, &pipelines, view, (&instances, &lights), (&maps, &no_records))
        });
    }
    let vertices = |stride: u64| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("warm-up"),
            contents: &vec![0u8; 3 * stride as usize],
            usage: wgpu::BufferUsages::VERTEX,
        })
    };
    let (full, plain) = (vertices(size_of::<VertexRaw>() as u64), vertices(size_of::<PlainVertexRaw>() as u64));
    let placement = vertices(size_of::<PlacementRaw>() as u64);
    let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("warm-up"),
        contents: bytemuck::cast_slice(&[0u16, 1, 2, 0]),
        usage: wgpu::BufferUsages::INDEX,
    });
    // Textures of each kind a slot holds, made once.
    let mut textures: HashMap<(Option<SlotState>, bool), (wgpu::TextureView, wgpu::Sampler)> = HashMap::new();
    let mut groups: HashMap<Slots, wgpu::BindGroup> = HashMap::new();
    for slots in wanted.iter().flat_map(|(_, r)| r).map(|r| &r.slots) {
        if groups.contains_key(slots) {
            continue;
        }
        let bound: Vec<(wgpu::TextureView, wgpu::Sampler)> = slots
            .iter()
            .zip(SRGB_SLOTS)
            .map(|(slot, srgb)| {
                textures
                    .entry((*slot, srgb))
                    .or_insert_with(|| super::resources::blank_texture(twin, *slot, srgb))
                    .clone()
            })
            .collect();
        let pairs: Vec<(&wgpu::TextureView, &wgpu::Sampler)> = bound.iter().map(|(v, s)| (v, s)).collect();
        let group = super::resources::material_group(twin, &pipelines, None, &material, 0, &pairs);
        groups.insert(*slots, group);
    }
    let mut codes: HashMap<&Arc<str>, Code> = HashMap::new();
    let mut passes: HashMap<(wgpu::TextureFormat, u32), Vec<WarmDraw>> = HashMap::new();
    for ((key, block), resources) in wanted {
        let code =
            codes.entry(block).or_insert_with(|| pipelines.code(device, pipeline::BAKED_LABEL, baked_source(block)));
        let built = pipelines.build(device, *key, code);
        let (format, variant, _) = *key;
        passes.entry((format, variant.samples)).or_default().push((built, variant, resources));
    }
    let mut encoder = device.create_command_encoder(&Default::default());
    for ((format, samples), draws) in &passes {
        let target = |format, usage| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some("warm-up"),
                    size: wgpu::Extent3d { width: 4, height: 4, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: *samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        let color = target(*format, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let depth = target(pipeline::DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("warm-up"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Discard },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        for (built, variant, resources) in draws {
            pass.set_pipeline(built);
            let main = matches!(variant.vertex, Vertex::Main(_));
            pass.set_vertex_buffer(0, if main { full.slice(..) } else { plain.slice(..) });
            if variant.vertex.is_run() {
                pass.set_vertex_buffer(1, placement.slice(..));
            }
            pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint16);
            for r in resources.iter() {
                pass.set_bind_group(0, &scene_groups[&r.maps], &[0]);
                pass.set_bind_group(1, &groups[&r.slots], &[]);
                pass.draw_indexed(0..3, 0, 0..1);
            }
        }
    }
    twin.queue.submit([encoder.finish()]);
    let _ = device.poll(wgpu::PollType::wait_indefinitely());
}
