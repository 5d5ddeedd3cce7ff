//! Many views of one scene in a row: `render_views` (view i + 1 drawn while view i is read
//! back) against a loop of `render` (draw, submit, wait, read, one view at a time), the same
//! turntable views, alternating rounds.

use std::time::Instant;

use anyhow::Result;
use halfway::{GpuRenderer, View};
use serde_json::{Value, json};

use crate::measure::{median, scene, turntable_view};

pub fn views(renderer: &GpuRenderer, count: usize, size: (u32, u32), rounds: usize) -> Result<Value> {
    println!("\nmany views in a row: render_views against a loop of render, {count} turntable views");
    let scene = scene(2_000, 1);
    let prepared = renderer.prepare(&scene)?;
    let views: Vec<View> = (0..count).map(|i| turntable_view(&scene, i, size.0, size.1)).collect();
    let (mut looped, mut pipelined) = (Vec::new(), Vec::new());
    for round in 0..rounds + 1 {
        let t = Instant::now();
        for view in &views {
            renderer.render(&prepared, view)?;
        }
        let one_by_one = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        renderer.render_views(&prepared, &views)?;
        let together = t.elapsed().as_secs_f64() * 1e3;
        // The first round warms both up.
        if round > 0 {
            looped.push(one_by_one);
            pipelined.push(together);
        }
    }
    let (looped, pipelined) = (median(looped), median(pipelined));
    println!(
        "  {count} views of {}x{}: render ×{count} {looped:8.1} ms, render_views {pipelined:8.1} ms; loop ÷ render_views {:.2}",
        size.0,
        size.1,
        looped / pipelined
    );
    Ok(
        json!({"views": count, "width": size.0, "height": size.1, "render_ms": looped, "render_views_ms": pipelined, "ratio": looped / pipelined}),
    )
}
