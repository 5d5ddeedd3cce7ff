//! Batch throughput: N views of one scene as one `halfway render --views N` process, against N
//! separate `halfway render --orbit` processes of the same views, each writing its PNG.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{Result, bail};
use serde_json::{Value, json};

fn run(exe: &Path, args: &[String]) -> Result<()> {
    let out = Command::new(exe).args(args).output()?;
    if !out.status.success() {
        bail!("halfway {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    }
    Ok(())
}

pub fn batch(exe: &Path, tmp: &Path, views: u32, side: u32) -> Result<Value> {
    let asset = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/spheres.gltf").to_string_lossy().into_owned();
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
