//! Renders an animated scene's picture and its forward and backward flow side by side, the flows
//! in the usual color wheel (the hue is the direction, white is still, full color the largest
//! motion in the tile): Fox's walk at 0.5 s by default (a file's animation named "Walk", else its
//! first), one frame at 24 fps either way, seen from the default view.
//! `cargo run --release --example flow_sheet -- [SCENE] [TIME] [OUT.png]`
//! (defaults: ../shared/gltf-samples/Fox/glTF/Fox.gltf, 0.5, docs/flow.png).

use halfway::{
    Aov, AovData, AovFrame, Color, Frame, GpuOptions, GpuRenderer, ImportOptions, Moment, View, ViewSpec, defaults,
    load_gltf, write_png,
};

const TILE: u32 = 256;

/// The flow as linear RGBA: hue by direction, saturation by length over the tile's largest;
/// black where nothing was drawn (`covered`).
fn wheel(flow: &AovFrame, covered: &[bool]) -> Vec<[f32; 4]> {
    let AovData::Float(v) = &flow.data else { unreachable!("a flow is float") };
    let length = |i: usize| v[i * 2].hypot(v[i * 2 + 1]);
    let n = covered.len();
    let largest = (0..n).filter(|&i| covered[i]).map(length).filter(|l| l.is_finite()).fold(1e-6, f32::max);
    (0..n)
        .map(|i| {
            if !covered[i] {
                return [0.0, 0.0, 0.0, 1.0];
            }
            let angle = v[i * 2 + 1].atan2(v[i * 2]) / std::f32::consts::TAU;
            let s = (length(i) / largest).min(1.0);
            let hue = |o: f32| ((angle + o) * std::f32::consts::TAU).cos() * 0.5 + 0.5;
            let c = |o: f32| (1.0 - s + s * hue(o)).powf(2.2);
            [c(0.0), c(1.0 / 3.0), c(2.0 / 3.0), 1.0]
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let file = args.next().unwrap_or_else(|| "../shared/gltf-samples/Fox/glTF/Fox.gltf".into());
    let time: f32 = args.next().map_or(Ok(0.5), |t| t.parse())?;
    let out = args.next().unwrap_or_else(|| "docs/flow.png".into());
    let dt = 1.0 / 24.0;
    let imported = load_gltf(&file, &ImportOptions::default())?;
    // Fox's walk, else the file's first animation.
    let animation = imported.motion.find_animation("Walk").or(Some(0));
    let pose = |t: f32| -> Result<halfway::Scene, halfway::Error> {
        let mut scene = imported.scene.clone();
        imported.motion.pose(&mut scene, animation, t)?;
        Ok(scene)
    };
    let (mut now, before, after) = (pose(time)?, pose(time - dt)?, pose(time + dt)?);
    let mut view = View::resolve(&now, &ViewSpec::default().with_size(Some((TILE, TILE))))?;
    defaults::light_if_unlit(&mut now, &view.camera);
    view.samples = 4;
    let renderer = GpuRenderer::new(&GpuOptions::default())?;
    let prepared = renderer.prepare(&now)?;
    let picture = renderer.render(&prepared, &view)?;
    let ids = renderer.render_aov(&prepared, &view, Aov::Instance)?;
    let AovData::Id(ids) = &ids.data else { unreachable!("ids") };
    let covered: Vec<bool> = ids.iter().map(|&id| id != AovFrame::NO_ID).collect();
    let camera = view.camera.clone();
    let forward = renderer.render_flow(&prepared, &view, Aov::Flow, Moment { scene: &after, camera: &camera })?;
    let backward =
        renderer.render_flow(&prepared, &view, Aov::BackwardFlow, Moment { scene: &before, camera: &camera })?;

    let mut sheet = Frame {
        width: TILE * 3,
        height: TILE,
        color: Color::LinearF32(vec![0.0; (TILE * TILE * 12) as usize]),
        depth: None,
    };
    let Color::LinearF32(dst) = &mut sheet.color else { unreachable!() };
    let tiles = [
        (0..TILE * TILE).map(|i| picture.linear(i % TILE, i / TILE)).collect(),
        wheel(&forward, &covered),
        wheel(&backward, &covered),
    ];
    for (t, tile) in tiles.iter().enumerate() {
        for (i, px) in tile.iter().enumerate() {
            let (x, y) = (t as u32 * TILE + i as u32 % TILE, i as u32 / TILE);
            let at = ((y * sheet.width + x) * 4) as usize;
            dst[at..at + 4].copy_from_slice(&[px[0], px[1], px[2], 1.0]);
        }
    }
    write_png(&sheet, std::path::Path::new(&out), halfway::ColorFormat::Srgb8)?;
    println!(
        "wrote {out}: {file} at {time} s: the picture, its flow to {} s and its backward flow to {} s",
        time + dt,
        time - dt
    );
    Ok(())
}
