//! The two tiers of pipelines (generic ones per structure, a scene's own baked ones, compiled in
//! the background) and the pipeline cache on disk. The pictures of both tiers are held to the
//! reference over the whole verification matrix in `tests/verify.rs`; here, what the tiers do.

mod common;

use std::path::Path;
use std::process::Command;

use common::cli::{asset, stderr};
use common::gltf_files::temp_dir;
use common::*;
use glam::Vec3;
use halfway::golden::{compare, gpu_vs_reference};
use halfway::{
    Attenuation, ColorFormat, GpuOptions, GpuRenderer, ImportOptions, Light, PipelineCache, Scene, Tier, View,
    load_gltf,
};

fn spheres() -> Scene {
    load_gltf(asset("spheres.gltf"), &ImportOptions::default()).unwrap().scene
}

fn float_view_of(scene: &Scene, width: u32, height: u32) -> View {
    let mut view = View::new(scene.cameras[0].clone(), width, height);
    view.format = ColorFormat::LinearF32;
    view
}

fn own_renderer(bake_after: Option<u32>) -> GpuRenderer {
    let options = GpuOptions::default().with_bake_after(bake_after).with_cache(PipelineCache::Off);
    GpuRenderer::new(&options).expect("a wgpu adapter")
}

#[test]
fn a_scene_rendered_often_bakes_in_the_background_and_draws_the_same_picture() {
    let renderer = own_renderer(Some(2));
    let scene = spheres();
    let prepared = renderer.prepare(&scene).unwrap();
    let view = float_view_of(&scene, 96, 54);
    let first = renderer.render(&prepared, &view).unwrap();
    assert_eq!(prepared.tier(), Tier::Generic);
    // The second frame is due for a bake: it starts behind it, and the frame does not wait.
    renderer.render(&prepared, &view).unwrap();
    assert_eq!(prepared.tier(), Tier::Generic);
    prepared.wait_for_bake();
    assert!(prepared.baked_pipelines() > 0, "nothing was baked");
    let baked = renderer.render(&prepared, &view).unwrap();
    assert_eq!(prepared.tier(), Tier::Baked);
    assert_eq!(bytes_differ(&baked, &first), None, "the baked tier's picture differs from the generic one's");
    // Both are the reference's picture.
    let cpu = render_cpu(&scene, &view);
    assert!(compare(&baked, &cpu, &gpu_vs_reference(ColorFormat::LinearF32)).unwrap().passed());

    // New lights: the lights were baked, so what was baked goes, and the next frames are the
    // generic tier's, with the new lights, until a bake catches up.
    let mut prepared = prepared;
    let mut relit = scene.clone();
    relit.lights = vec![Light::point(Vec3::new(0.0, 3.0, 4.0), Vec3::new(9.0, 6.0, 3.0), Attenuation::INVERSE_SQUARE)];
    renderer.set_lights(&mut prepared, &relit.lights).unwrap();
    let after = renderer.render(&prepared, &view).unwrap();
    assert_eq!(prepared.tier(), Tier::Generic);
    let expected = render_cpu(&relit, &view);
    let report = compare(&after, &expected, &gpu_vs_reference(ColorFormat::LinearF32)).unwrap();
    assert!(report.passed(), "the frame after set_lights: {report}");
}

#[test]
fn a_renderer_that_never_bakes_draws_generic_frames_only() {
    let renderer = own_renderer(None);
    let scene = spheres();
    let prepared = renderer.prepare(&scene).unwrap();
    let view = float_view_of(&scene, 32, 18);
    for _ in 0..6 {
        renderer.render(&prepared, &view).unwrap();
    }
    prepared.wait_for_bake();
    assert_eq!((prepared.tier(), prepared.baked_pipelines()), (Tier::Generic, 0));
}

