//! Real models and one-off renders against the peers (issue 32's targets), in child processes,
//! alternating: every textured model of a folder of glTF samples as one `halfway render` batch,
//! one view each, its time and peak resident memory, against three.js's `models.mjs` in the same
//! rounds (`../shared/peers/real_models.sh` measures the same) and against the largest peak of
//! the models rendered one per process; and a never-seen scene's `halfway render` against VTK's
//! cold render of it (`../shared/peers/VTK.md`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};

use crate::args::{adapter_flags, measured_command};
use crate::batch::run_with_peak;
use crate::measure::median;
use crate::paths::{repository, spheres};
use crate::variants::{gltf_variant, salt};

/// Whether the glTF JSON of `file` (.gltf, or a .glb's JSON chunk) lists images.
fn has_images(file: &Path) -> Result<bool> {
    let bytes = std::fs::read(file).with_context(|| format!("{}", file.display()))?;
    let json = if bytes.starts_with(b"glTF") && bytes.len() >= 20 {
        let len = u32::from_le_bytes(bytes[12..16].try_into()?) as usize;
        bytes.get(20..20 + len).with_context(|| format!("{}: a JSON chunk past the end", file.display()))?
    } else {
        &bytes[..]
    };
    let doc: Value = serde_json::from_slice(json).with_context(|| format!("{}", file.display()))?;
    Ok(doc["images"].as_array().is_some_and(|a| !a.is_empty()))
}

