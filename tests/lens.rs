//! Lens distortion, held to OpenCV: `View::project` lands points where `cv2.projectPoints` and
//! `cv2.fisheye.projectPoints` do, and both renderers draw small spheres centered on those
//! pixels across the image, corners included; every output follows (ids never blended, depth
//! and flows in the distorted image's pixels); zero coefficients are a pinhole's bytes; what no
//! lens can do is refused.

mod common;

use glam::{Mat4, Vec3};
use halfway::{
    Aov, AovData, AovFrame, Camera, CpuRenderer, Distortion, Material, Moment, Projection, Renderer, Scene, View,
    shapes,
};

const W: u32 = 160;
const H: u32 = 120;
const F: f32 = 110.0;
const CX: f32 = 81.0;
const CY: f32 = 58.5;

/// OpenCV's default model with strong barrel distortion, and a fisheye: the two of the unit
/// tests of `scene/distortion.rs`, whose numbers came from cv2.
const BARREL: Distortion = Distortion::RadialTangential { k1: -0.28, k2: 0.07, p1: 0.0012, p2: -0.0007, k3: 0.0 };
const FISHEYE: Distortion = Distortion::Fisheye { k1: -0.013, k2: 0.004, k3: -0.0006, k4: 0.0001 };

/// A view at the origin looking down −Z, of focal length `f` and principal point `(cx, cy)` for a
/// `width × height` image, through `lens`.
fn lens_view(f: f32, (cx, cy): (f32, f32), (width, height): (u32, u32), lens: Option<Distortion>) -> View {
    let projection =
        Projection::Intrinsics { fx: f, fy: f, cx, cy, width, height, znear: 0.1, zfar: None, distortion: lens };
    View::new(Camera { name: None, projection, world_from_view: Mat4::IDENTITY }, width, height)
}

fn view(lens: Option<Distortion>) -> View {
    lens_view(F, (CX, CY), (W, H), lens)
}

/// The camera-space point (glTF's axes) at depth `z` whose image through `lens` is pixel (u, v).
fn point_seen_at(lens: Distortion, (u, v): (f64, f64), z: f64) -> Vec3 {
    let d = ((u - f64::from(CX)) / f64::from(F), (v - f64::from(CY)) / f64::from(F));
    let (x, y) = lens.undistort(d).expect("inside the lens's image");
    Vec3::new((x * z) as f32, (-y * z) as f32, -z as f32)
}

/// Targets across the image, the corners' neighbourhoods included.
fn targets() -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for u in [9.0, 45.0, 80.0, 115.0, 151.0] {
        for v in [9.0, 35.0, 60.0, 85.0, 111.0] {
            out.push((u, v));
        }
    }
    out
}

