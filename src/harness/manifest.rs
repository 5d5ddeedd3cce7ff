//! The golden suite's manifest: a JSON file listing cases, goldens as PNG files beside it.
//!
//! ```json
//! {
//!   "defaults": {"size": [160, 160], "backend": "gpu", "tolerance": "gpu-vs-reference"},
//!   "cases": [
//!     {"name": "spheres", "scene": "../../assets/spheres.gltf", "camera": "front", "size": [192, 108]},
//!     {"name": "box", "scene": "box.glb", "tolerance": {"threshold": 2, "budget_pixels": 5, "flip_mean": 0.01}}
//!   ]
//! }
//! ```
//!
//! The file's format is [`ManifestFile`], each case a [`CaseEntry`] and each tolerance a
//! [`ToleranceEntry`]: their fields are the keys, documented there. Unknown keys are errors (a
//! misspelt key must not silently mean its default). [`load_manifest`] checks the values and
//! resolves each entry, with the file's `defaults`, into a [`Case`].

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::ColorFormat;
use crate::golden::{self, Criteria, FlipCriteria, Mask, Tolerance};

use super::HarnessError;

/// Which renderer a case uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The GPU pipeline (`"gpu"`).
    Gpu,
    /// The CPU reference (`"cpu"`).
    Cpu,
}

/// One case of a suite, resolved from its [`CaseEntry`] and the file's defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// The case's name (and its golden's default file name).
    pub name: String,
    /// The glTF file.
    pub scene: PathBuf,
    /// The glTF scene in it, by index or name.
    pub scene_name: Option<String>,
    /// The camera, by index or name.
    pub camera: Option<String>,
    /// The animation, by index or name, `"all"` or `"none"` ([`crate::Motion::pose_by_key`]);
    /// `None` is the first.
    pub animation: Option<String>,
    /// The time in the animation, seconds.
    pub time: f32,
    /// Image size.
    pub size: (u32, u32),
    /// The renderer.
    pub backend: Backend,
    /// Also render on the other backend and hold it to the verification tolerance.
    pub second_opinion: bool,
    /// sRGB or linear 8-bit.
    pub format: ColorFormat,
    /// I_La instead of the file's.
    pub ambient: Option<Vec3>,
    /// Exposure, EV.
    pub exposure: f32,
    /// Samples per pixel.
    pub samples: u32,
    /// The tone map.
    pub tonemap: crate::Tonemap,
    /// Linear RGBA.
    pub background: [f32; 4],
    /// Add the default headlight where the scene has no light.
    pub headlight: bool,
    /// What the frame must satisfy against its golden.
    pub criteria: Criteria,
    /// The golden PNG.
    pub golden: PathBuf,
    /// Skip (rather than fail) when the scene file is absent.
    pub optional: bool,
}

/// A parsed manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// The manifest file.
    pub path: PathBuf,
    /// Its cases, in file order.
    pub cases: Vec<Case>,
}

/// The manifest file: `{"defaults": {…}, "cases": [{…}, …]}`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestFile {
    /// Any case key but `name` and `golden`, for every case that does not state it.
    #[serde(default)]
    pub defaults: CaseEntry,
    /// The cases, run in this order.
    pub cases: Vec<CaseEntry>,
}

/// A case as the file states it; every key is optional here, and [`load_manifest`] says which
/// are required.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseEntry {
    /// Required, unique: letters, digits, `.`, `_` and `-` (it names the golden and the report's
    /// folder).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Required: the glTF file, relative to the manifest.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// The glTF scene in the file, by index or name; default: the file's default scene.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene_name: Option<IndexOrName>,
    /// The camera, by index or name; default: the file's first, else one that frames the scene
    /// (`View::resolve`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<IndexOrName>,
    /// The animation to pose the scene with: an index or name, `"all"` (every animation at
    /// once) or `"none"` (the rest pose); default: the file's first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub animation: Option<IndexOrName>,
    /// The time in the animation, seconds; default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<f32>,
    /// `[width, height]`, each at least 1; default `[256, 256]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size: Option<[u32; 2]>,
    /// `"gpu"` (the default) or `"cpu"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub backend: Option<Backend>,
    /// Also render on the other backend and compare the two with the verification tolerance;
    /// a case whose renderers disagree fails, and is never blessed. Default false.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub second_opinion: Option<bool>,
    /// `"srgb8"` (the default) or `"linear8"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub format: Option<FormatName>,
    /// `[r, g, b]`: I_La instead of the file's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ambient: Option<[f32; 3]>,
    /// `[r, g, b, a]`, linear; default transparent black.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub background: Option<[f32; 4]>,
    /// Exposure in EV; default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exposure: Option<f32>,
    /// Samples per pixel, 1 (the default) or 4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<u32>,
    /// `"none"` (the default), `"aces"` or `"khronos-neutral"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tonemap: Option<TonemapName>,
    /// Add the default headlight where the scene has no light; default true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub headlight: Option<bool>,
    /// What the frame must satisfy against its golden; default `"exact"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceEntry>,
    /// The golden PNG, relative to the manifest; default `<name>.png`. Not allowed in
    /// `defaults`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub golden: Option<String>,
    /// Skip the case (rather than fail) when its scene file is absent; default false.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub optional: Option<bool>,
    /// Free text for the reader of the manifest.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// A scene or camera named by its index (`0` or `"0"`) or its name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum IndexOrName {
    /// An index.
    Index(u64),
    /// A name, or an index written as a string.
    Name(String),
}

