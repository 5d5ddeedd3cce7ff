//! The BOP format (the benchmark for 6D object pose estimation): one scene folder holding
//! `rgb/`, `depth/`, `mask/` (amodal), `mask_visib/`, `scene_camera.json`, `scene_gt.json` and
//! `scene_gt_info.json`, one image id per view (0, 1, ...), one ground-truth entry per labelled
//! object, the category id as BOP's `obj_id`.
//!
//! Units are BOP's: translations in millimetres, depth PNGs in units of `depth_scale` mm
//! (`depth_mm = value × depth_scale`; 0 where nothing was drawn, or beyond the 16 bits), K in
//! the image's pixels (x right, y down, centers at half-integers), camera axes OpenCV's (+X
//! right, +Y down, +Z forward). `cam_R_m2c` is the rotation of the object's transform (its first
//! instance's) and `cam_t_m2c` its translation: a model point p (the mesh's vertex, scaled by the
//! transform's scale and in mm: 1000 · s ⊙ p) is at `cam_R_m2c · p + cam_t_m2c` in the camera.

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4};
use serde_json::{Value, json};

use super::labels::Label;
use super::mask::{Mask, groups};
use super::outputs::{write_depth_png, write_mask_png};
use super::short;
use crate::aov::AovFrame;
use crate::frame::{ColorFormat, Frame, write_png};
use crate::output::{OutputError, write_atomic};
use crate::render::View;
use crate::scene::Convention;

/// Why a view cannot be written as BOP.
#[derive(Debug, thiserror::Error)]
pub enum BopError {
    /// BOP states cameras by K: an orthographic view has none.
    #[error("bop: view {0} is orthographic; BOP's cameras are pinhole cameras stated by K")]
    Orthographic(u32),
    /// BOP states cameras by K alone: a view through a lens's distortion cannot be stated.
    #[error(
        "bop: view {0} has lens distortion; BOP's cameras are undistorted pinholes stated by K (write COCO or NeRF, which state it, or leave the distortion out)"
    )]
    Distorted(u32),
    /// `depth_scale` must be a positive number of millimetres.
    #[error("bop: depth_scale {0} is not a positive number of millimetres")]
    DepthScale(f64),
    /// The frames given do not belong together.
    #[error("bop: {0}")]
    Inputs(String),
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// One view's outputs, as [`Bop::add_view`] takes them.
pub struct BopView<'a> {
    /// The picture (written to `rgb/` as an 8-bit sRGB PNG).
    pub frame: &'a Frame,
    /// Its [`crate::Aov::Depth`] frame.
    pub depth: &'a AovFrame,
    /// Its [`crate::Aov::Instance`] frame.
    pub ids: &'a AovFrame,
    /// The amodal mask of each object, in the order of [`groups`] of the labels' objects
    /// ([`super::amodal_masks`]).
    pub amodal: &'a [Mask],
    /// The view.
    pub view: &'a View,
    /// Each instance's `world_from_model` as posed for the view (the scene's instances').
    pub poses: &'a [Mat4],
    /// The scene's labels ([`super::Labels::resolve`]).
    pub labels: &'a [Label],
}

/// A BOP scene folder being written, view by view; [`Bop::finish`] writes the JSON files.
pub struct Bop {
    dir: PathBuf,
    depth_scale: f64,
    /// Per image id (0, 1, ...): its entries of the three JSON files.
    camera: Vec<Value>,
    gt: Vec<Value>,
    info: Vec<Value>,
}

/// f32s as JSON numbers in their shortest decimal forms ([`short`]).
fn shorts(xs: impl IntoIterator<Item = f32>) -> Value {
    json!(xs.into_iter().map(short).collect::<Vec<_>>())
}

fn rows3(m: Mat3) -> Value {
    shorts((0..3).flat_map(|r| m.row(r).to_array()))
}

fn xywh(b: Option<[u32; 4]>) -> Value {
    match b {
        Some([x0, y0, x1, y1]) => json!([x0, y0, x1 - x0, y1 - y0]),
        // BOP's own tools write -1s for an object with no pixels.
        None => json!([-1, -1, -1, -1]),
    }
}

impl Bop {
    /// A writer of the scene folder `dir` (made where missing), depth PNGs in units of
    /// `depth_scale` mm.
    pub fn new(dir: impl Into<PathBuf>, depth_scale: f64) -> Result<Bop, BopError> {
        if !(depth_scale.is_finite() && depth_scale > 0.0) {
            return Err(BopError::DepthScale(depth_scale));
        }
        Ok(Bop { dir: dir.into(), depth_scale, camera: Vec::new(), gt: Vec::new(), info: Vec::new() })
    }

