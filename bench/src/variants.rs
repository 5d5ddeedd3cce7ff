//! Fresh scenes for the benchmarks of new scenes: copies of a file whose material values no
//! earlier run has seen (drivers keep compiled shaders on disk, so a benchmark of first frames
//! must not meet the same values twice).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use glam::Vec3;
use halfway::{ImportOptions, load_gltf, write_gltf};
use serde_json::Value;

/// A value in [0, 1) from `salt` and `i`, different every run (SplitMix64 of both).
pub fn fresh(salt: u64, i: u64) -> f32 {
    let mut z = salt ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

/// A salt no earlier run has used: the time in nanoseconds and the process id.
pub fn salt() -> u64 {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    nanos ^ (u64::from(std::process::id()) << 32)
}

/// `n` copies of `src` (a .glb) in `dir`, each with base colors of its own, as
/// `../shared/peers/make_variants.py` writes them (but fresh every run): `<stem>_vNNN.glb`.
pub fn glb_variants(src: &Path, dir: &Path, n: usize, salt: u64) -> Result<Vec<PathBuf>> {
    let data = std::fs::read(src).with_context(|| format!("{}", src.display()))?;
    if data.len() < 20 || &data[..4] != b"glTF" {
        bail!("{}: not a .glb file", src.display());
    }
    let json_len = u32::from_le_bytes(data[12..16].try_into()?) as usize;
    let doc: Value = serde_json::from_slice(&data[20..20 + json_len]).with_context(|| format!("{}", src.display()))?;
    let rest = &data[20 + json_len..];
    std::fs::create_dir_all(dir)?;
    let stem = src.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    let mut out = Vec::new();
    for i in 0..n {
        let mut d = doc.clone();
        if let Some(materials) = d["materials"].as_array_mut() {
            for (k, m) in materials.iter_mut().enumerate() {
                let c = |j| 0.1 + 0.8 * fresh(salt, (i * 16 + k * 4 + j) as u64);
                m["pbrMetallicRoughness"]["baseColorFactor"] = serde_json::json!([c(0), c(1), c(2), 1.0]);
            }
        }
        let mut json = serde_json::to_vec(&d)?;
        json.resize(json.len().next_multiple_of(4), b' ');
        let total = 12 + 8 + json.len() + rest.len();
        let mut bytes = Vec::with_capacity(total);
        bytes.extend_from_slice(b"glTF");
        bytes.extend_from_slice(&2u32.to_le_bytes());
        bytes.extend_from_slice(&(total as u32).to_le_bytes());
        bytes.extend_from_slice(&(json.len() as u32).to_le_bytes());
        bytes.extend_from_slice(b"JSON");
        bytes.extend_from_slice(&json);
        bytes.extend_from_slice(rest);
        let path = dir.join(format!("{stem}_v{i:03}.glb"));
        std::fs::write(&path, bytes)?;
        out.push(path);
    }
    Ok(out)
}

/// A copy of the glTF file `src` at `out` with material colors of its own (k_d and k_a; the
/// rest as it was).
pub fn gltf_variant(src: &Path, out: &Path, salt: u64, i: u64) -> Result<()> {
    let mut scene = load_gltf(src, &ImportOptions::default())?.scene;
    for (k, m) in scene.materials.iter_mut().enumerate() {
        let c = |j: u64| 0.1 + 0.8 * fresh(salt, i * 64 + k as u64 * 4 + j);
        m.k_d = Vec3::new(c(0), c(1), c(2));
        m.k_a = m.k_d;
    }
    write_gltf(&scene, out)?;
    Ok(())
}
