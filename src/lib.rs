//! # halfway
//!
//! A headless renderer for glTF 2.0 scenes: a wgpu pipeline rasterizes the meshes with a depth
//! buffer and evaluates the full Blinn-Phong illumination model per fragment in WGSL. It runs on
//! any wgpu adapter, including Mesa's lavapipe on machines with no GPU. A CPU reference renderer
//! ([`CpuRenderer`]) implements the same model independently, and the test suite verifies the GPU
//! against it ([`golden::gpu_vs_reference`]). The name is Blinn's halfway vector H.
//!
//! Data flows one way: file → [`Scene`] → renderer ([`GpuRenderer`] or [`CpuRenderer`], both
//! [`Renderer`]s) → [`Frame`] → PNG or [`golden::compare`].
//!
//! ```no_run
//! # fn main() -> Result<(), halfway::Error> {
//! use halfway::{GpuOptions, GpuRenderer, ImportOptions, View, defaults, load_gltf};
//!
//! let imported = load_gltf("assets/spheres.gltf", &ImportOptions::default())?;
//! let renderer = GpuRenderer::new(&GpuOptions::default())?;   // device and pipelines, once
//! let scene = renderer.prepare(&imported.scene)?;               // buffers, once
//! let camera = imported.scene.cameras[0].clone();
//! for size in [256, 512] {
//!     let frame = renderer.render(&scene, &View::new(camera.clone(), size, size))?;
//!     halfway::write_png(&frame, format!("spheres-{size}.png").as_ref(), frame.color.format())?;
//! }
//! # Ok(()) }
//! ```
//!
//! A scene can as well be built in code; this example runs as a doctest:
//!
//! ```
//! # fn main() -> Result<(), halfway::Error> {
//! use glam::{Mat4, Vec3};
//! use halfway::{Camera, ColorFormat, GpuOptions, GpuRenderer, Light, Material, Scene, View, shapes};
//!
//! // docs/shading.md's worked check: a unit sphere, a camera 5 units away on +Z, one directional
//! // light along −Z, k_d = 0.5, no ambient: the center pixel is 0.5 linear.
//! let mut scene = Scene::new();
//! let gray = scene.add_material(Material::new(Vec3::splat(0.5), Vec3::ZERO, 1.0));
//! let sphere = scene.add_mesh(shapes::uv_sphere(1.0, 64, 32, gray));
//! scene.add_instance(sphere, Mat4::IDENTITY);
//! scene.lights.push(Light::directional(Vec3::NEG_Z, Vec3::ONE));
//!
//! let renderer = GpuRenderer::new(&GpuOptions::default())?;
//! let uploaded = renderer.prepare(&scene)?;
//! let eye = Vec3::new(0.0, 0.0, 5.0);
//! let camera = Camera::look_at(eye, Vec3::ZERO, Vec3::Y, Camera::perspective(0.6, 0.1));
//! let mut view = View::new(camera, 33, 33);
//! view.format = ColorFormat::LinearF32;
//! let frame = renderer.render(&uploaded, &view)?;
//! let [r, g, b, a] = frame.linear(16, 16);
//! assert!((r - 0.5).abs() < 1e-3 && (g - 0.5).abs() < 1e-3 && (b - 0.5).abs() < 1e-3);
//! assert_eq!(a, 1.0);
//! # Ok(()) }
//! ```
//!
//! The reference renders the same views with no graphics driver at all, and the two agree:
//!
//! ```
//! # fn main() -> Result<(), halfway::Error> {
//! use halfway::{CpuRenderer, GpuRenderer, ImportOptions, Renderer, View, golden, load_gltf};
//!
//! let scene = load_gltf("assets/highlights.gltf", &ImportOptions::default())?.scene;
//! let view = View::new(scene.cameras[0].clone(), 64, 32);
//! let cpu = CpuRenderer::new();
//! let reference = cpu.render(&cpu.prepare(&scene)?, &view)?;
//! let gpu = GpuRenderer::new(&Default::default())?;
//! let frame = gpu.render(&gpu.prepare(&scene)?, &view)?;
//! let report = golden::compare(&frame, &reference, &golden::gpu_vs_reference(view.format))?;
//! assert!(report.passed(), "{report}");
//! # Ok(()) }
//! ```
//!
//! An animated file is imported once and posed at any time without reading it again; the
//! prepared scene's buffers are written in place:
//!
//! ```no_run
//! # fn main() -> Result<(), halfway::Error> {
//! use halfway::{GpuOptions, GpuRenderer, ImportOptions, Renderer, View, ViewSpec, load_gltf};
//!
//! let imported = load_gltf("Fox.gltf", &ImportOptions::default())?; // posed at 0 s of its first animation
//! let walk = imported.motion.find_animation("Walk").expect("Fox has a Walk");
//! let mut scene = imported.scene.clone();
//! let renderer = GpuRenderer::new(&GpuOptions::default())?;
//! let mut prepared = renderer.prepare(&scene)?;
//! let view = View::resolve(&scene, &ViewSpec::default())?;
//! for i in 0..24 {
//!     imported.motion.pose(&mut scene, Some(walk), i as f32 / 24.0)?;
//!     renderer.update_pose(&mut prepared, &scene)?;
//!     let frame = renderer.render(&prepared, &view)?;
//!     halfway::write_png(&frame, format!("fox-{i:02}.png").as_ref(), frame.color.format())?;
//! }
//! # Ok(()) }
//! ```
//!
//! ## Conventions
//!
//! Both renderers, and every module, follow these; other docs refer here.
//!
//! - glTF's: right-handed, +Y up, cameras look down their −Z, meters, linear color.
//! - wgpu's clip space, z in [0, 1], with **reversed depth**: the near plane is 1, the far plane
//!   (or infinity) 0; a 32-bit float depth buffer cleared to 0, and `Greater` passes.
//! - Image rows run top to bottom; pixel centers are at half-integers, so pixel (i, j) covers
//!   [i, i + 1) × [j, j + 1) and a camera's intrinsics ([`Projection::Intrinsics`]) put a point
//!   at OpenCV camera coordinates (X, Y, Z) at (fx X / Z + cx, fy Y / Z + cy). Coverage
//!   follows Vulkan with the top-left rule on 1/256-pixel snapped vertices (lavapipe's), so a
//!   sample on an edge shared by two triangles belongs to exactly one. Where two surfaces tie in
//!   depth, the first drawn in scene order wins.
//! - Counter-clockwise is the front face. Normals go through the inverse-transpose of the world
//!   matrix; an instance with a negative determinant flips the winding. Missing normals mean
//!   flat shading (glTF's rule). Single-sided materials cull back faces; double-sided ones turn
//!   the normal of a back face towards the viewer.
//! - Color: the equation is evaluated in linear RGB, 32-bit floats. 8-bit outputs store
//!   clamp(I, 0, 1), sRGB-encoded by default ([`ColorFormat`]); float outputs store I.
//! - Textures: glTF's UV origin is the image's top-left corner. Base color and emissive
//!   textures are sRGB, decoded before filtering; sampling follows Vulkan (LOD from the 2×2
//!   quad's derivatives, wrapping on integer texel coordinates). MASK discards fragments with
//!   alpha below the cutoff; BLEND draws after all opaque surfaces, back to front along the view
//!   direction by the center of each instance's bounds (ties in scene order), without writing
//!   depth.
//! - Normal textures are in glTF's tangent space: B = cross(N, T.xyz) · T.w, with the
//!   primitive's TANGENT or, where it has none, MikkTSpace tangents generated on import from the
//!   normal texture's own (transformed) coordinates. A back face of a double-sided material
//!   negates the whole mapped normal (as glTF-Sample-Viewer does).
//! - Samples: 1 at the pixel center, or 4 at Vulkan's standard positions (1/8 units: (3, 1),
//!   (7, 3), (1, 5), (5, 7)) with coverage and depth per sample. A pixel is shaded once per
//!   triangle that covers any of its samples, with attributes at the pixel center (not
//!   centroid); sRGB outputs resolve by averaging in linear light. Depth read back from a
//!   4-sample view comes from a one-sample pass: the depth at the pixel center.
//! - Output: I · 2^exposure, then the tone map ([`Tonemap`]), then the clamp and encoding of the
//!   format. The background is a color, not light: it is neither exposed nor tone-mapped.
//!
//! ## Lights and their falloff (one place for both spot models)
//!
//! `s_j` of docs/shading.md ("Lights") is, per light ([`LightKind`]):
//!
//! ```text
//! directional:  s = 1
//! point:        s = window(r) / (a + b r + c r²)
//! spot:         s = spot(cos α) · window(r) / (a + b r + c r²),   cos α = (−L)·S
//!   lecture:    spot = (cos α)^e  if cos α ≥ cos β, else 0           SpotCone::Lecture
//!   glTF:       spot = t², t = clamp((cos α − cos outer) / (cos inner − cos outer), 0, 1)
//!                                                                    SpotCone::Smooth
//! window(r) = clamp(1 − (r / range)⁴, 0, 1)²  with glTF's `range`, else 1
//! ```
//!
//! glTF lights import with (a, b, c) = (0, 0, 1) and glTF's smooth cone; `extras.blinn_phong`
//! states the lecture's attenuation and exponent (see [`load_gltf`]).
//!
//! ## Defaults
//!
//! [`View::resolve`] is the one default-view rule: the camera a [`ViewSpec`] names, else the
//! file's first, else [`defaults::framing_camera`], which frames the scene's bounds from the
//! front-right and above (or from a [`defaults::Orbit`] the spec gives);
//! the camera's default size. When a scene has no light, [`defaults::light_if_unlit`] adds
//! [`defaults::headlight`], from over the viewer's left shoulder; I_La is [`defaults::AMBIENT`]
//! (or [`defaults::AMBIENT_WITHOUT_LIGHTS`] for a file without lights)
//! unless the file states one.
//!
//! ## Map of the crate
//!
//! | what | where (in `src/`) | public face |
//! | --- | --- | --- |
//! | the scene model, validation, defaults, shapes | `scene/` | [`Scene`], [`Mesh`], [`Material`], [`Light`], [`Camera`], [`Texture`], [`defaults`], [`shapes`] |
//! | what inputs state of a camera: intrinsics, the default near plane, the axes' convention | `scene/camera.rs` | [`IntrinsicsInput`], [`ZNEAR`], [`Convention`] |
//! | animations, skins and morph targets, posed at a time | `scene/motion.rs`, `scene/gltf/motion.rs` | [`Motion`], [`Animation`] |
//! | glTF import and export (the only code that knows the gltf crate); its decoders of compressed geometry and KTX2 textures | `scene/gltf/` (`meshopt.rs`, `draco.rs`, `ktx2.rs`) | [`load_gltf`], [`write_gltf`] |
//! | the equation on the CPU, twin of `shaders/shading.wgsl` | `shading.rs` | (internal) |
//! | sRGB encoding and quantization | `color.rs` | (internal) |
//! | views and the renderer interface | `render.rs` | [`View`], [`ViewSpec`], [`Renderer`], [`ViewError`], [`PoseError`] |
//! | the GPU renderer: context, pipelines, GPU scene, cluster culling, targets | `gpu/` | [`GpuRenderer`], [`GpuScene`], [`GpuContext`] |
//! | the two tiers of pipelines (generic per structure, a scene's own baked ones in the background) and the pipeline cache on disk | `gpu/tier.rs`, `gpu/cache.rs` | [`Tier`], [`GpuRenderer::bake`], [`GpuOptions`], [`PipelineCache`] |
//! | the shader's rooms (`shaders/*.wgsl`) joined into one module, and naga's error positions mapped back to them | `gpu/shader.rs` | (internal) |
//! | the baked WGSL, written from one description of each struct's fields, and the dump of what was compiled | `gpu/fields.rs`, `gpu/specialize.rs`, `gpu/dump.rs` | [`GpuOptions::dump_wgsl`] |
//! | an embedder's device: its error handling stays its own; what runs concurrently | `gpu/context.rs`, `gpu/mod.rs` | [`GpuContext::from_device`], [`GpuRenderer::render_into`], [`wgpu`] |
//! | the CPU reference: clipping, raster, interpolation, textures; the rules it renders by (the one seam of its deliberate faults) | `cpu/`, `cpu/rules.rs` | [`CpuRenderer`], [`CpuScene`] |
//! | frames and PNG and OpenEXR output, atomic writes | `frame/`, `output.rs` | [`Frame`], [`write_png`], [`write_exr`], [`write_atomic`] |
//! | AOVs: the equation's terms, the surface and the motion (optical flow) per pixel, and their OpenEXR output | `aov/` | [`Aov`], [`AovFrame`], [`Renderer::render_aov`], [`Renderer::render_flow`], [`Moment`], [`write_aov_exr`] |
//! | one pixel's shading term by term | `cpu/probe.rs` | [`Probe`], [`CpuRenderer::probe`] |
//! | comparison metrics, goldens, the bless policy and the one pass/fail/bless decision, reports | `golden/` | [`golden`], [`golden::check`], [`golden::Bless`] |
//! | manifests, suites, goldens in users' tests | `harness/` | [`harness`] |
//! | datasets: class labels, visible and amodal masks, BOP, COCO and NeRF writers | `dataset/` | [`dataset`], [`dataset::Datasets`] |
//! | errors: each stage's own, and the one they all convert into | `error.rs` | [`Error`] |
//! | the process environment Mesa's drivers read, set once in `main` | `driver_env.rs` | [`DriverEnvironment`] |
//! | the one rule for a name from an input that becomes part of an output path (`{camera}`, `{scene}`, case names, dataset writers) | `file_name.rs` | [`check_file_name`], [`FileNameError`], [`FILE_NAME_RULE`] |
//!
//! Modules depend downwards only, in this order: `output`, `color`, `file_name` → `scene` →
//! `frame` → `aov`, `shadow`, `shadow_names` → `render` → `shading` → `cpu`, `gpu` → `golden`, `driver_env` → `error` → `harness`, `dataset`; each
//! imports a name from the module that defines it, never through this file's re-exports. One
//! edge runs the other way on purpose: the renderers (and the [`Renderer`] trait) return
//! [`Error`], the union of every stage's error, since one render can fail in several stages (the
//! scene, the view, the device). `tests/layers.rs` holds the order.
//!
//! One Cargo feature, off by default: `fault-injection` (the reference's deliberate faults, for
//! proving a suite has teeth). The benchmark is no part of the library: `halfway-bench`, the
//! workspace's `bench/` crate, measures through this public API alone.

