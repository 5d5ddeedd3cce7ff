//! Cameras stated by intrinsics (fx, fy, cx, cy in pixels) on both renderers: hand-computed
//! pixels of points at known camera coordinates, an off-center principal point and fx ≠ fy, exact
//! depth, the symmetric case against glTF's perspective, the renderers against each other, and
//! the mistakes refused.

mod common;

use common::gltf_files::temp_dir;
use common::*;
use glam::{Mat4, Vec3};
use halfway::{
    Aov, Camera, ColorFormat, CpuRenderer, Error, ImportOptions, Projection, Scene, View, ViewError, ViewSpec, golden,
    load_gltf, shapes,
};

/// 64×48 pixels, fx ≠ fy, the principal point well off the center (32, 24); znear 1, zfar 9.
const K: Projection = Projection::Intrinsics {
    fx: 70.0,
    fy: 50.0,
    cx: 20.0,
    cy: 30.0,
    width: 64,
    height: 48,
    znear: 1.0,
    zfar: Some(9.0),
    distortion: None,
};

/// A camera at the origin with glTF's axes (looking down −Z, +Y up): camera space is world space.
fn at_origin(projection: Projection) -> Camera {
    Camera { name: Some("k".into()), projection, world_from_view: Mat4::IDENTITY }
}

/// An emissive white material: covered pixels are exactly 1, the rest the zero background.
fn white() -> halfway::Material {
    let mut m = black();
    m.k_e = Vec3::ONE;
    m
}

/// The point of OpenCV camera coordinates (x right, y down, z forward) that pixel (u, v) sees
/// at depth `z`, in glTF's camera space (y up, looking down −z).
fn seen_at(k: Projection, u: f32, v: f32, z: f32) -> Vec3 {
    let Projection::Intrinsics { fx, fy, cx, cy, .. } = k else { unreachable!() };
    let (x, y) = ((u - cx) * z / fx, (v - cy) * z / fy);
    Vec3::new(x, -y, -z)
}

/// A rectangle facing the camera, `half_px` pixels either side of pixel (u, v) at depth `z`.
fn rectangle(scene: &mut Scene, k: Projection, u: f32, v: f32, z: f32, half_px: f32) {
    let Projection::Intrinsics { fx, fy, .. } = k else { unreachable!() };
    let m = scene.add_material(white());
    let quad = scene.add_mesh(shapes::quad(1.0, 0.0, m));
    let scale = Vec3::new(half_px * z / fx, half_px * z / fy, 1.0);
    scene.add_instance(quad, Mat4::from_translation(seen_at(k, u, v, z)) * Mat4::from_scale(scale));
}

/// The pixels of `frame` brighter than half, as (column, row).
fn lit(frame: &halfway::Frame) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 0..frame.height {
        for x in 0..frame.width {
            if frame.linear(x, y)[0] > 0.5 {
                out.push((x, y));
            }
        }
    }
    out
}

#[test]
fn points_at_known_camera_coordinates_land_at_fx_x_over_z_plus_cx() {
    // Two rectangles 1.25 px either side of their centers: one on the optical axis (it must
    // cover the four pixels around (cx, cy) = (20, 30)), one at u = 40.5, v = 12.5 (a 3×3 block
    // around pixel (40, 12)). An error of half a pixel in either axis changes either block.
    let mut scene = Scene::new();
    rectangle(&mut scene, K, 20.0, 30.0, 4.0, 1.25);
    rectangle(&mut scene, K, 40.5, 12.5, 6.0, 1.25);
    let mut expected: Vec<(u32, u32)> = Vec::new();
    for y in 11..=13 {
        expected.extend((39..=41).map(|x| (x, y)));
    }
    for y in 29..=30 {
        expected.extend((19..=20).map(|x| (x, y)));
    }
    expected.sort_by_key(|&(x, y)| (y, x));
    let view = float_view(at_origin(K), 64, 48);
    for (name, frame) in render(&scene, &view).each() {
        assert_eq!(lit(frame), expected, "{name}");
    }
    // The same in numbers: the axis point's clip coordinates are the principal point's.
    let c = view.camera.clip_from_view(view.aspect()) * Vec3::new(0.0, 0.0, -4.0).extend(1.0);
    let (u, v) = ((c.x / c.w + 1.0) * 32.0, (1.0 - c.y / c.w) * 24.0);
    assert!((u - 20.0).abs() < 1e-5 && (v - 30.0).abs() < 1e-5, "({u}, {v})");
}

