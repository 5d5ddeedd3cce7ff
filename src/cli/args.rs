//! The command line, as clap sees it. Raw options only: `render.rs` turns them into a job.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;
use halfway::{Api, Preset};

use super::values::{self, LightArg};

/// halfway: render glTF 2.0 scenes with the Blinn-Phong model, headless, on any GPU or on lavapipe.
#[derive(Debug, Parser)]
#[command(name = "halfway", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render glTF scenes (.gltf or .glb) to PNG or OpenEXR: one picture, or a batch of many
    /// scenes and views in one process, with AOVs and camera sidecars.
    Render(Box<RenderArgs>),
    /// Show one pixel's shading term by term: the surface hit (instance, material, P, N, V,
    /// depth), then k_e, k_a·I_La and, per light, N·L, B, the falloff and spot factors, the
    /// diffuse and specular shares, and their sum next to the rendered value.
    Probe(Box<ProbeArgs>),
    /// List the graphics adapters, best first and numbered from 0 (the first is the default
    /// choice; --adapter-index N takes the N-th).
    Adapters(AdapterArgs),
    /// Show what was imported from a glTF file: nodes, meshes, triangles, materials with their
    /// Blinn-Phong coefficients, textures, lights, cameras and warnings.
    Info(InfoArgs),
    /// Run a golden-image suite (a JSON manifest); exit 1 if any case fails, 2 on errors.
    Golden(GoldenArgs),
    /// Compare two PNG images; exit 0 within the tolerance, 1 beyond it, 2 on errors.
    Compare(CompareArgs),
}

#[derive(Debug, Args)]
pub struct ProbeArgs {
    /// The glTF file (.gltf or .glb).
    #[arg(value_name = "SCENE")]
    pub file: PathBuf,
    /// The pixel, X,Y from the top-left corner (0-based).
    #[arg(long, value_name = "X,Y", value_parser = values::pixel)]
    pub pixel: (u32, u32),
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub options: SceneOptions,
}

#[derive(Debug, Args)]
pub struct GoldenArgs {
    /// The manifest (JSON); goldens are PNG files beside it.
    #[arg(value_name = "MANIFEST")]
    pub manifest: PathBuf,
    /// Where to write the HTML report and the artifacts [default: target/halfway-golden/<manifest name>].
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Write the frames of failing and missing cases as their new goldens (atomically), and only those.
    #[arg(long)]
    pub bless: bool,
    #[command(flatten)]
    pub adapter: AdapterChoice,
    /// No progress line and no per-case lines, only the summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// How many cases render at once, each on a GPU device of its own [default: 2, or 1 on one core].
    #[arg(short, long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=64))]
    pub jobs: Option<u32>,
}

