//! `--cameras FILE.json`: a list of cameras, one view each.
//!
//! ```json
//! [
//!   {"name": "front", "eye": [0, 1, 5], "target": [0, 0, 0], "up": [0, 1, 0], "yfov": 0.8},
//!   {"name": "plan", "eye": [0, 10, 0], "target": [0, 0, 0], "up": [0, 0, -1], "ymag": 3, "znear": 0.1, "zfar": 20},
//!   {"world_from_camera": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1], "yfov": 0.6},
//!   {"name": "dataset", "K": [[600, 0, 310], [0, 620, 250], [0, 0, 1]], "width": 640, "height": 480,
//!    "convention": "opencv",
//!    "world_from_camera": [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 5], [0, 0, 0, 1]]}
//! ]
//! ```
//!
//! Placement: either `eye` and `target` (and `up`, default +Y), or `world_from_camera`, a rigid
//! transform (rotation and translation; no scale, shear or mirror) from camera space to world
//! space, as 16 numbers column-major (glTF's node `matrix`) or as 4 rows of 4 (as the sidecar
//! writes it). `convention` names its camera axes: `"opengl"` (glTF's, the default: the camera
//! looks down its −Z with +Y the image's up and +X right) or `"opencv"` (+Z forward, +Y down, +X
//! right).
//!
//! Projection, one of:
//! - `yfov` (radians, as glTF): a perspective camera; the image's aspect comes from `--size`.
//! - `ymag` (half the view's height, meters): an orthographic one; `xmag` is ymag times the
//!   image's aspect.
//! - intrinsics, as `K` (`[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`) or as `fx`, `fy`, `cx`, `cy`,
//!   with `width` and `height`, the image size they are stated for: pixels x right and y down
//!   from the top-left corner, pixel centers at half-integers, so a point at OpenCV camera
//!   coordinates (X, Y, Z) lands at (fx X / Z + cx, fy Y / Z + cy). The default `--size` is the
//!   stated one; another size scales K with it and must keep its aspect. With intrinsics, a
//!   lens: `camera_model` (`"OPENCV"`, the default, radial-tangential `k1`, `k2`, `p1`, `p2`,
//!   `k3`; or `"OPENCV_FISHEYE"`, `k1`..`k4`), every output drawn through it
//!   (docs/datasets.md, "Lens distortion").
//!
//! `znear` (default [`halfway::ZNEAR`], 0.01, for perspective and intrinsics, 0 for orthographic) and `zfar` (default
//! infinite; required for orthographic). `name` names the view in `{camera}` (default: its
//! index).

use std::path::Path;

use anyhow::{Context, Result, bail};
use glam::{Mat3, Mat4, Vec3, Vec4};
use halfway::{Camera, Convention, IntrinsicsInput, Projection, ZNEAR};
use serde::Deserialize;

// Unknown keys are refused here, for the flattened intrinsics too (serde checks what neither
// took).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    name: Option<String>,
    eye: Option<[f32; 3]>,
    target: Option<[f32; 3]>,
    up: Option<[f32; 3]>,
    world_from_camera: Option<Matrix>,
    convention: Option<String>,
    yfov: Option<f32>,
    ymag: Option<f32>,
    #[serde(flatten)]
    intrinsics: IntrinsicsInput,
    znear: Option<f32>,
    zfar: Option<f32>,
}

/// A 4×4 matrix as the file gives it.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Matrix {
    /// 16 numbers, column-major (glTF's node `matrix`).
    Columns([f32; 16]),
    /// 4 rows of 4 (the sidecar's form).
    Rows([[f32; 4]; 4]),
}

impl Matrix {
    fn to_mat4(&self) -> Mat4 {
        match self {
            Matrix::Columns(m) => Mat4::from_cols_array(m),
            Matrix::Rows(r) => Mat4::from_cols_array_2d(r).transpose(),
        }
    }
}

