//! Running a manifest: render each case, hold it to its golden, write the artifacts and the
//! report, and bless only when asked.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};

use crate::cpu::CpuRenderer;
use crate::error::Error;
use crate::frame::Frame;
use crate::golden::{self, Artifacts, Bless, CaseReport, CompareError, GoldenError, Outcome, Status, Wrong, compare};
use crate::gpu::{GpuError, GpuOptions, GpuRenderer};
use crate::output::OutputError;
use crate::render::{Renderer, View, ViewSpec};
use crate::scene::gltf::{ImportError, ImportOptions, load_gltf};
use crate::scene::{Scene, defaults};

use super::HarnessError;
use super::manifest::{Backend, Case, Manifest};
use super::stages;

/// Why a case could not be run, as its report's verdict says (a case's failure is its own, not
/// the suite's: [`HarnessError`] is for the suite as a whole).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CaseError {
    /// Its scene file could not be imported.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// Its scene could not be posed or viewed as the case asks.
    #[error("{}: {source}", path.display())]
    Scene {
        /// The scene file.
        path: PathBuf,
        /// Why.
        source: Error,
    },
    /// The GPU renderer could not be made (once, for every GPU case).
    #[error(transparent)]
    Gpu(Arc<GpuError>),
    /// A renderer failed on it.
    #[error(transparent)]
    Render(Error),
    /// The second opinion's renderer panicked.
    #[error("the second opinion's renderer panicked")]
    SecondOpinionPanicked,
    /// Its frame and the second opinion's cannot be compared.
    #[error(transparent)]
    Compare(#[from] CompareError),
    /// Its golden could not be compared or written, or an artifact could not be written.
    #[error(transparent)]
    Golden(#[from] GoldenError),
}

impl From<OutputError> for CaseError {
    fn from(e: OutputError) -> Self {
        CaseError::Golden(e.into())
    }
}

/// How to run a suite.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct SuiteOptions {
    /// Which goldens the frames may replace (never those that matched).
    pub bless: Bless,
    /// Where the report and the artifacts go (created if needed).
    pub report_dir: PathBuf,
    /// Show progress on stderr (only when it is a terminal).
    pub progress: bool,
    /// The GPU adapter, for GPU cases.
    pub gpu: GpuOptions,
    /// How many cases render at once, on as many GPU devices at most (made as cases need them):
    /// at least one. The report is in the manifest's order whatever the number.
    pub render_workers: usize,
}

impl SuiteOptions {
    /// Artifacts and the report in `report_dir`; no blessing, no progress, the default adapter.
    pub fn new(report_dir: impl Into<PathBuf>) -> Self {
        let cores = std::thread::available_parallelism().map_or(1, usize::from);
        SuiteOptions {
            bless: Bless::Never,
            report_dir: report_dir.into(),
            progress: false,
            gpu: GpuOptions::default(),
            render_workers: DEFAULT_RENDER_WORKERS.min(cores),
        }
    }

    /// The same, blessing as `bless` says.
    pub fn with_bless(mut self, bless: Bless) -> Self {
        self.bless = bless;
        self
    }

    /// The same, with progress on a terminal or not.
    pub fn with_progress(mut self, progress: bool) -> Self {
        self.progress = progress;
        self
    }

    /// The same, on the adapter `gpu` chooses.
    pub fn with_gpu(mut self, gpu: GpuOptions) -> Self {
        self.gpu = gpu;
        self
    }

    /// The same, rendering `workers` cases at once (0 is taken as 1; by default
    /// [`DEFAULT_RENDER_WORKERS`], or fewer on fewer cores).
    pub fn with_render_workers(mut self, workers: usize) -> Self {
        self.render_workers = workers.max(1);
        self
    }
}

/// What a suite run found.
#[derive(Clone, Debug)]
pub struct SuiteSummary {
    /// Every case, in manifest order.
    pub cases: Vec<CaseReport>,
    /// The HTML report.
    pub report: PathBuf,
    /// llvmpipe's texture sampling path, where GPU cases ran on llvmpipe.
    pub llvmpipe_sampling: Option<crate::gpu::LlvmpipeSampling>,
}