/// The metrics and their tolerances (the same as a manifest's `tolerance`).
#[derive(Debug, Args)]
pub struct ToleranceArgs {
    /// The largest difference allowed per channel, in levels.
    #[arg(long, default_value_t = 1.0)]
    pub threshold: f32,
    /// How far an edge pixel may look for a matching neighbor (0: exact positions).
    #[arg(long, default_value_t = 1, alias = "neighbourhood",
          value_parser = clap::value_parser!(u32).range(0..=halfway::golden::Tolerance::MAX_NEIGHBORHOOD as i64))]
    pub neighborhood: u32,
    /// The contrast, in levels, that makes a pixel an edge pixel of the expected image.
    #[arg(long, default_value_t = 16.0)]
    pub edge_contrast: f32,
    /// The fraction of pixels that may fail.
    #[arg(long, default_value_t = 0.0)]
    pub budget: f64,
    /// The number of pixels that may fail (instead of --budget).
    #[arg(long, value_name = "N")]
    pub budget_pixels: Option<usize>,
    /// The largest mean error allowed, in levels.
    #[arg(long, value_name = "LEVELS")]
    pub mean: Option<f32>,
    /// The lowest PSNR allowed, in dB.
    #[arg(long, value_name = "DB")]
    pub psnr: Option<f64>,
    /// The largest FLIP mean allowed (0 to 1).
    #[arg(long, value_name = "V")]
    pub flip_mean: Option<f32>,
    /// The largest FLIP value allowed at a percentile, as P:V (e.g. 0.99:0.1).
    #[arg(long, value_name = "P:V", value_parser = values::flip_percentile)]
    pub flip_percentile: Option<(f32, f32)>,
    /// A region to ignore, X0,Y0,X1,Y1 in pixels (repeatable).
    #[arg(long = "mask", value_name = "X0,Y0,X1,Y1", value_parser = values::mask)]
    pub masks: Vec<halfway::golden::Mask>,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The image under test.
    #[arg(value_name = "ACTUAL.png")]
    pub actual: PathBuf,
    /// The expected image.
    #[arg(value_name = "EXPECTED.png")]
    pub expected: PathBuf,
    #[command(flatten)]
    pub tolerance: ToleranceArgs,
    /// Write the difference heatmap here.
    #[arg(long, value_name = "OUT.png")]
    pub diff: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The glTF file (.gltf or .glb).
    #[arg(value_name = "SCENE")]
    pub file: PathBuf,
    /// The glTF scene to describe, by index or name [default: the file's default scene].
    #[arg(long, value_name = "N|NAME")]
    pub scene: Option<String>,
    /// Let the file's URIs reach files outside its own folder.
    #[arg(long)]
    pub allow_outside: bool,
    /// The largest texture side kept (see `halfway render --help`).
    #[arg(long, value_name = "TEXELS", default_value_t = halfway::ImportOptions::MAX_TEXTURE_SIZE,
          value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub max_texture_size: u32,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also say where the import's time went: reading, buffers, decompression, images,
    /// transcodes, mips, tangents and the rest, each as its work summed across threads, beside
    /// the wall time.
    #[arg(long)]
    pub timing: bool,
}

/// Which adapter to use.
#[derive(Debug, Args)]
pub struct AdapterChoice {
    /// Use the adapter whose name contains NAME (case-insensitive); see `halfway adapters`.
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Use the N-th adapter of `halfway adapters` (with the same --api), from 0: the way to
    /// choose among identical GPUs, whose names are alike.
    #[arg(long, value_name = "N", conflicts_with = "adapter")]
    pub adapter_index: Option<usize>,
    /// Only consider adapters of this graphics API.
    #[arg(long, value_enum)]
    pub api: Option<ApiArg>,
    /// Keep no compiled shaders on disk, read none: neither halfway's pipeline cache
    /// ($XDG_CACHE_HOME/halfway, else ~/.cache/halfway) nor Mesa's shader cache
    /// (MESA_SHADER_CACHE_DISABLE). Every process then compiles its shaders anew.
    #[arg(long)]
    pub no_cache: bool,
}

impl AdapterChoice {
    /// The library's options for this choice.
    pub fn options(&self) -> halfway::GpuOptions {
        let cache = if self.no_cache { halfway::PipelineCache::Off } else { halfway::PipelineCache::Default };
        halfway::GpuOptions::default()
            .with_adapter(self.adapter.clone())
            .with_adapter_index(self.adapter_index)
            .with_api(self.api.map(Into::into))
            .with_cache(cache)
    }
}

/// The most samples a `render` draws of one scene and still compiles its shaders for speed of
/// compiling ([`Command::few_samples_per_shader`]): four 1024² views at 4 samples.
pub const FEW_SAMPLES: u64 = 1 << 24;

impl Command {
    /// The adapter options of a command that renders on the GPU.
    pub fn adapter(&self) -> Option<&AdapterChoice> {
        match self {
            Command::Render(args) => Some(&args.options.adapter),
            Command::Probe(args) => Some(&args.options.adapter),
            Command::Golden(args) => Some(&args.adapter),
            Command::Adapters(_) | Command::Info(_) | Command::Compare(_) => None,
        }
    }

