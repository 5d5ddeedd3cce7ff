//! Batch throughput: N views of one scene as one `halfway render --views N` process, against N
//! separate `halfway render --orbit` processes of the same views, each writing its PNG.

use std::path::Path;
use std::time::Instant;

use anyhow::{Result, bail};
use serde_json::{Value, json};

use crate::args::{adapter_flags, measured_command};
use crate::paths::spheres;
use crate::variants;

fn run(exe: &Path, args: &[String]) -> Result<()> {
    let out = measured_command(exe).args(args).args(adapter_flags()).output()?;
    if !out.status.success() {
        bail!("halfway {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    }
    Ok(())
}

pub fn batch(exe: &Path, tmp: &Path, views: u32, side: u32) -> Result<Value> {
    let asset = spheres().to_string_lossy().into_owned();
    println!("\nbatch throughput: {views} views of assets/spheres.gltf at {side}x{side}, 4 samples, PNG each");
    let size = format!("{side}x{side}");
    let dir = tmp.join("batch");
    std::fs::create_dir_all(&dir)?;
    let pattern = dir.join("one-{view:03}.png").to_string_lossy().into_owned();
    let t = Instant::now();
    let args = ["render", &asset, "-o", &pattern, "--views", &views.to_string(), "--size", &size, "-q", "--force"];
    run(exe, &args.map(String::from))?;
    let batch_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    for i in 0..views {
        let azimuth = 35.0 + 360.0 * i as f32 / views as f32;
        let png = dir.join(format!("many-{i:03}.png")).to_string_lossy().into_owned();
        let orbit = format!("{azimuth},25");
        run(exe, &["render", &asset, "-o", &png, "--orbit", &orbit, "--size", &size, "-q"].map(String::from))?;
    }
    let separate_s = t.elapsed().as_secs_f64();
    let (batch_rate, separate_rate) = (views as f64 / batch_s, views as f64 / separate_s);
    println!("  one process:        {batch_s:.2} s, {batch_rate:.1} views/s");
    println!("  {views} processes:     {separate_s:.2} s, {separate_rate:.1} views/s");
    println!("  batch / processes:  {:.2}x the throughput", batch_rate / separate_rate);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(json!({"views": views, "size": side, "batch_s": batch_s, "separate_s": separate_s,
              "batch_views_per_s": batch_rate, "separate_views_per_s": separate_rate}))
}

/// Runs `exe` with `args` to its end, polling its peak resident memory (VmHWM, Linux); the
/// wall time in seconds and the peak in KiB (0 where /proc has none).
pub fn run_with_peak(exe: &Path, args: &[String], env: &[(&str, &Path)]) -> Result<(f64, u64)> {
    let mut cmd = measured_command(exe);
    cmd.args(args).args(adapter_flags()).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let t = Instant::now();
    let mut child = cmd.spawn()?;
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    let code = loop {
        if let Ok(text) = std::fs::read_to_string(&status) {
            let hwm = text.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1));
            peak = peak.max(hwm.and_then(|v| v.parse().ok()).unwrap_or(0));
        }
        if let Some(code) = child.try_wait()? {
            break code;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    let secs = t.elapsed().as_secs_f64();
    if !code.success() {
        let mut err = String::new();
        if let Some(mut e) = child.stderr.take() {
            let _ = std::io::Read::read_to_string(&mut e, &mut err);
        }
        bail!("halfway {}: {}", args.join(" "), err.trim());
    }
    Ok((secs, peak))
}

/// A batch of `n` scenes that differ only in their material colors (fresh every run), one view
/// each, against one scene's `n` views: the time and the peak resident memory of each process,
/// the driver's shader cache empty for both.
pub fn distinct(exe: &Path, tmp: &Path, n: usize, side: u32) -> Result<Value> {
    println!(
        "\nnew scenes in one batch: {n} copies of assets/spheres.gltf with material colors of their own, one view \
         each, against {n} views of one scene; {side}x{side}, 4 samples; shader caches empty"
    );
    let dir = tmp.join("distinct");
    std::fs::create_dir_all(&dir)?;
    let asset = spheres();
    let salt = variants::salt();
    let mut list = String::new();
    for i in 0..n {
        let file = dir.join(format!("scene{i:04}.gltf"));
        variants::gltf_variant(&asset, &file, salt, i as u64)?;
        list += &format!("scene{i:04}.gltf\n");
    }
    let list_path = dir.join("scenes.txt");
    std::fs::write(&list_path, list)?;
    let size = format!("{side}x{side}");
    let measure = |what: &str, args: Vec<String>| -> Result<(f64, u64)> {
        let home = tmp.join(format!("distinct-cache-{what}"));
        let _ = std::fs::remove_dir_all(&home);
        run_with_peak(exe, &args, &[("XDG_CACHE_HOME", &home)])
    };
    let out = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let many = [
        "render".into(),
        format!("@{}", list_path.display()),
        "-o".into(),
        out("{scene}.png"),
        "--size".into(),
        size.clone(),
        "-q".into(),
        "--force".into(),
    ];
    let one = [
        "render".into(),
        asset.to_string_lossy().into_owned(),
        "-o".into(),
        out("one-{view:04}.png"),
        "--views".into(),
        n.to_string(),
        "--size".into(),
        size,
        "-q".into(),
        "--force".into(),
    ];
    let (many_s, many_kib) = measure("many", many.to_vec())?;
    let (one_s, one_kib) = measure("one", one.to_vec())?;
    let mib = |k: u64| k as f64 / 1024.0;
    println!("  {n} scenes, a view each: {many_s:6.2} s, peak {:6.1} MiB", mib(many_kib));
    println!("  one scene, {n} views:    {one_s:6.2} s, peak {:6.1} MiB", mib(one_kib));
    println!(
        "  new scenes ÷ one scene: {:.2}x the time, {:.2}x the memory",
        many_s / one_s,
        many_kib as f64 / one_kib as f64
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(json!({"scenes": n, "size": side, "distinct_s": many_s, "distinct_peak_kib": many_kib,
              "one_scene_s": one_s, "one_scene_peak_kib": one_kib}))
}