#[test]
fn scenes_of_one_structure_share_their_generic_pipelines() {
    let renderer = own_renderer(None);
    let view_of = |scene: &Scene| float_view_of(scene, 24, 16);
    let render = |scene: &Scene| {
        let prepared = renderer.prepare(scene).unwrap();
        renderer.render(&prepared, &view_of(scene)).unwrap()
    };
    let base = spheres();
    render(&base);
    let count = renderer.generic_pipelines();
    assert!(count > 0);
    // Thirty scenes with other colors and other light values: no new pipeline.
    for i in 0..30 {
        let mut scene = base.clone();
        let t = i as f32 / 30.0;
        for m in &mut scene.materials {
            m.k_d = Vec3::new(t, 1.0 - t, 0.5);
        }
        for l in &mut scene.lights {
            l.intensity *= 0.5 + t;
        }
        render(&scene);
    }
    assert_eq!(renderer.generic_pipelines(), count, "scenes that differ only in values built new pipelines");

    // Point lights in buckets: 3 and 4 point lights are one structure (the buffer pads the 3 to
    // 4 with lights of no intensity), 5 another; each picture is the reference's.
    let lit = |n: usize| {
        let mut scene = base.clone();
        scene.lights = (0..n)
            .map(|i| {
                let a = i as f32 * 1.7;
                Light::point(
                    Vec3::new(3.0 * a.cos(), 2.0, 3.0 * a.sin() + 2.0),
                    Vec3::splat(3.0),
                    Attenuation::INVERSE_SQUARE,
                )
            })
            .collect();
        scene
    };
    let counts: Vec<usize> = [3, 4, 5]
        .iter()
        .map(|&n| {
            let scene = lit(n);
            let gpu = render(&scene);
            let report =
                compare(&gpu, &render_cpu(&scene, &view_of(&scene)), &gpu_vs_reference(ColorFormat::LinearF32));
            assert!(report.unwrap().passed(), "{n} point lights");
            renderer.generic_pipelines()
        })
        .collect();
    assert_eq!(counts[0], counts[1], "3 and 4 point lights built separate pipelines");
    assert!(counts[2] > counts[1], "5 point lights took the 4 lights' pipelines");
}

/// Runs `halfway` with `args`, its caches (ours and Mesa's) under `cache_home`.
fn halfway_with_cache(cache_home: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_halfway")).args(args).env("XDG_CACHE_HOME", cache_home).output().unwrap()
}

fn render_args<'a>(out: &'a str, spheres: &'a str) -> Vec<&'a str> {
    vec!["render", spheres, "-o", out, "--size", "32x18", "--samples", "1"]
}

/// The pipeline cache files under `cache_home`.
fn cache_files(cache_home: &Path) -> Vec<std::path::PathBuf> {
    std::fs::read_dir(cache_home.join("halfway")).map_or_else(
        |_| Vec::new(),
        |dir| dir.map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "bin")).collect(),
    )
}

#[test]
fn the_pipeline_cache_is_kept_refuses_a_corrupt_file_and_survives_two_writers() {
    let dir = temp_dir("pipeline-cache");
    let (home, out) = (dir.join("cache"), dir.join("out.png"));
    let (out, spheres) = (out.to_str().unwrap(), asset("spheres.gltf"));
    let render = || {
        let run = halfway_with_cache(&home, &render_args(out, &spheres));
        assert!(run.status.success(), "{}", stderr(&run));
        stderr(&run)
    };
    render();
    let files = cache_files(&home);
    // A file is kept where the device has wgpu's PIPELINE_CACHE (Vulkan's, lavapipe's too): the
    // process's renderer is on the adapter the command line picks by default.
    let kept = renderer().context().device.features().contains(halfway::wgpu::Features::PIPELINE_CACHE);
    if !kept {
        assert!(files.is_empty(), "an adapter without PIPELINE_CACHE wrote {files:?}");
        common::skip("the adapter has no pipeline cache (PIPELINE_CACHE): there is no file to check");
        return;
    }
    assert_eq!(files.len(), 1, "the adapter has PIPELINE_CACHE, so one file is kept: {files:?}");
    assert!(std::fs::read(&files[0]).unwrap().starts_with(b"halfway\x01"));
    assert!(!render().contains("warning"), "the file written was not trusted");

    // A corrupt file: one warning, the picture all the same, and a trusted file again after.
    std::fs::write(&files[0], b"not what halfway wrote").unwrap();
    std::fs::remove_file(out).unwrap();
    let err = render();
    assert!(err.contains("warning: pipeline cache") && err.contains("ignored"), "{err}");
    assert!(Path::new(out).is_file(), "no picture with a corrupt cache");
    assert!(!render().contains("warning"), "the corrupt file was not replaced");

    // Two processes writing at once: the file is whole afterwards, and no temporary is left.
    std::fs::remove_file(&files[0]).unwrap();
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_halfway"))
            .args(render_args(out, &spheres))
            .env("XDG_CACHE_HOME", &home)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    for child in [a, b] {
        let done = child.wait_with_output().unwrap();
        assert!(done.status.success(), "{}", String::from_utf8_lossy(&done.stderr));
    }
    assert!(!render().contains("warning"), "two writers left a file that is not trusted");
    let left: Vec<_> = std::fs::read_dir(home.join("halfway")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(left, files, "temporary files were left");
}

#[test]
fn no_cache_writes_nothing() {
    let dir = temp_dir("no-cache");
    let home = dir.join("cache");
    let out = dir.join("out.png");
    let spheres = asset("spheres.gltf");
    let mut args = render_args(out.to_str().unwrap(), &spheres);
    args.push("--no-cache");
    let run = halfway_with_cache(&home, &args);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(out.is_file());
    // Neither halfway's pipeline cache nor Mesa's shader cache: nothing under the cache home.
    assert!(!home.exists(), "--no-cache wrote {:?}", std::fs::read_dir(&home).map(|d| d.count()));
}

/// naga's parse and validation of `source`, its error written out where it fails.
fn validate_wgsl(path: &Path, source: &str) {
    let module = naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(source)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(source)));
}