    /// Whether the command draws so few samples with each compiled shader that compiling it
    /// fast matters more than running it fast: llvmpipe then compiles without LLVM's
    /// optimization passes (`main` sets `GALLIVM_PERF=nopt`), which draws the same bits.
    ///
    /// - `golden` and `probe`: one frame of each scene.
    /// - `render`: where each scene's views hold at most [`FEW_SAMPLES`] samples together
    ///   (`--views` times the size times `--samples`: one view of 2048² at 4 samples, or four
    ///   of the default 1024²). A batch of files, one view each, is the case this is for: each
    ///   new model's textures are new shader variants to compile.
    /// - Not a `--cameras` file (its views are counted only once it is read) and not
    ///   `adapters`, `info` or `compare`, which start no driver.
    ///
    /// Not counted: the per-object passes of amodal masks (`--aov amodal`, BOP), which draw the
    /// instance id, the cheapest shader; and files of one structure in a batch, which share
    /// generic pipelines (the 25 textured samples' batch, caches warm, took the same time either
    /// way). llvmpipe keeps the two ways' compiled code apart in its disk cache (its cache's name
    /// hashes `GALLIVM_PERF`), so neither finds what the other compiled.
    ///
    /// Measured on lavapipe, 2 cores (`docs/performance.md`): a never-compiled one-view render of
    /// DamagedHelmet at 1024² takes 0.53–0.61 s this way against 0.72–0.83, and 25 textured
    /// models at 512² without caches 112 ms each against 222–244; with every shader already in
    /// the driver's disk cache the two are the same. Each frame drawn costs more (a 1024²
    /// 4-sample frame of DamagedHelmet 85 ms against 74), so many views keep the optimizations.
    pub fn few_samples_per_shader(&self) -> bool {
        match self {
            Command::Golden(_) | Command::Probe(_) => true,
            Command::Render(args) if args.cameras.is_some() => false,
            Command::Render(args) => {
                let (w, h) = args.options.size.unwrap_or((1024, 1024));
                let views = u64::from(args.views.unwrap_or(1));
                let samples =
                    [w, h, args.options.samples].into_iter().fold(views, |n, k| n.saturating_mul(u64::from(k)));
                samples <= FEW_SAMPLES
            }
            Command::Adapters(_) | Command::Info(_) | Command::Compare(_) => false,
        }
    }

    /// Whether the command draws shadow maps: `render` and `probe` with `--shadows`. (A golden
    /// manifest's cases may ask too; a suite is not started again for them.)
    pub fn draws_shadow_maps(&self) -> bool {
        match self {
            Command::Render(args) => args.options.shadows.is_some(),
            Command::Probe(args) => args.options.shadows.is_some(),
            _ => false,
        }
    }
}