impl IndexOrName {
    fn key(&self) -> String {
        match self {
            IndexOrName::Index(i) => i.to_string(),
            IndexOrName::Name(n) => n.clone(),
        }
    }
}

/// A case's tone map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TonemapName {
    /// `"none"`.
    None,
    /// `"aces"`.
    Aces,
    /// `"khronos-neutral"`.
    KhronosNeutral,
}

/// The stored format of a case's frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FormatName {
    /// sRGB-encoded 8-bit (`"srgb8"`).
    Srgb8,
    /// Linear 8-bit (`"linear8"`).
    Linear8,
}

/// A tolerance: a preset's name, or an object of [`ToleranceFields`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Value", into = "Value")]
pub enum ToleranceEntry {
    /// `"exact"`, `"gpu-vs-reference"` or `"textured"`.
    Preset(PresetName),
    /// An object that starts from a preset (`"exact"` unless it names one) and changes some
    /// figures.
    Fields(ToleranceFields),
}

/// The tolerances a manifest can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PresetName {
    /// `"exact"`: [`Tolerance::EXACT`].
    Exact,
    /// `"same-renderer"`: [`golden::SAME_RENDERER_8BIT`], a renderer against its own golden.
    SameRenderer,
    /// `"gpu-vs-reference"`: [`golden::GPU_VS_REFERENCE_8BIT`], the verification suite's.
    GpuVsReference,
    /// `"textured"`: [`golden::GPU_VS_REFERENCE_TEXTURED_8BIT`].
    Textured,
}

impl PresetName {
    fn tolerance(self) -> Tolerance {
        match self {
            PresetName::Exact => Tolerance::EXACT,
            PresetName::SameRenderer => golden::SAME_RENDERER_8BIT,
            PresetName::GpuVsReference => golden::GPU_VS_REFERENCE_8BIT,
            PresetName::Textured => golden::GPU_VS_REFERENCE_TEXTURED_8BIT,
        }
    }
}

/// A tolerance stated figure by figure (see [`Tolerance`] and [`Criteria`] for what each means).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToleranceFields {
    /// The preset to start from; default `"exact"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<PresetName>,
    /// Largest difference per channel, in levels (>= 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f32>,
    /// Allowed difference relative to the value (>= 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative: Option<f32>,
    /// How far (in pixels, at most [`Tolerance::MAX_NEIGHBORHOOD`]) an edge pixel may look for
    /// a match.
    #[serde(skip_serializing_if = "Option::is_none", alias = "neighbourhood")]
    pub neighborhood: Option<u32>,
    /// Contrast (levels) that makes a pixel an edge pixel.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edge_contrast: Option<f32>,
    /// Largest depth difference (>= 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<f32>,
    /// Largest mean error, in levels (>= 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean: Option<f32>,
    /// The fraction of pixels that may fail, 0 to 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget: Option<f64>,
    /// The number of pixels that may fail (instead of `budget`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_pixels: Option<usize>,
    /// The lowest PSNR allowed, dB.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psnr: Option<f64>,
    /// The largest FLIP mean (0 to 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flip_mean: Option<f32>,
    /// `[p, v]`: the FLIP value at percentile p (0 to 1) at most v.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flip_percentile: Option<[f32; 2]>,
    /// `[[x0, y0, x1, y1], …]`: regions every metric ignores (x0 < x1, y0 < y1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub masks: Option<Vec<[u32; 4]>>,
}