#![warn(missing_docs)]

mod aov;
mod color;
mod cpu;
pub mod dataset;
mod driver_env;
mod error;
mod file_name;
mod frame;
pub mod golden;
mod gpu;
pub mod harness;
mod lens;
mod output;
mod render;
mod scene;
mod shading;
mod shadow;
mod shadow_names;

pub use aov::{Aov, AovData, AovFrame, Moment, distance_from_depth, write_aov_exr};
pub use cpu::{CpuRenderer, CpuScene, LightProbe, Probe};
pub use driver_env::DriverEnvironment;
pub use error::Error;
pub use file_name::{FILE_NAME_RULE, FileNameError, FileNameProblem, MAX_FILE_NAME_BYTES, check_file_name};
pub use frame::{Color, ColorFormat, Frame, write_exr, write_png};
pub use gpu::{
    AdapterSummary, Api, GpuContext, GpuError, GpuOptions, GpuRenderer, GpuScene, LlvmpipeSampling, PipelineCache,
    Tier, choose_llvmpipe_sampling, keep_freed_memory, list_adapters,
};
pub use output::{OutputError, write_atomic};
pub use render::{MAX_PRIMITIVE_PIXELS, PoseError, Renderer, Tonemap, View, ViewError, ViewSpec};
pub use scene::gltf::{
    ImportError, ImportOptions, ImportTiming, Imported, PhaseTime, WriteError, load_gltf, load_gltf_bytes, write_gltf,
};
pub use scene::{
    AlphaMode, Animation, Attenuation, Bounds, CLEARCOAT_F0, Camera, Clearcoat, Convention, ConventionError,
    Deformation, Dielectric, Distortion, DistortionError, Filter, Instance, Interpolation, IntrinsicsError,
    IntrinsicsInput, Levels, Light, LightKind, Material, MaterialTextures, Mesh, MetallicRoughness, Motion, OPENCV,
    OPENCV_FISHEYE, PINHOLE, Preset, Projection, Sampler, Scene, SceneError, SpecularGlossiness, SpecularModel,
    SpotCone, Stated, Texture, TextureRef, Topology, Wrap, ZNEAR, defaults, shapes, validate_camera,
};
pub use shadow::{ShadowBias, ShadowError, ShadowLights, Shadows};

