//! The golden-image harness: manifests of cases run against goldens (`halfway golden`), and an
//! API for users' own test suites.
//!
//! This is where scenes, renderers and goldens meet; `golden` itself knows only frames and files.
//!
//! ```no_run
//! use halfway::golden::GPU_VS_REFERENCE_8BIT;
//! use halfway::harness::Goldens;
//! # fn main() -> Result<(), halfway::Error> {
//! let scene = halfway::load_gltf("assets/spheres.gltf", &Default::default())?.scene;
//! let view = halfway::View::new(scene.cameras[0].clone(), 160, 90);
//! let renderer = halfway::CpuRenderer::new();
//! // Fails with the verdict and the paths of the artifacts; HALFWAY_BLESS=1 writes the golden.
//! Goldens::new("tests/goldens").assert_render("spheres", &renderer, &scene, &view, &GPU_VS_REFERENCE_8BIT);
//! # Ok(()) }
//! ```
//!
//! # The manifest
//!
//! A suite is a JSON file (this section is its one reference; docs/golden.md links here). Scenes and
//! goldens are paths relative to the manifest's folder, goldens PNG files:
//!
//! ```
//! # use std::path::Path;
//! let text = r#"{
//!   "defaults": {"size": [160, 160], "backend": "gpu", "tolerance": "gpu-vs-reference"},
//!   "cases": [
//!     {"name": "spheres", "scene": "../../assets/spheres.gltf", "camera": "front", "size": [192, 108]},
//!     {"name": "box", "scene": "box.glb", "tolerance": {"threshold": 2, "budget_pixels": 5, "flip_mean": 0.01}},
//!     {"name": "off-center", "scene": "box.glb", "intrinsics": {"K": [[200, 0, 60], [0, 180, 70], [0, 0, 1]]}}
//!   ]
//! }"#;
//! let manifest = halfway::harness::parse_manifest(text, Path::new("tests/golden/suite.json"))?;
//! assert_eq!(manifest.cases[1].size, (160, 160));
//! assert_eq!(manifest.cases[1].tolerance.threshold, 2.0);
//! let k = halfway::Projection::Intrinsics {
//!     fx: 200.0, fy: 180.0, cx: 60.0, cy: 70.0, width: 160, height: 160, znear: 0.01, zfar: None, distortion: None,
//! };
//! assert_eq!(manifest.cases[2].intrinsics, Some(k));
//! # Ok::<(), halfway::harness::HarnessError>(())
//! ```
//!
//! The top level holds `cases`, a list run in its order, and optionally `defaults`: any case key
//! but `name` and `golden`, for every case that does not state it. A case's keys:
//!
//! | key | value | default |
//! | --- | --- | --- |
//! | `name` | required, unique: one file name by [`check_file_name`]'s rule (letters and digits of any script, spaces, `. _ - + , = @ ( ) [ ] ' &`; not `.`, `..`, nor starting with `.`), since it names the golden and the report's folder | |
//! | `scene` | required: the glTF file | |
//! | `scene_name` | the glTF scene in the file, by index (`0` or `"0"`) or name | the file's default scene |
//! | `camera` | the camera, by index or name | the file's first, else one that frames the scene ([`crate::View::resolve`]) |
//! | `intrinsics` | `{"K": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]}` or `{"fx", "fy", "cx", "cy"}` in pixels, with `width`, `height` (the size they are stated for; default the case's `size`, whose aspect it must have), `znear` (default [`crate::ZNEAR`], 0.01), `zfar` (default infinite), and a lens's `camera_model` and `k1`..`k4`, `p1`, `p2` ([`crate::Distortion::from_coefficients`]): a [`crate::Projection::Intrinsics`] instead of the camera's projection, its placement kept | the camera's projection |
//! | `animation` | the animation to pose the scene with: an index or name, `"all"` (every animation at once) or `"none"` (the rest pose) | the file's first |
//! | `time` | the time in the animation, seconds (finite) | 0 |
//! | `size` | `[width, height]`, each at least 1 | `[256, 256]` |
//! | `backend` | `"gpu"` or `"cpu"` | `"gpu"` |
//! | `second_opinion` | also render on the other backend and compare the two with the verification tolerance ([`golden::gpu_vs_reference_sampled`]); a case whose renderers disagree fails, and is never blessed | false |
//! | `format` | `"srgb8"` or `"linear8"` | `"srgb8"` |
//! | `ambient` | `[r, g, b]`: I_La instead of the file's (finite) | the file's |
//! | `background` | `[r, g, b, a]`, linear (finite) | transparent black |
//! | `exposure` | exposure in EV (finite) | 0 |
//! | `samples` | samples per pixel, 1 or 4 | 1 |
//! | `point_size`, `line_width` | a point's side and a segment's width in pixels, in (0, 1024] | 1 |
//! | `tonemap` | `"none"`, `"aces"` or `"khronos-neutral"` | `"none"` |
//! | `headlight` | add the default headlight where the scene has no light | true |
//! | `shadows` | the lights that cast shadows, in `halfway render --shadows`'s words: `"all"`, kinds (`"directional,spot"`), light indices (`"0,2"`) or `"none"`; or an object `{"lights": …, "map_size": texels, "filter": K, "bias": [c, s, n]}` ([`crate::Shadows`]; indices are checked against the case's lights when it renders) | `"none"` |
//! | `floor` | put a floor under the scene ([`crate::defaults::add_floor`]); the default camera frames the scene without it | false |
//! | `tolerance` | what the frame must satisfy against its golden: a preset's name or an object (below) | `"exact"` |
//! | `golden` | the golden PNG; not allowed in `defaults` | `<name>.png` |
//! | `optional` | skip the case (rather than fail) when its scene file is absent | false |
//! | `note` | free text for the reader of the manifest | |
//!
//! A tolerance preset is `"exact"` ([`Tolerance::EXACT`](golden::Tolerance::EXACT)),
//! `"same-renderer"` ([`golden::SAME_RENDERER_8BIT`], a renderer against its own golden),
//! `"gpu-vs-reference"` ([`golden::GPU_VS_REFERENCE_8BIT`], the verification suite's) or
//! `"textured"` ([`golden::GPU_VS_REFERENCE_TEXTURED_8BIT`]). An object starts from `preset`
//! (default `"exact"`) and changes the figures it states ([`golden::Tolerance`] says what each
//! means):
//!
//! | key | value |
//! | --- | --- |
//! | `preset` | the preset to start from |
//! | `threshold` | the largest difference per channel, in levels (>= 0) |
//! | `relative` | the difference allowed relative to the value (>= 0) |
//! | `neighborhood` (or `neighbourhood`) | how far (in pixels, at most [`MAX_NEIGHBORHOOD`](golden::Tolerance::MAX_NEIGHBORHOOD)) an edge pixel may look for a match |
//! | `edge_contrast` | the contrast (levels) that makes a pixel an edge pixel (>= 0) |
//! | `depth` | the largest depth difference (>= 0) |
//! | `mean` | the largest mean error, in levels (>= 0) |
//! | `budget` | the fraction of pixels that may fail, 0 to 1 |
//! | `budget_pixels` | the number of pixels that may fail (instead of `budget`; not both) |
//! | `psnr` | the lowest PSNR allowed, dB (>= 0) |
//! | `flip_mean` | the largest FLIP mean (>= 0) |
//! | `flip_percentile` | `[p, v]`: the FLIP value at percentile p (0 to 1) at most v (>= 0) |
//! | `masks` | `[[x0, y0, x1, y1], …]`: regions every metric ignores (x0 < x1, y0 < y1) |
//!
//! Unknown keys are errors (a misspelt key must not silently mean its default), and so are values
//! out of range; each error names the manifest, the case and the key. [`load_manifest`] reads and
//! checks a file and resolves each case, with the defaults, into a [`Case`].

