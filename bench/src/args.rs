//! The benchmark's command line: what it measures and how, and the adapter choice of the
//! `halfway` commands that render (`--adapter`, `--adapter-index`, `--api`, `--no-cache`: the
//! command line's own flags, declared again here, the bench being a program of its own on the
//! public API; `tests/smoke.rs` holds the two to the same flags).

use std::path::PathBuf;

use clap::{Args, Parser, ValueEnum};
use halfway::{Api, GpuOptions, PipelineCache};

/// halfway-bench: measure halfway (cold start, first picture, tiers, steady state against its
/// floors, the CPU reference, import and upload, imports by phase, animated models, memory,
/// batches) with the halfway command beside it; prints a table (best run from a release build).
#[derive(Debug, Parser)]
#[command(name = "halfway-bench", version, long_about = None)]
pub struct BenchArgs {
    /// The smallest case of each section, in seconds (for CI).
    #[arg(long)]
    pub smoke: bool,
    /// Also write the figures as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Frames measured per steady-state case [default: 10, or 2 with --smoke].
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    #[command(flatten)]
    pub adapter: AdapterChoice,
    /// Internal: the memory section's child process for one mesh size.
    #[arg(long, hide = true, value_name = "TRIANGLES:FRAMES")]
    pub worker: Option<String>,
    /// Instead of the sections: a soak of this many frames (e.g. 10000) in one process, on both
    /// renderers' scenes in turn, alternating scenes and sizes, reporting resident memory at
    /// frames 100, 1,000, 10,000 and the last.
    #[arg(long, value_name = "FRAMES")]
    pub soak: Option<usize>,
    /// Instead of the sections: the peer turntable of ../shared/peers on the meshes that its
    /// gen_scenes.py wrote into DIR (sphere_2k, sphere_100k, sphere_1m .glb).
    #[arg(long, value_name = "DIR")]
    pub peer_turntable: Option<PathBuf>,
    /// Instead of the sections: the peers' "new objects, one view each" on fresh copies of
    /// DIR/sphere_2k.glb (gen_scenes.py writes it), at 256² and 1024² (or --size).
    #[arg(long, value_name = "DIR", conflicts_with = "peer_turntable")]
    pub peer_new_objects: Option<PathBuf>,
    /// Instead of the sections: only "instances of one mesh" (runs against one draw per
    /// instance, at 512x512 or --size) and "many views in a row" (render_views against a loop of
    /// render, at 256x256 or --size).
    #[arg(long, conflicts_with_all = ["peer_turntable", "peer_new_objects"])]
    pub instances: bool,
    /// Instead of the sections: only the golden suite (tests/golden), caches empty then warm, one
    /// render worker (`--jobs 1`) alternating with the default, --rounds times each.
    #[arg(long, conflicts_with_all = ["peer_turntable", "peer_new_objects", "instances", "shadows", "soak", "imports", "real_models", "vtk"])]
    pub golden: bool,
    /// Instead of the sections: only the imports section, on FILE... (by default the largest
    /// textured Khronos samples), each imported --rounds times after one unmeasured import.
    #[arg(long, value_name = "FILE", num_args = 0.., conflicts_with_all = ["peer_turntable", "peer_new_objects", "instances"])]
    pub imports: Option<Vec<PathBuf>>,
    /// Instead of the sections: real models, one view each, on every textured model of ROOT (a
    /// folder of Khronos samples, e.g. ../shared/gltf-samples): one `halfway render` batch per
    /// round, its time per model and peak memory, three.js's models.mjs alternating with --three,
    /// and the largest peak of the models rendered one per process (512x512 or --size).
    #[arg(long, value_name = "ROOT", conflicts_with_all = ["peer_turntable", "peer_new_objects", "instances", "imports"])]
    pub real_models: Option<PathBuf>,
    /// Instead of the sections: a never-seen scene's `halfway render` against VTK's cold render
    /// (../shared/peers/vtk/vtk_cold.py run by PYTHON, one with VTK installed, as VTK.md sets it
    /// up), --rounds runs each, alternating (1024x1024 or --size).
    #[arg(long, value_name = "PYTHON", conflicts_with_all = ["peer_turntable", "peer_new_objects", "instances", "imports", "real_models"])]
    pub vtk: Option<PathBuf>,
    /// With --peer-new-objects: how many objects per round.
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = clap::value_parser!(u32).range(2..=10000))]
    pub objects: u32,
    /// With --peer-turntable, --peer-new-objects or --real-models: also run three.js's side from PEERS, a
    /// writable copy of ../shared/peers where `npm ci` was run in threejs/ (needs node and
    /// chromium), alternating with halfway's.
    #[arg(long, value_name = "PEERS")]
    pub three: Option<PathBuf>,
    /// With --peer-turntable, --peer-new-objects, --real-models, --vtk or --golden: how many times
    /// each side measures each case; with --imports, how many times each file is imported.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub rounds: u32,
    /// With --peer-turntable, --peer-new-objects, --instances, --real-models or --vtk: the image
    /// size [default: 1024x1024 for the turntable and --vtk, 256x256 and 1024x1024 for new
    /// objects, 512x512 for instances and real models].
    #[arg(long, value_name = "WxH", value_parser = size)]
    pub size: Option<(u32, u32)>,
    /// Shadows: with --peer-turntable, the turntable with every light casting (2048² PCF maps)
    /// onto three.js's floor, against three.js's `BENCH_SHADOWS=1`; alone, instead of the
    /// sections, the first picture shadowed against unshadowed (`halfway render --shadows all`,
    /// never-rendered colors each run) and its cold start phase by phase.
    #[arg(long, conflicts_with_all = ["peer_new_objects", "instances", "soak", "imports", "real_models", "vtk"])]
    pub shadows: bool,
    /// Internal: the cold-start breakdown's child process, SCENE:SIDE.
    #[arg(long, hide = true, value_name = "SCENE:SIDE")]
    pub cold_worker: Option<String>,
}