impl SuiteSummary {
    /// Cases that failed or had no golden.
    pub fn failed(&self) -> usize {
        self.cases.iter().filter(|c| matches!(c.status, Status::Fail | Status::Missing)).count()
    }

    /// Cases that could not be run.
    pub fn errors(&self) -> usize {
        self.cases.iter().filter(|c| c.status == Status::Error).count()
    }

    /// 0 when every case passed or was skipped, 1 when some failed, 2 when some could not run.
    pub fn exit_code(&self) -> u8 {
        if self.errors() > 0 {
            2
        } else if self.failed() > 0 {
            1
        } else {
            0
        }
    }
}

/// Imported files that later cases use again (a file in several cases is read once), each kept
/// until its last case.
#[derive(Default)]
struct Imports {
    /// Per (file, scene), the cases still to come and the import, once made.
    kept: std::collections::HashMap<(PathBuf, Option<String>), (usize, Option<crate::scene::gltf::Imported>)>,
}

impl Imports {
    fn new(cases: &[Case]) -> Self {
        let mut imports = Imports::default();
        for case in cases {
            imports.kept.entry((case.scene.clone(), case.scene_name.clone())).or_default().0 += 1;
        }
        imports.kept.retain(|_, (uses, _)| *uses > 1);
        imports
    }

    /// `case`'s scene as imported (and its animations), read once for every case that uses it.
    fn import(&mut self, case: &Case) -> Result<crate::scene::gltf::Imported, ImportError> {
        let options = ImportOptions::default().with_scene(case.scene_name.clone());
        let key = (case.scene.clone(), case.scene_name.clone());
        let Some((uses, kept)) = self.kept.get_mut(&key) else {
            return load_gltf(&case.scene, &options);
        };
        let imported = match kept.take() {
            Some(imported) => imported,
            None => load_gltf(&case.scene, &options)?,
        };
        *uses -= 1;
        if *uses > 0 {
            *kept = Some(imported.clone());
        } else {
            self.kept.remove(&key);
        }
        Ok(imported)
    }
}

/// The scene and view of a case, ready to render.
fn prepare(case: &Case, imports: &mut Imports) -> Result<(Scene, View), CaseError> {
    let imported = imports.import(case)?;
    let mut scene = imported.scene;
    if case.animation.is_some() || case.time != 0.0 {
        imported
            .motion
            .pose_by_key(&mut scene, case.animation.as_deref(), case.time)
            .map_err(|e| scene_error(case, e))?;
    }
    if let Some(a) = case.ambient {
        scene.ambient = a;
    }
    let floor = if case.floor { defaults::add_floor(&mut scene) } else { None };
    let spec = ViewSpec::default()
        .with_camera(case.camera.clone())
        .with_size(Some(case.size))
        .with_framing(floor.map(|f| f.under));
    let mut view = View::resolve(&scene, &spec).map_err(|e| scene_error(case, e))?;
    if let Some(projection) = case.intrinsics {
        view.camera.projection = projection;
    }
    if case.headlight {
        defaults::light_if_unlit(&mut scene, &view.camera);
    }
    view.format = case.format;
    view.background = case.background;
    view.exposure = case.exposure;
    view.samples = case.samples;
    (view.point_size, view.line_width) = (case.point_size, case.line_width);
    view.tonemap = case.tonemap;
    view.shadows = case.shadows.clone();
    Ok((scene, view))
}

fn scene_error(case: &Case, e: impl Into<Error>) -> CaseError {
    CaseError::Scene { path: case.scene.clone(), source: e.into() }
}

fn render_with<R: Renderer>(renderer: &R, scene: &Scene, view: &View) -> Result<Frame, CaseError> {
    let prepared = renderer.prepare(scene).map_err(CaseError::Render)?;
    renderer.render(&prepared, view).map_err(CaseError::Render)
}

