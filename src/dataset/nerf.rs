//! NeRF's `transforms.json`, as nerfstudio reads it (and instant-ngp's loaders alike): the
//! intrinsics (`fl_x`, `fl_y`, `cx`, `cy`, `w`, `h`, `camera_model` (`OPENCV`, or
//! `OPENCV_FISHEYE` for a fisheye lens) and its distortion coefficients, the lens's or zero),
//! and per frame its picture's `file_path` and its camera-to-world
//! `transform_matrix` in the OpenGL convention (+X right, +Y up, looking down −Z: glTF's
//! `world_from_camera`, as it is), with `depth_file_path` and `mask_path` where written.
//!
//! The intrinsics shared by every frame are stated once at the top; where frames differ, each
//! states its own, but for `camera_model`, which nerfstudio reads from the top only: frames of
//! two models are refused.

use serde_json::{Map, Value, json};

use super::short;
use crate::render::View;
use crate::scene::{OPENCV, Projection};

/// Why a view cannot be a NeRF frame.
#[derive(Debug, thiserror::Error)]
pub enum NerfError {
    /// NeRF's cameras are pinhole cameras stated by focal lengths and a principal point.
    #[error("nerf: view {0} is orthographic; transforms.json states pinhole cameras")]
    Orthographic(usize),
    /// nerfstudio reads `camera_model` once, for the whole file.
    #[error(
        "nerf: view {view}'s camera_model is {model}, the earlier views' {first}; transforms.json states one model for all its frames"
    )]
    Models {
        /// The view.
        view: usize,
        /// Its model.
        model: &'static str,
        /// The earlier views'.
        first: &'static str,
    },
}

/// A `transforms.json` being built, frame by frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Nerf {
    frames: Vec<(Map<String, Value>, Map<String, Value>)>,
    /// The frames' one camera model, stated at the top: nerfstudio reads it nowhere else.
    model: Option<&'static str>,
}

/// A matrix as four rows, each an f32 in its shortest decimal form.
fn rows(m: glam::Mat4) -> Value {
    json!((0..4).map(|r| m.row(r).to_array().map(short).to_vec()).collect::<Vec<_>>())
}

impl Nerf {
    /// An empty file.
    pub fn new() -> Nerf {
        Nerf::default()
    }

    /// Adds the frame of `view` whose picture is `file_path` (relative to the file's folder, as
    /// nerfstudio resolves it), with its depth (a 16-bit PNG in millimetres, nerfstudio's
    /// default `depth_unit_scale_factor` of 0.001) and mask where given.
    pub fn add_view(
        &mut self,
        view: &View,
        file_path: &str,
        depth_file_path: Option<&str>,
        mask_path: Option<&str>,
    ) -> Result<(), NerfError> {
        let k = view.pinhole_k().ok_or(NerfError::Orthographic(self.frames.len()))?;
        let mut intrinsics = Map::new();
        for (key, value) in [("fl_x", k[0]), ("fl_y", k[4]), ("cx", k[2]), ("cy", k[5])] {
            intrinsics.insert(key.into(), json!(short(value)));
        }
        intrinsics.insert("w".into(), json!(view.width));
        intrinsics.insert("h".into(), json!(view.height));
        let (model, coefficients) = match view.camera.projection {
            Projection::Intrinsics { distortion: Some(lens), .. } => (lens.model(), lens.coefficients()),
            _ => (OPENCV, vec![("k1", 0.0), ("k2", 0.0), ("p1", 0.0), ("p2", 0.0)]),
        };
        match self.model {
            Some(first) if first != model => {
                return Err(NerfError::Models { view: self.frames.len(), model, first });
            }
            _ => self.model = Some(model),
        }
        for (key, value) in coefficients {
            intrinsics.insert(key.into(), json!(value));
        }
        let mut frame = Map::new();
        frame.insert("file_path".into(), json!(file_path));
        frame.insert("transform_matrix".into(), rows(view.camera.world_from_view));
        if let Some(depth) = depth_file_path {
            frame.insert("depth_file_path".into(), json!(depth));
        }
        if let Some(mask) = mask_path {
            frame.insert("mask_path".into(), json!(mask));
        }
        self.frames.push((intrinsics, frame));
        Ok(())
    }