    /// The folder written.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes one view's images and adds its entries; returns its image id.
    pub fn add_view(&mut self, v: &BopView<'_>) -> Result<u32, BopError> {
        let im_id = self.camera.len() as u32;
        let k = v.view.pinhole_k().ok_or(BopError::Orthographic(im_id))?;
        if v.view.is_distorted() {
            return Err(BopError::Distorted(im_id));
        }
        let (w, h) = (v.view.width, v.view.height);
        let sized = |f: &AovFrame| f.width == w && f.height == h;
        if !sized(v.depth) || !sized(v.ids) || v.amodal.iter().any(|m| m.width != w || m.height != h) {
            return Err(BopError::Inputs(format!("view {im_id}: the frames are not all {w}x{h}")));
        }
        let objects: Vec<usize> = v.labels.iter().map(|l| l.object).collect();
        let groups = groups(&objects);
        if groups.len() != v.amodal.len() {
            return Err(BopError::Inputs(format!(
                "view {im_id}: {} amodal masks for {} objects",
                v.amodal.len(),
                groups.len()
            )));
        }
        let name = format!("{im_id:06}");
        write_png(v.frame, &self.dir.join("rgb").join(format!("{name}.png")), ColorFormat::Srgb8)?;
        write_depth_png(&self.dir.join("depth").join(format!("{name}.png")), v.depth, self.depth_scale / 1000.0)?;

        // OpenCV's camera from world, translations in mm.
        let camera_from_world = Convention::OpenCv.world_from_camera(v.view.camera.world_from_view).inverse();
        let (_, r_w2c, t_w2c) = camera_from_world.to_scale_rotation_translation();
        self.camera.push(json!({
                "cam_K": shorts(k),
                "depth_scale": self.depth_scale,
                "cam_R_w2c": rows3(Mat3::from_quat(r_w2c)),
                "cam_t_w2c": shorts((t_w2c * 1000.0).to_array()),
        }));
        let (mut gts, mut infos) = (Vec::new(), Vec::new());
        for (members, amodal) in groups.iter().zip(v.amodal) {
            let Some(category) = &v.labels[members[0]].category else { continue };
            let gt_id = gts.len();
            let visible = Mask::of_instances(v.ids, members);
            write_mask_png(&self.dir.join("mask").join(format!("{name}_{gt_id:06}.png")), amodal)?;
            write_mask_png(&self.dir.join("mask_visib").join(format!("{name}_{gt_id:06}.png")), &visible)?;
            let model = v.poses.get(members[0]).copied().unwrap_or(Mat4::ZERO);
            let (_, r, t) = (camera_from_world * model).to_scale_rotation_translation();
            gts.push(json!({
                "cam_R_m2c": rows3(Mat3::from_quat(r)),
                "cam_t_m2c": shorts((t * 1000.0).to_array()),
                "obj_id": category.id,
            }));
            let (all, visib) = (amodal.count(), visible.count());
            infos.push(json!({
                "bbox_obj": xywh(amodal.bbox()),
                "bbox_visib": xywh(visible.bbox()),
                "px_count_all": all,
                "px_count_valid": all,
                "px_count_visib": visib,
                "visib_fract": if all == 0 { 0.0 } else { visib as f64 / all as f64 },
            }));
        }
        self.gt.push(Value::Array(gts));
        self.info.push(Value::Array(infos));
        Ok(im_id)
    }

    /// Writes `scene_camera.json`, `scene_gt.json` and `scene_gt_info.json` (each atomically);
    /// can be called after every view, so that a batch stopped halfway leaves a usable folder.
    pub fn finish(&self) -> Result<(), BopError> {
        for (file, map) in
            [("scene_camera.json", &self.camera), ("scene_gt.json", &self.gt), ("scene_gt_info.json", &self.info)]
        {
            write_atomic(&self.dir.join(file), by_image_id(map).as_bytes())?;
        }
        Ok(())
    }
}

/// A JSON object of `entries` keyed by image id ("0", "1", ...), in numeric order as BOP's
/// files list them (serde_json's own maps would sort "10" before "2"), one line per entry.
fn by_image_id(entries: &[Value]) -> String {
    let lines: Vec<String> = entries.iter().enumerate().map(|(id, e)| format!("  \"{id}\": {e}")).collect();
    if lines.is_empty() { "{}\n".to_string() } else { format!("{{\n{}\n}}\n", lines.join(",\n")) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xywh_of_half_open_edges() {
        assert_eq!(xywh(Some([2, 3, 5, 7])), json!([2, 3, 3, 4]));
        assert_eq!(xywh(None), json!([-1, -1, -1, -1]));
    }

    #[test]
    fn the_image_ids_are_in_numeric_order() {
        let entries: Vec<Value> = (0..11).map(|i| json!([i])).collect();
        let text = by_image_id(&entries);
        assert!(text.find("\"2\": [2]").unwrap() < text.find("\"10\": [10]").unwrap());
        let back: serde_json::Map<String, Value> = serde_json::from_str(&text).unwrap();
        assert_eq!(back.len(), 11);
        assert_eq!(back["10"], json!([10]));
        assert_eq!(by_image_id(&[]), "{}\n");
    }
}