/// How many cases render at once by default (fewer on fewer cores), each on a GPU device of its
/// own. llvmpipe compiles a shader at its first draw, on its device's one queue thread, so a
/// suite whose shaders are new is bound by that thread; on two devices two compile side by side
/// (`tests/golden` with caches empty, 2 cores: about three quarters of the time on one device,
/// warm about the same, at a peak about a third higher; docs/performance.md).
pub const DEFAULT_RENDER_WORKERS: usize = 2;

/// The GPU renderers the render workers share, made on demand, up to one per worker: a case
/// takes one that is idle or makes one, and gives it back once rendered. Where none can be made,
/// every GPU case has the error of the try that found it (none tries again); where a further one
/// cannot, cases wait for those there are. So a case's verdict never depends on which worker
/// took it.
struct GpuPool<'s> {
    options: &'s GpuOptions,
    state: Mutex<PoolState>,
    given_back: Condvar,
}

struct PoolState {
    idle: Vec<GpuRenderer>,
    /// Renderers made, or being made.
    made: usize,
    /// How many may be: one per worker, or those made once a further one could not be.
    most: usize,
    /// Why none could be made.
    failed: Option<Arc<GpuError>>,
    /// llvmpipe's texture sampling path, once a renderer exists and where it is llvmpipe.
    sampling: Option<crate::gpu::LlvmpipeSampling>,
}

/// A renderer taken from the pool, given back when dropped (by a worker that panics too, so
/// that the others do not wait for it).
struct Taken<'p> {
    pool: &'p GpuPool<'p>,
    renderer: Option<GpuRenderer>,
}

impl std::ops::Deref for Taken<'_> {
    type Target = GpuRenderer;

    fn deref(&self) -> &GpuRenderer {
        self.renderer.as_ref().expect("held until dropped")
    }
}

impl Drop for Taken<'_> {
    fn drop(&mut self) {
        if let Some(renderer) = self.renderer.take() {
            self.pool.lock().idle.push(renderer);
            self.pool.given_back.notify_one();
        }
    }
}

