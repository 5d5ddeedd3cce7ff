//! `--cameras FILE.json`: a list of cameras, one view each.
//!
//! ```json
//! [
//!   {"name": "front", "eye": [0, 1, 5], "target": [0, 0, 0], "up": [0, 1, 0], "yfov": 0.8},
//!   {"name": "plan", "eye": [0, 10, 0], "target": [0, 0, 0], "up": [0, 0, -1], "ymag": 3, "znear": 0.1, "zfar": 20},
//!   {"world_from_camera": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1], "yfov": 0.6}
//! ]
//! ```
//!
//! Either `eye` and `target` (and `up`, default +Y), or `world_from_camera`: 16 numbers,
//! column-major as glTF's node `matrix`, a rigid transform whose −Z is the view direction and
//! +Y the image's up (glTF's camera convention). Projection: `yfov` (radians, as glTF) for a
//! perspective camera, `ymag` (half the view's height, meters) for an orthographic one; `znear`
//! (default 0.01 for perspective, 0 for orthographic) and `zfar` (default infinite for
//! perspective; required for orthographic). The image's aspect comes from `--size`, so `xmag` is
//! ymag times that aspect. `name` names the view in `{camera}` (default: its index).

use std::path::Path;

use anyhow::{Context, Result, bail};
use glam::{Mat4, Vec3};
use halfway::{Camera, Projection};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    name: Option<String>,
    eye: Option<[f32; 3]>,
    target: Option<[f32; 3]>,
    up: Option<[f32; 3]>,
    world_from_camera: Option<[f32; 16]>,
    yfov: Option<f32>,
    ymag: Option<f32>,
    znear: Option<f32>,
    zfar: Option<f32>,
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
            let camera = camera(&e).with_context(|| format!("--cameras {}: camera {i}", path.display()))?;
            let name = e.name.unwrap_or_else(|| i.to_string());
            if !names.insert(name.clone()) {
                bail!("--cameras {}: two cameras are named '{name}'", path.display());
            }
            Ok(Camera { name: Some(name), ..camera })
        })
        .collect()
}

fn camera(e: &Entry) -> Result<Camera> {
    let projection = match (e.yfov, e.ymag) {
        (Some(yfov), None) => {
            if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                bail!("yfov {yfov} must be between 0 and π radians");
            }
            Projection::Perspective { yfov, aspect_ratio: None, znear: e.znear.unwrap_or(0.01), zfar: e.zfar }
        }
        (None, Some(ymag)) => {
            let zfar = e.zfar.context("an orthographic camera (ymag) needs zfar")?;
            Projection::Orthographic { xmag: ymag, ymag, znear: e.znear.unwrap_or(0.0), zfar }
        }
        _ => bail!("give either yfov (perspective) or ymag (orthographic)"),
    };
    let camera = match (e.eye, e.target, e.world_from_camera) {
        (Some(eye), Some(target), None) => {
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
            Camera { name: None, projection, world_from_view: Mat4::from_cols_array(&m) }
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
    fn mistakes_are_named() {
        let e = |json: &str| format!("{:#}", parse(json).unwrap_err());
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,0]}]"#).contains("either yfov"));
        assert!(e(r#"[{"eye": [0,0,5], "yfov": 1}]"#).contains("either eye and target"));
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,5], "yfov": 1}]"#).contains("must differ"));
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,0], "ymag": 1}]"#).contains("needs zfar"));
        assert!(e(r#"[{"eye": [0,0,5], "target": [0,0,0], "yfov": 1, "fov": 2}]"#).contains("unknown field"));
        assert!(e(r#"[]"#).contains("empty"));
        assert!(e(r#"[{"name": "x", "eye": [0,0,5], "target": [0,0,0], "yfov": 1}, {"name": "x", "eye": [0,0,5], "target": [0,0,0], "yfov": 1}]"#).contains("two cameras"));
    }
}