#[test]
fn the_wgsl_dump_holds_the_generic_module_and_the_scenes_baked_one_with_its_lights() {
    // The folder is the renderer's option, not the environment's: this test does not race the
    // others (which read HALFWAY_DUMP_WGSL through GpuOptions::default(), once).
    let folder = temp_dir("wgsl-dump").join("modules");
    let options =
        GpuOptions::default().with_bake_after(None).with_cache(PipelineCache::Off).with_dump_wgsl(Some(folder.clone()));
    let renderer = GpuRenderer::new(&options).expect("a wgpu adapter");
    let mut scene = spheres();
    scene.lights = vec![
        Light::directional(Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.75, 0.5, 0.25)),
        Light::point(Vec3::new(1.5, 3.25, 4.0), Vec3::new(9.25, 6.5, 3.125), Attenuation::INVERSE_SQUARE),
    ];
    let prepared = renderer.prepare(&scene).unwrap();
    let view = float_view_of(&scene, 32, 18);
    renderer.render(&prepared, &view).unwrap();
    renderer.bake(&prepared, &view).unwrap();
    prepared.wait_for_bake();
    assert!(prepared.baked_pipelines() > 0, "nothing was baked");

    let mut generic = Vec::new();
    let mut baked = Vec::new();
    for entry in std::fs::read_dir(&folder).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        assert!(name.ends_with(".wgsl"), "{name}: not a module (a temporary file left?)");
        let source = std::fs::read_to_string(&path).unwrap();
        validate_wgsl(&path, &source);
        if name.starts_with("blinn_phong-baked-") {
            baked.push(source);
        } else {
            assert!(name.starts_with("blinn_phong-"), "{name}");
            generic.push(source);
        }
    }
    // The shader as written, once, and the scene's own module with its lights as constants.
    assert_eq!(generic.len(), 1, "generic modules");
    assert!(generic[0].contains("const BAKED_LIGHTS: bool = false;"));
    assert!(!baked.is_empty(), "no baked module was written");
    for source in &baked {
        assert!(source.contains("const BAKED_LIGHTS: bool = true;"));
        for value in ["vec3<f32>(0.75f, 0.5f, 0.25f)", "vec3<f32>(1.5f, 3.25f, 4.0f)", "vec3<f32>(9.25f, 6.5f, 3.125f)"]
        {
            assert!(source.contains(value), "{value} is not in the baked module");
        }
    }
}

#[test]
fn a_warm_up_changes_no_frame_and_takes_any_format_and_sample_count() {
    // The warm-up only submits a resolve of its own: the frames after it are those of a renderer
    // that never warmed up, at every format it can multisample, and it accepts what it cannot
    // (float frames without the adapter's formats, one sample) as nothing to do.
    let scene = spheres();
    let (plain, warmed) = (own_renderer(None), own_renderer(None));
    for format in [ColorFormat::Srgb8, ColorFormat::Linear8, ColorFormat::LinearF32] {
        for (samples, size) in [(4, (48, 27)), (1, (48, 27)), (4, (64, 64))] {
            warmed.warm_up(format, samples, size).unwrap();
        }
    }
    let (a, b) = (plain.prepare(&scene).unwrap(), warmed.prepare(&scene).unwrap());
    for format in [ColorFormat::Srgb8, ColorFormat::Linear8] {
        let mut view = View::new(scene.cameras[0].clone(), 48, 27);
        (view.format, view.samples) = (format, 4);
        let (x, y) = (plain.render(&a, &view).unwrap(), warmed.render(&b, &view).unwrap());
        assert!(x.color == y.color, "{format:?}: the warmed renderer drew another frame");
    }
}