/// The wgpu that halfway's API speaks ([`GpuContext::from_device`], [`GpuRenderer::render_into`]):
/// an embedder that names its types through this path always has the version halfway was built
/// with.
pub use wgpu;

// The renderers, what they prepare and what they return cross threads (see [`GpuRenderer`]'s
// "Threads"); a change that breaks that fails to compile here rather than in an embedder.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<GpuContext>();
    send_sync::<GpuRenderer>();
    send_sync::<GpuScene>();
    send_sync::<CpuRenderer>();
    send_sync::<CpuScene>();
    send_sync::<Scene>();
    send_sync::<Imported>();
    send_sync::<Frame>();
    send_sync::<AovFrame>();
    send_sync::<Error>();
};

/// Deliberate mistakes of the CPU reference, for proving that a verification suite notices them
/// (feature `fault-injection`).
#[cfg(feature = "fault-injection")]
pub use cpu::Fault;

/// README.md's Rust examples, compiled as doctests (and run, where they are not `no_run`), so
/// that the page cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// docs/embedding.md's Rust examples, as README's.
#[cfg(doctest)]
#[doc = include_str!("../docs/embedding.md")]
pub struct EmbeddingDoctests;

/// docs/golden.md's Rust example, as README's.
#[cfg(doctest)]
#[doc = include_str!("../docs/golden.md")]
pub struct GoldenDoctests;
