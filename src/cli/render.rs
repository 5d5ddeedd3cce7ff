//! `halfway render`: raw options → a resolved job → the library → a PNG.
//!
//! Settings resolve in one place ([`RenderJob::resolve`]): an option given on the command line
//! wins over the file, and the file over halfway's defaults.

use std::path::PathBuf;

use anyhow::{Context, Result};
use halfway::{
    ColorFormat, CpuRenderer, Frame, GpuOptions, GpuRenderer, ImportOptions, Motion, Renderer, Scene, SpecularModel,
    View, ViewSpec, defaults, load_gltf, write_png,
};

use super::args::{BackendArg, RenderArgs, SpecularArg};
use super::values::LightArg;

/// Everything a render needs, resolved from the options and the file.
pub struct RenderJob {
    pub scene: Scene,
    pub view: View,
    pub output: PathBuf,
    pub backend: BackendArg,
    pub gpu: GpuOptions,
    pub quiet: bool,
}

impl RenderJob {
    pub fn resolve(args: RenderArgs) -> Result<Self> {
        let import = ImportOptions::default()
            .with_scene(args.scene.clone())
            .with_allow_outside(args.allow_outside)
            .with_max_texture_size(args.max_texture_size);
        let imported = load_gltf(&args.file, &import)?;
        if !args.quiet {
            for w in &imported.warnings {
                eprintln!("halfway: warning: {}: {w}", args.file.display());
            }
        }
        let mut scene = imported.scene;
        pose(&imported.motion, &mut scene, args.animation.as_deref(), args.time)
            .with_context(|| format!("{}", args.file.display()))?;

        if let Some(ambient) = args.ambient {
            scene.ambient = ambient;
        }
        if let Some(model) = args.specular {
            let model = match model {
                SpecularArg::Blinn => SpecularModel::BlinnPhong,
                SpecularArg::Phong => SpecularModel::Phong,
            };
            scene.materials.iter_mut().for_each(|m| m.model = model);
        }
        if let Some((preset, color)) = args.material {
            for m in &mut scene.materials {
                let own = if m.k_d.max_element() > 0.0 { m.k_d } else { m.k_s };
                let mut replaced = preset.material(color.unwrap_or(own)).named(m.name.clone().unwrap_or_default());
                replaced.double_sided = m.double_sided;
                *m = replaced;
            }
        }

        let spec = ViewSpec::default().with_camera(args.camera.clone()).with_size(args.size).with_orbit(args.orbit);
        let mut view = View::resolve(&scene, &spec).with_context(|| format!("--camera: {}", args.file.display()))?;
        let camera = &view.camera;

        if args.replace_lights {
            scene.lights.clear();
        }
        for light in &args.lights {
            scene.lights.push(match light {
                LightArg::Light(l) => l.clone(),
                LightArg::Headlight => defaults::headlight(camera),
            });
        }
        defaults::light_if_unlit(&mut scene, camera);

        view.background = args.background.unwrap_or([0.0; 4]);
        view.format = if args.linear { ColorFormat::Linear8 } else { ColorFormat::Srgb8 };
        view.exposure = args.exposure;
        view.samples = args.samples;
        view.tonemap = args.tonemap.into();
        Ok(RenderJob {
            scene,
            view,
            output: args.output,
            backend: args.backend,
            gpu: args.adapter.options(),
            quiet: args.quiet,
        })
    }

    pub fn run(self) -> Result<()> {
        let frame = match self.backend {
            BackendArg::Gpu => {
                let renderer = GpuRenderer::new(&self.gpu)?;
                if !self.quiet
                    && renderer.context().is_software()
                    && let Some(adapter) = renderer.context().adapter_summary()
                {
                    eprintln!("halfway: rendering on {adapter}: a software rasterizer on the CPU, not a GPU");
                }
                render(&renderer, &self.scene, &self.view)?
            }
            BackendArg::Cpu => render(&CpuRenderer::new(), &self.scene, &self.view)?,
        };
        write_png(&frame, &self.output, self.view.format)?;
        Ok(())
    }
}

/// Poses `scene` as `--animation` and `--time` say. The importer already posed it with the
/// first animation at 0 s, so only another choice poses it again.
fn pose(motion: &Motion, scene: &mut Scene, animation: Option<&str>, time: Option<f32>) -> Result<()> {
    if animation.is_some() || time.is_some() {
        motion.pose_by_key(scene, animation, time.unwrap_or(0.0)).context("--animation")?;
    }
    Ok(())
}

fn render<R: Renderer>(renderer: &R, scene: &Scene, view: &View) -> Result<Frame> {
    let prepared = renderer.prepare(scene)?;
    Ok(renderer.render(&prepared, view)?)
}
