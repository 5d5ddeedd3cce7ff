//! The headless wgpu context: an instance with no window or surface, an adapter, a device.
//!
//! Adapter choice: the adapters are ranked best first by kind — discrete, integrated, virtual,
//! other, then software (CPU) — and, between equals, by API: Vulkan, Metal, DX12, GL; between
//! equals again (N identical GPUs) they keep the driver's enumeration order. That ranked list is
//! what `halfway adapters` prints, numbered from 0. The `--adapter` substring (case-insensitive,
//! over the adapter's name) takes the first that matches, `--adapter-index N` takes the N-th
//! (a user with N identical GPUs, whose names are all alike, needs the index), and without
//! either the first is taken. On a machine with no GPU that is lavapipe on Vulkan (without
//! starting GL, which could only offer llvmpipe again). The device asks for the adapter's own
//! limits, so large images and buffers work wherever the hardware allows.
//!
//! llvmpipe (lavapipe's rasterizer) has two texture sampling paths, chosen once per process from
//! `GALLIVM_PERF` when the driver first starts. Its default ("AoS") filters 8-bit textures in
//! 8-bit fixed point; with `no_aos_sampling` it filters in f32 as Vulkan's rules, and the CPU
//! reference, do. Measured on LightsPunctualLamp at 256² (a 2048² emissive texture, minified):
//! 73 pixels beyond 8 levels of the reference by default, 0 (max error 1) on the exact path, and
//! golden images rendered on one path fail on the other. So before halfway's first instance it
//! sets `GALLIVM_PERF=no_aos_sampling` where the variable is unset, and a picture does not depend
//! on an environment variable its user never heard of; a value the user set (even empty) is
//! kept. [`GpuContext::llvmpipe_sampling`] says which path a context renders with.

use std::fmt;
use std::sync::Arc;

use wgpu::{AdapterInfo, Backend, Backends, DeviceType};

use super::GpuError;
use crate::frame::ColorFormat;

/// A graphics API, to restrict which adapters are considered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Api {
    /// Vulkan (lavapipe on a machine with no GPU).
    Vulkan,
    /// OpenGL / GLES (through EGL on Linux).
    Gl,
    /// Metal (macOS).
    Metal,
    /// Direct3D 12 (Windows).
    Dx12,
}

impl Api {
    /// Every API, in the order of preference between otherwise equal adapters.
    pub const ALL: [Api; 4] = [Api::Vulkan, Api::Metal, Api::Dx12, Api::Gl];

    fn backends(self) -> Backends {
        match self {
            Api::Vulkan => Backends::VULKAN,
            Api::Gl => Backends::GL,
            Api::Metal => Backends::METAL,
            Api::Dx12 => Backends::DX12,
        }
    }

    fn of(backend: Backend) -> Option<Api> {
        match backend {
            Backend::Vulkan => Some(Api::Vulkan),
            Backend::Gl => Some(Api::Gl),
            Backend::Metal => Some(Api::Metal),
            Backend::Dx12 => Some(Api::Dx12),
            _ => None,
        }
    }
}

impl std::str::FromStr for Api {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "vulkan" | "vk" => Ok(Api::Vulkan),
            "gl" | "gles" | "opengl" => Ok(Api::Gl),
            "metal" => Ok(Api::Metal),
            "dx12" | "d3d12" => Ok(Api::Dx12),
            _ => Err(format!("unknown API '{s}' (expected vulkan, gl, metal or dx12)")),
        }
    }
}

impl fmt::Display for Api {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Api::Vulkan => "vulkan",
            Api::Gl => "gl",
            Api::Metal => "metal",
            Api::Dx12 => "dx12",
        })
    }
}