mod manifest;
mod stages;
mod suite;

pub use manifest::{Backend, Case, Manifest, load_manifest, parse_manifest};
pub use suite::{CaseError, DEFAULT_RENDER_WORKERS, SuiteOptions, SuiteSummary, run_suite};

use std::path::{Path, PathBuf};

use crate::file_name::{FileNameError, check_file_name};
use crate::frame::Frame;
use crate::golden::{self, Artifacts, Bless, GoldenError, Outcome, Tolerance};
use crate::output::OutputError;
use crate::render::{Renderer, View};
use crate::scene::Scene;

/// What the harness fails with: a manifest it cannot use, or a lower stage (a golden, an output)
/// that failed for the suite as a whole. (A case's own failures are in its report, not errors.)
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HarnessError {
    /// The manifest is unreadable or ill-formed.
    #[error("{}: {problem}", path.display())]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// A lower stage failed: a golden could not be read, compared or written, or the report or
    /// an artifact could not be written.
    #[error(transparent)]
    Stage(#[from] crate::error::Error),
    /// A golden's name cannot name its files ([`check_file_name`]).
    #[error("golden {0}")]
    Name(#[from] FileNameError),
}

impl From<GoldenError> for HarnessError {
    fn from(e: GoldenError) -> Self {
        HarnessError::Stage(e.into())
    }
}

impl From<OutputError> for HarnessError {
    fn from(e: OutputError) -> Self {
        HarnessError::Stage(e.into())
    }
}

/// A folder of goldens for a test suite of one's own.
#[derive(Clone, Debug)]
pub struct Goldens {
    dir: PathBuf,
    out: PathBuf,
    bless: Bless,
}

/// What [`Goldens::check`] found and did, with the files it left for review.
#[derive(Debug)]
#[non_exhaustive]
pub struct Check {
    /// The one decision's outcome ([`golden::check`]).
    pub outcome: Outcome,
    /// The artifacts written ([`golden::Artifacts`]): none for a frame that passed or was
    /// blessed; the frame (the candidate) for a missing or unusable golden; the frame, the golden
    /// and the heatmap for a failing one.
    pub artifacts: Vec<PathBuf>,
}

impl Goldens {
    /// Goldens in `dir` (`<name>.png`); artifacts in `$HALFWAY_GOLDEN_OUT` or
    /// `target/halfway-golden`; blessing as [`Bless::requested`] decides (`HALFWAY_BLESS=1`,
    /// never in CI).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        let out = std::env::var_os("HALFWAY_GOLDEN_OUT")
            .map_or_else(|| PathBuf::from("target/halfway-golden"), PathBuf::from);
        Goldens { dir: dir.into(), out, bless: Bless::requested(false) }
    }

    /// The same, with artifacts in `out` and blessing as `bless` says.
    pub fn with(dir: impl Into<PathBuf>, out: impl Into<PathBuf>, bless: Bless) -> Self {
        Goldens { dir: dir.into(), out: out.into(), bless }
    }

    /// The golden file of `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{name}.png"))
    }

    /// Holds `frame` to the golden `name`, which names its files and so must be one file name
    /// ([`check_file_name`]; [`HarnessError::Name`] where it is not, before
    /// anything is read or written).
    pub fn check(&self, name: &str, frame: &Frame, tolerance: &Tolerance) -> Result<Check, HarnessError> {
        check_file_name(name)?;
        let checked = golden::check(&self.path(name), frame, tolerance, self.bless)?;
        let artifacts = Artifacts::new(&self.out, name);
        let artifacts = match &checked.outcome {
            Outcome::Passed(_) | Outcome::Blessed { .. } => Vec::new(),
            _ => artifacts.write(frame, checked.expected.as_ref())?,
        };
        Ok(Check { outcome: checked.outcome, artifacts })
    }

    /// [`Goldens::check`], panicking with the verdict and the artifacts' paths unless it matched.
    #[track_caller]
    pub fn assert(&self, name: &str, frame: &Frame, tolerance: &Tolerance) {
        let Check { outcome, artifacts } = match self.check(name, frame, tolerance) {
            Ok(check) => check,
            Err(e) => panic!("golden \"{name}\": {e}"),
        };
        let paths: Vec<String> = artifacts.iter().map(|p| p.display().to_string()).collect();
        match outcome {
            Outcome::Passed(_) => {}
            Outcome::Blessed { golden, .. } => eprintln!("golden \"{name}\": blessed {}", golden.display()),
            Outcome::Failed(report) => {
                panic!("golden \"{name}\": {report}\n  artifacts: {}\n  bless with HALFWAY_BLESS=1", paths.join(", "));
            }
            Outcome::Missing => panic!(
                "golden \"{name}\": {} does not exist; the candidate is {} (bless with HALFWAY_BLESS=1)",
                self.path(name).display(),
                paths.join(", ")
            ),
            Outcome::Unusable(e) => {
                panic!("golden \"{name}\": {e}; the frame is {} (bless with HALFWAY_BLESS=1)", paths.join(", "))
            }
        }
    }

    /// Renders `view` of `scene` with `renderer` and asserts it matches the golden `name`.
    #[track_caller]
    pub fn assert_render<R: Renderer>(
        &self,
        name: &str,
        renderer: &R,
        scene: &Scene,
        view: &View,
        tolerance: &Tolerance,
    ) {
        let frame = renderer
            .prepare(scene)
            .and_then(|p| renderer.render(&p, view))
            .unwrap_or_else(|e| panic!("golden \"{name}\": rendering failed: {e}"));
        self.assert(name, &frame, tolerance);
    }

    /// The folder of goldens.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}