/// A python with OpenCV, or `None` (then only outside CI).
fn python_with_cv2() -> Option<String> {
    let python = std::env::var("HALFWAY_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = std::process::Command::new(&python).args(["-c", "import cv2, numpy"]).output();
    if probe.is_ok_and(|o| o.status.success()) {
        return Some(python);
    }
    assert!(std::env::var_os("CI").is_none(), "CI: {python} lacks OpenCV (pip install opencv-python-headless)");
    eprintln!("skipped: {python} has no cv2; View::project is not held to OpenCV here");
    None
}

#[test]
fn view_project_lands_points_where_opencv_projects_them() {
    let Some(python) = python_with_cv2() else { return };
    // Points at several depths over a grid that reaches past the image's corners.
    let mut points = Vec::new();
    for i in -6..=6 {
        for j in -5..=5 {
            let z = 2.0 + (i + j + 11) as f32 * 0.25;
            points.push(Vec3::new(i as f32 * 0.13 * z, j as f32 * 0.12 * z, -z));
        }
    }
    // OpenCV's camera axes: X = x, Y = −y, Z = −z.
    let cv: Vec<[f32; 3]> = points.iter().map(|p| [p.x, -p.y, -p.z]).collect();
    for (lens, call) in [
        (BARREL, "cv2.projectPoints(P, r, t, K, np.array([-0.28, 0.07, 0.0012, -0.0007, 0.0]))[0]"),
        (
            FISHEYE,
            "cv2.fisheye.projectPoints(P.reshape(-1, 1, 3), r, t, K, np.array([-0.013, 0.004, -0.0006, 0.0001]))[0]",
        ),
    ] {
        let script = format!(
            "import cv2, json, numpy as np\n\
             P = np.array({cv:?}, dtype=np.float64)\n\
             K = np.array([[{F}, 0, {CX}], [0, {F}, {CY}], [0, 0, 1]], dtype=np.float64)\n\
             r = np.zeros(3); t = np.zeros(3)\n\
             print(json.dumps({call}.reshape(-1, 2).tolist()))"
        );
        let run = std::process::Command::new(&python).args(["-c", &script]).output().unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let theirs: Vec<[f64; 2]> = serde_json::from_slice(&run.stdout).unwrap();
        let view = view(Some(lens));
        let mut inside = 0;
        for (p, cv) in points.iter().zip(&theirs) {
            let ours = view.project(*p).expect("in front of the camera");
            let off = (f64::from(ours[0]) - cv[0]).hypot(f64::from(ours[1]) - cv[1]);
            assert!(off < 1e-3, "{lens:?} {p}: halfway {ours:?}, OpenCV {cv:?}");
            inside += usize::from((0.0..f64::from(W)).contains(&cv[0]) && (0.0..f64::from(H)).contains(&cv[1]));
        }
        assert!(inside > 40, "{inside} of the points land in the image");
    }
}

/// The radius of the spheres of [`spheres`] per unit of depth: about 4 px on a pinhole's axis.
const RADIUS: f32 = 0.036;

/// Small emissive spheres, one per target, at depth 4 to 7, each of [`RADIUS`] times its depth.
fn spheres(lens: Distortion) -> (Scene, Vec<Vec3>) {
    let mut scene = Scene::new();
    let m = scene.add_material(Material { k_e: Vec3::ONE, ..Material::default() });
    let mesh = scene.add_mesh(shapes::uv_sphere(RADIUS, 32, 16, m));
    let mut centers = Vec::new();
    for (n, t) in targets().into_iter().enumerate() {
        let z = 4.0 + (n % 4) as f32;
        let c = point_seen_at(lens, t, f64::from(z));
        scene.add_instance(mesh, Mat4::from_translation(c) * Mat4::from_scale(Vec3::splat(z)));
        centers.push(c);
    }
    (scene, centers)
}

/// The centroid of each instance's pixels in `ids`, in pixels (centers at half-integers).
fn centroids(ids: &AovFrame, n: usize) -> Vec<Option<[f64; 2]>> {
    let AovData::Id(data) = &ids.data else { panic!("ids") };
    let mut sums = vec![(0.0, 0.0, 0u32); n];
    for (i, &id) in data.iter().enumerate() {
        if let Some(s) = sums.get_mut(id as usize) {
            s.0 += (i as u32 % ids.width) as f64 + 0.5;
            s.1 += (i as u32 / ids.width) as f64 + 0.5;
            s.2 += 1;
        }
    }
    sums.into_iter().map(|(x, y, c)| (c > 0).then(|| [x / f64::from(c), y / f64::from(c)])).collect()
}

/// The alpha-weighted centroid of the picture in the window of `radius` px about `at`.
fn picture_centroid(frame: &halfway::Frame, at: [f32; 2], radius: i64) -> [f64; 2] {
    let (mut x, mut y, mut total) = (0.0, 0.0, 0.0);
    for j in (at[1] as i64 - radius).max(0)..(at[1] as i64 + radius + 1).min(i64::from(H)) {
        for i in (at[0] as i64 - radius).max(0)..(at[0] as i64 + radius + 1).min(i64::from(W)) {
            let a = f64::from(frame.rgba8(i as u32, j as u32).unwrap()[3]);
            x += a * (i as f64 + 0.5);
            y += a * (j as f64 + 0.5);
            total += a;
        }
    }
    [x / total, y / total]
}

fn spheres_land_where_opencv_projects_them<R: Renderer>(renderer: &R, name: &str) {
    for lens in [BARREL, FISHEYE] {
        let (scene, centers) = spheres(lens);
        let prepared = renderer.prepare(&scene).unwrap();
        let view = view(Some(lens));
        let ids = renderer.render_aov(&prepared, &view, Aov::Instance).unwrap();
        let picture = renderer.render(&prepared, &view).unwrap();
        assert_eq!((ids.width, ids.height, picture.width, picture.height), (W, H, W, H));
        let pinhole = view.clone().without_distortion();
        let (mut moved, mut worst_ids, mut worst_picture) = (0.0f64, 0.0f64, 0.0f64);
        for (id, (c, at)) in centers.iter().zip(centroids(&ids, centers.len())).enumerate() {
            let at = at.unwrap_or_else(|| panic!("{name} {lens:?}: sphere {id} is not drawn"));
            let want = view.project(*c).unwrap();
            let off = |p: [f64; 2]| (p[0] - f64::from(want[0])).hypot(p[1] - f64::from(want[1]));
            let seen = picture_centroid(&picture, want, 8);
            worst_ids = worst_ids.max(off(at));
            worst_picture = worst_picture.max(off(seen));
            let p = pinhole.project(*c).unwrap();
            moved = moved.max(f64::from(want[0] - p[0]).hypot(f64::from(want[1] - p[1])));
        }
        // The picture is resampled bilinearly: its spheres sit on OpenCV's pixels to a quarter
        // pixel (0.22 measured, the rest being the perspective ellipse's own offset and the
        // pixel grid). The ids take the nearest wide pixel, up to half a pixel from each ray:
        // their centroids are within that (0.505 measured; a pinhole's are within 0.2).
        assert!(worst_picture < 0.25, "{name} {lens:?}: a picture's sphere is {worst_picture} px off OpenCV's");
        assert!(worst_ids < 0.6, "{name} {lens:?}: an id mask's centroid is {worst_ids} px off OpenCV's");
        // The test means something: the lens moves the corner spheres far from a pinhole's.
        assert!(moved > 8.0, "{lens:?} moves points by at most {moved} px");
    }
}

trait WithoutDistortion {
    fn without_distortion(self) -> View;
}

impl WithoutDistortion for View {
    fn without_distortion(mut self) -> View {
        if let Projection::Intrinsics { distortion, .. } = &mut self.camera.projection {
            *distortion = None;
        }
        self
    }
}

#[test]
fn spheres_land_where_opencv_projects_their_centers_on_both_renderers() {
    spheres_land_where_opencv_projects_them(&CpuRenderer::new(), "cpu");
    spheres_land_where_opencv_projects_them(common::renderer(), "gpu");
}

#[test]
fn both_renderers_draw_the_same_distorted_picture() {
    let (mut scene, _) = spheres(BARREL);
    let m = scene.add_material(Material { k_d: Vec3::new(0.6, 0.5, 0.4), ..Material::default() });
    let floor = scene.add_mesh(shapes::quad(3.0, 0.0, m));
    scene.add_instance(floor, Mat4::from_translation(Vec3::new(0.0, -0.6, -5.0)) * Mat4::from_rotation_x(-1.2));
    let view = view(Some(BARREL));
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let cpu = CpuRenderer::new();
    let (a, b) = (cpu.render(&cpu.prepare(&scene).unwrap(), &view).unwrap(), {
        let gpu = common::renderer();
        gpu.render(&gpu.prepare(&scene).unwrap(), &view).unwrap()
    });
    // The suite's tolerance: the lens resamples both alike, so what differs is the renderers'.
    let tolerance = halfway::golden::gpu_vs_reference(halfway::ColorFormat::Srgb8);
    let report = halfway::golden::compare(&b, &a, &tolerance).unwrap();
    assert!(report.passed(), "{report:?}");
}

#[test]
fn depth_and_distance_are_the_surfaces_and_ids_are_never_blended() {
    let renderer = CpuRenderer::new();
    let (scene, centers) = spheres(BARREL);
    let prepared = renderer.prepare(&scene).unwrap();
    let view = view(Some(BARREL));
    let ids = renderer.render_aov(&prepared, &view, Aov::Instance).unwrap();
    let depth = renderer.render_aov(&prepared, &view, Aov::Depth).unwrap();
    let distance = renderer.render_aov(&prepared, &view, Aov::Distance).unwrap();
    let (AovData::Id(ids), AovData::Float(depth), AovData::Float(distance)) = (&ids.data, &depth.data, &distance.data)
    else {
        panic!("kinds")
    };
    for (i, &id) in ids.iter().enumerate() {
        if id == AovFrame::NO_ID {
            assert!(depth[i].is_infinite() && distance[i].is_infinite(), "pixel {i}: background");
            continue;
        }
        // Every id is one of the spheres (never a blend of two), and the planar z and the
        // distance of what is seen there are that sphere's, within its radius.
        let c = centers[id as usize];
        let r = RADIUS * -c.z;
        assert!((depth[i] - -c.z).abs() < r, "pixel {i}: depth {} of sphere {id} at z {}", depth[i], c.z);
        assert!(distance[i] < c.length() && distance[i] > c.length() - r, "pixel {i}: distance {}", distance[i]);
    }
}

#[test]
fn flows_are_in_the_distorted_images_pixels() {
    let renderer = CpuRenderer::new();
    let (scene, centers) = spheres(BARREL);
    let shift = Vec3::new(0.05, -0.03, 0.0);
    let mut then = scene.clone();
    for inst in &mut then.instances {
        inst.world_from_model = Mat4::from_translation(shift) * inst.world_from_model;
    }
    let prepared = renderer.prepare(&scene).unwrap();
    let view = view(Some(BARREL));
    let to = Moment { scene: &then, camera: &view.camera };
    let flow = renderer.render_flow(&prepared, &view, Aov::Flow, to).unwrap();
    let AovData::Float(flow) = &flow.data else { panic!("float") };
    // At the pixel nearest each sphere's projected center, the flow is the move of that
    // center's projection through the lens (within the sphere's size, the point seen there
    // being on its surface, and the nearest-pixel sampling).
    for c in &centers {
        let now = view.project(*c).unwrap();
        let next = view.project(*c + shift).unwrap();
        let (x, y) = (now[0] as usize, now[1] as usize);
        let f = &flow[2 * (y * W as usize + x)..][..2];
        let want = [next[0] - now[0], next[1] - now[1]];
        assert!((f[0] - want[0]).abs() < 0.2 && (f[1] - want[1]).abs() < 0.2, "at {now:?}: flow {f:?}, want {want:?}");
    }
    // Nothing moves: zero everywhere (to the rounding of the renderers' own flow).
    let still =
        renderer.render_flow(&prepared, &view, Aov::Flow, Moment { scene: &scene, camera: &view.camera }).unwrap();
    let AovData::Float(still) = &still.data else { panic!("float") };
    assert!(still.iter().all(|&v| v.abs() < 1e-3), "{:?}", still.iter().map(|v| v.abs()).fold(0.0, f32::max));
    // A moment of another lens is refused.
    let other = self::view(None).camera;
    let e = renderer.render_flow(&prepared, &view, Aov::Flow, Moment { scene: &then, camera: &other }).unwrap_err();
    assert!(e.to_string().contains("one lens"), "{e}");
}

#[test]
fn zero_coefficients_are_a_pinholes_bytes_and_impossible_lenses_are_refused() {
    let dir = common::gltf_files::temp_dir("lens-cli");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/spheres.gltf");
    let camera = |extra: &str| {
        format!(
            r#"{{"eye": [0, 2, 8], "target": [0, 0.5, 0], "K": [[100, 0, 40], [0, 100, 30], [0, 0, 1]], "width": 80, "height": 60{extra}}}"#
        )
    };
    let render = |name: &str, entry: &str| {
        let cameras = dir.join(format!("{name}.json"));
        std::fs::write(&cameras, format!("[{entry}]")).unwrap();
        let out = dir.join(format!("{name}.png"));
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_halfway"))
            .args(["render", scene, "--cameras"])
            .arg(&cameras)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        (run.status.success(), String::from_utf8_lossy(&run.stderr).into_owned(), out)
    };
    let (ok, err, pinhole) = render("pinhole", &camera(""));
    assert!(ok, "{err}");
    let (ok, err, zeros) =
        render("zeros", &camera(r#", "camera_model": "OPENCV", "k1": 0, "k2": 0, "p1": 0, "p2": 0, "k3": 0"#));
    assert!(ok, "{err}");
    assert_eq!(std::fs::read(&pinhole).unwrap(), std::fs::read(&zeros).unwrap());
    let (ok, err, barrel) = render("barrel", &camera(r#", "k1": -0.2"#));
    assert!(ok, "{err}");
    assert_ne!(std::fs::read(&pinhole).unwrap(), std::fs::read(&barrel).unwrap());
    // Refused, naming what is wrong: a coefficient of the other model, an unknown model, a
    // fisheye wider than a pinhole image can hold.
    for (name, extra, says) in [
        ("p1-fisheye", r#", "camera_model": "OPENCV_FISHEYE", "p1": 0.01"#, "p1 is not a coefficient"),
        ("k4-opencv", r#", "k4": 0.01"#, "k4 is not a coefficient"),
        ("model", r#", "camera_model": "KANNALA""#, "camera_model \"KANNALA\""),
        ("folded", r#", "k1": -5"#, "lens distortion"),
    ] {
        let (ok, err, _) = render(name, &camera(extra));
        assert!(!ok && err.contains(says), "{name}: {err}");
    }
    let wide = r#"{"eye": [0, 2, 8], "target": [0, 0.5, 0], "K": [[20, 0, 40], [0, 20, 30], [0, 0, 1]], "width": 80, "height": 60, "camera_model": "OPENCV_FISHEYE"}"#;
    let (ok, err, out) = render("wide", wide);
    assert!(!ok && err.contains("lens distortion") && !out.exists(), "{err}");
}

#[test]
fn a_view_at_another_size_scales_the_intrinsics_and_keeps_the_lens() {
    // Half the stated size: K halves with it, the lens (on normalized coordinates) stays, so
    // each sphere lands at half its full-size pixel.
    let renderer = CpuRenderer::new();
    let (scene, centers) = spheres(BARREL);
    let prepared = renderer.prepare(&scene).unwrap();
    let full = view(Some(BARREL));
    let mut half = full.clone();
    (half.width, half.height) = (W / 2, H / 2);
    let ids = renderer.render_aov(&prepared, &half, Aov::Instance).unwrap();
    assert_eq!((ids.width, ids.height), (W / 2, H / 2));
    for (id, (c, at)) in centers.iter().zip(centroids(&ids, centers.len())).enumerate() {
        let (want, big) = (half.project(*c).unwrap(), full.project(*c).unwrap());
        assert!((want[0] - big[0] / 2.0).abs() < 1e-3 && (want[1] - big[1] / 2.0).abs() < 1e-3);
        let at = at.unwrap_or_else(|| panic!("sphere {id} is not drawn"));
        let off = (at[0] - f64::from(want[0])).hypot(at[1] - f64::from(want[1]));
        assert!(off < 0.6, "sphere {id} drawn at {at:?}, projected at {want:?}");
    }
}

#[test]
fn a_lens_that_folds_its_image_over_is_refused_and_projects_nothing_beyond_the_fold() {
    // k1 = −0.5, k2 = 0.1 folds at r = 1 (scene/distortion.rs): an image reaching past it is
    // refused, and a point past it has no pixel.
    let folding = Distortion::RadialTangential { k1: -0.5, k2: 0.1, p1: 0.0, p2: 0.0, k3: 0.0 };
    let wide = lens_view(100.0, (200.0, 150.0), (400, 300), Some(folding));
    let renderer = CpuRenderer::new();
    let prepared = renderer.prepare(&spheres(BARREL).0).unwrap();
    let e = renderer.render(&prepared, &wide).unwrap_err();
    assert!(e.to_string().contains("lens distortion"), "{e}");
    assert!(wide.project(Vec3::new(0.5, 0.0, -1.0)).is_some());
    assert!(wide.project(Vec3::new(1.2, 0.0, -1.0)).is_none());
    // A 0×0 view is refused as any empty view is, not planned.
    let mut empty = view(Some(BARREL));
    (empty.width, empty.height) = (0, 0);
    assert!(renderer.render(&prepared, &empty).unwrap_err().to_string().contains("empty"));
}