#[test]
fn a_fronto_parallel_plane_has_exact_depth() {
    // A plane 4 m in front, filling the view: the depth buffer is n (F − d) / (d (F − n)) =
    // 1 · 5 / (4 · 8) = 0.15625 and the Depth AOV 4 at every pixel, the corners too.
    let mut scene = Scene::new();
    let m = scene.add_material(white());
    let quad = scene.add_mesh(shapes::quad(100.0, -4.0, m));
    scene.add_instance(quad, Mat4::IDENTITY);
    let view = float_view(at_origin(K), 64, 48);
    let prepared = (renderer().prepare(&scene).unwrap(), CpuRenderer::new().prepare(&scene).unwrap());
    let aovs = [
        ("gpu", renderer().render_aov(&prepared.0, &view, Aov::Depth).unwrap()),
        ("cpu", CpuRenderer::new().render_aov(&prepared.1, &view, Aov::Depth).unwrap()),
    ];
    let frames = render(&scene, &view);
    for ((name, frame), (_, aov)) in frames.each().into_iter().zip(&aovs) {
        for (x, y) in [(0, 0), (63, 0), (0, 47), (63, 47), (20, 30), (40, 12)] {
            let d = frame.depth_at(x, y).unwrap();
            assert!((d - 0.15625).abs() <= 1e-6, "{name} depth buffer ({x}, {y}): {d}");
            let z = aov.value(x, y).unwrap()[0];
            assert!((z - 4.0).abs() <= 4e-5, "{name} Depth AOV ({x}, {y}): {z}");
        }
    }
}

/// The scene `assets/spheres.gltf`, lit as its file says, and its default camera's placement.
fn spheres() -> (Scene, Camera) {
    let path = format!("{}/assets/spheres.gltf", env!("CARGO_MANIFEST_DIR"));
    let scene = load_gltf(&path, &ImportOptions::default()).unwrap().scene;
    let view = View::resolve(&scene, &ViewSpec::default().with_size(Some((96, 64)))).unwrap();
    (scene, view.camera)
}

#[test]
fn symmetric_intrinsics_are_gltfs_perspective() {
    // cx = w/2, cy = h/2, fx = fy = h / (2 tan(yfov/2)): the same projection as glTF's. The two
    // matrices are computed by different arithmetic (f / aspect against 2 fx / w), so they agree
    // to a few ulps, not bit for bit, and a rasterizer may decide an edge pixel differently: the
    // pictures are held to the GPU-vs-reference tolerance, each renderer against itself.
    let (scene, camera) = spheres();
    let (w, h) = (96u32, 64u32);
    let yfov = 0.7f32;
    let f = h as f32 / (2.0 * (0.5 * yfov).tan());
    let perspective = Camera {
        projection: Projection::Perspective { yfov, aspect_ratio: None, znear: 0.1, zfar: Some(50.0) },
        ..camera.clone()
    };
    let intrinsics = Camera {
        projection: Projection::Intrinsics {
            fx: f,
            fy: f,
            cx: 0.5 * w as f32,
            cy: 0.5 * h as f32,
            width: w,
            height: h,
            znear: 0.1,
            zfar: Some(50.0),
            distortion: None,
        },
        ..camera
    };
    let aspect = w as f32 / h as f32;
    let (a, b) = (perspective.clip_from_view(aspect), intrinsics.clip_from_view(aspect));
    assert!(a.abs_diff_eq(b, 1e-6), "{a} against {b}");
    let tolerance = golden::gpu_vs_reference(ColorFormat::LinearF32);
    let ours = render(&scene, &float_view(intrinsics, w, h));
    let theirs = render(&scene, &float_view(perspective, w, h));
    for ((name, i), (_, p)) in ours.each().into_iter().zip(theirs.each()) {
        let report = golden::compare(i, p, &tolerance).unwrap();
        assert!(report.passed(), "{name}: {report}");
    }
}