/// The files of Mesa's shader cache under `cache_home` (its entries; not its index).
fn mesa_cache_entries(cache_home: &Path) -> usize {
    fn count(dir: &Path) -> usize {
        std::fs::read_dir(dir).map_or(0, |entries| {
            entries
                .flatten()
                .map(|e| match e.file_type() {
                    Ok(t) if t.is_dir() => count(&e.path()),
                    Ok(t) if t.is_file() && e.file_name() != "index" => 1,
                    _ => 0,
                })
                .sum()
        })
    }
    std::fs::read_dir(cache_home).map_or(0, |entries| {
        entries
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with("mesa_shader_cache"))
            .map(|e| count(&e.path()))
            .sum()
    })
}

/// The worker of the test below, in a process of its own (the driver reads its cache's place
/// once): shadowed frames of spheres.gltf with maps of `map_size` texels until its bake is
/// ready, and with `baked_frame` one frame more, which the baked tier draws.
fn shadowed_bake_worker(map_size: u32, baked_frame: bool) {
    let renderer = own_renderer(Some(2));
    let scene = spheres();
    let prepared = renderer.prepare(&scene).unwrap();
    let mut view = View::new(scene.cameras[0].clone(), 64, 36);
    view.shadows = halfway::Shadows::of(halfway::ShadowLights::All);
    view.shadows.map_size = map_size;
    for _ in 0..2 {
        renderer.render(&prepared, &view).unwrap();
    }
    prepared.wait_for_bake();
    assert!(prepared.baked_pipelines() > 0, "nothing was baked");
    if baked_frame {
        renderer.render(&prepared, &view).unwrap();
        assert_eq!(prepared.tier(), Tier::Baked);
    }
}

#[test]
fn a_shadowed_scenes_first_baked_frame_finds_its_code_compiled_by_the_bake() {
    // On llvmpipe a draw compiles at its first use, so the bake draws each baked pipeline once
    // on a device of its own and the driver's disk cache hands the code on. Its warm-up draws
    // must bind resources of the kinds the frame's draws bind: with the blank one-layer map in
    // place of a shadowed pass's five, llvmpipe compiled another variant, and the first baked
    // frame compiled on the render thread (up to 1.4 s, once per new shader). Here the first
    // process bakes and draws no baked frame; the second, with the same caches, bakes (all of
    // it found on disk) and draws one: no new entry in Mesa's cache means it compiled nothing.
    if let (Ok(which), Ok(size)) = (std::env::var("HALFWAY_TEST_BAKE_WORKER"), std::env::var("HALFWAY_TEST_MAP_SIZE")) {
        return shadowed_bake_worker(size.parse().unwrap(), which == "baked");
    }
    if !halfway::list_adapters(None).first().is_some_and(|a| a.name.contains("llvmpipe")) {
        common::skip("the default adapter is not llvmpipe, whose compiles the bake's warm-up is for");
        return;
    }
    // The default size, and one whose side is not a power of two (llvmpipe tells them apart).
    for map_size in [2048, 1000] {
        let dir = temp_dir(&format!("bake-warm-up-{map_size}"));
        let worker = |which: &str| {
            let mut run = Command::new(std::env::current_exe().unwrap());
            run.args(["--exact", "a_shadowed_scenes_first_baked_frame_finds_its_code_compiled_by_the_bake"])
                .env("HALFWAY_TEST_BAKE_WORKER", which)
                .env("HALFWAY_TEST_MAP_SIZE", map_size.to_string())
                .env("XDG_CACHE_HOME", &dir)
                .env("MESA_SHADER_CACHE_DIR", dir.join("mesa_shader_cache"));
            // Mesa's cache on, one file per entry (what the count below reads).
            for off in ["MESA_SHADER_CACHE_DISABLE", "MESA_GLSL_CACHE_DISABLE", "MESA_DISK_CACHE_SINGLE_FILE"] {
                run.env_remove(off);
            }
            let run = run.env_remove("MESA_DISK_CACHE_DATABASE").output().unwrap();
            assert!(run.status.success(), "the {which} worker failed: {}", stderr(&run));
            mesa_cache_entries(&dir)
        };
        let baked = worker("bakes");
        assert!(baked > 0, "Mesa's shader cache under {} holds nothing: is it on?", dir.display());
        let after_a_baked_frame = worker("baked");
        assert_eq!(
            after_a_baked_frame, baked,
            "maps of {map_size}: the first baked frame compiled code its bake's warm-up did not"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