/// How to pick the adapter, and how the renderer keeps its compiled pipelines.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct GpuOptions {
    /// A case-insensitive substring of the adapter's name; `None` takes the best one.
    pub adapter: Option<String>,
    /// The index of the adapter in [`list_adapters`]'s list for the same [`GpuOptions::api`]
    /// (best first, from 0: the numbers `halfway adapters` prints); `None` takes the best one.
    /// Giving it and [`GpuOptions::adapter`] both is an error.
    pub adapter_index: Option<usize>,
    /// Only adapters of this API; `None` considers all.
    pub api: Option<Api>,
    /// Where the driver's compiled pipelines are kept between processes (see [`PipelineCache`]).
    pub cache: PipelineCache,
    /// After how many frames of a prepared scene its baked pipelines are compiled, in the
    /// background (`None`: only when asked, [`crate::GpuRenderer::bake`]). A scene draws with
    /// the generic pipelines of its structure until its own are ready.
    pub bake_after: Option<u32>,
    /// Set glibc's allocator to keep freed memory (see [`keep_freed_memory`]) when the device
    /// is made.
    pub keep_freed_memory: bool,
    /// A folder to write every WGSL module the renderer compiles to, generic and baked, as
    /// `<label>-<hash>.wgsl` (`blinn_phong-…` is the shader as written, `blinn_phong-baked-…`
    /// a scene's, with its values as constants), to see what a scene compiled to. `None`: none
    /// written. The default is `$HALFWAY_DUMP_WGSL` where it is set and not empty, read once per
    /// process. A file that cannot be written is a warning on stderr, never an error.
    pub dump_wgsl: Option<std::path::PathBuf>,
}

/// `$HALFWAY_DUMP_WGSL`, read once: the default [`GpuOptions::dump_wgsl`].
fn dump_wgsl_from_env() -> Option<std::path::PathBuf> {
    static FOLDER: std::sync::OnceLock<Option<std::path::PathBuf>> = std::sync::OnceLock::new();
    FOLDER.get_or_init(|| std::env::var_os("HALFWAY_DUMP_WGSL").filter(|v| !v.is_empty()).map(Into::into)).clone()
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            adapter: None,
            adapter_index: None,
            api: None,
            cache: PipelineCache::Default,
            bake_after: Some(GpuOptions::BAKE_AFTER),
            keep_freed_memory: true,
            dump_wgsl: dump_wgsl_from_env(),
        }
    }
}

/// Where the driver's compiled pipelines are kept from one process to the next.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum PipelineCache {
    /// `$XDG_CACHE_HOME/halfway`, else `$HOME/.cache/halfway` (none where neither is set).
    #[default]
    Default,
    /// In this folder.
    At(std::path::PathBuf),
    /// Nowhere: nothing is read or written.
    Off,
}

impl GpuOptions {
    /// The frames of a scene after which its baked pipelines are compiled by default: a scene
    /// rendered once or twice (a picture, a dataset's view, a golden case) never pays for a
    /// compile of its own; one rendered on and on (a turntable, an animation) soon draws with
    /// its values as constants.
    pub const BAKE_AFTER: u32 = 4;

    /// The same options, keeping pipelines as `cache` says.
    pub fn with_cache(mut self, cache: PipelineCache) -> Self {
        self.cache = cache;
        self
    }

    /// The same options, baking a scene's pipelines after `frames` frames of it (`None`: only
    /// when asked).
    pub fn with_bake_after(mut self, frames: Option<u32>) -> Self {
        self.bake_after = frames;
        self
    }

    /// The same options, setting glibc's allocator to keep freed memory or not.
    pub fn with_keep_freed_memory(mut self, keep: bool) -> Self {
        self.keep_freed_memory = keep;
        self
    }

    /// The same options, writing each WGSL module compiled into `folder` (`None`: none; see
    /// [`GpuOptions::dump_wgsl`]).
    pub fn with_dump_wgsl(mut self, folder: Option<std::path::PathBuf>) -> Self {
        self.dump_wgsl = folder;
        self
    }

    /// The same options, asking for the adapter whose name contains `adapter`.
    pub fn with_adapter(mut self, adapter: Option<String>) -> Self {
        self.adapter = adapter;
        self
    }

    /// The same options, asking for the adapter at `index` in [`list_adapters`]'s list (see
    /// [`GpuOptions::adapter_index`]).
    pub fn with_adapter_index(mut self, index: Option<usize>) -> Self {
        self.adapter_index = index;
        self
    }

    /// The same options, restricted to `api`.
    pub fn with_api(mut self, api: Option<Api>) -> Self {
        self.api = api;
        self
    }
}

