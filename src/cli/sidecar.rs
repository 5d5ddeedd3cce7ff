//! `--sidecar`: what a reconstruction or learning pipeline needs to use a view's pixels.

use std::path::Path;

use glam::Mat4;
use halfway::{Convention, Projection, Scene, View};
use serde_json::{Value, json};

/// A 4×4 matrix as four rows.
fn rows(m: Mat4) -> Value {
    json!((0..4).map(|r| m.row(r).to_array()).collect::<Vec<_>>())
}

/// Where the scene came from and when: the file, the glTF scene chosen, the animation time.
pub struct Origin<'a> {
    pub file: &'a Path,
    pub scene: Option<&'a str>,
    pub animation: Option<&'a str>,
    pub time: f32,
}

/// The sidecar of one view: the image, the projection and intrinsics, the camera's placement,
/// its origin, the files written, and (with id AOVs) the legend of the ids.
pub fn sidecar(view: &View, scene: &Scene, origin: &Origin, outputs: &[(String, String)], ids: bool) -> Value {
    let camera = &view.camera;
    let (w, h) = (view.width as f32, view.height as f32);
    let aspect = w / h;
    let projection = match camera.projection {
        Projection::Perspective { yfov, znear, zfar, .. } => {
            json!({"type": "perspective", "yfov": yfov, "aspect": aspect, "znear": znear, "zfar": zfar})
        }
        Projection::Orthographic { ymag, znear, zfar, .. } => {
            json!({"type": "orthographic", "xmag": ymag * aspect, "ymag": ymag, "znear": znear, "zfar": zfar})
        }
        Projection::Intrinsics { fx, fy, cx, cy, width, height, znear, zfar, .. } => json!({
            "type": "intrinsics", "fx": fx, "fy": fy, "cx": cx, "cy": cy,
            "width": width, "height": height, "znear": znear, "zfar": zfar
        }),
    };
    // Pixel units, origin at the image's top-left corner, x right and y down; pixel centers at
    // half-integers, so the principal point of a centered projection is (w/2, h/2). K of a
    // pinhole (perspective or intrinsics) camera is the library's (`View::pinhole_k`).
    let (intrinsics, k) = match (view.pinhole_intrinsics(), camera.projection) {
        (Some([fx, fy, cx, cy]), _) => {
            (json!({"fx": fx, "fy": fy, "cx": cx, "cy": cy}), json!([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]))
        }
        (None, Projection::Orthographic { ymag, .. }) => {
            let s = 0.5 * h / ymag;
            (json!({"pixels_per_meter_x": s, "pixels_per_meter_y": s, "cx": 0.5 * w, "cy": 0.5 * h}), Value::Null)
        }
        (None, _) => unreachable!("every pinhole projection has intrinsics"),
    };
    let world_from_opencv = Convention::OpenCv.world_from_camera(camera.world_from_view);
    // OpenCV's reading of the picture: K with these coefficients (nerfstudio's names).
    let distortion = match camera.projection {
        Projection::Intrinsics { distortion: Some(lens), .. } => {
            let mut d = json!({"camera_model": lens.model()});
            for (name, value) in lens.coefficients() {
                d[name] = json!(value);
            }
            d
        }
        _ => Value::Null,
    };
    // With a lens, K alone does not place a point: the conventions say how the two combine.
    let k_convention = if distortion.is_null() {
        "pixels: x right, y down from the top-left corner, centers at half-integers; (u, v, 1) ~ K (X, Y, Z) for OpenCV camera coordinates"
    } else {
        "pixels: x right, y down from the top-left corner, centers at half-integers (OpenCV's remap puts them at integers); with the lens of \"distortion\" (OpenCV's model, on normalized coordinates), (u, v, 1) ~ K (distort(X / Z, Y / Z), 1) for OpenCV camera coordinates, and pixel (u, v) sees undistort(K^-1 (u, v, 1))"
    };
    let mut out = json!({
        "image": {"width": view.width, "height": view.height},
        "projection": projection,
        "intrinsics": intrinsics,
        "K": k,
        "distortion": distortion,
        "convention": "glTF: right-handed, meters; the camera looks down its -Z with +Y up and +X right. Matrices are rows of 4; world_from_camera maps camera-space points to world space. Pixels: x right, y down from the top-left corner, centers at half-integers. A perspective pixel (u, v) sees the camera-space direction ((u - cx) / fx, -(v - cy) / fy, -1)",
        "conventions": {
            "world_from_camera": "opengl",
            "camera_from_world": "opengl",
            "world_from_camera_opencv": "opencv",
            "camera_from_world_opencv": "opencv",
            "K": k_convention,
            "opengl": "the camera looks down its -Z, +Y up, +X right (glTF's)",
            "opencv": "the camera looks down its +Z, +Y down, +X right"
        },
        "world_from_camera": rows(camera.world_from_view),
        "camera_from_world": rows(camera.view_from_world()),
        "world_from_camera_opencv": rows(world_from_opencv),
        "camera_from_world_opencv": rows(world_from_opencv.inverse()),
        "camera": camera.name,
        "scene_file": origin.file.display().to_string(),
        "scene": origin.scene,
        "animation": origin.animation,
        "time": origin.time,
        "outputs": outputs.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
    });
    if ids {
        let instances: Vec<Value> = scene
            .instances
            .iter()
            .enumerate()
            .map(|(i, inst)| json!({"id": i, "mesh": inst.mesh, "mesh_name": scene.meshes[inst.mesh].name}))
            .collect();
        let materials: Vec<Value> =
            scene.materials.iter().enumerate().map(|(i, m)| json!({"id": i, "name": m.name})).collect();
        out["legend"] = json!({"no_id": halfway::AovFrame::NO_ID, "instances": instances, "materials": materials});
    }
    out
}