    /// How many frames it has.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether it has no frame yet.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The file's JSON.
    pub fn to_json(&self) -> Value {
        let shared = self.frames.first().map(|(i, _)| i).filter(|first| self.frames.iter().all(|(i, _)| i == *first));
        let mut top = shared.cloned().unwrap_or_default();
        top.insert("camera_model".into(), json!(self.model.unwrap_or(OPENCV)));
        let frames: Vec<Value> = self
            .frames
            .iter()
            .map(|(intrinsics, frame)| {
                let mut f = frame.clone();
                if shared.is_none() {
                    f.extend(intrinsics.clone());
                }
                Value::Object(f)
            })
            .collect();
        top.insert("frames".into(), Value::Array(frames));
        Value::Object(top)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, Projection};
    use glam::{Mat4, Vec3};

    fn view(fx: f32, at: Vec3) -> View {
        let projection = Projection::Intrinsics {
            fx,
            fy: 90.0,
            cx: 31.5,
            cy: 24.0,
            width: 64,
            height: 48,
            znear: 0.1,
            zfar: None,
            distortion: None,
        };
        View::new(Camera { name: None, projection, world_from_view: Mat4::from_translation(at) }, 64, 48)
    }

    #[test]
    fn shared_intrinsics_are_stated_once_and_differing_ones_per_frame() {
        let mut nerf = Nerf::new();
        nerf.add_view(&view(80.0, Vec3::X), "images/0.png", Some("depth/0.png"), None).unwrap();
        nerf.add_view(&view(80.0, Vec3::Y), "images/1.png", None, None).unwrap();
        let j = nerf.to_json();
        assert_eq!(
            (j["fl_x"].clone(), j["fl_y"].clone(), j["cx"].clone(), j["cy"].clone()),
            (json!(80.0), json!(90.0), json!(31.5), json!(24.0))
        );
        assert_eq!(
            (j["w"].clone(), j["h"].clone(), j["camera_model"].clone()),
            (json!(64), json!(48), json!("OPENCV"))
        );
        assert_eq!(j["frames"][0]["transform_matrix"][0], json!([1.0, 0.0, 0.0, 1.0]));
        assert_eq!(j["frames"][1]["transform_matrix"][1], json!([0.0, 1.0, 0.0, 1.0]));
        assert_eq!(j["frames"][0]["depth_file_path"], "depth/0.png");
        assert!(j["frames"][1].get("depth_file_path").is_none());
        nerf.add_view(&view(70.0, Vec3::Z), "images/2.png", None, None).unwrap();
        let j = nerf.to_json();
        assert!(j.get("fl_x").is_none());
        assert_eq!(j["frames"][2]["fl_x"], 70.0);
        assert_eq!(j["frames"][0]["fl_x"], 80.0);
    }

    #[test]
    fn a_lens_is_stated_by_nerfstudios_names() {
        let mut v = view(80.0, Vec3::X);
        if let Projection::Intrinsics { distortion, .. } = &mut v.camera.projection {
            *distortion = Some(crate::scene::Distortion::Fisheye { k1: 0.1, k2: -0.01, k3: 0.0, k4: 0.002 });
        }
        let mut nerf = Nerf::new();
        nerf.add_view(&v, "images/0.png", None, None).unwrap();
        let j = nerf.to_json();
        assert_eq!(j["camera_model"], "OPENCV_FISHEYE");
        assert_eq!((j["k1"].clone(), j["k2"].clone(), j["k4"].clone()), (json!(0.1), json!(-0.01), json!(0.002)));
        assert!(j.get("p1").is_none());
        // A pinhole is OpenCV's model with zero coefficients.
        let mut nerf = Nerf::new();
        nerf.add_view(&view(80.0, Vec3::X), "images/0.png", None, None).unwrap();
        assert_eq!(
            (nerf.to_json()["camera_model"].clone(), nerf.to_json()["k1"].clone()),
            (json!("OPENCV"), json!(0.0))
        );
        // The model is the file's: a fisheye after a pinhole is refused, and where frames
        // differ in their numbers, the model stays at the top.
        let e = nerf.add_view(&v, "images/1.png", None, None).unwrap_err();
        assert!(e.to_string().contains("OPENCV_FISHEYE, the earlier views' OPENCV"), "{e}");
        nerf.add_view(&view(70.0, Vec3::Y), "images/1.png", None, None).unwrap();
        let j = nerf.to_json();
        assert_eq!((j["camera_model"].clone(), j["frames"][1]["fl_x"].clone()), (json!("OPENCV"), json!(70.0)));
        assert!(j["frames"][1].get("camera_model").is_none());
    }
}