/// What `halfway adapters` prints about one adapter.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AdapterSummary {
    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// Its API.
    pub api: Option<Api>,
    /// Discrete, integrated, CPU, …
    pub device_type: DeviceType,
    /// Driver name and version.
    pub driver: String,
    /// A software rasterizer (lavapipe, SwiftShader, WARP), not a GPU.
    pub is_software: bool,
    /// The PCI address, `domain:bus:device.function` in lowercase hex (`0000:3b:00.0`), where
    /// the driver states one (Vulkan's VK_EXT_pci_bus_info; lavapipe, a CPU, has none): what
    /// tells N identical GPUs apart, and what `nvidia-smi --query-gpu=pci.bus_id` names too
    /// (written there as `00000000:3B:00.0`).
    pub pci_bus_id: Option<String>,
}

impl AdapterSummary {
    fn of(info: &AdapterInfo) -> Self {
        let driver = format!("{} {}", info.driver, info.driver_info).trim().to_string();
        AdapterSummary {
            name: info.name.clone(),
            api: Api::of(info.backend),
            device_type: info.device_type,
            driver,
            is_software: is_software(info),
            pci_bus_id: Some(info.device_pci_bus_id.clone()).filter(|id| !id.is_empty()),
        }
    }
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let api = self.api.map_or("other".to_string(), |a| a.to_string());
        write!(f, "{} ({api}, {:?}", self.name, self.device_type)?;
        if !self.driver.is_empty() {
            write!(f, ", {}", self.driver)?;
        }
        if let Some(id) = &self.pci_bus_id {
            write!(f, ", pci {id}")?;
        }
        if self.is_software {
            write!(f, ", software")?;
        }
        write!(f, ")")
    }
}

/// Whether an adapter rasterizes on the CPU.
pub fn is_software(info: &AdapterInfo) -> bool {
    let name = info.name.to_ascii_lowercase();
    info.device_type == DeviceType::Cpu
        || ["llvmpipe", "lavapipe", "swiftshader", "softpipe", "microsoft basic render"]
            .iter()
            .any(|s| name.contains(s))
}

/// llvmpipe's texture sampling path (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LlvmpipeSampling {
    /// f32 filtering, as Vulkan's rules and the CPU reference (`GALLIVM_PERF=no_aos_sampling`).
    Exact,
    /// The driver's default, 8-bit fixed-point filtering of 8-bit textures.
    Fast,
}

impl LlvmpipeSampling {
    /// The path `GALLIVM_PERF`'s value selects: a comma- or space-separated list of flags.
    fn of(value: &str) -> Self {
        if value.split([',', ' ', ':', ';']).any(|flag| flag.trim() == "no_aos_sampling") {
            LlvmpipeSampling::Exact
        } else {
            LlvmpipeSampling::Fast
        }
    }
}

impl fmt::Display for LlvmpipeSampling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LlvmpipeSampling::Exact => "llvmpipe sampling exact (GALLIVM_PERF=no_aos_sampling)",
            LlvmpipeSampling::Fast => "llvmpipe sampling fast (the driver's 8-bit AoS filtering)",
        })
    }
}

/// Chooses llvmpipe's exact sampling path where the user has not set `GALLIVM_PERF`, once,
/// before the first instance (the driver reads the variable when it starts); the path in effect.
///
/// [`GpuContext::new`] calls it. A program that starts threads of its own before its first
/// context (an importer, say) calls it first, while it has one thread, so that the environment
/// never changes under another thread's reader.
pub fn choose_llvmpipe_sampling() -> LlvmpipeSampling {
    static CHOSEN: std::sync::OnceLock<LlvmpipeSampling> = std::sync::OnceLock::new();
    *CHOSEN.get_or_init(|| match std::env::var("GALLIVM_PERF") {
        Ok(value) => LlvmpipeSampling::of(&value),
        Err(_) => {
            // SAFETY: the environment is written once, under the lock of the OnceLock, before
            // halfway starts any driver; Rust's own readers of the environment take std's lock.
            // A C library reading the environment on another thread at this instant could see
            // it change, which is why an embedder that cares sets GALLIVM_PERF itself.
            unsafe { std::env::set_var("GALLIVM_PERF", "no_aos_sampling") };
            LlvmpipeSampling::Exact
        }
    })
}