impl TryFrom<Value> for ToleranceEntry {
    type Error = String;
    fn try_from(value: Value) -> Result<Self, String> {
        match value {
            Value::String(name) => {
                serde_json::from_value(Value::String(name.clone())).map(ToleranceEntry::Preset).map_err(|_| {
                    format!("unknown tolerance preset \"{name}\" (exact, same-renderer, gpu-vs-reference, textured)")
                })
            }
            Value::Object(_) => {
                serde_json::from_value(value).map(ToleranceEntry::Fields).map_err(|e| format!("tolerance: {e}"))
            }
            other => Err(format!("\"tolerance\" must be a preset name or an object, got {other}")),
        }
    }
}

impl From<ToleranceEntry> for Value {
    fn from(entry: ToleranceEntry) -> Value {
        match entry {
            ToleranceEntry::Preset(p) => serde_json::to_value(p),
            ToleranceEntry::Fields(f) => serde_json::to_value(f),
        }
        .expect("tolerances serialize")
    }
}

impl ToleranceEntry {
    /// The criteria this entry states, its figures checked.
    fn criteria(&self) -> Result<Criteria, String> {
        let f = match self {
            ToleranceEntry::Preset(p) => return Ok(Criteria::new(p.tolerance())),
            ToleranceEntry::Fields(f) => f,
        };
        let non_negative = |key: &str, v: Option<f64>| match v {
            Some(x) if !(x.is_finite() && x >= 0.0) => {
                Err(format!("tolerance \"{key}\" must be a number >= 0, got {x}"))
            }
            _ => Ok(v),
        };
        let mut t = f.preset.unwrap_or(PresetName::Exact).tolerance();
        for (key, value, field) in [
            ("threshold", f.threshold, &mut t.threshold),
            ("relative", f.relative, &mut t.relative),
            ("edge_contrast", f.edge_contrast, &mut t.edge_contrast),
            ("depth", f.depth, &mut t.depth),
            ("mean", f.mean, &mut t.mean),
        ] {
            if let Some(v) = non_negative(key, value.map(f64::from))? {
                *field = v as f32;
            }
        }
        if let Some(n) = f.neighborhood {
            if n > Tolerance::MAX_NEIGHBORHOOD {
                return Err(format!(
                    "tolerance \"neighborhood\" {n} is more than the largest allowed, {}",
                    Tolerance::MAX_NEIGHBORHOOD
                ));
            }
            t.neighborhood = n;
        }
        if let Some(b) = non_negative("budget", f.budget)? {
            if b > 1.0 {
                return Err(format!("tolerance \"budget\" is a fraction of the pixels (0 to 1), got {b}"));
            }
            t.budget = b;
        }
        let mut c = Criteria::new(t);
        c.budget_pixels = f.budget_pixels;
        c.psnr = non_negative("psnr", f.psnr)?;
        let flip_mean = non_negative("flip_mean", f.flip_mean.map(f64::from))?.map(|v| v as f32);
        let flip_percentile = match f.flip_percentile {
            Some([p, v]) if (0.0..=1.0).contains(&p) && v >= 0.0 => Some((p, v)),
            Some(pv) => return Err(format!("\"flip_percentile\" must be [p, v] with p in [0, 1], got {pv:?}")),
            None => None,
        };
        if flip_mean.is_some() || flip_percentile.is_some() {
            c.flip = Some(FlipCriteria { mean: flip_mean, percentile: flip_percentile, ..FlipCriteria::default() });
        }
        for &[x0, y0, x1, y1] in f.masks.iter().flatten() {
            if !(x0 < x1 && y0 < y1) {
                return Err(format!(
                    "a mask must be [x0, y0, x1, y1] with x0 < x1 and y0 < y1, got {:?}",
                    [x0, y0, x1, y1]
                ));
            }
            c.masks.push(Mask { x0, y0, x1, y1 });
        }
        Ok(c)
    }
}

/// Whether `name` may name a case (and so a file and a folder).
fn is_case_name(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
}

