//! The golden-image harness: manifests of cases run against goldens (`halfway golden`), and an
//! API for users' own test suites.
//!
//! This is where scenes, renderers and goldens meet; `golden` itself knows only frames and files.
//!
//! ```no_run
//! use halfway::golden::{Criteria, GPU_VS_REFERENCE_8BIT};
//! use halfway::harness::Goldens;
//! # fn main() -> Result<(), halfway::Error> {
//! let scene = halfway::load_gltf("assets/spheres.gltf", &Default::default())?.scene;
//! let view = halfway::View::new(scene.cameras[0].clone(), 160, 90);
//! let renderer = halfway::CpuRenderer::new();
//! // Fails with the verdict and the paths of the artifacts; HALFWAY_BLESS=1 writes the golden.
//! Goldens::new("tests/goldens").assert_render("spheres", &renderer, &scene, &view, &Criteria::new(GPU_VS_REFERENCE_8BIT));
//! # Ok(()) }
//! ```

mod manifest;
mod suite;

pub use manifest::{
    Backend, Case, CaseEntry, FormatName, IndexOrName, Manifest, ManifestFile, PresetName, ToleranceEntry,
    ToleranceFields, TonemapName, load_manifest, parse_manifest,
};
pub use suite::{SuiteOptions, SuiteSummary, run_suite};

use std::path::{Path, PathBuf};

use crate::golden::{self, Criteria, GoldenError, Outcome, evaluate, read_golden_for, write_golden};
use crate::output::OutputError;
use crate::{Frame, Renderer, Scene, View, write_png};

/// A suite that could not run at all.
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
    /// A file or folder could not be written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// A folder of goldens for a test suite of one's own.
#[derive(Clone, Debug)]
pub struct Goldens {
    dir: PathBuf,
    out: PathBuf,
    bless: bool,
}

/// What [`Goldens::check`] found.
#[derive(Debug)]
#[non_exhaustive]
pub enum Check {
    /// The frame matched its golden.
    Matched(Outcome),
    /// It did not match, or there was no golden, and it was written as the golden (blessing was
    /// requested). `outcome` is the comparison with the old golden, `None` where there was none.
    Blessed {
        /// The comparison against the golden it replaced.
        outcome: Option<Outcome>,
        /// The golden written.
        golden: PathBuf,
    },
    /// It did not; the artifacts are in `artifacts`.
    Mismatched {
        /// The figures.
        outcome: Outcome,
        /// actual, expected and difference PNGs.
        artifacts: Vec<PathBuf>,
    },
    /// There was no golden; the candidate is at `candidate`.
    Missing {
        /// The frame, written for review.
        candidate: PathBuf,
    },
}

impl Goldens {
    /// Goldens in `dir` (`<name>.png`); artifacts in `$HALFWAY_GOLDEN_OUT` or
    /// `target/halfway-golden`; blessing as [`golden::bless_requested`] decides (`HALFWAY_BLESS=1`,
    /// never in CI).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        let out = std::env::var_os("HALFWAY_GOLDEN_OUT")
            .map_or_else(|| PathBuf::from("target/halfway-golden"), PathBuf::from);
        Goldens { dir: dir.into(), out, bless: golden::bless_requested(false) }
    }

    /// The same, with artifacts in `out` and blessing as `bless` says.
    pub fn with(dir: impl Into<PathBuf>, out: impl Into<PathBuf>, bless: bool) -> Self {
        Goldens { dir: dir.into(), out: out.into(), bless }
    }

    /// The golden file of `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{name}.png"))
    }

    fn artifact(&self, name: &str, kind: &str, frame: &Frame) -> Result<PathBuf, GoldenError> {
        std::fs::create_dir_all(&self.out).map_err(|source| OutputError::Io { path: self.out.clone(), source })?;
        let path = self.out.join(format!("{name}-{kind}.png"));
        write_png(frame, &path, frame.color.format())?;
        Ok(path)
    }

    /// Holds `frame` to the golden `name`.
    pub fn check(&self, name: &str, frame: &Frame, criteria: &Criteria) -> Result<Check, GoldenError> {
        let path = self.path(name);
        match read_golden_for(&path, frame) {
            Ok(expected) => {
                let outcome = evaluate(frame, &expected, criteria)
                    .map_err(|source| GoldenError::Compare { path: path.clone(), source })?;
                if outcome.passed {
                    return Ok(Check::Matched(outcome));
                }
                if self.bless {
                    write_golden(&path, frame)?;
                    return Ok(Check::Blessed { outcome: Some(outcome), golden: path });
                }
                let heat = Frame {
                    color: crate::Color::Srgb8(golden::heatmap(frame, &expected)),
                    depth: None,
                    ..expected.clone()
                };
                let artifacts = vec![
                    self.artifact(name, "actual", frame)?,
                    self.artifact(name, "expected", &expected)?,
                    self.artifact(name, "diff", &heat)?,
                ];
                Ok(Check::Mismatched { outcome, artifacts })
            }
            Err(GoldenError::Missing(_)) if self.bless => {
                write_golden(&path, frame)?;
                Ok(Check::Blessed { outcome: None, golden: path })
            }
            Err(GoldenError::Missing(_)) => Ok(Check::Missing { candidate: self.artifact(name, "new", frame)? }),
            Err(e) => Err(e),
        }
    }

    /// [`Goldens::check`], panicking with the verdict and the artifacts' paths unless it matched.
    #[track_caller]
    pub fn assert(&self, name: &str, frame: &Frame, criteria: &Criteria) {
        match self.check(name, frame, criteria) {
            Ok(Check::Matched(_)) => {}
            Ok(Check::Blessed { golden, .. }) => eprintln!("golden \"{name}\": blessed {}", golden.display()),
            Ok(Check::Mismatched { outcome, artifacts }) => {
                let paths: Vec<String> = artifacts.iter().map(|p| p.display().to_string()).collect();
                panic!(
                    "golden \"{name}\": {}\n  artifacts: {}\n  bless with HALFWAY_BLESS=1",
                    outcome.verdict(),
                    paths.join(", ")
                );
            }
            Ok(Check::Missing { candidate }) => {
                panic!(
                    "golden \"{name}\": {} does not exist; the candidate is {} (bless with HALFWAY_BLESS=1)",
                    self.path(name).display(),
                    candidate.display()
                )
            }
            Err(e) => panic!("golden \"{name}\": {e}"),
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
        criteria: &Criteria,
    ) {
        let frame = renderer
            .prepare(scene)
            .and_then(|p| renderer.render(&p, view))
            .unwrap_or_else(|e| panic!("golden \"{name}\": rendering failed: {e}"));
        self.assert(name, &frame, criteria);
    }

    /// The folder of goldens.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}
