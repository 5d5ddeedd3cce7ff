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
//! A case: `name` (letters, digits, `.`, `_`, `-`), `scene` (relative to the manifest), and
//! optionally `scene_name`, `camera` (index or name; default the file's first, else one that frames
//! the scene), `size` [w, h], `backend` ("gpu" or "cpu"), `second_opinion` (also render on the other
//! backend and compare with the verification tolerance), `format` ("srgb8" or "linear8"),
//! `ambient` [r, g, b], `background` [r, g, b, a], `headlight` (add one where the scene has no
//! light; default true), `tolerance`, `golden` (default `<name>.png`), `optional` (skip when
//! the scene file is absent). `defaults` holds any of these for every case.
//!
//! `tolerance` is a preset — "exact", "gpu-vs-reference", "textured" (the verification suite's) —
//! or an object: `threshold`, `relative`, `neighborhood`, `edge_contrast`, `depth`, `mean`,
//! `budget` (a fraction), `budget_pixels`, `psnr` (dB, minimum), `flip_mean`, `flip_percentile`
//! [p, v], `masks` [[x0, y0, x1, y1], …]. An object starts from "exact" unless it names a
//! `preset`.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use glam::Vec3;
use serde_json::{Map, Value};

use crate::ColorFormat;
use crate::golden::{self, Criteria, FlipCriteria, Mask, Tolerance};

use super::HarnessError;

/// Which renderer a case uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// The GPU pipeline.
    Gpu,
    /// The CPU reference.
    Cpu,
}

/// One case of a suite.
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

fn preset(name: &str) -> Option<Tolerance> {
    match name {
        "exact" => Some(Tolerance::EXACT),
        "gpu-vs-reference" => Some(golden::GPU_VS_REFERENCE_8BIT),
        "textured" => Some(golden::GPU_VS_REFERENCE_TEXTURED_8BIT),
        _ => None,
    }
}

struct Fields<'a> {
    case: &'a Map<String, Value>,
    defaults: &'a Map<String, Value>,
    item: String,
}

impl Fields<'_> {
    fn get(&self, key: &str) -> Option<&Value> {
        self.case.get(key).or_else(|| self.defaults.get(key))
    }
    fn err(&self, key: &str, what: &str, got: &Value) -> String {
        format!("{}: \"{key}\" must be {what}, got {got}", self.item)
    }
    fn string(&self, key: &str) -> Result<Option<String>, String> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(Value::Number(n)) => Ok(Some(n.to_string())),
            Some(v) => Err(self.err(key, "a string", v)),
        }
    }
    fn bool(&self, key: &str, default: bool) -> Result<bool, String> {
        match self.get(key) {
            None => Ok(default),
            Some(Value::Bool(b)) => Ok(*b),
            Some(v) => Err(self.err(key, "true or false", v)),
        }
    }
    fn numbers(&self, key: &str, n: usize) -> Result<Option<Vec<f64>>, String> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => {
                let a = v
                    .as_array()
                    .filter(|a| a.len() == n)
                    .ok_or_else(|| self.err(key, &format!("an array of {n} numbers"), v))?;
                a.iter()
                    .map(|x| x.as_f64().filter(|f| f.is_finite()).ok_or_else(|| self.err(key, "numbers", v)))
                    .collect::<Result<Vec<_>, _>>()
                    .map(Some)
            }
        }
    }
}

fn number(obj: &Map<String, Value>, key: &str, item: &str) -> Result<Option<f64>, String> {
    match obj.get(key) {
        None => Ok(None),
        Some(v) => v
            .as_f64()
            .filter(|x| x.is_finite() && *x >= 0.0)
            .map(Some)
            .ok_or_else(|| format!("{item}: tolerance \"{key}\" must be a number >= 0, got {v}")),
    }
}