#[derive(Debug, Args)]
pub struct AdapterArgs {
    /// Only list adapters of this graphics API.
    #[arg(long, value_enum)]
    pub api: Option<ApiArg>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ApiArg {
    Vulkan,
    Gl,
    Metal,
    Dx12,
}

impl From<ApiArg> for Api {
    fn from(a: ApiArg) -> Api {
        match a {
            ApiArg::Vulkan => Api::Vulkan,
            ApiArg::Gl => Api::Gl,
            ApiArg::Metal => Api::Metal,
            ApiArg::Dx12 => Api::Dx12,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// wgpu on a GPU, or on lavapipe where there is none.
    Gpu,
    /// The CPU reference renderer (no graphics driver needed).
    Cpu,
}

fn samples(s: &str) -> Result<u32, String> {
    match s {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err(format!("'{s}': halfway takes 1 or 4 samples per pixel")),
    }
}

fn pixels(s: &str) -> Result<f32, String> {
    let max = halfway::MAX_PRIMITIVE_PIXELS;
    match s.parse::<f32>() {
        Ok(px) if px > 0.0 && px <= max => Ok(px),
        _ => Err(format!("'{s}': a size in pixels, more than 0 and at most {max}")),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TonemapArg {
    /// No tone map: 8-bit outputs clamp to [0, 1].
    None,
    /// ACES filmic, Narkowicz's fit.
    Aces,
    /// Khronos PBR Neutral.
    KhronosNeutral,
}

impl From<TonemapArg> for halfway::Tonemap {
    fn from(t: TonemapArg) -> halfway::Tonemap {
        match t {
            TonemapArg::None => halfway::Tonemap::None,
            TonemapArg::Aces => halfway::Tonemap::Aces,
            TonemapArg::KhronosNeutral => halfway::Tonemap::KhronosNeutral,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SpecularArg {
    /// Blinn-Phong: (N·H)^n_s.
    Blinn,
    /// Phong: (R·V)^n_s.
    Phong,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The glTF files (.gltf with its buffers beside it, or .glb); `@LIST.txt` reads more paths
    /// from a file, one per line (blank lines and lines starting with # skipped; relative paths
    /// are relative to the list's folder).
    #[arg(value_name = "SCENE", required = true)]
    pub files: Vec<String>,

    /// The file to write, .png (8-bit) or .exr (linear float, OpenEXR); for a batch, a pattern
    /// with {scene} (the file's stem), {view} (the view's number; {view:03} pads it to 3
    /// digits) and {camera} (the --cameras entry's name, or --camera's value), e.g.
    /// out/{scene}_{view:03}.png. Only the pattern places files in folders: {scene} and {camera}
    /// must each be one file name (letters and digits of any script, spaces and
    /// . _ - + , = @ ( ) [ ] ' &, not starting with '.' nor ending with '.' or a space, not a
    /// Windows device name such as CON or NUL, at most 255 bytes), else the batch stops before
    /// any job, naming the entry. Written to a temporary file first and renamed, so a failed
    /// render never leaves a half-written or clobbered file, and an existing one is complete.
    #[arg(short, long, value_name = "OUT.png|OUT.exr|PATTERN")]
    pub output: String,

    /// A turntable of N views about the framing target, at the elevation of --orbit (first view
    /// at its azimuth, then every 360/N degrees to the right).
    #[arg(long, value_name = "N", conflicts_with_all = ["camera", "cameras"],
          value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub views: Option<u32>,

    /// A JSON file of cameras, one view each (see docs/cli.md, "Batches and shards": eye, target, up, yfov or
    /// ymag, znear, zfar, or a world_from_camera matrix).
    #[arg(long, value_name = "FILE.json", conflicts_with_all = ["camera", "orbit"])]
    pub cameras: Option<PathBuf>,

    /// Also write these AOVs beside each picture, as <stem>.<name>.exr: depth, normal,
    /// position, instance, material, emissive, ambient, diffuse, specular, shadow (with
    /// --shadows), flow, backward_flow, distance (radial, where depth is planar z), and from the
    /// labels' objects amodal (each object's whole mask, a channel per object) and class (the
    /// category id per pixel), comma-separated, or `all` (all but amodal and class). The flows go to the next and
    /// the previous moment: the animation --flow-dt later or earlier, the next or previous view's
    /// camera in a batch.
    #[arg(long, value_name = "NAME,...", value_parser = values::aovs)]
    pub aov: Option<values::AovList>,

    /// Also write the batch as a dataset in the format its users load (repeat for several):
    /// bop:DIR (a BOP scene folder per input file, DIR/000000/...), coco:FILE.json (COCO
    /// instances of every view), nerf:DIR (DIR/transforms.json of one scene's views). Objects
    /// are the labelled instances (--labels, or glTF extras "category"; see docs/datasets.md).
    /// Every job of the batch renders (a dataset is written whole, so none is skipped).
    #[arg(long, value_name = "FORMAT:PATH", value_parser = super::dataset::dataset_arg)]
    pub dataset: Vec<super::dataset::DatasetArg>,

    /// Class labels: a JSON list of rules giving instances, by node or mesh name (globs), a
    /// category id and name, and making a node's instances one object (docs/datasets.md,
    /// "Labels").
    #[arg(long, value_name = "FILE.json")]
    pub labels: Option<PathBuf>,

    /// --dataset bop's depth unit (BOP's depth_scale): depth PNGs hold the depth in units of MM
    /// millimetres.
    #[arg(long, value_name = "MM", default_value_t = 1.0)]
    pub depth_scale: f64,

    /// Also write <stem>.json beside each picture: the image size, projection, intrinsics in
    /// pixels, world_from_camera and camera_from_world, the scene file, scene and time.
    #[arg(long)]
    pub sidecar: bool,

    /// With --sidecar, also list every instance in it as "objects": its visible pixel count and
    /// 2D box (from the instance AOV, an extra pass unless --aov instance draws it), its
    /// world-space bounds, their 8 corners projected to pixels, and whether the image border
    /// cuts it (see docs/datasets.md, "Objects").
    #[arg(long, requires = "sidecar")]
    pub objects: bool,

    /// The time step of --aov flow and backward_flow in an animated scene: the next moment is
    /// --time + SECONDS, the previous --time − SECONDS [default: one frame at --fps].
    #[arg(long, value_name = "SECONDS", value_parser = values::positive_seconds, conflicts_with = "fps")]
    pub flow_dt: Option<f32>,

    /// The frame rate that sets the flows' time step, 1/FPS [default: 24].
    #[arg(long, value_name = "FPS", value_parser = values::fps)]
    pub fps: Option<f32>,

    /// Render jobs whose outputs already exist too (by default they are skipped, so a batch
    /// that stopped resumes where it was).
    #[arg(long)]
    pub force: bool,

    /// Append one JSON line per job to FILE: scene, view, outputs, camera, milliseconds, error.
    #[arg(long, value_name = "FILE.jsonl")]
    pub log: Option<PathBuf>,

    /// Render only the I-th of N parts of the job list (0-based), e.g. 3/8 from a Slurm array
    /// or a Kubernetes Indexed Job: the same parts on every machine, disjoint, covering every
    /// job once.
    #[arg(long, value_name = "I/N", value_parser = values::shard)]
    pub shard: Option<(u32, u32)>,

    #[command(flatten)]
    pub options: SceneOptions,
}

/// The options that shape a scene and its views: `halfway render`'s and `halfway probe`'s.
#[derive(Debug, Args)]
pub struct SceneOptions {
    /// Image size in pixels [default: 1024x1024, or 1024 on the longer side in the camera's aspect].
    #[arg(long, value_name = "WxH", value_parser = values::size)]
    pub size: Option<(u32, u32)>,

    /// The camera: an index into the file's cameras or a camera's name [default: the file's first
    /// camera; with none, one that frames the scene from the front-right and above].
    #[arg(long, value_name = "N|NAME", conflicts_with = "orbit")]
    pub camera: Option<String>,

    /// Frame the scene from this viewpoint instead of the file's camera: degrees about the
    /// vertical axis from the front (+Z, positive to the right) and above the horizon (within
    /// ±90); e.g. 0,0 is glTF's own front view, 90,0 the right side [default view: 35,25].
    #[arg(long, value_name = "AZIMUTH,ELEVATION", value_parser = values::orbit, allow_hyphen_values = true)]
    pub orbit: Option<halfway::defaults::Orbit>,

    /// The glTF scene to render, by index or name [default: the file's default scene].
    #[arg(long, value_name = "N|NAME")]
    pub scene: Option<String>,

    /// The animation to pose the scene with, by index or name; `all` for every animation at
    /// once (a file that animates each object on its own); `none` for the rest pose (skins and
    /// morph weights still apply) [default: the file's first animation].
    #[arg(long, value_name = "N|NAME|all|none")]
    pub animation: Option<String>,

    /// The time in the animation, seconds; before its first key the pose is the first key's,
    /// after its last the last's [default: 0].
    #[arg(long, value_name = "SECONDS", value_parser = values::time, allow_hyphen_values = true)]
    pub time: Option<f32>,

    /// The ambient intensity I_La, linear [default: the file's extras.blinn_phong.ambient, else 0.1,0.1,0.1 where the file has lights and 0.3,0.3,0.3 where it has none].
    #[arg(long, value_name = "R,G,B", value_parser = values::rgb)]
    pub ambient: Option<Vec3>,

    /// Use this specular model for every material [default: each material's own, Blinn-Phong unless stated].
    #[arg(long, value_enum)]
    pub specular: Option<SpecularArg>,

    /// Replace every material by one of the lecture's presets (metal, plastic, planet), in the given
    /// color or else in the material's own diffuse color (its specular color where that is black).
    #[arg(long, value_name = "PRESET[:R,G,B]", value_parser = values::material)]
    pub material: Option<(Preset, Option<Vec3>)>,

    /// Add a light (repeatable). With no light at all, a headlight is used.
    #[arg(long = "light", value_name = "SPEC", value_parser = values::light, long_help = values::LIGHT_SYNTAX)]
    pub lights: Vec<LightArg>,

    /// Drop the file's own lights, keeping only those given with --light (or the headlight).
    #[arg(long)]
    pub replace_lights: bool,

    /// Background color, linear, each component in [0, 1] [default: 0,0,0,0, transparent].
    #[arg(long, value_name = "R,G,B[,A]", value_parser = values::rgba)]
    pub background: Option<[f32; 4]>,

    /// Store linear values instead of sRGB-encoded ones.
    #[arg(long)]
    pub linear: bool,

    /// Exposure in EV: every surface's color is multiplied by 2^EV before the tone map and the
    /// output encoding (e.g. -2 brings a lamp four times too bright back into range).
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,

    /// Samples per pixel: 4 (multisampled antialiasing at Vulkan's standard positions) or 1.
    #[arg(long, value_name = "1|4", default_value_t = 4, value_parser = samples)]
    pub samples: u32,

    /// The side of a point's square (glTF POINTS), in pixels.
    #[arg(long, value_name = "PX", default_value_t = 1.0, value_parser = pixels)]
    pub point_size: f32,

    /// The width of a line segment's rectangle (glTF LINES, LINE_STRIP, LINE_LOOP), in pixels.
    #[arg(long, value_name = "PX", default_value_t = 1.0, value_parser = pixels)]
    pub line_width: f32,

    /// The tone map after the exposure: none (the lecture's clamp), aces (Narkowicz's ACES
    /// filmic fit) or khronos-neutral (Khronos PBR Neutral).
    #[arg(long, value_enum, default_value_t = TonemapArg::None)]
    pub tonemap: TonemapArg,

    /// Let the file's URIs reach files outside its own folder.
    #[arg(long)]
    pub allow_outside: bool,

    /// The largest texture side kept; larger images are downscaled (with a warning), and those
    /// more than twice as large are refused before decoding.
    #[arg(long, value_name = "TEXELS", default_value_t = halfway::ImportOptions::MAX_TEXTURE_SIZE,
          value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub max_texture_size: u32,

    /// Shadows, cast by these lights: `all`; the lights of some kinds (`directional`, `point`,
    /// `spot`, comma-separated); or lights by index (`0,2`) in the scene's lights — the file's in
    /// its order, then each --light in order (the headlight, where there are none, is light 0).
    /// Each casting light's term is scaled by its visibility V_j from a shadow map (docs/shading.md,
    /// "Shadows") [default: none, the lecture's model].
    #[arg(long, value_name = "all|KINDS|INDICES", value_parser = values::shadow_lights)]
    pub shadows: Option<halfway::ShadowLights>,

    /// The side of each shadow map, in texels, 1 to 8192 [default: 2048].
    #[arg(long, value_name = "TEXELS", requires = "shadows", value_parser = values::shadow_map_size)]
    pub shadow_map_size: Option<u32>,

    /// Percentage-closer filtering of the shadow maps: K × K bilinear comparisons one texel apart,
    /// 1 (the sharpest edge, about 2 texels soft) to 8 [default: 3].
    #[arg(long, value_name = "K", requires = "shadows", value_parser = values::shadow_filter)]
    pub shadow_filter: Option<u32>,

    /// The shadow bias, in texels of the map at the point, each 0 to 64: the point moves towards
    /// the light by C and along its normal by N·sin θ (θ between the normal and the light), and
    /// is compared S texels' worth of its own plane's depth slope nearer the light
    /// [default: 0.5,1,0.5].
    #[arg(long, value_name = "C,S,N", requires = "shadows", value_parser = values::shadow_bias)]
    pub shadow_bias: Option<halfway::ShadowBias>,

    /// Put a floor under the scene, for its shadows to fall on: a square of gray plastic facing
    /// up, 8 radii of the scene's bounds across, 1/1000 of a radius below their lowest point (see
    /// docs/cli.md, "Shadows"). The default camera frames the scene, not the floor.
    #[arg(long)]
    pub floor: bool,

    /// The renderer: the GPU pipeline (wgpu, on the chosen adapter) or the CPU reference.
    #[arg(long, value_enum, default_value_t = BackendArg::Gpu)]
    pub backend: BackendArg,

    #[command(flatten)]
    pub adapter: AdapterChoice,

    /// Print nothing but errors (no software-adapter note, no import warnings, no progress).
    #[arg(short, long)]
    pub quiet: bool,
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    fn few(args: &[&str]) -> bool {
        let cli = Cli::try_parse_from([&["halfway"], args].concat()).expect("the arguments parse");
        cli.command.few_samples_per_shader()
    }

    #[test]
    fn one_off_pictures_compile_fast_and_many_views_compile_well() {
        // One view: any size up to 2048² at 4 samples, or 4096² at 1.
        assert!(few(&["render", "a.gltf", "-o", "a.png"]));
        assert!(few(&["render", "a.gltf", "b.glb", "c.gltf", "-o", "{scene}.png", "--size", "512x512"]));
        assert!(few(&["render", "a.gltf", "-o", "a.png", "--size", "2048x2048"]));
        assert!(few(&["render", "a.gltf", "-o", "a.png", "--size", "4096x4096", "--samples", "1"]));
        assert!(!few(&["render", "a.gltf", "-o", "a.png", "--size", "4096x2048"]));
        // Views: four of the default size, sixteen of 512² are few; five and seventeen are not.
        assert!(few(&["render", "a.gltf", "-o", "{view}.png", "--views", "4"]));
        assert!(!few(&["render", "a.gltf", "-o", "{view}.png", "--views", "5"]));
        assert!(few(&["render", "a.gltf", "-o", "{view}.png", "--views", "16", "--size", "512x512"]));
        assert!(!few(&["render", "a.gltf", "-o", "{view}.png", "--views", "17", "--size", "512x512"]));
        // A cameras file's views are not counted before it is read.
        assert!(!few(&["render", "a.gltf", "-o", "{view}.png", "--cameras", "c.json"]));
        assert!(few(&["probe", "a.gltf", "--pixel", "3,4"]));
        assert!(few(&["golden", "m.json"]));
        assert!(!few(&["info", "a.gltf"]));
        assert!(!few(&["adapters"]));
        // No overflow: a size too large to render is many samples.
        let huge = ["render", "a.gltf", "-o", "{view}.png", "--views", "100000", "--size", "4000000000x4000000000"];
        assert!(!few(&huge));
    }
}