#[test]
fn the_renderers_agree_on_an_off_center_view() {
    let (scene, camera) = spheres();
    let k = Projection::Intrinsics {
        fx: 110.0,
        fy: 90.0,
        cx: 30.0,
        cy: 40.0,
        width: 96,
        height: 64,
        znear: 0.1,
        zfar: None,
        distortion: None,
    };
    let view = float_view(Camera { projection: k, ..camera }, 96, 64);
    let frames = render(&scene, &view);
    let covered = (0..96 * 64).filter(|i| frames.cpu.linear(i % 96, i / 96)[3] > 0.5).count();
    assert!(covered > 1000, "the spheres are in view: {covered} pixels");
    let report = golden::compare(&frames.gpu, &frames.cpu, &golden::gpu_vs_reference(ColorFormat::LinearF32)).unwrap();
    eprintln!("off-center spheres: {report}");
    assert!(report.passed(), "{report}");
}

#[test]
fn a_view_of_the_intrinsics_scaled_is_the_same_picture_at_another_resolution() {
    // Twice the size: the rectangle 1.2 px either side of (40.5, 12.5) in the 64×48 image is
    // 2.4 px either side of (81, 25) in the 128×96 one, [78.6, 83.4] × [22.6, 27.4], covering the
    // centers of columns 79..=82 and rows 23..=26.
    let mut scene = Scene::new();
    rectangle(&mut scene, K, 40.5, 12.5, 6.0, 1.2);
    let mut expected: Vec<(u32, u32)> = Vec::new();
    for y in 23..=26 {
        expected.extend((79..=82).map(|x| (x, y)));
    }
    let view = float_view(at_origin(K), 128, 96);
    for (name, frame) in render(&scene, &view).each() {
        assert_eq!(lit(frame), expected, "{name}");
    }
}

