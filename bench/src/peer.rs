//! The peer turntable of `../shared/peers/README.md`: halfway's side, measured exactly as
//! three.js's is, and, given the peers' folder, three.js's side run in the same session,
//! alternating, so the two are compared as a ratio.
//!
//! Both sides: one sphere mesh (`gen_scenes.py`'s `sphere_2k/100k/1m.glb`), one directional and
//! four point lights fixed in the world (1/d²), ambient 0.03, a 45° camera at distance 3.5 and
//! height 0.6 orbiting the origin, one sample per pixel, 5 warm-up frames, then 100 frames each
//! read back into host memory before the next starts; the figure is the median frame.
//!
//! halfway's side is also measured without cluster culling (the same frames, bit for bit), so
//! that lever's saving shows on its own in every run.
//!
//! With shadows (`--shadows`; three.js's `BENCH_SHADOWS=1`): every light casts, through 2048²
//! maps filtered by PCF, onto three.js's floor (8 m square, 1.2 m under the sphere's center,
//! gray 0.7). three.js redraws its maps every frame; halfway keeps its own while nothing they
//! see moves, so its steady frame is the shadowed shading alone. halfway's side is also
//! measured without shadows on the same scene, floor included, so the shading's share shows.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use glam::Vec3;
use halfway::{
    Attenuation, Camera, GpuRenderer, GpuScene, ImportOptions, Light, Scene, ShadowLights, Shadows, View, load_gltf,
};
use serde_json::{Value, json};

use crate::args::measured_command;
use crate::floors;
use crate::measure::median;
use crate::variants;

/// The meshes, in the order measured.
const MESHES: [&str; 3] = ["sphere_2k", "sphere_100k", "sphere_1m"];
const WARM_UP: usize = 5;
const FRAMES: usize = 100;

/// The peers' lights and ambient, added to the mesh file's scene.
fn peer_scene(file: &Path) -> Result<Scene> {
    let mut scene = load_gltf(file, &ImportOptions::default())?.scene;
    scene.ambient = Vec3::splat(0.03);
    scene.lights = vec![Light::directional(Vec3::new(-0.4, -0.6, -0.7), Vec3::splat(1.5))];
    let inverse_square = Attenuation::new(0.0, 0.0, 1.0);
    for (at, color) in [
        (Vec3::new(2.5, 1.5, 2.0), Vec3::new(1.0, 0.9, 0.8)),
        (Vec3::new(-2.5, 1.0, 2.0), Vec3::new(0.6, 0.7, 1.0)),
        (Vec3::new(0.0, -2.5, 1.5), Vec3::new(0.8, 1.0, 0.8)),
        (Vec3::new(0.0, 2.5, -2.5), Vec3::ONE),
    ] {
        scene.lights.push(Light::point(at, color * 3.0, inverse_square));
    }
    Ok(scene)
}

/// The peers' scene with three.js's shadowed floor (`bench_three.mjs`, `BENCH_SHADOWS=1`): an
/// 8 m square at y = −1.2 facing up, MeshPhongMaterial's gray 0.7 (its default specular
/// 0x111111, shininess 30).
fn peer_scene_with_floor(file: &Path) -> Result<Scene> {
    let mut scene = peer_scene(file)?;
    // 0x111111 is 0.0667 in sRGB, 0.0056 linear.
    let gray = halfway::Material::new(Vec3::splat(0.7), Vec3::splat(0.0056), 30.0);
    let material = scene.add_material(gray.named("floor"));
    let mut floor = halfway::shapes::quad(4.0, 0.0, material);
    // shapes::quad faces +Z in z = 0: turned to face +Y, then lowered to y = −1.2.
    let world = glam::Mat4::from_translation(Vec3::new(0.0, -1.2, 0.0))
        * glam::Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    floor.name = Some("floor".into());
    let mesh = scene.add_mesh(floor);
    scene.add_instance(mesh, world);
    Ok(scene)
}

/// The view at orbit angle `a` (radians): from (3.5 sin a, 0.6, 3.5 cos a) at the origin.
fn peer_view(a: f32, width: u32, height: u32) -> View {
    let eye = Vec3::new(3.5 * a.sin(), 0.6, 3.5 * a.cos());
    let camera = Camera::look_at(eye, Vec3::ZERO, Vec3::Y, Camera::perspective(45f32.to_radians(), 0.1));
    let mut view = View::new(camera, width, height);
    // three.js's background, sRGB (0.1, 0.1, 0.12), in linear light.
    view.background = [0.010, 0.010, 0.0137, 1.0];
    view
}