/// The cameras of `path`, named (by `name`, else by index).
pub fn load(path: &Path) -> Result<Vec<Camera>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("--cameras {}", path.display()))?;
    let entries: Vec<Entry> = serde_json::from_str(&text)
        .with_context(|| format!("--cameras {}: not a JSON list of cameras", path.display()))?;
    if entries.is_empty() {
        bail!("--cameras {}: the list is empty", path.display());
    }
    let mut names = std::collections::HashSet::new();
    entries
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            let entry = match &e.name {
                Some(name) => format!("camera {i} '{name}'"),
                None => format!("camera {i}"),
            };
            let camera = camera(&e).with_context(|| format!("--cameras {}: {entry}", path.display()))?;
            let name = e.name.unwrap_or_else(|| i.to_string());
            if !names.insert(name.clone()) {
                bail!("--cameras {}: two cameras are named '{name}'", path.display());
            }
            let camera = Camera { name: Some(name), ..camera };
            halfway::validate_camera(&camera)
                .map_err(|err| anyhow::anyhow!("--cameras {}: {entry}: {}", path.display(), err.problem))?;
            Ok(camera)
        })
        .collect()
}

/// Refuses a placement that is not a rotation and a translation, to 1e-4.
fn check_rigid(m: Mat4) -> Result<()> {
    let r = Mat3::from_mat4(m);
    let off = (r.transpose() * r - Mat3::IDENTITY).to_cols_array().iter().fold(0f32, |a, x| a.max(x.abs()));
    let bottom = m.row(3);
    if !m.is_finite() || off > 1e-4 || r.determinant() < 0.0 || !bottom.abs_diff_eq(Vec4::W, 1e-6) {
        bail!(
            "world_from_camera is not rigid (a rotation and a translation, last row 0 0 0 1): its rotation part is off orthonormal by {off:.2e}, determinant {:.4}, last row {bottom}",
            r.determinant()
        );
    }
    Ok(())
}