fn criteria(value: Option<&Value>, item: &str) -> Result<Criteria, String> {
    let unknown =
        |name: &str| format!("{item}: unknown tolerance preset \"{name}\" (exact, gpu-vs-reference, textured)");
    let obj = match value {
        None => return Ok(Criteria::new(Tolerance::EXACT)),
        Some(Value::String(name)) => return preset(name).map(Criteria::new).ok_or_else(|| unknown(name)),
        Some(Value::Object(o)) => o,
        Some(v) => return Err(format!("{item}: \"tolerance\" must be a preset name or an object, got {v}")),
    };
    const KEYS: [&str; 13] = [
        "preset",
        "threshold",
        "relative",
        "neighborhood",
        "edge_contrast",
        "depth",
        "mean",
        "budget",
        "budget_pixels",
        "psnr",
        "flip_mean",
        "flip_percentile",
        "masks",
    ];
    if let Some(k) = obj.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(format!("{item}: unknown tolerance key \"{k}\" (known: {})", KEYS.join(", ")));
    }
    let mut t = match obj.get("preset") {
        None => Tolerance::EXACT,
        Some(Value::String(name)) => preset(name).ok_or_else(|| unknown(name))?,
        Some(v) => return Err(format!("{item}: tolerance \"preset\" must be a name, got {v}")),
    };
    let f = |key: &str| number(obj, key, item);
    if let Some(v) = f("threshold")? {
        t.threshold = v as f32;
    }
    if let Some(v) = f("relative")? {
        t.relative = v as f32;
    }
    if let Some(v) = f("neighborhood")? {
        t.neighborhood = v as u32;
    }
    if let Some(v) = f("edge_contrast")? {
        t.edge_contrast = v as f32;
    }
    if let Some(v) = f("depth")? {
        t.depth = v as f32;
    }
    if let Some(v) = f("mean")? {
        t.mean = v as f32;
    }
    if let Some(v) = f("budget")? {
        if v > 1.0 {
            return Err(format!("{item}: tolerance \"budget\" is a fraction of the pixels (0 to 1), got {v}"));
        }
        t.budget = v;
    }
    let mut c = Criteria::new(t);
    c.budget_pixels = f("budget_pixels")?.map(|v| v as usize);
    c.psnr = f("psnr")?;
    let flip_mean = f("flip_mean")?.map(|v| v as f32);
    let flip_percentile = match obj.get("flip_percentile") {
        None => None,
        Some(v) => {
            let pair = v.as_array().filter(|a| a.len() == 2).and_then(|a| Some((a[0].as_f64()?, a[1].as_f64()?)));
            match pair {
                Some((p, v)) if (0.0..=1.0).contains(&p) && v >= 0.0 => Some((p as f32, v as f32)),
                _ => return Err(format!("{item}: \"flip_percentile\" must be [p, v] with p in [0, 1], got {v}")),
            }
        }
    };
    if flip_mean.is_some() || flip_percentile.is_some() {
        c.flip = Some(FlipCriteria { mean: flip_mean, percentile: flip_percentile, ..FlipCriteria::default() });
    }
    if let Some(masks) = obj.get("masks") {
        let list = masks.as_array().ok_or_else(|| format!("{item}: \"masks\" must be a list of [x0, y0, x1, y1]"))?;
        for m in list {
            let r: Option<Vec<u32>> = m
                .as_array()
                .filter(|a| a.len() == 4)
                .and_then(|a| a.iter().map(|v| v.as_u64().map(|v| v as u32)).collect());
            match r {
                Some(r) if r[0] < r[2] && r[1] < r[3] => c.masks.push(Mask { x0: r[0], y0: r[1], x1: r[2], y1: r[3] }),
                _ => return Err(format!("{item}: a mask must be [x0, y0, x1, y1] with x0 < x1 and y0 < y1, got {m}")),
            }
        }
    }
    Ok(c)
}