/// halfway's median frames (ms) on the peer turntable.
struct HalfwaySide {
    frame: f64,
    /// The same frames drawn whole (no cluster culling).
    unculled: f64,
    /// The floors (`floors.rs`): the same frames unlit, and a clear with readback alone.
    flat: f64,
    clear: f64,
}

fn halfway_side(renderer: &GpuRenderer, file: &Path, (w, h): (u32, u32)) -> Result<HalfwaySide> {
    let scene = peer_scene(file)?;
    let unculled = GpuRenderer::from_context(renderer.context().clone())?.with_cluster_culling(false);
    let prepared = renderer.prepare(&scene)?;
    let prepared_unculled = unculled.prepare(&scene)?;
    let flat = renderer.prepare(&floors::flat(&scene))?;
    let clear = renderer.prepare(&floors::clear(&scene))?;
    let sides = [(renderer, &prepared), (&unculled, &prepared_unculled), (renderer, &flat), (renderer, &clear)];
    // A turntable's embedder knows it renders the scene on and on: it asks for the baked
    // pipelines at once; the warm-up frames draw with the generic ones meanwhile, and the
    // measured frames start once every bake is done.
    for (r, p) in sides {
        r.bake(p, &peer_view(0.0, w, h))?;
    }
    let measure = |(renderer, prepared): (&GpuRenderer, &GpuScene)| -> Result<f64> {
        for i in 0..WARM_UP {
            std::hint::black_box(renderer.render(prepared, &peer_view(0.1 * i as f32, w, h))?);
        }
        for (_, p) in sides {
            p.wait_for_bake();
        }
        let mut times = Vec::with_capacity(FRAMES);
        for i in 0..FRAMES {
            let view = peer_view(std::f32::consts::TAU * i as f32 / FRAMES as f32, w, h);
            let t = Instant::now();
            std::hint::black_box(renderer.render(prepared, &view)?);
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        Ok(median(times))
    };
    let [frame, unculled, flat, clear] = sides;
    Ok(HalfwaySide {
        frame: measure(frame)?,
        unculled: measure(unculled)?,
        flat: measure(flat)?,
        clear: measure(clear)?,
    })
}

/// halfway's median frames (ms) on the shadowed turntable: every light casting (the maps drawn
/// once, at the first frame, and kept), and the same scene and views without shadows.
struct ShadowedSide {
    frame: f64,
    unshadowed: f64,
    /// The first frame, which draws the maps (after the warm-up of the unshadowed views).
    first: f64,
}

fn halfway_shadowed_side(renderer: &GpuRenderer, file: &Path, (w, h): (u32, u32)) -> Result<ShadowedSide> {
    let scene = peer_scene_with_floor(file)?;
    let view = |a: f32, shadowed: bool| {
        let mut view = peer_view(a, w, h);
        if shadowed {
            view.shadows = Shadows::of(ShadowLights::All);
        }
        view
    };
    let prepared = renderer.prepare(&scene)?;
    renderer.bake(&prepared, &view(0.0, true))?;
    renderer.bake(&prepared, &view(0.0, false))?;
    let frames = |shadowed: bool| -> Result<f64> {
        for i in 0..WARM_UP {
            std::hint::black_box(renderer.render(&prepared, &view(0.1 * i as f32, shadowed))?);
        }
        prepared.wait_for_bake();
        let mut times = Vec::with_capacity(FRAMES);
        for i in 0..FRAMES {
            let v = view(std::f32::consts::TAU * i as f32 / FRAMES as f32, shadowed);
            let t = Instant::now();
            std::hint::black_box(renderer.render(&prepared, &v)?);
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        Ok(median(times))
    };
    let unshadowed = frames(false)?;
    let t = Instant::now();
    std::hint::black_box(renderer.render(&prepared, &view(0.0, true))?);
    let first = t.elapsed().as_secs_f64() * 1e3;
    Ok(ShadowedSide { frame: frames(true)?, unshadowed, first })
}

/// The peers' meshes that `dir` holds (`gen_scenes.py DIR` writes them), by name; an error where
/// it holds none.
fn peer_meshes(dir: &Path) -> Result<Vec<(&'static str, PathBuf)>> {
    let meshes: Vec<(&str, PathBuf)> =
        MESHES.iter().map(|m| (*m, dir.join(format!("{m}.glb")))).filter(|(_, p)| p.exists()).collect();
    if meshes.is_empty() {
        bail!(
            "{}: no sphere_2k.glb, sphere_100k.glb or sphere_1m.glb; write them with ../shared/peers/gen_scenes.py DIR",
            dir.display()
        );
    }
    Ok(meshes)
}

/// The shadowed turntable: halfway (shadowed, and the same without shadows) against three.js's
/// `BENCH_SHADOWS=1` where `peers` is given, `rounds` times, alternating which goes first.
pub fn peer_turntable_shadowed(
    renderer: &GpuRenderer,
    dir: &Path,
    peers: Option<&Path>,
    size: (u32, u32),
    rounds: u32,
) -> Result<Value> {
    let meshes = peer_meshes(dir)?;
    println!(
        "\npeer turntable with shadows ({}), {}x{}: every light casting (2048² PCF maps) onto an 8 m floor, \
         1 sample, median of {FRAMES} frames with readback after {WARM_UP}; {rounds} round(s), alternating",
        dir.display(),
        size.0,
        size.1
    );
    let mut rows = Vec::new();
    for (name, file) in &meshes {
        let (mut ours, mut plain, mut first, mut theirs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for round in 0..rounds {
            let three_first = round % 2 == 1;
            if let (true, Some(p)) = (three_first, peers) {
                theirs.push(three_side(p, file, size, true)?);
            }
            let side = halfway_shadowed_side(renderer, file, size)?;
            ours.push(side.frame);
            plain.push(side.unshadowed);
            first.push(side.first);
            if let (false, Some(p)) = (three_first, peers) {
                theirs.push(three_side(p, file, size, true)?);
            }
        }
        let (ours_m, plain_m, first_m) = (median(ours.clone()), median(plain.clone()), median(first.clone()));
        let mut row = json!({"mesh": name, "shadowed_ms": ours, "unshadowed_ms": plain, "first_shadowed_ms": first,
                             "shadowed_median_ms": ours_m, "unshadowed_median_ms": plain_m,
                             "first_shadowed_median_ms": first_m});
        let mut line = format!(
            "  {name:<12} halfway shadowed {ours_m:>7.1} ms (unshadowed {plain_m:>6.1} ms, ÷ {:.2}; the frame that \
             draws the maps {first_m:>6.1} ms)",
            ours_m / plain_m
        );
        if !theirs.is_empty() {
            let ratios: Vec<f64> = ours.iter().zip(&theirs).map(|(o, t)| o / t).collect();
            let (three_m, ratio_m) = (median(theirs.clone()), median(ratios.clone()));
            let each: Vec<String> = ratios.iter().map(|r| format!("{r:.3}")).collect();
            line += &format!(
                "\n  {:<12} three.js shadowed {three_m:>7.1} ms   halfway ÷ three.js {ratio_m:.3} (rounds {})",
                "",
                each.join(", ")
            );
            row["three_ms"] = json!(theirs);
            row["three_median_ms"] = json!(three_m);
            row["halfway_over_three"] = json!(ratios);
        }
        println!("{line}");
        rows.push(row);
    }
    Ok(Value::Array(rows))
}

/// `bench_three.mjs MODE ARGS` in a child process, on ANGLE → GL (llvmpipe), three.js's
/// fastest configuration on a machine without a GPU (with `BENCH_SHADOWS=1` where `shadows`):
/// the JSON line it prints.
fn run_three(peers: &Path, mode: &str, args: &[String], shadows: bool) -> Result<Value> {
    let script = peers.join("threejs/bench_three.mjs");
    let mut command = measured_command(Path::new("node"));
    if shadows {
        command.env("BENCH_SHADOWS", "1");
    }
    let run = command
        .arg(&script)
        .arg(mode)
        .args(args)
        .env("BENCH_CHROME_GL", "angle-gl")
        .output()
        .with_context(|| format!("running node {}", script.display()))?;
    if !run.status.success() {
        bail!("{} failed: {}", script.display(), String::from_utf8_lossy(&run.stderr).trim());
    }
    let stdout = String::from_utf8_lossy(&run.stdout);
    let line = stdout.lines().rev().find(|l| l.starts_with('{')).context("bench_three.mjs printed no JSON")?;
    serde_json::from_str(line).context("bench_three.mjs's JSON")
}

/// three.js's median frame (ms): `bench_three.mjs steady` (with `BENCH_SHADOWS=1` where
/// `shadows`).
fn three_side(peers: &Path, file: &Path, (w, h): (u32, u32), shadows: bool) -> Result<f64> {
    let args = [file.to_string_lossy().into_owned(), w.to_string(), h.to_string(), FRAMES.to_string()];
    let result = run_three(peers, "steady", &args, shadows)?;
    if shadows && result["shadows"] != Value::Bool(true) {
        bail!("bench_three.mjs did not draw shadows (its JSON says \"shadows\": {})", result["shadows"]);
    }
    result["frame_median_ms"].as_f64().context("bench_three.mjs's JSON has no frame_median_ms")
}

/// The section: every mesh of `dir` on halfway, and on three.js where `peers` (a copy of
/// `../shared/peers` with `npm ci` done in `threejs/`) is given, `rounds` times, alternating
/// which side goes first. Prints a table and returns the figures.
pub fn peer_turntable(
    renderer: &GpuRenderer,
    dir: &Path,
    peers: Option<&Path>,
    size: (u32, u32),
    rounds: u32,
) -> Result<Value> {
    let meshes = peer_meshes(dir)?;
    println!(
        "\npeer turntable ({}), {}x{}, 1 sample, median of {FRAMES} frames with readback after {WARM_UP}; \
         {rounds} round(s), alternating",
        dir.display(),
        size.0,
        size.1
    );
    let mut rows = Vec::new();
    for (name, file) in &meshes {
        let (mut ours, mut unculled, mut flat, mut clear, mut theirs) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for round in 0..rounds {
            let three_first = round % 2 == 1;
            if let (true, Some(p)) = (three_first, peers) {
                theirs.push(three_side(p, file, size, false)?);
            }
            let side = halfway_side(renderer, file, size)?;
            ours.push(side.frame);
            unculled.push(side.unculled);
            flat.push(side.flat);
            clear.push(side.clear);
            if let (false, Some(p)) = (three_first, peers) {
                theirs.push(three_side(p, file, size, false)?);
            }
        }
        let ratios: Vec<f64> = ours.iter().zip(&theirs).map(|(o, t)| o / t).collect();
        let (ours_m, flat_m, clear_m) = (median(ours.clone()), median(flat.clone()), median(clear.clone()));
        let unculled_m = median(unculled.clone());
        let mut row = json!({"mesh": name, "halfway_ms": ours, "unculled_ms": unculled, "flat_ms": flat,
                             "clear_ms": clear, "halfway_median_ms": ours_m, "unculled_median_ms": unculled_m,
                             "flat_median_ms": flat_m, "clear_median_ms": clear_m});
        let three = if theirs.is_empty() {
            String::new()
        } else {
            let (three_m, ratio_m) = (median(theirs.clone()), median(ratios.clone()));
            row["three_ms"] = json!(theirs);
            row["three_median_ms"] = json!(three_m);
            row["halfway_over_three"] = json!(ratios);
            let each: Vec<String> = ratios.iter().map(|r| format!("{r:.2}")).collect();
            format!(
                "\n  {:<12} three.js {three_m:>7.1} ms   halfway ÷ three.js {ratio_m:.2} ({:.2}x {}; rounds {})",
                "",
                if ratio_m < 1.0 { 1.0 / ratio_m } else { ratio_m },
                if ratio_m < 1.0 { "faster" } else { "slower" },
                each.join(", ")
            )
        };
        println!(
            "  {name:<12} halfway  {ours_m:>7.1} ms (without cluster culling {unculled_m:>5.1} ms; floors: flat {flat_m:>5.1} ms, \
             clear {clear_m:>4.1} ms; ÷flat {:.2}){three}",
            ours_m / flat_m
        );
        rows.push(row);
    }
    Ok(Value::Array(rows))
}

/// halfway's side of "new objects": one long-lived renderer (made before the clock starts, as
/// three.js's is); per file, import, the peers' lights, prepare, one frame at orbit angle 0 read
/// back, drop. The milliseconds of each object.
fn new_objects_halfway(gpu: &halfway::GpuOptions, files: &[PathBuf], (w, h): (u32, u32)) -> Result<Vec<f64>> {
    let renderer = GpuRenderer::new(gpu)?;
    let mut times = Vec::new();
    for file in files {
        let t = Instant::now();
        let scene = peer_scene(file)?;
        let prepared = renderer.prepare(&scene)?;
        std::hint::black_box(renderer.render(&prepared, &peer_view(0.0, w, h))?);
        drop(prepared);
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(times)
}

/// three.js's side: `bench_three.mjs many` over the same files (every .glb of `first`'s folder).
fn new_objects_three(peers: &Path, first: &Path, (w, h): (u32, u32)) -> Result<Vec<f64>> {
    let result =
        run_three(peers, "many", &[first.to_string_lossy().into_owned(), w.to_string(), h.to_string()], false)?;
    let times = result["per_object_ms"].as_array().context("bench_three.mjs's JSON has no per_object_ms")?;
    Ok(times.iter().filter_map(Value::as_f64).collect())
}

/// The first object's time and the median of the others'.
fn first_and_rest(times: &[f64]) -> (f64, f64) {
    (times.first().copied().unwrap_or(f64::NAN), median(times.iter().skip(1).copied().collect()))
}

/// "New objects, one view each" of `../shared/peers/README.md`: `count` copies of
/// `dir/sphere_2k.glb` with base colors no earlier run has seen (a fresh set per round), at each
/// size, halfway against three.js (where `peers` is given), alternating which goes first.
pub fn new_objects(
    gpu: &halfway::GpuOptions,
    dir: &Path,
    peers: Option<&Path>,
    sizes: &[(u32, u32)],
    count: usize,
    rounds: u32,
    tmp: &Path,
) -> Result<Value> {
    let src = dir.join("sphere_2k.glb");
    if !src.is_file() {
        bail!("{}: no sphere_2k.glb; write it with ../shared/peers/gen_scenes.py DIR", dir.display());
    }
    println!(
        "\nnew objects, one view each: {count} fresh copies of sphere_2k.glb per round, one long-lived renderer, \
         import + prepare + one frame read back per object; {rounds} round(s), alternating"
    );
    let mut rows = Vec::new();
    for &size in sizes {
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        for round in 0..rounds {
            let folder = tmp.join(format!("objects-{}x{}-{round}", size.0, size.1));
            let _ = std::fs::remove_dir_all(&folder);
            let files = variants::glb_variants(&src, &folder, count, variants::salt())?;
            let three_first = round % 2 == 1;
            if let (true, Some(p)) = (three_first, peers) {
                theirs.push(first_and_rest(&new_objects_three(p, &files[0], size)?));
            }
            ours.push(first_and_rest(&new_objects_halfway(gpu, &files, size)?));
            if let (false, Some(p)) = (three_first, peers) {
                theirs.push(first_and_rest(&new_objects_three(p, &files[0], size)?));
            }
            let _ = std::fs::remove_dir_all(&folder);
        }
        let med = |v: &[(f64, f64)], pick: fn(&(f64, f64)) -> f64| median(v.iter().map(pick).collect());
        let (first, rest) = (med(&ours, |x| x.0), med(&ours, |x| x.1));
        let mut row = json!({"width": size.0, "height": size.1, "objects": count,
            "halfway_first_ms": first, "halfway_per_object_ms": rest,
            "halfway_rounds": ours.iter().map(|x| x.1).collect::<Vec<_>>()});
        let mut line = format!("  {}x{}: halfway {rest:6.1} ms per further object (first {first:.0})", size.0, size.1);
        if !theirs.is_empty() {
            let (t_first, t_rest) = (med(&theirs, |x| x.0), med(&theirs, |x| x.1));
            let ratios: Vec<f64> = ours.iter().zip(&theirs).map(|(o, t)| o.1 / t.1).collect();
            let each: Vec<String> = ratios.iter().map(|r| format!("{r:.2}")).collect();
            line += &format!(
                "; three.js {t_rest:6.1} ms (first {t_first:.0}); halfway ÷ three.js {:.2} (rounds {})",
                median(ratios.clone()),
                each.join(", ")
            );
            row["three_first_ms"] = json!(t_first);
            row["three_per_object_ms"] = json!(t_rest);
            row["three_rounds"] = json!(theirs.iter().map(|x| x.1).collect::<Vec<_>>());
            row["halfway_over_three"] = json!(ratios);
        }
        println!("{line}");
        rows.push(row);
    }
    Ok(Value::Array(rows))
}