#[test]
fn mistakes_are_refused_naming_the_camera() {
    let scene = quad_scene(white());
    let with = |k: Projection| View::new(at_origin(k), 64, 48);
    let bad = |change: fn(&mut Projection)| {
        let mut k = K;
        change(&mut k);
        k
    };
    let cases: [(Projection, &str); 5] = [
        (
            bad(|k| {
                if let Projection::Intrinsics { fx, .. } = k {
                    *fx = 0.0
                }
            }),
            "fx 0",
        ),
        (
            bad(|k| {
                if let Projection::Intrinsics { fy, .. } = k {
                    *fy = f32::NAN
                }
            }),
            "fy NaN",
        ),
        (
            bad(|k| {
                if let Projection::Intrinsics { cx, .. } = k {
                    *cx = 1000.0
                }
            }),
            "principal point (1000, 30)",
        ),
        (
            bad(|k| {
                if let Projection::Intrinsics { znear, .. } = k {
                    *znear = 0.0
                }
            }),
            "znear 0",
        ),
        (
            bad(|k| {
                if let Projection::Intrinsics { zfar, .. } = k {
                    *zfar = Some(0.5)
                }
            }),
            "zfar 0.5",
        ),
    ];
    for (k, said) in cases {
        let cpu = CpuRenderer::new();
        let errors = [
            ("gpu", renderer().render(&renderer().prepare(&scene).unwrap(), &with(k)).unwrap_err()),
            ("cpu", cpu.render(&cpu.prepare(&scene).unwrap(), &with(k)).unwrap_err()),
        ];
        for (name, e) in errors {
            let Error::Scene(e) = &e else { panic!("{name}: {e}") };
            assert_eq!(e.item, "camera \"k\"", "{name}");
            assert!(e.problem.contains(said), "{name}: {e}");
        }
        // The scene's own cameras are checked with the scene.
        let mut scene = scene.clone();
        scene.cameras.push(at_origin(k));
        let e = scene.validate().unwrap_err();
        assert_eq!(e.item, "camera 0 \"k\"");
    }
    // A view of another aspect would stretch the picture.
    let view = View::new(at_origin(K), 64, 64);
    let e = renderer().render(&renderer().prepare(&scene).unwrap(), &view).unwrap_err();
    assert!(matches!(e, Error::View(ViewError::IntrinsicsAspect { width: 64, height: 64, .. })), "{e}");
    let e = CpuRenderer::new().render(&CpuRenderer::new().prepare(&scene).unwrap(), &view).unwrap_err();
    assert!(e.to_string().contains("64x48"), "{e}");
    // Half the size, each side rounded (33 for 32), is accepted and is the same picture: K
    // scales with the view per axis (u · 33/64, v · 24/48). A rectangle over [30, 50] × [8, 28]
    // of the 64×48 image covers the centers of columns 30..=49 and rows 8..=27 there, and
    // [15.47, 25.78] × [4, 14] at 33×24: columns 15..=25, rows 4..=13.
    let mut scene = Scene::new();
    rectangle(&mut scene, K, 40.0, 18.0, 5.0, 10.0);
    for ((w, h), columns, rows) in [((64, 48), 30..=49, 8..=27), ((33, 24), 15..=25, 4..=13)] {
        let expected: Vec<(u32, u32)> = rows.flat_map(|y| columns.clone().map(move |x| (x, y))).collect();
        for (name, frame) in render(&scene, &float_view(at_origin(K), w, h)).each() {
            assert_eq!(lit(frame), expected, "{name} at {w}x{h}");
        }
    }
}

