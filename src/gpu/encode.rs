//! The pass encoder: what one pass of a view records, apart from the renderer's API (`mod.rs`),
//! which owns the targets, submits and reads back.
//!
//! A pass writes the view's uniform, draws the shadow maps it needs, chooses each draw's indices
//! (the clusters that face the camera, `cull.rs`) and its pipeline (the scene's baked one where
//! it is ready, else its structure's generic one, `tier.rs`), and records the draws in the
//! scene's order, blended ones back to front. What a draw binds is the scene's business
//! ([`GpuScene::record`]); which pipeline it draws with is this module's.

use crate::aov::Aov;
use crate::render::View;

use super::GpuContext;
use super::pipeline::{PipelineKey, Pipelines, Variant};
use super::scene::{Bound, Draw, GpuScene};
use super::specialize::{Specialization, ViewKey};
use super::target::texture_format;
use super::tier::MapsKind;

/// What a pass draws: every draw with its own fragment stage, every draw writing an AOV, or
/// the position AOV of a flow, each instance's vertices carrying where they are at the other
/// moment (one buffer per instance, `None` where it is not drawn).
#[derive(Clone, Copy, Debug)]
pub(super) enum Pass<'m> {
    Draw,
    Aov(Aov),
    Moved(&'m [Option<wgpu::Buffer>]),
}

impl Pass<'_> {
    /// The AOV it writes.
    pub fn aov(self) -> Option<Aov> {
        match self {
            Pass::Draw => None,
            Pass::Aov(aov) => Some(aov),
            Pass::Moved(_) => Some(Aov::Position),
        }
    }
}

/// What a pass draws into: a color attachment (resolved into `resolve` when it has several
/// samples) of `format` and a depth attachment, both of `samples` samples.
#[derive(Clone, Copy)]
pub(super) struct Targets<'a> {
    pub color: &'a wgpu::TextureView,
    pub resolve: Option<&'a wgpu::TextureView>,
    pub format: wgpu::TextureFormat,
    pub depth: &'a wgpu::TextureView,
    pub samples: u32,
}

/// What a pass does to each draw's pipeline: the target's format and samples, the view's key,
/// and whether it records surfaces (nothing blends).
struct Style {
    format: wgpu::TextureFormat,
    view: ViewKey,
    samples: u32,
    surface: bool,
    /// A flow's pass ([`Pass::Moved`]).
    moved: bool,
}

impl Style {
    /// The pipeline `draw` of `scene` takes in this pass.
    fn key(&self, scene: &GpuScene, draw: &Draw) -> PipelineKey {
        // Points and lines neither cast nor receive shadows.
        let view = if draw.variant.vertex.pulls() { self.view.unshadowed() } else { self.view };
        let lights = scene.light_key().for_view(&view);
        let specialization = Specialization { lights, material: draw.key, view };
        (self.format, self.variant(draw.variant), specialization)
    }

    /// The variant a draw of `variant` takes in this pass.
    fn variant(&self, variant: Variant) -> Variant {
        let vertex = if self.moved { variant.vertex.moved() } else { variant.vertex };
        Variant { samples: self.samples, blend: variant.blend && !self.surface, vertex, ..variant }
    }
}

/// Where a draw of a pass takes its indices from.
#[derive(Clone, Copy, Debug)]
enum Indices {
    /// Its mesh's index buffer, whole.
    Whole,
    /// `count` indices at `offset` (`bytes` long) of the pass's culled indices.
    Culled { offset: u64, bytes: u64, count: u32 },
    /// None: every triangle faces away.
    Nothing,
}

/// Marks the pipelines a color pass of `view` of `scene` draws with, as [`PassEncoder`] picks
/// them, as wanted by the scene's next bake.
pub(super) fn want_baked(scene: &GpuScene, view: &View) {
    let style = Style {
        format: texture_format(view.format),
        view: ViewKey::of(view, None, scene.casts_shadows(view)),
        samples: view.samples,
        surface: false,
        moved: false,
    };
    scene.want_baked(scene.maps_kind(view), |draw| style.key(scene, draw));
}