fn case(dir: &Path, value: &Value, defaults: &Map<String, Value>, index: usize) -> Result<Case, String> {
    let obj = value.as_object().ok_or_else(|| format!("case {index} must be an object"))?;
    let name = match obj.get("name") {
        Some(Value::String(n))
            if !n.is_empty() && n.chars().all(|c| c.is_ascii_alphanumeric() || "._-".contains(c)) =>
        {
            n.clone()
        }
        Some(v) => return Err(format!("case {index}: \"name\" must use letters, digits, '.', '_' and '-', got {v}")),
        None => return Err(format!("case {index} has no \"name\"")),
    };
    let f = Fields { case: obj, defaults, item: format!("case \"{name}\"") };
    const KEYS: [&str; 15] = [
        "name",
        "scene",
        "scene_name",
        "camera",
        "size",
        "backend",
        "second_opinion",
        "format",
        "ambient",
        "background",
        "headlight",
        "tolerance",
        "golden",
        "optional",
        "note",
    ];
    for k in obj.keys().chain(defaults.keys()) {
        if !KEYS.contains(&k.as_str()) {
            return Err(format!("{}: unknown key \"{k}\" (known: {})", f.item, KEYS.join(", ")));
        }
    }
    let scene = f.string("scene")?.ok_or_else(|| format!("{}: no \"scene\"", f.item))?;
    let size = match f.numbers("size", 2)? {
        Some(v) if v.iter().all(|&x| x >= 1.0 && x.fract() == 0.0) => (v[0] as u32, v[1] as u32),
        Some(v) => return Err(format!("{}: \"size\" must be two whole numbers >= 1, got {v:?}", f.item)),
        None => (256, 256),
    };
    let backend = match f.string("backend")?.as_deref() {
        None | Some("gpu") => Backend::Gpu,
        Some("cpu") => Backend::Cpu,
        Some(other) => return Err(format!("{}: \"backend\" must be \"gpu\" or \"cpu\", got \"{other}\"", f.item)),
    };
    let format = match f.string("format")?.as_deref() {
        None | Some("srgb8") => ColorFormat::Srgb8,
        Some("linear8") => ColorFormat::Linear8,
        Some(other) => return Err(format!("{}: \"format\" must be \"srgb8\" or \"linear8\", got \"{other}\"", f.item)),
    };
    let v3 = |v: Vec<f64>| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
    let background =
        f.numbers("background", 4)?.map_or([0.0; 4], |v| [v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32]);
    let golden = f.string("golden")?.unwrap_or_else(|| format!("{name}.png"));
    if obj.get("golden").is_none() && defaults.contains_key("golden") {
        return Err(format!("{}: \"golden\" cannot be a default", f.item));
    }
    Ok(Case {
        scene: dir.join(scene),
        scene_name: f.string("scene_name")?,
        camera: f.string("camera")?,
        size,
        backend,
        second_opinion: f.bool("second_opinion", false)?,
        format,
        ambient: f.numbers("ambient", 3)?.map(v3),
        background,
        headlight: f.bool("headlight", true)?,
        criteria: criteria(f.get("tolerance"), &f.item)?,
        golden: dir.join(golden),
        optional: f.bool("optional", false)?,
        name,
    })
}

/// Reads and checks a manifest.
pub fn load_manifest(path: &Path) -> Result<Manifest, HarnessError> {
    let err = |problem: String| HarnessError::Manifest { path: path.to_path_buf(), problem };
    let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read the file: {e}")))?;
    let json: Value = serde_json::from_str(&text).map_err(|e| err(format!("not valid JSON: {e}")))?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let empty = Map::new();
    let defaults = match json.get("defaults") {
        None => &empty,
        Some(Value::Object(d)) => d,
        Some(v) => return Err(err(format!("\"defaults\" must be an object, got {v}"))),
    };
    let list = json.get("cases").and_then(Value::as_array).ok_or_else(|| err("there is no \"cases\" list".into()))?;
    let mut cases = Vec::new();
    let mut names = HashSet::new();
    for (i, c) in list.iter().enumerate() {
        let case = case(dir, c, defaults, i).map_err(err)?;
        if !names.insert(case.name.clone()) {
            return Err(err(format!("two cases are named \"{}\"", case.name)));
        }
        cases.push(case);
    }
    Ok(Manifest { path: path.to_path_buf(), cases })
}