/// Tells glibc's allocator (where it is the process's) to keep freed memory for reuse instead
/// of handing it back to the kernel at once, for the life of the process. llvmpipe allocates
/// and frees its binning memory (tens of MB for a large mesh) every frame; returned to the
/// kernel, every page of it faults in again on the next frame (measured: 13% of a 1M-triangle
/// frame in page faults, `halfway-bench --peer-turntable`). The process keeps its peak, which a
/// renderer reaches on its first frame anyway. [`GpuContext::new`] calls it unless
/// [`GpuOptions::keep_freed_memory`] is false; it sets what `MALLOC_TRIM_THRESHOLD_=1073741824`
/// and `MALLOC_MMAP_THRESHOLD_=67108864` in the environment would.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            unsafe extern "C" {
                fn mallopt(param: std::ffi::c_int, value: std::ffi::c_int) -> std::ffi::c_int;
            }
            // glibc's <malloc.h>: M_TRIM_THRESHOLD -1, M_MMAP_THRESHOLD -3.
            const M_TRIM_THRESHOLD: std::ffi::c_int = -1;
            const M_MMAP_THRESHOLD: std::ffi::c_int = -3;
            // SAFETY: glibc's mallopt sets the thresholds under the main arena's lock, and may be
            // called from any thread at any time; other threads' arenas read them as they next
            // trim or map.
            unsafe {
                mallopt(M_TRIM_THRESHOLD, 1 << 30);
                mallopt(M_MMAP_THRESHOLD, 64 << 20);
            }
        });
    }
}

fn instance(api: Option<Api>) -> wgpu::Instance {
    instance_of(api.map_or(Backends::all(), Api::backends))
}

fn instance_of(backends: Backends) -> wgpu::Instance {
    choose_llvmpipe_sampling();
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    wgpu::Instance::new(desc)
}

/// The adapters [`GpuContext::new`] chooses from as `options` say.
///
/// A name or an index is looked for among every adapter (the list `halfway adapters` numbers).
/// Where the best is asked for on any API: every API but GL first, and GL's adapters added
/// unless some were found and the machine has no GPU that GL could reach (no device node of
/// one: DRM's, NVIDIA's, WSL's, Android's). There GL could only offer llvmpipe again, which
/// ranks below Vulkan's, and starting it (EGL and Mesa's GL driver, loaded and linked) costs a
/// cold start 17 ms of CPU (`perf stat` of `halfway adapters` against `--api vulkan`, lavapipe).
fn adapters_to_choose_from(options: &GpuOptions) -> Vec<wgpu::Adapter> {
    if options.api.is_some() || options.adapter.is_some() || options.adapter_index.is_some() {
        return pollster::block_on(instance(options.api).enumerate_adapters(Backends::all()));
    }
    let mut adapters =
        pollster::block_on(instance_of(Backends::all() - Backends::GL).enumerate_adapters(Backends::all()));
    if adapters.is_empty() || may_have_a_gpu() {
        adapters.extend(pollster::block_on(instance_of(Backends::GL).enumerate_adapters(Backends::GL)));
    }
    adapters
}

/// Whether the machine may have a GPU: on Linux, a GPU's device node in /dev (DRM's `dri/`,
/// NVIDIA's, WSL's `dxg`, Android's `kgsl` and `mali`); elsewhere, always.
fn may_have_a_gpu() -> bool {
    if !cfg!(target_os = "linux") {
        return true;
    }
    let Ok(dev) = std::fs::read_dir("/dev") else { return true };
    dev.flatten().any(|entry| {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        ["dri", "nvidia", "dxg", "kgsl", "mali"].iter().any(|gpu| name.starts_with(gpu))
    })
}

fn rank(info: &AdapterInfo) -> (u8, usize) {
    let kind = match info.device_type {
        DeviceType::DiscreteGpu => 0,
        DeviceType::IntegratedGpu => 1,
        DeviceType::VirtualGpu => 2,
        DeviceType::Other => 3,
        DeviceType::Cpu => 4,
    };
    let kind = if is_software(info) { 4 } else { kind };
    let api = Api::of(info.backend).and_then(|a| Api::ALL.iter().position(|&b| b == a)).unwrap_or(9);
    (kind, api)
}