impl CaseEntry {
    /// This entry with the file's `defaults` filling what it does not state, checked and
    /// resolved against the manifest's folder `dir`.
    fn resolve(self, defaults: &CaseEntry, dir: &Path) -> Result<Case, String> {
        let name = self.name.clone().ok_or("has no \"name\"")?;
        if !is_case_name(&name) {
            return Err(format!("\"name\" must use letters, digits, '.', '_' and '-', got \"{name}\""));
        }
        let d = defaults.clone();
        let scene = self.scene.or(d.scene).ok_or("no \"scene\"")?;
        let size = match self.size.or(d.size) {
            Some([w, h]) if w >= 1 && h >= 1 => (w, h),
            Some(s) => return Err(format!("\"size\" must be two whole numbers >= 1, got {s:?}")),
            None => (256, 256),
        };
        let finite = |key: &str, v: &[f32]| {
            if v.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(format!("\"{key}\" must be finite, got {v:?}")) }
        };
        let ambient = self.ambient.or(d.ambient);
        if let Some(a) = &ambient {
            finite("ambient", a)?;
        }
        let background = self.background.or(d.background).unwrap_or([0.0; 4]);
        finite("background", &background)?;
        let criteria = match self.tolerance.or(d.tolerance) {
            Some(t) => t.criteria()?,
            None => Criteria::new(Tolerance::EXACT),
        };
        Ok(Case {
            scene: dir.join(scene),
            scene_name: self.scene_name.or(d.scene_name).map(|k| k.key()),
            camera: self.camera.or(d.camera).map(|k| k.key()),
            animation: self.animation.or(d.animation).map(|k| k.key()),
            time: match self.time.or(d.time) {
                Some(t) if !t.is_finite() => return Err(format!("\"time\" must be finite, got {t}")),
                t => t.unwrap_or(0.0),
            },
            size,
            backend: self.backend.or(d.backend).unwrap_or(Backend::Gpu),
            second_opinion: self.second_opinion.or(d.second_opinion).unwrap_or(false),
            format: match self.format.or(d.format) {
                None | Some(FormatName::Srgb8) => ColorFormat::Srgb8,
                Some(FormatName::Linear8) => ColorFormat::Linear8,
            },
            ambient: ambient.map(Vec3::from),
            exposure: match self.exposure.or(d.exposure) {
                Some(ev) if !ev.is_finite() => return Err(format!("\"exposure\" must be finite, got {ev}")),
                ev => ev.unwrap_or(0.0),
            },
            samples: match self.samples.or(d.samples) {
                None => 1,
                Some(n @ (1 | 4)) => n,
                Some(n) => return Err(format!("\"samples\" must be 1 or 4, got {n}")),
            },
            tonemap: match self.tonemap.or(d.tonemap) {
                None | Some(TonemapName::None) => crate::Tonemap::None,
                Some(TonemapName::Aces) => crate::Tonemap::Aces,
                Some(TonemapName::KhronosNeutral) => crate::Tonemap::KhronosNeutral,
            },
            background,
            headlight: self.headlight.or(d.headlight).unwrap_or(true),
            criteria,
            golden: dir.join(self.golden.unwrap_or_else(|| format!("{name}.png"))),
            optional: self.optional.or(d.optional).unwrap_or(false),
            name,
        })
    }
}

/// Reads and checks a manifest.
pub fn load_manifest(path: &Path) -> Result<Manifest, HarnessError> {
    let text = std::fs::read_to_string(path).map_err(|e| HarnessError::Manifest {
        path: path.to_path_buf(),
        problem: format!("cannot read the file: {e}"),
    })?;
    parse_manifest(&text, path)
}

/// Checks a manifest's text; `path` is where it came from (errors name it, and scenes and goldens
/// resolve against its folder).
pub fn parse_manifest(text: &str, path: &Path) -> Result<Manifest, HarnessError> {
    let err = |problem: String| HarnessError::Manifest { path: path.to_path_buf(), problem };
    let json: Value = serde_json::from_str(text).map_err(|e| err(format!("not valid JSON: {e}")))?;
    let Value::Object(mut top) = json else { return Err(err("the manifest must be a JSON object".into())) };
    // Each case on its own, so that an error names the case it is in.
    let Some(Value::Array(entries)) = top.remove("cases") else {
        return Err(err("there is no \"cases\" list".into()));
    };
    top.insert("cases".into(), Value::Array(Vec::new()));
    let file: ManifestFile = serde_json::from_value(Value::Object(top)).map_err(|e| err(format!("{e}")))?;
    if file.defaults.name.is_some() || file.defaults.golden.is_some() {
        return Err(err("\"defaults\" cannot hold \"name\" or \"golden\"".into()));
    }
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut cases = Vec::new();
    let mut names = HashSet::new();
    for (i, value) in entries.into_iter().enumerate() {
        let label = match value.get("name").and_then(Value::as_str) {
            Some(name) => format!("case \"{name}\""),
            None => format!("case {i}"),
        };
        let entry: CaseEntry = serde_json::from_value(value).map_err(|e| err(format!("{label}: {e}")))?;
        let case = entry.resolve(&file.defaults, dir).map_err(|e| err(format!("{label}: {e}")))?;
        if !names.insert(case.name.clone()) {
            return Err(err(format!("two cases are named \"{}\"", case.name)));
        }
        cases.push(case);
    }
    Ok(Manifest { path: path.to_path_buf(), cases })
}