/// One file per model folder of `root` (the Khronos layout, `MODEL/VARIANT/FILE`) whose JSON
/// lists images, relative to `root`: the `glTF` variant where there is one, else `glTF-Binary`,
/// else the first other; sorted by model.
pub fn textured_models(root: &Path) -> Result<Vec<PathBuf>> {
    let mut models: Vec<PathBuf> = std::fs::read_dir(root)
        .with_context(|| format!("{}", root.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    models.sort();
    let mut out = Vec::new();
    for model in models {
        let mut variants: Vec<PathBuf> =
            std::fs::read_dir(&model)?.flatten().map(|e| e.path()).filter(|p| p.is_dir()).collect();
        let rank = |p: &PathBuf| match p.file_name().and_then(|n| n.to_str()) {
            Some("glTF") => 0,
            Some("glTF-Binary") => 1,
            _ => 2,
        };
        variants.sort_by_key(|p| (rank(p), p.clone()));
        let file = variants.iter().find_map(|v| {
            let mut files: Vec<PathBuf> = std::fs::read_dir(v).ok()?.flatten().map(|e| e.path()).collect();
            files.sort();
            files.into_iter().find(|f| f.extension().is_some_and(|e| e == "gltf" || e == "glb"))
        });
        if let Some(file) = file
            && has_images(&file)?
        {
            out.push(file.strip_prefix(root)?.to_path_buf());
        }
    }
    Ok(out)
}

/// three.js's side: `models.mjs ROOT W H FILES` in `peers/threejs`; its time per model (ms)
/// and how many models failed.
fn three_models(peers: &Path, root: &Path, files: &[PathBuf], (w, h): (u32, u32)) -> Result<(f64, u64)> {
    let script = peers.join("threejs/models.mjs");
    let run = measured_command(Path::new("node"))
        .arg(&script)
        .arg(root)
        .args([w.to_string(), h.to_string()])
        .args(files)
        .output()
        .with_context(|| format!("running node {}", script.display()))?;
    if !run.status.success() {
        bail!("{} failed: {}", script.display(), String::from_utf8_lossy(&run.stderr).trim());
    }
    let stdout = String::from_utf8_lossy(&run.stdout);
    let line = stdout.lines().rev().find(|l| l.starts_with('{')).context("models.mjs printed no JSON")?;
    let summary: Value = serde_json::from_str(line).context("models.mjs's JSON")?;
    let (total, models) = (summary["total_ms"].as_f64(), summary["models"].as_f64());
    let (Some(total), Some(models)) = (total, models) else { bail!("models.mjs's summary lacks total_ms or models") };
    Ok((total / models, summary["failed"].as_u64().unwrap_or(0)))
}

/// Every textured model of `root` as one batch, `rounds` times, with three.js's side from
/// `peers` alternating where given; then each model alone, for the largest single peak.
pub fn real_models(
    exe: &Path,
    root: &Path,
    peers: Option<&Path>,
    (w, h): (u32, u32),
    rounds: u32,
    tmp: &Path,
) -> Result<Value> {
    let files = textured_models(root)?;
    if files.is_empty() {
        bail!("{}: no textured glTF model (a folder per model, a variant folder each)", root.display());
    }
    println!(
        "\nreal models, one view each: the {} textured models of {}, {w}x{h}, 1 sample, one `halfway render` \
         process for all (time per model; peak resident memory){}",
        files.len(),
        root.display(),
        if peers.is_some() { ", against three.js's models.mjs in the same rounds" } else { "" }
    );
    let size = format!("{w}x{h}");
    let out = tmp.join("real").join("{scene}.png").to_string_lossy().into_owned();
    let paths: Vec<String> = files.iter().map(|f| root.join(f).to_string_lossy().into_owned()).collect();
    let mut batch: Vec<String> = ["render"].iter().map(|s| s.to_string()).chain(paths.iter().cloned()).collect();
    batch.extend(["-o", &out, "--size", &size, "--samples", "1", "--force", "-q"].map(String::from));
    let n = files.len() as f64;
    let mut results = Vec::new();
    for round in 1..=rounds {
        let (secs, peak) = run_with_peak(exe, &batch, &[])?;
        let halfway_ms = secs * 1e3 / n;
        let three = peers.map(|p| three_models(p, root, &files, (w, h))).transpose()?;
        match three {
            Some((three_ms, failed)) => println!(
                "  round {round}: halfway {halfway_ms:6.1} ms per model (peak {:.0} MiB), three.js {three_ms:6.1} ms \
                 ({failed} failed): halfway ÷ three.js {:.2}",
                peak as f64 / 1024.0,
                halfway_ms / three_ms
            ),
            None => println!(
                "  round {round}: halfway {halfway_ms:6.1} ms per model (peak {:.0} MiB)",
                peak as f64 / 1024.0
            ),
        }
        results.push(json!({"round": round, "halfway_ms_per_model": halfway_ms, "halfway_peak_kib": peak,
                            "three_ms_per_model": three.map(|t| t.0), "three_failed": three.map(|t| t.1)}));
    }
    // Each model alone: the batch's memory against the largest of theirs.
    let one = tmp.join("real-one.png").to_string_lossy().into_owned();
    let mut largest = (0, String::new());
    for path in &paths {
        let args = ["render", path, "-o", &one, "--size", &size, "--samples", "1", "-q"].map(String::from);
        let (_, peak) = run_with_peak(exe, &args, &[])?;
        if peak > largest.0 {
            largest = (peak, path.clone());
        }
    }
    let batch_peak = results.iter().filter_map(|r| r["halfway_peak_kib"].as_u64()).max().unwrap_or(0);
    println!(
        "  peak resident memory: the batch {:.0} MiB, the largest single render {:.0} MiB ({}): {:.2}x",
        batch_peak as f64 / 1024.0,
        largest.0 as f64 / 1024.0,
        largest.1,
        batch_peak as f64 / largest.0.max(1) as f64
    );
    let _ = std::fs::remove_dir_all(tmp.join("real"));
    Ok(json!({"models": files.len(), "size": [w, h], "rounds": results, "batch_peak_kib": batch_peak,
              "largest_single_peak_kib": largest.0, "largest_single": largest.1}))
}

/// Runs `program` with `args` to its end; its wall time in ms.
fn timed(program: &Path, args: &[&str]) -> Result<f64> {
    let t = Instant::now();
    let out =
        measured_command(program).args(args).output().with_context(|| format!("running {}", program.display()))?;
    let ms = t.elapsed().as_secs_f64() * 1e3;
    if !out.status.success() {
        bail!("{} {}: {}", program.display(), args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(ms)
}

/// A never-seen scene's one-off render, process start to PNG written: `halfway render` of
/// assets/spheres.gltf with fresh material colors against VTK's `vtk_cold.py` (run by
/// `python`, which has VTK) of another fresh copy, `runs` times alternating, at `w`×`h`; medians.
pub fn vtk_cold(exe: &Path, python: &Path, (w, h): (u32, u32), runs: u32, tmp: &Path) -> Result<Value> {
    let script = repository().join("../shared/peers/vtk/vtk_cold.py");
    if !script.is_file() {
        bail!("{} is missing: VTK's side is the peers' script", script.display());
    }
    println!(
        "\none-off render of a never-seen scene (assets/spheres.gltf, fresh material colors each run), {w}x{h}, \
         process start to PNG: halfway render against VTK's vtk_cold.py ({runs} runs each, alternating)"
    );
    let size = format!("{w}x{h}");
    let png = tmp.join("cold.png").to_string_lossy().into_owned();
    let (w_s, h_s, salt) = (w.to_string(), h.to_string(), salt());
    let (mut halfway, mut vtk) = (Vec::new(), Vec::new());
    for run in 0..runs {
        let fresh = |who: u64| -> Result<String> {
            let file = tmp.join(format!("cold-{run}-{who}.gltf"));
            gltf_variant(&spheres(), &file, salt, u64::from(run) * 2 + who)?;
            Ok(file.to_string_lossy().into_owned())
        };
        let file = fresh(0)?;
        let render = ["render", &file, "-o", &png, "--size", &size, "-q"];
        let flags = adapter_flags().iter().map(String::as_str);
        halfway.push(timed(exe, &render.into_iter().chain(flags).collect::<Vec<_>>())?);
        let file = fresh(1)?;
        let script = script.to_string_lossy();
        vtk.push(timed(python, &[&script, &file, &w_s, &h_s, &png])?);
    }
    let (h, v) = (median(halfway.clone()), median(vtk.clone()));
    println!("  halfway render: {h:7.0} ms   (runs {halfway:.0?})");
    println!("  VTK:            {v:7.0} ms   (runs {vtk:.0?})");
    println!("  halfway ÷ VTK:  {:.2}", h / v);
    Ok(json!({"size": [w, h], "runs": runs, "halfway_ms": h, "vtk_ms": v, "halfway_over_vtk": h / v,
              "halfway_runs_ms": halfway, "vtk_runs_ms": vtk}))
}