fn camera(e: &Entry) -> Result<Camera> {
    // The numbers themselves are checked with the rest of the camera, as the renderers check it.
    let intrinsics = e.intrinsics.projection(None, e.znear.unwrap_or(ZNEAR), e.zfar)?;
    let projection = match (e.yfov, e.ymag, intrinsics) {
        (Some(yfov), None, None) => {
            if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                bail!("yfov {yfov} must be between 0 and π radians");
            }
            Projection::Perspective { yfov, aspect_ratio: None, znear: e.znear.unwrap_or(ZNEAR), zfar: e.zfar }
        }
        (None, Some(ymag), None) => {
            let zfar = e.zfar.context("an orthographic camera (ymag) needs zfar")?;
            Projection::Orthographic { xmag: ymag, ymag, znear: e.znear.unwrap_or(0.0), zfar }
        }
        (None, None, Some(k)) => k,
        _ => bail!("give one of yfov (perspective), ymag (orthographic) or intrinsics (K, or fx, fy, cx, cy)"),
    };
    let convention = e.convention.as_deref().map_or(Ok(Convention::default()), str::parse::<Convention>)?;
    let camera = match (e.eye, e.target, &e.world_from_camera) {
        (Some(eye), Some(target), None) => {
            if e.convention.is_some() {
                bail!("convention goes with world_from_camera, not with eye and target");
            }
            let (eye, target, up) = (Vec3::from(eye), Vec3::from(target), Vec3::from(e.up.unwrap_or([0.0, 1.0, 0.0])));
            let forward = target - eye;
            if forward.length_squared() == 0.0 || forward.cross(up).length_squared() == 0.0 {
                bail!("eye and target must differ, and up must not be along the view direction");
            }
            Camera::look_at(eye, target, up, projection)
        }
        (None, None, Some(m)) => {
            if e.up.is_some() {
                bail!("up goes with eye and target, not with world_from_camera");
            }
            let m = m.to_mat4();
            check_rigid(m)?;
            let world_from_view = convention.world_from_view(m);
            Camera { name: None, projection, world_from_view }
        }
        _ => bail!("give either eye and target or world_from_camera"),
    };
    Ok(camera)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(json: &str) -> Result<Vec<Camera>> {
        let path = std::env::temp_dir().join(format!("halfway-cameras-{}-{}.json", std::process::id(), json.len()));
        std::fs::write(&path, json).unwrap();
        let result = load(&path);
        std::fs::remove_file(&path).unwrap();
        result
    }

    #[test]
    fn look_at_and_matrix_cameras_agree() {
        let cameras = parse(
            r#"[{"name": "a", "eye": [0, 0, 5], "target": [0, 0, 0], "yfov": 0.8},
                {"world_from_camera": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1], "yfov": 0.8}]"#,
        )
        .unwrap();
        assert_eq!(cameras[0].name.as_deref(), Some("a"));
        assert_eq!(cameras[1].name.as_deref(), Some("1"));
        assert!(cameras[0].world_from_view.abs_diff_eq(cameras[1].world_from_view, 1e-6));
        assert_eq!(cameras[1].eye(), Vec3::new(0.0, 0.0, 5.0));
    }

    #[test]
    fn rows_columns_and_conventions_agree() {
        let cameras = parse(
            r#"[{"world_from_camera": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1], "yfov": 0.8},
                {"world_from_camera": [[1,0,0,0], [0,1,0,0], [0,0,1,5], [0,0,0,1]], "yfov": 0.8},
                {"world_from_camera": [[1,0,0,0], [0,-1,0,0], [0,0,-1,5], [0,0,0,1]], "convention": "opencv",
                 "K": [[100, 0, 50], [0, 90, 40], [0, 0, 1]], "width": 100, "height": 80}]"#,
        )
        .unwrap();
        assert_eq!(cameras[0].world_from_view, cameras[1].world_from_view);
        assert_eq!(cameras[0].world_from_view, cameras[2].world_from_view);
        let k = Projection::Intrinsics {
            fx: 100.0,
            fy: 90.0,
            cx: 50.0,
            cy: 40.0,
            width: 100,
            height: 80,
            znear: ZNEAR,
            zfar: None,
            distortion: None,
        };
        assert_eq!(cameras[2].projection, k);
    }

    #[test]
    fn mistakes_are_named() {
        let e = |json: &str| format!("{:#}", parse(json).unwrap_err());
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,0]}]"#).contains("one of yfov"));
        assert!(e(r#"[{"eye": [0,0,5], "yfov": 1}]"#).contains("either eye and target"));
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,5], "yfov": 1}]"#).contains("must differ"));
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,0], "ymag": 1}]"#).contains("needs zfar"));
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,0], "yfov": 1, "fov": 2}]"#).contains("unknown field"));
        assert!(e(r#"[]"#).contains("empty"));
        let k = r#""K": [[100, 0, 50], [0, 90, 40], [0, 0, 1]], "width": 100, "height": 80"#;
        let skewed = r#""K": [[100, 1, 50], [0, 90, 40], [0, 0, 1]], "width": 100, "height": 80"#;
        let at = r#""eye": [0,0,5], "target": [0,0,0]"#;
        assert!(e(&format!(r#"[{{{at}, {skewed}}}]"#)).contains("no skew"));
        assert!(e(&format!(r#"[{{{at}, {k}, "yfov": 1}}]"#)).contains("one of yfov"));
        assert!(e(&format!(r#"[{{{at}, {k}, "fx": 100}}]"#)).contains("not both"));
        assert!(e(&format!(r#"[{{{at}, "yfov": 1, "width": 100}}]"#)).contains("go with intrinsics"));
        assert!(
            e(&format!(r#"[{{{at}, "yfov": 1, "convention": "opencv"}}]"#)).contains("goes with world_from_camera")
        );
        let mirrored = r#""world_from_camera": [-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1]"#;
        assert!(e(&format!(r#"[{{{mirrored}, "yfov": 1}}]"#)).contains("not rigid"));
        assert!(e(r#"[{"name": "x", "eye": [0,0,5], "target": [0,0,0], "yfov": 1}, {"name": "x", "eye": [0,0,5], "target": [0,0,0], "yfov": 1}]"#).contains("two cameras"));
    }
}