/// Every adapter the instance sees, best first (the first is the default choice).
pub fn list_adapters(api: Option<Api>) -> Vec<AdapterSummary> {
    let mut infos: Vec<AdapterInfo> = pollster::block_on(instance(api).enumerate_adapters(Backends::all()))
        .iter()
        .map(wgpu::Adapter::get_info)
        .collect();
    infos.sort_by_key(rank);
    infos.iter().map(AdapterSummary::of).collect()
}

/// A device and queue, owned or borrowed from an embedder, with what is known of the adapter.
#[derive(Clone, Debug)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's description (`None` for a borrowed device whose adapter was not given).
    pub adapter: Option<AdapterInfo>,
    /// Which color formats (Srgb8, Linear8, LinearF32) the device renders with 4 samples.
    multisample: [bool; 3],
    /// Whether the device renders into float (Rgba32Float) targets.
    float_targets: bool,
}

impl GpuContext {
    /// Picks an adapter as `options` say and creates a device on it.
    pub fn new(options: &GpuOptions) -> Result<Self, GpuError> {
        if options.keep_freed_memory {
            keep_freed_memory();
        }
        let mut adapters = adapters_to_choose_from(options);
        if adapters.is_empty() {
            return Err(GpuError::NoAdapter { api: options.api });
        }
        // Stable: N identical GPUs keep the driver's order, as `list_adapters` lists them.
        adapters.sort_by_key(|a| rank(&a.get_info()));
        let listed = |adapters: &[wgpu::Adapter]| -> Vec<String> {
            adapters.iter().enumerate().map(|(i, a)| format!("{i}: {}", AdapterSummary::of(&a.get_info()))).collect()
        };
        let adapter = match (&options.adapter, options.adapter_index) {
            (None, None) => adapters.swap_remove(0),
            (Some(wanted), Some(index)) => {
                return Err(GpuError::AdapterChoice { wanted: wanted.clone(), index });
            }
            (None, Some(index)) => {
                if index >= adapters.len() {
                    return Err(GpuError::NoAdapterAt { index, available: listed(&adapters) });
                }
                adapters.swap_remove(index)
            }
            (Some(wanted), None) => {
                let needle = wanted.to_ascii_lowercase();
                let found = adapters.iter().position(|a| a.get_info().name.to_ascii_lowercase().contains(&needle));
                match found {
                    Some(i) => adapters.swap_remove(i),
                    None => {
                        return Err(GpuError::NoMatchingAdapter {
                            wanted: wanted.clone(),
                            available: listed(&adapters),
                        });
                    }
                }
            }
        };
        GpuContext::on(&adapter)
    }

    /// A second device on the adapter of this one, through an instance of its own (so that
    /// dropping it flushes what its driver wrote to disk); `None` where the adapter is not
    /// known or no longer found. The baked tier warms a software rasterizer's shaders on it.
    pub(crate) fn twin(&self) -> Option<GpuContext> {
        let info = self.adapter.as_ref()?;
        let api = Api::of(info.backend)?;
        let adapters = pollster::block_on(instance(Some(api)).enumerate_adapters(Backends::all()));
        let same = |a: &wgpu::Adapter| {
            let other = a.get_info();
            other.name == info.name && other.driver == info.driver && other.device == info.device
        };
        let adapter = adapters.into_iter().find(same)?;
        GpuContext::on(&adapter).ok()
    }