/// Which adapter to use.
#[derive(Debug, Args)]
pub struct AdapterChoice {
    /// Use the adapter whose name contains NAME (case-insensitive); see `halfway adapters`.
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Use the N-th adapter of `halfway adapters` (with the same --api), from 0: the way to
    /// choose among identical GPUs, whose names are alike.
    #[arg(long, value_name = "N", conflicts_with = "adapter")]
    pub adapter_index: Option<usize>,
    /// Only consider adapters of this graphics API.
    #[arg(long, value_enum)]
    pub api: Option<ApiArg>,
    /// Keep no compiled shaders on disk, read none: neither halfway's pipeline cache
    /// ($XDG_CACHE_HOME/halfway, else ~/.cache/halfway) nor Mesa's shader cache
    /// (MESA_SHADER_CACHE_DISABLE). Every process then compiles its shaders anew.
    #[arg(long)]
    pub no_cache: bool,
}

impl AdapterChoice {
    /// The library's options for this choice.
    pub fn options(&self) -> GpuOptions {
        let cache = if self.no_cache { PipelineCache::Off } else { PipelineCache::Default };
        GpuOptions::default()
            .with_adapter(self.adapter.clone())
            .with_adapter_index(self.adapter_index)
            .with_api(self.api.map(Into::into))
            .with_cache(cache)
    }

    /// The same choice as flags, for the processes the bench runs: the `halfway` commands it
    /// measures and its own workers, so that every side of a comparison renders on one adapter.
    pub fn flags(&self) -> Vec<String> {
        let mut flags = Vec::new();
        if let Some(a) = &self.adapter {
            flags.extend(["--adapter".to_string(), a.clone()]);
        }
        if let Some(i) = self.adapter_index {
            flags.extend(["--adapter-index".to_string(), i.to_string()]);
        }
        if let Some(api) = self.api.and_then(|a| a.to_possible_value()) {
            flags.extend(["--api".to_string(), api.get_name().to_string()]);
        }
        if self.no_cache {
            flags.push("--no-cache".to_string());
        }
        flags
    }
}

/// The adapter flags of this run ([`AdapterChoice::flags`]), set once by `main`.
static FLAGS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();

/// Records this run's adapter choice for [`adapter_flags`].
pub fn set_adapter_flags(choice: &AdapterChoice) {
    let _ = FLAGS.set(choice.flags());
}

/// The flags every `halfway` command and worker the bench starts is given (none before `main`
/// set them).
pub fn adapter_flags() -> &'static [String] {
    FLAGS.get().map_or(&[], Vec::as_slice)
}

/// Whether `GALLIVM_PERF` was unset as the bench started ([`record_start_environment`]).
static NO_USER_GALLIVM_PERF: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// Notes what of the environment the bench's own use of the library will change: llvmpipe's
/// `GALLIVM_PERF`, which the library sets where it is unset. First thing in `main`.
pub fn record_start_environment() {
    let _ = NO_USER_GALLIVM_PERF.set(std::env::var_os("GALLIVM_PERF").is_none());
}

/// A command to time (`halfway`'s, or a peer's: three.js's Chromium and VTK draw on llvmpipe
/// too), in the environment the bench was started with as far as llvmpipe goes: where the user
/// set no `GALLIVM_PERF`, the command chooses its own (`halfway render` of one view compiles
/// without LLVM's optimizations; a peer samples textures by llvmpipe's default path), not the
/// value the bench's own use of the library set.
pub fn measured_command(program: &std::path::Path) -> std::process::Command {
    let mut cmd = std::process::Command::new(program);
    if NO_USER_GALLIVM_PERF.get().copied().unwrap_or(false) {
        cmd.env_remove("GALLIVM_PERF");
    }
    cmd
}

/// A graphics API, as the command line names it.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ApiArg {
    Vulkan,
    Gl,
    Metal,
    Dx12,
}

impl From<ApiArg> for Api {
    fn from(a: ApiArg) -> Api {
        match a {
            ApiArg::Vulkan => Api::Vulkan,
            ApiArg::Gl => Api::Gl,
            ApiArg::Metal => Api::Metal,
            ApiArg::Dx12 => Api::Dx12,
        }
    }
}

/// `WIDTHxHEIGHT`, both at least 1 (as `halfway render --size` reads it).
fn size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("'{s}' is not WIDTHxHEIGHT (e.g. 1024x768)"))?;
    let side = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("'{s}': '{v}' is not a whole number of pixels"));
    let (w, h) = (side(w)?, side(h)?);
    if w == 0 || h == 0 {
        return Err(format!("'{s}': both sides must be at least 1 pixel"));
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_adapter_choice_goes_on_as_the_same_flags() {
        let parsed =
            BenchArgs::try_parse_from(["halfway-bench", "--adapter-index", "2", "--api", "vulkan", "--no-cache"]);
        let args = parsed.unwrap();
        assert_eq!(args.adapter.flags(), ["--adapter-index", "2", "--api", "vulkan", "--no-cache"]);
        let args = BenchArgs::try_parse_from(["halfway-bench", "--adapter", "llvm"]).unwrap();
        assert_eq!(args.adapter.flags(), ["--adapter", "llvm"]);
        assert!(BenchArgs::try_parse_from(["halfway-bench", "--adapter", "a", "--adapter-index", "0"]).is_err());
    }
}
