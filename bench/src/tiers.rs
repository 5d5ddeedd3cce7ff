//! The tiers of pipelines: a frame drawn with the generic pipelines of its structure against
//! the same frame drawn with the scene's own baked ones, and what the bake cost (in the
//! background: the wall time from asking to ready, and the first baked frame, which loads what
//! the bake compiled).

use std::time::Instant;

use anyhow::Result;
use halfway::{GpuOptions, GpuRenderer, Tier};
use serde_json::{Value, json};

use crate::measure::{per_frame, scene, turntable_view};

pub fn tiers(
    renderer: &GpuRenderer,
    meshes: &[usize],
    lights: &[usize],
    size: (u32, u32),
    frames: usize,
) -> Result<Value> {
    let (w, h) = size;
    println!(
        "\ntiers: ms per frame with readback at {w}x{h}, the generic pipelines against the scene's baked ones \
         (median of {frames}); the bake, in the background"
    );
    println!(
        "  {:>9} {:>6} {:>9} {:>9} {:>8} {:>10} {:>12}",
        "triangles", "lights", "generic", "baked", "÷baked", "bake ms", "first baked"
    );
    // A renderer of its own on the same device, baking only when asked.
    let renderer = GpuRenderer::with_options(renderer.context().clone(), &GpuOptions::default().with_bake_after(None))?;
    let mut rows = Vec::new();
    for &tris in meshes {
        for &n in lights {
            let s = scene(tris, n);
            let prepared = renderer.prepare(&s)?;
            let render = |i| -> Result<()> {
                std::hint::black_box(renderer.render(&prepared, &turntable_view(&s, i, w, h))?);
                Ok(())
            };
            let generic = per_frame(frames, 2, render)?;
            let t = Instant::now();
            renderer.bake(&prepared, &turntable_view(&s, 0, w, h))?;
            prepared.wait_for_bake();
            let bake_ms = t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            render(0)?;
            let first_baked = t.elapsed().as_secs_f64() * 1e3;
            let baked = per_frame(frames, 1, render)?;
            let tier = prepared.tier();
            let ratio = generic / baked;
            println!(
                "  {:>9} {n:>6} {generic:>9.2} {baked:>9.2} {ratio:>8.2} {bake_ms:>10.0} {first_baked:>12.1}{}",
                s.triangle_count(),
                if tier == Tier::Baked { "" } else { "  (not all baked)" }
            );
            rows.push(json!({"triangles": s.triangle_count(), "lights": n, "width": w, "height": h,
                "generic_ms": generic, "baked_ms": baked, "ratio": ratio, "bake_ms": bake_ms,
                "first_baked_ms": first_baked, "baked": tier == Tier::Baked}));
        }
    }
    Ok(Value::Array(rows))
}