    /// A device on `adapter`, with the features halfway uses where the adapter has them.
    fn on(adapter: &wgpu::Adapter) -> Result<Self, GpuError> {
        let info = adapter.get_info();
        // Blending into float frames (BLEND materials in LinearF32 views), multisampling
        // formats beyond WebGPU's guaranteed ones (float frames), and a pipeline cache to keep
        // across processes, where the adapter can.
        let features = adapter.features()
            & (wgpu::Features::FLOAT32_BLENDABLE
                | wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES
                | wgpu::Features::PIPELINE_CACHE);
        let adapter_specific = features.contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES);
        let multisample = [ColorFormat::Srgb8, ColorFormat::Linear8, ColorFormat::LinearF32].map(|f| {
            let format = super::target::texture_format(f);
            let four = adapter.get_texture_format_features(format).flags.sample_count_supported(4);
            four && (adapter_specific || f != ColorFormat::LinearF32)
        });
        // WebGPU guarantees it, but a downlevel adapter (GL's llvmpipe here) may not have it.
        let float_format = super::target::texture_format(ColorFormat::LinearF32);
        let float_targets = adapter
            .get_texture_format_features(float_format)
            .allowed_usages
            .contains(wgpu::TextureUsages::RENDER_ATTACHMENT);
        let desc = wgpu::DeviceDescriptor {
            label: Some("halfway"),
            required_features: features,
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|source| GpuError::RequestDevice { adapter: info.name.clone(), source })?;
        // halfway's calls run inside error scopes (their errors come back as `Result`s), so
        // anything that escapes them is a halfway bug: on a device of its own it is reported
        // rather than turned into wgpu's default panic.
        device.on_uncaptured_error(Arc::new(|e| eprintln!("halfway: uncaptured wgpu error: {e}")));
        let mut context = GpuContext::from_device(device, queue, Some(info));
        (context.multisample, context.float_targets) = (multisample, float_targets);
        Ok(context)
    }

    /// Wraps an embedder's device and queue. halfway renders into its own textures on it, or into
    /// the embedder's ([`crate::GpuRenderer::render_into`]).
    ///
    /// The device's error handling stays its owner's: halfway installs no uncaptured-error
    /// handler. Each of its own calls runs inside error scopes, and what they catch is returned
    /// as [`GpuError::Wgpu`] from the call that caused it; the embedder's own errors reach the
    /// embedder's handler (or wgpu's default) as before.
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue, adapter: Option<AdapterInfo>) -> Self {
        // WebGPU guarantees 4 samples for the 8-bit formats; a borrowed device's float support
        // is not known.
        GpuContext { device, queue, adapter, multisample: [true, true, false], float_targets: true }
    }

    /// Whether frames of `format` can be rendered with 4 samples.
    pub fn can_multisample(&self, format: ColorFormat) -> bool {
        self.multisample[match format {
            ColorFormat::Srgb8 => 0,
            ColorFormat::Linear8 => 1,
            ColorFormat::LinearF32 => 2,
        }]
    }

    /// Whether frames of `format` can be rendered at all: the float format needs the adapter's
    /// support for float render targets, which WebGPU guarantees and a downlevel adapter (GL)
    /// may lack. (A borrowed device's is taken as there.)
    pub fn can_render(&self, format: ColorFormat) -> bool {
        format != ColorFormat::LinearF32 || self.float_targets
    }

    /// The adapter in use, as `halfway adapters` would print it.
    pub fn adapter_summary(&self) -> Option<AdapterSummary> {
        self.adapter.as_ref().map(AdapterSummary::of)
    }

    /// Whether the adapter is a software rasterizer.
    pub fn is_software(&self) -> bool {
        self.adapter.as_ref().is_some_and(is_software)
    }

    /// Which texture sampling path llvmpipe renders with, where the adapter is llvmpipe
    /// (lavapipe); `None` on any other adapter. It is read from the environment: a driver that an
    /// embedder started before halfway made its first context keeps the path it started with.
    pub fn llvmpipe_sampling(&self) -> Option<LlvmpipeSampling> {
        let info = self.adapter.as_ref()?;
        if !info.name.to_ascii_lowercase().contains("llvmpipe") {
            return None;
        }
        Some(std::env::var("GALLIVM_PERF").map_or(LlvmpipeSampling::Fast, |v| LlvmpipeSampling::of(&v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_choice_is_the_best_adapter_of_every_api() {
        // GpuContext::new leaves GL out where the machine has no GPU; the adapter it picks must
        // still be the one `halfway adapters` stars, which looks at every API.
        let chosen = GpuContext::new(&GpuOptions::default().with_cache(PipelineCache::Off)).expect("an adapter");
        assert_eq!(chosen.adapter_summary().as_ref(), list_adapters(None).first());
        // Asked for GL, GL's own (llvmpipe through EGL here) is found as before.
        if !list_adapters(Some(Api::Gl)).is_empty() {
            let gl = GpuContext::new(&GpuOptions::default().with_api(Some(Api::Gl))).expect("GL's adapter");
            assert_eq!(gl.adapter_summary().and_then(|a| a.api), Some(Api::Gl));
        }
    }
}