/// The renderer's device and pipelines, as a pass records with them.
pub(super) struct PassEncoder<'r> {
    pub context: &'r GpuContext,
    pub pipelines: &'r Pipelines,
    /// Whether draws that cull back faces leave out the clusters that face away.
    pub cluster_culling: bool,
}

impl PassEncoder<'_> {
    /// Records a pass of `view` of `scene` into `encoder`, drawing into `targets`; the caller
    /// holds the scene's [`GpuScene::in_flight`] until it submits.
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &GpuScene,
        view: &View,
        targets: Targets<'_>,
        what: Pass,
    ) {
        scene.write_view_uniforms(&self.context.queue, view);
        let aov = what.aov();
        let moved = match what {
            Pass::Moved(buffers) => Some(buffers),
            _ => None,
        };
        // A surface AOV records the nearest surface, blended ones too: nothing blends (and no
        // light is read: no shadow).
        let surface = aov.is_some_and(|a| !a.is_term());
        let reads_light = (!surface || aov == Some(Aov::Shadow)) && moved.is_none();
        // A run draws its instances at once, but for a pass that tells instances apart (the
        // instance AOV reads each one's index, a flow its own moved vertices): one draw each.
        let one_by_one = moved.is_some() || aov == Some(Aov::Instance);
        let draws = scene.pass_draws(view, one_by_one);
        let style = |shadowed: bool| Style {
            format: targets.format,
            view: ViewKey::of(view, aov, shadowed),
            samples: targets.samples,
            surface,
            moved: moved.is_some(),
        };
        let maps_pipelines = scene.first_maps_pipelines(view, reads_light);
        if !maps_pipelines.is_empty() {
            // The scene's first shadowed pass: the maps' pipelines and its own (generic, as a
            // scene's first frames are) built side by side, as draw() and the maps would build
            // each their own one after the other.
            let style = style(true);
            let keys: Vec<PipelineKey> =
                maps_pipelines.into_iter().chain(draws.iter().map(|d| style.key(scene, d))).collect();
            self.pipelines.generics(&self.context.device, &keys);
        }
        let shadowed = scene.shadowed_group(self.context, self.pipelines, encoder, view, reads_light);
        let mut culled = scene.culled_indices();
        let indices = self.cull(encoder, scene, view, &draws, &mut culled);
        let mut pass = self.begin(encoder, view, &targets);
        let draws = draws.iter().zip(indices).filter_map(|(draw, indices)| match indices {
            Indices::Whole => Some((draw, None)),
            Indices::Culled { offset, bytes, count } => {
                let culled = culled.as_ref().expect("cull made the buffer it copied into");
                Some((draw, Some((culled.slice(offset..offset + bytes), count))))
            }
            Indices::Nothing => None,
        });
        let style = style(shadowed.is_some());
        let (group, maps) = shadowed.as_ref().map_or((scene.bind_group(), MapsKind::BLANK), |(g, kind)| (g, *kind));
        self.draw(&mut pass, scene, (group, maps), &style, moved, draws);
    }

    /// Where each of `draws` takes its indices from in a pass of `view`: for a draw that culls
    /// back faces, only its clusters that do not all face away (see [`super::cull`]), copied
    /// into `culled` (grown as needed) by copies recorded into `encoder`, ahead of the pass.
    fn cull(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &GpuScene,
        view: &View,
        draws: &[Draw],
        culled: &mut Option<wgpu::Buffer>,
    ) -> Vec<Indices> {
        let limit = self.context.device.limits().max_buffer_size;
        let (mut runs, mut copies) = (Vec::new(), Vec::new());
        let mut end = 0u64;
        let mut of = |draw: &Draw| {
            let Some(mesh) = scene.mesh(draw.mesh) else { return Indices::Whole };
            let Some((clusters, size, source)) =
                mesh.culling().filter(|_| self.cluster_culling && draw.variant.cull_back)
            else {
                return Indices::Whole;
            };
            let Some(viewpoint) = super::cull::Viewpoint::of(&view.camera, draw.model_from_world) else {
                return Indices::Whole;
            };
            let count = clusters.visible_runs(viewpoint, &mut runs);
            if count == 0 {
                return Indices::Nothing;
            }
            // Where nearly all of it is drawn, the copies would cost more than they save.
            let bytes = (u64::from(count) * size).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
            if u64::from(count) * 10 > u64::from(clusters.index_count()) * 9 || end + bytes > limit {
                return Indices::Whole;
            }
            let offset = end;
            for &(first, n) in &runs {
                // Runs are whole clusters, of a multiple of 4 bytes, but for the mesh's last one,
                // which pads into the buffer's own padding to 4 bytes.
                let run_bytes = (u64::from(n) * size).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
                copies.push((source, u64::from(first) * size, end, run_bytes));
                end += run_bytes;
            }
            Indices::Culled { offset, bytes, count }
        };
        let indices: Vec<Indices> = draws.iter().map(&mut of).collect();
        if copies.is_empty() {
            return indices;
        }
        if culled.as_ref().is_none_or(|b| b.size() < end) {
            *culled = Some(self.context.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("culled indices"),
                size: end.next_power_of_two().min(limit),
                usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        let target = culled.as_ref().expect("set above");
        for (source, from, to, bytes) in copies {
            encoder.copy_buffer_to_buffer(source, from, target, to, bytes);
        }
        indices
    }

    /// Begins a pass into `targets`: color cleared to the background, depth to the far value.
    fn begin<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        view: &View,
        targets: &Targets<'_>,
    ) -> wgpu::RenderPass<'e> {
        let [r, g, b, a] = view.background.map(f64::from);
        // Reversed Z: clear to the far value, 0.
        let depth_ops = Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store });
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("halfway"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: targets.color,
                depth_slice: None,
                resolve_target: targets.resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: targets.depth,
                depth_ops,
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }

    /// Records `draws` into `pass` with `group` (and the kind of the shadow maps it binds),
    /// each with the variant `style` makes of its own, switching pipelines only where they
    /// change (and the scene binds only what changes, [`Bound`]); a
    /// draw with culled indices (a slice and their count) draws those instead of its mesh's. A
    /// flow's pass binds each draw's `moved` positions as the second vertex buffer, with the
    /// generic pipelines only (a flow is not a frame of the scene's to bake for).
    #[allow(clippy::too_many_arguments)]
    fn draw<'d, 'b>(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        scene: &GpuScene,
        (group, maps): (&wgpu::BindGroup, MapsKind),
        style: &Style,
        moved: Option<&[Option<wgpu::Buffer>]>,
        draws: impl Iterator<Item = (&'d Draw, Option<(wgpu::BufferSlice<'b>, u32)>)>,
    ) {
        let device = &self.context.device;
        let draws: Vec<_> = draws.collect();
        let mut tiers = scene.tiers().frame(maps);
        // Each draw that switches pipelines, with the scene's own where it is baked, else the key
        // of its structure's generic one: those are fetched at once, the missing ones built
        // side by side (a new structure's first frame needs several).
        let mut current = None;
        let switches: Vec<Option<Result<wgpu::RenderPipeline, PipelineKey>>> = draws
            .iter()
            .map(|(draw, _)| {
                let key = style.key(scene, draw);
                if current == Some((key, draw.block, draw.material)) {
                    return None;
                }
                current = Some((key, draw.block, draw.material));
                let baked = if moved.is_none() { scene.baked_pipeline(&mut tiers, key, draw) } else { None };
                Some(baked.ok_or(key))
            })
            .collect();
        let keys: Vec<PipelineKey> = switches.iter().flatten().filter_map(|s| s.as_ref().err().copied()).collect();
        let mut generic = self.pipelines.generics(device, &keys).into_iter();
        let mut bound = Bound::default();
        for ((draw, culled), switch) in draws.into_iter().zip(switches) {
            match switch {
                Some(Ok(baked)) => pass.set_pipeline(&baked),
                Some(Err(_)) => pass.set_pipeline(&generic.next().expect("a pipeline per key")),
                None => {}
            }
            scene.record(self.context, self.pipelines, pass, group, draw, culled, moved, &mut bound);
        }
        tiers.finish();
    }
}