#[test]
fn gltf_says_symmetric_intrinsics_and_refuses_the_rest() {
    let mut scene = quad_scene(white());
    let symmetric = Projection::Intrinsics {
        fx: 50.0,
        fy: 50.0,
        cx: 32.0,
        cy: 24.0,
        width: 64,
        height: 48,
        znear: 1.0,
        zfar: None,
        distortion: None,
    };
    scene.cameras.push(at_origin(symmetric));
    let dir = std::env::temp_dir().join(format!("halfway-intrinsics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("symmetric.gltf");
    halfway::write_gltf(&scene, &path).unwrap();
    let back = load_gltf(&path, &ImportOptions::default()).unwrap().scene;
    let Projection::Perspective { yfov, aspect_ratio, znear, zfar } = back.cameras[0].projection else {
        panic!("{:?}", back.cameras[0].projection)
    };
    assert!((yfov - 2.0 * (24.0f32 / 50.0).atan()).abs() < 1e-6, "{yfov}");
    assert_eq!((aspect_ratio, znear, zfar), (Some(64.0 / 48.0), 1.0, None));
    scene.cameras[0].projection = K;
    let e = halfway::write_gltf(&scene, &path).unwrap_err();
    assert!(e.to_string().contains("camera 0") && e.to_string().contains("principal point"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `halfway render` of `assets/spheres.gltf` from every camera of `cameras` (a JSON list), as
/// `<dir>/<camera>.png` with sidecars; the run's output.
fn render_cameras(dir: &std::path::Path, file: &str, cameras: &serde_json::Value) -> std::process::Output {
    let path = dir.join(format!("cameras-{file}"));
    std::fs::write(&path, cameras.to_string()).unwrap();
    let pattern = dir.join("{camera}.png");
    let spheres = cli::asset("spheres.gltf");
    let args = ["render", &spheres, "-o", pattern.to_str().unwrap(), "--cameras", path.to_str().unwrap()];
    cli::halfway(&[&args[..], &["--sidecar", "--force", "-q"]].concat())
}

/// The numbers of a JSON matrix, row by row, as the f32s they were written from.
fn f32s(rows: &serde_json::Value) -> Vec<f32> {
    let rows = rows.as_array().unwrap().iter().map(|r| r.as_array().unwrap());
    rows.flatten().map(|x| x.as_f64().unwrap() as f32).collect()
}

/// The bytes of `<dir>/<name>`.
fn read(dir: &std::path::Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A glTF camera placement at (1.5, 1, 5) looking at (0, 0.2, 0), and its OpenCV twin (the same
/// camera with its y and z axes turned around), as 4 rows each.
fn twin_poses() -> ([[f32; 4]; 4], [[f32; 4]; 4]) {
    let gl = Camera::look_at(Vec3::new(1.5, 1.0, 5.0), Vec3::new(0.0, 0.2, 0.0), Vec3::Y, K).world_from_view;
    let cv = gl * Mat4::from_scale(Vec3::new(1.0, -1.0, -1.0));
    (gl.transpose().to_cols_array_2d(), cv.transpose().to_cols_array_2d())
}

#[test]
fn an_opencv_pose_and_its_gltf_twin_give_the_same_picture() {
    let dir = temp_dir("intrinsics-twins");
    let (gl, cv) = twin_poses();
    let k = [[80.0, 0.0, 40.0], [0.0, 72.0, 20.0], [0.0, 0.0, 1.0]];
    let cameras = serde_json::json!([
        {"name": "gl", "world_from_camera": gl, "K": k, "width": 96, "height": 64},
        {"name": "cv", "world_from_camera": cv, "convention": "opencv", "fx": 80, "fy": 72, "cx": 40, "cy": 20, "width": 96, "height": 64},
        {"name": "gl-yfov", "world_from_camera": gl, "yfov": 0.8},
        {"name": "cv-yfov", "world_from_camera": cv, "convention": "opencv", "yfov": 0.8},
    ]);
    let run = render_cameras(&dir, "twins.json", &cameras);
    assert!(run.status.success(), "{}", cli::stderr(&run));
    assert_eq!(read(&dir, "gl.png"), read(&dir, "cv.png"), "intrinsics");
    assert_eq!(read(&dir, "gl-yfov.png"), read(&dir, "cv-yfov.png"), "yfov");
    assert_ne!(read(&dir, "gl.png"), read(&dir, "gl-yfov.png"), "K is not the yfov camera's");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_view_from_a_sidecars_camera_is_the_same_picture() {
    let dir = temp_dir("intrinsics-sidecar");
    let (_, cv) = twin_poses();
    let k = [[80.0, 0.0, 40.5], [0.0, 72.0, 20.25], [0.0, 0.0, 1.0]];
    let cameras = serde_json::json!([
        {"name": "first", "world_from_camera": cv, "convention": "opencv", "K": k, "width": 96, "height": 64, "znear": 0.5, "zfar": 40},
    ]);
    let run = render_cameras(&dir, "first.json", &cameras);
    assert!(run.status.success(), "{}", cli::stderr(&run));
    let sidecar: serde_json::Value = serde_json::from_slice(&read(&dir, "first.json")).unwrap();
    assert_eq!(f32s(&sidecar["K"]), k.as_flattened());
    assert_eq!(f32s(&sidecar["world_from_camera_opencv"]), cv.as_flattened());
    assert_eq!(sidecar["conventions"]["world_from_camera"], "opengl");
    assert_eq!(sidecar["conventions"]["world_from_camera_opencv"], "opencv");
    assert_eq!(sidecar["projection"]["type"], "intrinsics");
    // The sidecar's own fields, as they are, for both of its placements.
    let image = &sidecar["image"];
    let projection = &sidecar["projection"];
    let again = |name: &str, matrix: &str, convention: &str| {
        serde_json::json!({
            "name": name, "K": sidecar["K"], "width": image["width"], "height": image["height"],
            "znear": projection["znear"], "zfar": projection["zfar"],
            "world_from_camera": sidecar[matrix], "convention": convention,
        })
    };
    let cameras = serde_json::json!([
        again("from-opengl", "world_from_camera", "opengl"),
        again("from-opencv", "world_from_camera_opencv", "opencv"),
    ]);
    let run = render_cameras(&dir, "again.json", &cameras);
    assert!(run.status.success(), "{}", cli::stderr(&run));
    assert_eq!(read(&dir, "first.png"), read(&dir, "from-opengl.png"));
    assert_eq!(read(&dir, "first.png"), read(&dir, "from-opencv.png"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mistakes_in_a_cameras_file_name_the_entry() {
    let dir = temp_dir("intrinsics-mistakes");
    let (gl, _) = twin_poses();
    let mut scaled = gl;
    for row in &mut scaled[..3] {
        row[0] *= 2.0;
    }
    let k = |fx: f32, cx: f32| serde_json::json!([[fx, 0.0, cx], [0.0, 72.0, 20.0], [0.0, 0.0, 1.0]]);
    let cases = [
        (serde_json::json!({"world_from_camera": gl, "K": k(0.0, 40.0), "width": 96, "height": 64}), "fx 0"),
        (serde_json::json!({"world_from_camera": gl, "K": k(-5.0, 40.0), "width": 96, "height": 64}), "fx -5"),
        (
            serde_json::json!({"world_from_camera": gl, "K": k(80.0, 5000.0), "width": 96, "height": 64}),
            "principal point (5000, 20)",
        ),
        (serde_json::json!({"world_from_camera": scaled, "K": k(80.0, 40.0), "width": 96, "height": 64}), "not rigid"),
        (serde_json::json!({"world_from_camera": gl, "convention": "vulkan", "yfov": 0.8}), "convention 'vulkan'"),
        (serde_json::json!({"world_from_camera": gl, "K": k(80.0, 40.0)}), "need width and height"),
        (
            serde_json::json!({"world_from_camera": gl, "fx": 80, "fy": 72, "cx": 40, "width": 96, "height": 64}),
            "all four",
        ),
    ];
    for (i, (entry, said)) in cases.into_iter().enumerate() {
        let mut entry = entry;
        entry["name"] = serde_json::json!("bad");
        let fine = serde_json::json!({"name": "fine", "eye": [0, 0, 5], "target": [0, 0, 0], "yfov": 0.8});
        let run = render_cameras(&dir, &format!("bad-{i}.json"), &serde_json::json!([fine, entry]));
        let err = cli::stderr(&run);
        assert_eq!(run.status.code(), Some(2), "{said}: {err}");
        assert!(err.contains("camera 1 'bad'") && err.contains(said), "{said}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_golden_case_takes_intrinsics_instead_of_its_cameras_projection() {
    // The suite's frame of a case with intrinsics is the reference's frame of the same view built
    // by hand: the resolved camera's placement, K for the case's size, the headlight if unlit.
    let dir = temp_dir("intrinsics-suite");
    let file = format!("{}/assets/spheres.gltf", env!("CARGO_MANIFEST_DIR"));
    let manifest = serde_json::json!({"cases": [{
        "name": "k", "scene": file, "size": [96, 64], "backend": "cpu",
        "intrinsics": {"K": [[110, 0, 30], [0, 90, 40], [0, 0, 1]], "zfar": 30}
    }]});
    let path = dir.join("suite.json");
    std::fs::write(&path, manifest.to_string()).unwrap();
    let manifest = halfway::harness::load_manifest(&path).unwrap();
    let options =
        halfway::harness::SuiteOptions::new(dir.join("report")).with_bless(halfway::golden::Bless::WhereWrong);
    let summary = halfway::harness::run_suite(&manifest, &options).unwrap();
    assert_eq!(summary.exit_code(), 0, "{:?}", summary.cases);
    assert!(
        summary.cases[0].settings.contains("intrinsics fx 110, fy 90, cx 30, cy 40 for 96×64"),
        "{}",
        summary.cases[0].settings
    );
    let golden = golden::read_golden(&dir.join("k.png"), ColorFormat::Srgb8).unwrap();
    let (mut scene, camera) = spheres();
    let k = Projection::Intrinsics {
        fx: 110.0,
        fy: 90.0,
        cx: 30.0,
        cy: 40.0,
        width: 96,
        height: 64,
        znear: 0.01,
        zfar: Some(30.0),
        distortion: None,
    };
    let view = View::new(Camera { projection: k, ..camera }, 96, 64);
    halfway::defaults::light_if_unlit(&mut scene, &view.camera);
    let frame = render_cpu(&scene, &view);
    let report = golden::compare(&frame, &golden, &golden::Tolerance::EXACT).unwrap();
    assert!(report.passed(), "{report}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_size_that_would_stretch_a_cameras_intrinsics_fails_before_rendering() {
    let dir = temp_dir("intrinsics-size");
    let cameras = serde_json::json!([
        {"name": "fine", "eye": [0, 0, 5], "target": [0, 0, 0], "yfov": 0.8},
        {"name": "k", "eye": [0, 0, 5], "target": [0, 0, 0], "K": [[80, 0, 40], [0, 80, 30], [0, 0, 1]], "width": 96, "height": 64},
    ]);
    let path = dir.join("cameras-k.json");
    std::fs::write(&path, cameras.to_string()).unwrap();
    let pattern = dir.join("{camera}.png");
    let spheres = cli::asset("spheres.gltf");
    let run = |size: &str| {
        let args = ["render", &spheres, "-o", pattern.to_str().unwrap(), "--cameras", path.to_str().unwrap()];
        cli::halfway(&[&args[..], &["--size", size, "-q"]].concat())
    };
    let stretched = run("96x96");
    let err = cli::stderr(&stretched);
    assert_eq!(stretched.status.code(), Some(2), "{err}");
    assert!(err.contains("camera 'k' with --size 96x96") && err.contains("96x64"), "{err}");
    assert!(!dir.join("fine.png").exists(), "a job ran before the mistake was found");
    // Half the size keeps the aspect: K scales with it.
    let half = run("48x32");
    assert!(half.status.success(), "{}", cli::stderr(&half));
    assert!(dir.join("k.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_yfov_cameras_sidecar_k_gives_back_its_picture() {
    // A glTF camera's K is its focal length h / (2 tan(yfov / 2)) rounded to f32, so the view
    // from it is the same picture to the GPU-vs-reference tolerance (not bit for bit).
    let dir = temp_dir("intrinsics-yfov-sidecar");
    let (gl, _) = twin_poses();
    let run =
        render_cameras(&dir, "yfov.json", &serde_json::json!([{"name": "yfov", "world_from_camera": gl, "yfov": 0.8}]));
    assert!(run.status.success(), "{}", cli::stderr(&run));
    let sidecar: serde_json::Value = serde_json::from_slice(&read(&dir, "yfov.json")).unwrap();
    let (w, h) = (sidecar["image"]["width"].clone(), sidecar["image"]["height"].clone());
    let again = serde_json::json!([{"name": "k", "K": sidecar["K"], "width": w, "height": h, "world_from_camera": sidecar["world_from_camera"]}]);
    let run = render_cameras(&dir, "k.json", &again);
    assert!(run.status.success(), "{}", cli::stderr(&run));
    let frame = |name: &str| golden::read_golden(&dir.join(name), ColorFormat::Srgb8).unwrap();
    let report =
        golden::compare(&frame("k.png"), &frame("yfov.png"), &golden::gpu_vs_reference(ColorFormat::Srgb8)).unwrap();
    assert!(report.passed(), "{report}");
    std::fs::remove_dir_all(&dir).unwrap();
}