impl<'s> GpuPool<'s> {
    fn new(options: &'s GpuOptions, workers: usize) -> Self {
        let state = PoolState { idle: Vec::new(), made: 0, most: workers, failed: None, sampling: None };
        GpuPool { options, state: Mutex::new(state), given_back: Condvar::new() }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, PoolState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// An idle renderer, or a new one where fewer than the most are made, or the next given
    /// back; the error where none can be made.
    fn take(&'s self) -> Result<Taken<'s>, Arc<GpuError>> {
        let mut state = self.lock();
        loop {
            if let Some(renderer) = state.idle.pop() {
                return Ok(Taken { pool: self, renderer: Some(renderer) });
            }
            if let Some(e) = &state.failed {
                return Err(Arc::clone(e));
            }
            if state.made < state.most {
                // Made unlocked: another worker may take a renderer given back meanwhile.
                state.made += 1;
                drop(state);
                let made = GpuRenderer::new(self.options);
                state = self.lock();
                match made {
                    Ok(renderer) => {
                        state.sampling = state.sampling.or_else(|| renderer.context().llvmpipe_sampling());
                        return Ok(Taken { pool: self, renderer: Some(renderer) });
                    }
                    Err(e) if state.made == 1 => {
                        state.made = 0;
                        state.failed = Some(Arc::new(e));
                        self.given_back.notify_all();
                    }
                    Err(_) => {
                        state.made -= 1;
                        state.most = state.made;
                    }
                }
                continue;
            }
            state = self.given_back.wait(state).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn sampling(&self) -> Option<crate::gpu::LlvmpipeSampling> {
        self.lock().sampling
    }
}

/// The renderers a case uses, made.
#[derive(Clone, Copy)]
struct Ready<'r> {
    gpu: Option<&'r GpuRenderer>,
    cpu: &'r CpuRenderer,
}

impl Ready<'_> {
    fn render(&self, backend: Backend, scene: &Scene, view: &View) -> Result<Frame, CaseError> {
        match (backend, self.gpu) {
            (Backend::Cpu, _) => render_with(self.cpu, scene, view),
            (Backend::Gpu, Some(gpu)) => render_with(gpu, scene, view),
            (Backend::Gpu, None) => unreachable!("render_case takes a GPU renderer for every backend asked"),
        }
    }
}

/// The report's line of what `case` renders: the renderer, size, samples and format always, the
/// rest where it differs from the defaults.
fn settings(case: &Case) -> String {
    let mut parts = vec![
        match case.backend {
            Backend::Gpu => "gpu".to_string(),
            Backend::Cpu => "cpu reference".to_string(),
        },
        format!("{}×{}", case.size.0, case.size.1),
        format!("{} sample{}", case.samples, if case.samples == 1 { "" } else { "s" }),
        format!("{:?}", case.format),
    ];
    if let Some(camera) = &case.camera {
        parts.push(format!("camera {camera}"));
    }
    if let Some(crate::scene::Projection::Intrinsics { fx, fy, cx, cy, width, height, .. }) = case.intrinsics {
        parts.push(format!("intrinsics fx {fx}, fy {fy}, cx {cx}, cy {cy} for {width}×{height}"));
    }
    if case.animation.is_some() || case.time != 0.0 {
        parts.push(format!("animation {} at {} s", case.animation.as_deref().unwrap_or("0"), case.time));
    }
    if case.exposure != 0.0 {
        parts.push(format!("exposure {} EV", case.exposure));
    }
    if (case.point_size, case.line_width) != (1.0, 1.0) {
        parts.push(format!("points {} px, lines {} px", case.point_size, case.line_width));
    }
    if case.shadows.any() {
        let crate::shadow::Shadows { lights, map_size, filter, bias, .. } = &case.shadows;
        parts.push(format!(
            "shadows {lights} ({map_size}² maps, filter {filter}, bias {},{},{})",
            bias.constant, bias.slope, bias.normal
        ));
    }
    if case.floor {
        parts.push("floor".into());
    }
    if case.tonemap != crate::render::Tonemap::None {
        parts.push(format!("tone map {:?}", case.tonemap));
    }
    if case.second_opinion {
        parts.push("with a second opinion".into());
    }
    parts.join(" · ")
}

/// A case's scene and view, imported ahead of its render; `None` where the case is skipped.
type Imported = Option<Result<(Scene, View), CaseError>>;

/// What the import stage makes of `case`: nothing for a case skipped because its optional
/// scene is absent, else its scene and view.
fn import_case(case: &Case, imports: &mut Imports) -> Imported {
    (!skipped(case)).then(|| prepare(case, imports))
}

fn skipped(case: &Case) -> bool {
    case.optional && !case.scene.exists()
}

/// A case's frames: its own and the second opinion's where asked.
struct Frames {
    frame: Frame,
    second: Option<Result<Frame, CaseError>>,
    /// Whether the scene has textures (the second opinion's tolerance depends on it).
    textured: bool,
}

/// A case rendered, for the judging stage: its frames, or why not.
struct Rendered {
    frames: Result<Frames, CaseError>,
    /// llvmpipe's sampling path, where a GPU drew the case on llvmpipe.
    sampling: Option<crate::gpu::LlvmpipeSampling>,
}

/// Renders a case imported ahead (`None`: skipped) with a GPU renderer of `gpus` where it needs
/// one, and `cpu`.
fn render_case<'s>(case: &Case, imported: Imported, gpus: &'s GpuPool<'s>, cpu: &CpuRenderer) -> Option<Rendered> {
    let imported = imported?;
    let other = if case.backend == Backend::Gpu { Backend::Cpu } else { Backend::Gpu };
    // The other renderer only for a second opinion: a CPU case needs no GPU, nor its driver.
    let needs_gpu = case.backend == Backend::Gpu || case.second_opinion;
    let frames = (|| {
        let (scene, view) = imported?;
        let gpu = needs_gpu.then(|| gpus.take()).transpose().map_err(CaseError::Gpu)?;
        let ready = Ready { gpu: gpu.as_deref(), cpu };
        // The second opinion renders beside the case's own frame: its renderer and the other's
        // compile and import steps keep both cores busy.
        let (frame, second) = std::thread::scope(|s| {
            let second = case.second_opinion.then(|| s.spawn(|| ready.render(other, &scene, &view)));
            let frame = ready.render(case.backend, &scene, &view);
            let second = second.map(|h| h.join().unwrap_or(Err(CaseError::SecondOpinionPanicked)));
            (frame, second)
        });
        Ok(Frames { frame: frame?, second, textured: !scene.textures.is_empty() })
    })();
    // Which of llvmpipe's sampling paths drew it: goldens made on one fail on the other.
    let sampling = needs_gpu.then(|| gpus.sampling()).flatten();
    Some(Rendered { frames, sampling })
}

/// Holds a rendered case to its golden: writes its artifacts, compares, blesses where asked;
/// the case's report. `None` is a case skipped.
fn judge(case: &Case, rendered: Option<Rendered>, options: &SuiteOptions) -> CaseReport {
    let mut report = CaseReport {
        name: case.name.clone(),
        status: Status::Error,
        settings: settings(case),
        verdict: String::new(),
        badness: 0.0,
        images: Vec::new(),
    };
    let Some(rendered) = rendered else {
        report.status = Status::Skipped;
        report.verdict = format!("skipped: {} is absent on this machine", case.scene.display());
        return report;
    };
    if let Err(e) = judge_frames(case, rendered.frames, options, &mut report) {
        report.status = Status::Error;
        report.verdict = e.to_string();
    }
    if let Some(sampling) = rendered.sampling {
        report.settings += &format!(" · {sampling}");
    }
    report
}

/// The judging of a case that rendered (or did not): its golden's outcome, the second opinion's
/// say, and the artifacts, into `report`.
fn judge_frames(
    case: &Case,
    frames: Result<Frames, CaseError>,
    options: &SuiteOptions,
    report: &mut CaseReport,
) -> Result<(), CaseError> {
    let Frames { frame, second, textured } = frames?;
    let other = if case.backend == Backend::Gpu { Backend::Cpu } else { Backend::Gpu };
    // The second opinion first: a frame the other renderer disagrees with is a fault of a
    // renderer, and must never become the golden.
    let second = match second {
        Some(second) => {
            let second = second?;
            let tolerance = golden::gpu_vs_reference_sampled(case.format, textured, case.samples);
            let r = compare(&frame, &second, &tolerance)?;
            Some((second, r))
        }
        None => None,
    };
    let agrees = second.as_ref().is_none_or(|(_, r)| r.passed());
    let policy = if agrees { options.bless } else { Bless::Never };
    let checked = golden::check(&case.golden, &frame, &case.tolerance, policy)?;
    let artifacts = Artifacts::new(&options.report_dir, &case.name);
    let relative = |path: &Path| path.strip_prefix(&options.report_dir).unwrap_or(path).to_path_buf();
    artifacts.write(&frame, checked.expected.as_ref())?;
    if checked.expected.is_some() {
        report.images.push(("expected".into(), relative(&artifacts.expected)));
    }
    report.images.push(("actual".into(), relative(&artifacts.actual)));
    if checked.expected.is_some() {
        report.images.push(("difference".into(), relative(&artifacts.diff)));
    }
    let outcome = checked.outcome;
    let missing = || format!("no golden at {}; the candidate is {}", case.golden.display(), artifacts.actual.display());
    report.status = outcome.status();
    report.badness = outcome.report().map_or(0.0, |r| r.badness());
    report.verdict = match &outcome {
        Outcome::Passed(r) | Outcome::Failed(r) | Outcome::Blessed { was: Wrong::Failed(r), .. } => r.to_string(),
        Outcome::Missing | Outcome::Blessed { was: Wrong::Missing, .. } => missing(),
        Outcome::Unusable(e) | Outcome::Blessed { was: Wrong::Unusable(e), .. } => e.to_string(),
    };
    if let Some((second, r)) = &second {
        let path = artifacts.actual.with_file_name("second.png");
        crate::frame::write_png(second, &path, second.color.format())?;
        report.images.push(("second opinion".into(), relative(&path)));
        report.verdict += &format!("; second opinion ({other:?}): {r}");
    }
    if !agrees {
        // Blessing fixes the golden, not a disagreement between the renderers.
        let held = match &outcome {
            Outcome::Failed(_) | Outcome::Unusable(_) => options.bless.writes(false),
            Outcome::Missing => options.bless.writes(true),
            _ => false,
        };
        if held {
            report.verdict += "; not blessed: the second opinion disagrees";
        }
        if held || !matches!(outcome, Outcome::Unusable(_)) {
            report.status = Status::Fail;
        }
    }
    if let Outcome::Blessed { golden, .. } = &outcome {
        report.verdict = format!("blessed {} ({})", golden.display(), report.verdict);
    }
    Ok(())
}

/// Runs every case of `manifest`, writes the artifacts and `index.html` under
/// `options.report_dir`, and blesses only if `options.bless`.
pub fn run_suite(manifest: &Manifest, options: &SuiteOptions) -> Result<SuiteSummary, HarnessError> {
    std::fs::create_dir_all(&options.report_dir)
        .map_err(|source| OutputError::Folder { path: options.report_dir.clone(), source })?;
    let progress = options.progress && std::io::stderr().is_terminal();
    let workers = options.render_workers.max(1);
    let gpus = GpuPool::new(&options.gpu, workers);
    let mut imports = Imports::new(&manifest.cases);
    let cases = &manifest.cases;
    // The next case is imported while the workers render the ones before it, each case judged
    // (its artifacts encoded and written) as soon as it and those before it have rendered. Two
    // cases per worker and two more are held at most: with one worker, one imported ahead, one
    // rendering, one waiting and one being judged, as the stages did on one thread each (with
    // two in all the import stage waited on the judging one).
    let reports = stages::in_stages(
        cases.len(),
        (workers, 2 * workers + 2),
        |i| import_case(&cases[i], &mut imports),
        |i, imported| render_case(&cases[i], imported, &gpus, &CpuRenderer::new()),
        |i, rendered| judge(&cases[i], rendered, options),
        |i| {
            if progress {
                eprint!("\r\x1b[2K[{}/{}] {}", i + 1, cases.len(), cases[i].name);
                let _ = std::io::stderr().flush();
            }
        },
    );
    if progress {
        eprintln!();
    }
    let title = format!("halfway golden suite: {}", manifest.path.display());
    let report = golden::write_report(&options.report_dir, &title, &reports)?;
    Ok(SuiteSummary { cases: reports, report, llvmpipe_sampling: gpus.sampling() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gpu_that_cannot_be_made_gives_every_take_the_error_of_the_try_that_found_it() {
        // An adapter no machine has: takes at once may each try, but once one try has found
        // that none can be made, every take, on any thread, has that one error rather than a
        // try of its own.
        let options = GpuOptions::default().with_adapter(Some("no adapter is named this".into()));
        let pool = GpuPool::new(&options, 3);
        let errors: Vec<Arc<GpuError>> = std::thread::scope(|s| {
            let takes: Vec<_> = (0..3).map(|_| s.spawn(|| pool.take().err().expect("no adapter"))).collect();
            takes.into_iter().map(|t| t.join().unwrap()).collect()
        });
        let again = pool.take().err().expect("no adapter");
        assert!(errors.iter().all(|e| Arc::ptr_eq(e, &again)), "a take tried to make a renderer again: {again}");
        assert!(again.to_string().contains("no adapter is named this"), "{again}");
        assert_eq!(pool.sampling(), None);
    }
}
