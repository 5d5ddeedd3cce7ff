//! Renders a scene's picture and every AOV side by side, made viewable: depth as gray (near
//! white, far dark), normals as 0.5 + 0.5 N, positions scaled to the scene's bounds, ids as
//! colors, and the four terms as the picture shows light (sRGB, clamped).
//! `cargo run --release --example aov_sheet -- [SCENE] [OUT.png]`
//! (defaults: ../shared/gltf-samples/DamagedHelmet/glTF-Binary/DamagedHelmet.glb, docs/aovs.png).

use halfway::{
    Aov, AovData, AovFrame, Color, Frame, GpuOptions, GpuRenderer, ImportOptions, View, ViewSpec, defaults, load_gltf,
    write_png,
};

const TILE: u32 = 192;

/// Maps an AOV to displayable linear RGBA; `covered` says where a surface was drawn (the
/// terms are 0 both on black surfaces and where nothing was).
fn viewable(aov: &AovFrame, bounds: (glam::Vec3, glam::Vec3), covered: &[bool]) -> Vec<[f32; 4]> {
    let pixels = (aov.width * aov.height) as usize;
    match &aov.data {
        AovData::Id(ids) => ids
            .iter()
            .map(|&id| {
                if id == AovFrame::NO_ID {
                    return [0.0; 4];
                }
                // A few well-separated hues.
                let h = (id as f32 * 0.618_034).fract();
                let c = |o: f32| (((h + o) * std::f32::consts::TAU).cos() * 0.5 + 0.5).powf(2.2);
                [c(0.0), c(1.0 / 3.0), c(2.0 / 3.0), 1.0]
            })
            .collect(),
        AovData::Float(v) if aov.aov == Aov::Depth => {
            let finite: Vec<f32> = v.iter().copied().filter(|d| d.is_finite()).collect();
            let (lo, hi) = finite.iter().fold((f32::MAX, f32::MIN), |(a, b), &d| (a.min(d), b.max(d)));
            v.iter()
                .map(|&d| {
                    if !d.is_finite() {
                        return [0.0; 4];
                    }
                    let g = (1.0 - (d - lo) / (hi - lo).max(1e-6)).powf(2.2);
                    [g, g, g, 1.0]
                })
                .collect()
        }
        AovData::Float(v) => (0..pixels)
            .map(|i| {
                let p = glam::Vec3::new(v[i * 3], v[i * 3 + 1], v[i * 3 + 2]);
                if !covered[i] {
                    return [0.0; 4];
                }
                let shown = match aov.aov {
                    Aov::Normal => (p * 0.5 + 0.5).powf(2.2),
                    Aov::Position => ((p - bounds.0) / (bounds.1 - bounds.0).max(glam::Vec3::splat(1e-6))).powf(2.2),
                    _ => p,
                };
                [shown.x, shown.y, shown.z, 1.0]
            })
            .collect(),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let file =
        args.next().unwrap_or_else(|| "../shared/gltf-samples/DamagedHelmet/glTF-Binary/DamagedHelmet.glb".into());
    let out = args.next().unwrap_or_else(|| "docs/aovs.png".into());
    let mut scene = load_gltf(&file, &ImportOptions::default())?.scene;
    let mut view = View::resolve(&scene, &ViewSpec::default().with_size(Some((TILE, TILE))))?;
    defaults::light_if_unlit(&mut scene, &view.camera);
    view.format = halfway::ColorFormat::LinearF32;
    view.samples = 4;
    let renderer = GpuRenderer::new(&GpuOptions::default())?;
    let prepared = renderer.prepare(&scene)?;
    let picture = renderer.render(&prepared, &view)?;
    let bounds = scene.bounds().map_or((glam::Vec3::ZERO, glam::Vec3::ONE), |b| (b.min, b.max));
    let mut tiles = vec![(0..TILE * TILE).map(|i| picture.linear(i % TILE, i / TILE)).collect::<Vec<_>>()];
    let ids = renderer.render_aov(&prepared, &view, Aov::Instance)?;
    let AovData::Id(ids_data) = &ids.data else { unreachable!("ids") };
    let covered: Vec<bool> = ids_data.iter().map(|&id| id != AovFrame::NO_ID).collect();
    // The flows need a second moment, and a still helmet has none.
    for aov in Aov::ALL.into_iter().filter(|a| !a.is_flow()) {
        tiles.push(viewable(&renderer.render_aov(&prepared, &view, aov)?, bounds, &covered));
    }
    // Two rows of five: the picture and four surface AOVs, then the material ids and the terms.
    let (columns, rows) = (5u32, 2u32);
    let (w, h) = (columns * TILE, rows * TILE);
    let mut sheet = vec![0f32; (w * h * 4) as usize];
    let order = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9];
    for (slot, &t) in order.iter().enumerate() {
        let (tx, ty) = (slot as u32 % columns * TILE, slot as u32 / columns * TILE);
        for (i, px) in tiles[t].iter().enumerate() {
            let (x, y) = (tx + i as u32 % TILE, ty + i as u32 / TILE);
            let at = ((y * w + x) * 4) as usize;
            // Over the gray backdrop of the contact sheet.
            for c in 0..3 {
                sheet[at + c] = px[c] * px[3] + 0.2 * (1.0 - px[3]);
            }
            sheet[at + 3] = 1.0;
        }
    }
    let frame = Frame { width: w, height: h, color: Color::LinearF32(sheet), depth: None };
    write_png(&frame, out.as_ref(), halfway::ColorFormat::Srgb8)?;
    println!("{out}: picture, depth, normal, position, instance; material, emissive, ambient, diffuse, specular");
    Ok(())
}
