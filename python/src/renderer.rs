//! `Renderer`: the device and pipelines, made once, and its render calls; `Uploaded`, a scene
//! uploaded to it and what that keeps between renders; `adapters()`, the adapters it can be made
//! on.

use std::mem::ManuallyDrop;
use std::sync::Mutex;

use halfway::dataset::Label;
use halfway::{Api, list_adapters};
use halfway::{
    CpuRenderer, CpuScene, GpuOptions, GpuRenderer, GpuScene, Light as RsLight, Scene as RsScene, View, ViewSpec,
    defaults,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

use crate::views::{Look, Output, Request, request, tonemap};
use crate::{Camera, Scene, datasets, error, not_picklable, shadows, views};

pub(crate) enum Backend {
    Gpu(Box<GpuRenderer>),
    Cpu(CpuRenderer),
}

/// A renderer: the device and pipelines, made once. `backend` is "gpu" (wgpu on the machine's
/// Vulkan driver, or lavapipe on a CPU-only machine) or "cpu" (the reference renderer);
/// `adapter` picks one by a part of its name (a str) or by its index in `halfway.adapters()`
/// (an int), as the command line's `--adapter` and `--adapter-index`.
///
/// Across a fork (multiprocessing's default on Linux): a GPU renderer made before it belongs to
/// the parent, whose driver threads the child does not have, so using it in the child is a
/// `HalfwayError` that says so, and the child never destroys it (that would reach into the
/// parent's device); a new Renderer made in the child works (`python/tests`). The CPU backend
/// holds no device and crosses a fork as any Python object.
#[pyclass(module = "halfway")]
pub(crate) struct Renderer {
    /// Not dropped in a child of a fork: the device is the parent's.
    backend: ManuallyDrop<Backend>,
    /// The process the renderer was made in (`std::process::id`).
    process: u32,
}

impl Drop for Renderer {
    fn drop(&mut self) {
        if self.process == std::process::id() {
            // SAFETY: dropped once, here, and never used after.
            unsafe { ManuallyDrop::drop(&mut self.backend) }
        }
    }
}

/// What `Renderer(adapter=...)` was given: a part of a name, or an index.
pub(crate) fn adapter_choice(adapter: Option<&Bound<'_, PyAny>>) -> PyResult<(Option<String>, Option<usize>)> {
    let Some(adapter) = adapter else { return Ok((None, None)) };
    if adapter.is_none() {
        return Ok((None, None));
    }
    if !adapter.is_instance_of::<PyBool>()
        && let Ok(index) = adapter.extract::<i64>()
    {
        return match usize::try_from(index) {
            Ok(index) => Ok((None, Some(index))),
            Err(_) => {
                Err(PyValueError::new_err(format!("adapter {index}: an index counts from 0 in halfway.adapters()")))
            }
        };
    }
    if let Ok(name) = adapter.extract::<String>() {
        return Ok((Some(name), None));
    }
    Err(PyTypeError::new_err(format!(
        "adapter must be a part of an adapter's name (str) or its index in halfway.adapters() (int), not {}",
        adapter.get_type().name()?
    )))
}

impl Renderer {
    /// The backend, in the process the renderer was made in (a GPU one only there).
    fn here(&self) -> PyResult<&Backend> {
        if matches!(*self.backend, Backend::Gpu(_)) && self.process != std::process::id() {
            return Err(forked("Renderer", self.process));
        }
        Ok(&self.backend)
    }

    /// The uploaded scene `scene` is (a Scene is uploaded for the call).
    fn uploaded<'py>(&self, py: Python<'py>, scene: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Uploaded>> {
        if let Ok(u) = scene.cast::<Uploaded>() {
            return Ok(u.clone());
        }
        let scene = scene.cast::<Scene>().map_err(|_| {
            PyValueError::new_err("scene must be a halfway.Scene or a halfway.Uploaded (Renderer.upload)")
        })?;
        Bound::new(py, self.upload(py, scene)?)
    }

    /// `request` with its scene's labels where it asks for `class` or `amodal`: `labels` (a
    /// labels file's path or its rules), else the glTF extras alone.
    fn labelled(
        &self,
        py: Python<'_>,
        request: Request,
        uploaded: &Bound<'_, Uploaded>,
        labels: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Request> {
        if !request.labelled() {
            if labels.is_some() {
                return Err(PyValueError::new_err("labels= is for aovs \"class\" and \"amodal\"; neither is asked"));
            }
            return Ok(request);
        }
        Ok(request.with_labels(Self::labels_of(py, uploaded, labels)?))
    }

    /// The uploaded scene's labels by `labels` (a labels file's path or its rules; else the glTF
    /// extras alone).
    fn labels_of(
        py: Python<'_>,
        uploaded: &Bound<'_, Uploaded>,
        labels: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<Label>> {
        let rules = datasets::labels_of(py, labels)?;
        let source = uploaded.get().source.bind(py).borrow();
        rules.resolve(source.library(), Some(source.motion())).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Runs `f` on the backend and the uploaded scene's state, the scene as it is now posed (its
    /// pose written where it changed since), with the GIL released throughout.
    fn with_state<T: Send>(
        &self,
        py: Python<'_>,
        uploaded: &Bound<'_, Uploaded>,
        f: impl FnOnce(&Backend, &mut State) -> PyResult<T> + Send,
    ) -> PyResult<T> {
        let backend = self.here()?;
        let uploaded = uploaded.get();
        let state = uploaded.here()?;
        let source = uploaded.source.bind(py).borrow();
        let source: &Scene = &source;
        py.detach(|| {
            let mut guard = state.lock().unwrap_or_else(|e| e.into_inner());
            let state = &mut *guard;
            if state.poses != source.poses() {
                let written = match (backend, &mut state.prepared) {
                    (Backend::Gpu(r), Prepared::Gpu(p)) => r.update_pose(p, source.library()),
                    (Backend::Cpu(r), Prepared::Cpu(p)) => r.update_pose(p, source.library()),
                    _ => Ok(()),
                };
                written.map_err(|e| error(format!("{e} (since the upload; upload the scene again)")))?;
                state.scene.instances.clone_from(&source.library().instances);
                state.scene.meshes.clone_from(&source.library().meshes);
                state.poses = source.poses();
            }
            f(backend, state)
        })
    }

    /// Draws the views `make` makes of the uploaded scene (the scene as it is now posed), with
    /// the GIL released throughout.
    fn draw(
        &self,
        py: Python<'_>,
        uploaded: &Bound<'_, Uploaded>,
        make: impl FnOnce(&RsScene) -> PyResult<Vec<View>> + Send,
        request: &Request,
    ) -> PyResult<views::Stacks> {
        self.with_state(py, uploaded, |backend, state| {
            let views = make(&state.scene)?;
            if views.is_empty() {
                return Err(PyValueError::new_err("no cameras: give at least one"));
            }
            let (w, h) = (views[0].width, views[0].height);
            if let Some(v) = views.iter().find(|v| (v.width, v.height) != (w, h)) {
                return Err(PyValueError::new_err(format!(
                    "the views differ in size ({w}x{h} and {}x{}): give size=(width, height)",
                    v.width, v.height
                )));
            }
            let stacks = match (backend, &mut state.prepared) {
                (Backend::Gpu(r), Prepared::Gpu(p)) => {
                    views::draw_views(r.as_ref(), p, &mut state.lights, &state.scene, &views, request)
                }
                (Backend::Cpu(r), Prepared::Cpu(p)) => {
                    views::draw_views(r, p, &mut state.lights, &state.scene, &views, request)
                }
                // A mistake of the Python caller's, not an error of the library's.
                _ => return Err(error("scene: it was uploaded to a renderer of the other backend")),
            };
            stacks.map_err(error)
        })
    }
}

#[pymethods]
impl Renderer {
    #[new]
    #[pyo3(signature = (backend="gpu", adapter=None))]
    fn new(py: Python<'_>, backend: &str, adapter: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let (name, index) = adapter_choice(adapter)?;
        let backend = match backend {
            "gpu" => {
                let options = GpuOptions::default().with_adapter(name).with_adapter_index(index);
                Backend::Gpu(Box::new(py.detach(|| GpuRenderer::new(&options)).map_err(error)?))
            }
            "cpu" => Backend::Cpu(CpuRenderer::new()),
            other => return Err(PyValueError::new_err(format!("backend '{other}': 'gpu' or 'cpu'"))),
        };
        Ok(Renderer { backend: ManuallyDrop::new(backend), process: std::process::id() })
    }

    fn __reduce__(&self) -> PyResult<()> {
        Err(not_picklable("Renderer", "a device does not cross processes: make one in each worker's __init__"))
    }

    /// The adapter in use ("cpu reference" for the CPU backend), as `halfway.adapters()`
    /// describes it.
    #[getter]
    fn adapter(&self) -> PyResult<String> {
        Ok(match self.here()? {
            Backend::Gpu(r) => r.context().adapter_summary().map_or_else(|| "unknown".into(), |a| a.to_string()),
            Backend::Cpu(_) => "cpu reference".into(),
        })
    }

    /// Uploads `scene` once (validated) for many renders.
    fn upload(&self, py: Python<'_>, scene: &Bound<'_, Scene>) -> PyResult<Uploaded> {
        let backend = self.here()?;
        let (inner, poses) = {
            let s = scene.borrow();
            (s.library().clone(), s.poses())
        };
        let prepared = py.detach(|| match backend {
            Backend::Gpu(r) => r.prepare(&inner).map(|p| Prepared::Gpu(Box::new(p))),
            Backend::Cpu(r) => r.prepare(&inner).map(|p| Prepared::Cpu(Box::new(p))),
        });
        let lights = inner.lights.clone();
        let prepared = prepared.map_err(error)?;
        let gpu = matches!(prepared, Prepared::Gpu(_));
        let state = State { prepared, lights, scene: inner, poses };
        Ok(Uploaded {
            state: ManuallyDrop::new(Mutex::new(state)),
            source: scene.clone().unbind(),
            process: std::process::id(),
            gpu,
        })
    }

    /// Renders a view of `scene` (a Scene, uploaded for this call, or an Uploaded one) and
    /// returns an Output:
    ///
    /// - `color`: (H, W, 4), or (H, W, 3) with `rgba=False`; uint8 sRGB, or float32 linear with
    ///   `float=True`;
    /// - `depth` (with `depth=True`, or "depth" among `aovs`): (H, W) float32, the distance
    ///   along the camera's forward axis in meters (the library's depth AOV), `depth_background`
    ///   where nothing was drawn (+inf, or 0.0 as pyrender); else None;
    /// - the other AOVs as attributes: normal/position and the terms (H, W, 3) float32,
    ///   instance/material (H, W) uint32, shadow and distance (H, W) float32; from the labels'
    ///   objects (`labels`: a labels file's path or its rules, else the glTF extras), class
    ///   (H, W) uint32, the category id per pixel (0: none), and amodal (objects, H, W) bool,
    ///   each object's whole mask however others hide it, with amodal_objects (objects,) uint32
    ///   their ids (an object's first instance).
    ///
    /// `shadows` names the lights that cast shadows (none by default): `True` or `"all"`, the
    /// command line's words (`"directional,spot"`, `"0,2"`), pyrender's `RenderFlags.SHADOWS_*`
    /// (or their names), a list of light indices, or a dict `{"lights": ..., "map_size": texels,
    /// "filter": K, "bias": (c, s, n)}`.
    ///
    /// `color, depth = renderer.render(...)` unpacks it as pyrender's `render` returns.
    #[pyo3(signature = (scene, size=None, camera=None, samples=4, float=false, rgba=true, depth=false, depth_background=f32::INFINITY, aovs=None, exposure=0.0, tonemap="none", background=(0.0, 0.0, 0.0, 0.0), orbit=None, point_size=1.0, line_width=1.0, shadows=None, labels=None))]
    #[allow(clippy::too_many_arguments)]
    fn render(
        &self,
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        size: Option<(u32, u32)>,
        camera: Option<Camera>,
        samples: u32,
        float: bool,
        rgba: bool,
        depth: bool,
        depth_background: f32,
        aovs: Option<Vec<String>>,
        exposure: f32,
        tonemap: &str,
        background: (f32, f32, f32, f32),
        orbit: Option<(f32, f32)>,
        point_size: f32,
        line_width: f32,
        shadows: Option<&Bound<'_, PyAny>>,
        labels: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Output> {
        let request = request(rgba, depth, depth_background, aovs)?;
        let uploaded = self.uploaded(py, scene)?;
        let request = self.labelled(py, request, &uploaded, labels)?;
        let look = Look {
            size,
            samples,
            float,
            exposure,
            tonemap: self::tonemap(tonemap)?,
            background: [background.0, background.1, background.2, background.3],
            point_size,
            line_width,
            shadows: shadows::shadows_of(shadows)?,
        };
        let make = |scene: &RsScene| -> PyResult<Vec<View>> {
            let view = match camera {
                Some(c) => look.view_of(c),
                None => {
                    let spec = ViewSpec::default()
                        .with_size(look.size)
                        .with_orbit(orbit.map(|(azimuth, elevation)| defaults::Orbit { azimuth, elevation }));
                    look.apply(View::resolve(scene, &spec).map_err(error)?)
                }
            };
            Ok(vec![view])
        };
        self.draw(py, &uploaded, make, &request)?.output(py, true)
    }

    /// Renders a view of `scene` for each of `cameras` in one call, with the GIL released
    /// throughout, and returns one Output of stacked arrays: `color` (N, H, W, 4|3), `depth`
    /// (N, H, W), each AOV (N, H, W[, 3]). The arguments are `render`'s; every view has the one size
    /// (`size`, or the cameras' own). The pictures are those of N `render` calls.
    #[pyo3(signature = (scene, cameras, size=None, samples=4, float=false, rgba=true, depth=false, depth_background=f32::INFINITY, aovs=None, exposure=0.0, tonemap="none", background=(0.0, 0.0, 0.0, 0.0), point_size=1.0, line_width=1.0, shadows=None, labels=None))]
    #[allow(clippy::too_many_arguments)]
    fn render_many(
        &self,
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        cameras: Vec<Camera>,
        size: Option<(u32, u32)>,
        samples: u32,
        float: bool,
        rgba: bool,
        depth: bool,
        depth_background: f32,
        aovs: Option<Vec<String>>,
        exposure: f32,
        tonemap: &str,
        background: (f32, f32, f32, f32),
        point_size: f32,
        line_width: f32,
        shadows: Option<&Bound<'_, PyAny>>,
        labels: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Output> {
        let request = request(rgba, depth, depth_background, aovs)?;
        let uploaded = self.uploaded(py, scene)?;
        let request = self.labelled(py, request, &uploaded, labels)?;
        let look = Look {
            size,
            samples,
            float,
            exposure,
            tonemap: self::tonemap(tonemap)?,
            background: [background.0, background.1, background.2, background.3],
            point_size,
            line_width,
            shadows: shadows::shadows_of(shadows)?,
        };
        let make = |_: &RsScene| -> PyResult<Vec<View>> { Ok(cameras.into_iter().map(|c| look.view_of(c)).collect()) };
        self.draw(py, &uploaded, make, &request)?.output(py, false)
    }

    /// Renders `cameras` of `scene` (a Scene, or one uploaded) and writes them as the datasets
    /// their users load, as the command line's `--dataset` does: each picture to `images` (a
    /// pattern with `{view}`, or `{view:06}` padded, ending in .png), and from them a BOP
    /// dataset (`bop`: a folder, its scene `bop/000000/`, depth in units of `depth_scale` mm),
    /// COCO instances (`coco`: a .json file) and NeRF's transforms.json (`nerf`: a folder; each
    /// frame's depth too with `nerf_depth`). Objects are the instances `labels` names (a labels
    /// file's path, or its rules as a list of dicts, docs/datasets.md), else those the glTF
    /// extras name. Returns the pictures' paths.
    #[pyo3(signature = (scene, cameras, images, bop=None, coco=None, nerf=None, labels=None, depth_scale=1.0, nerf_depth=false, size=None, samples=4, shadows=None))]
    #[allow(clippy::too_many_arguments)]
    fn write_dataset(
        &self,
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        cameras: Vec<Camera>,
        images: &str,
        bop: Option<std::path::PathBuf>,
        coco: Option<std::path::PathBuf>,
        nerf: Option<std::path::PathBuf>,
        labels: Option<&Bound<'_, PyAny>>,
        depth_scale: f64,
        nerf_depth: bool,
        size: Option<(u32, u32)>,
        samples: u32,
        shadows: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<String>> {
        if cameras.is_empty() {
            return Err(PyValueError::new_err("no cameras: give at least one"));
        }
        let asked = datasets::Asked { bop, coco, nerf, depth_scale, nerf_depth };
        let mut sets = asked.datasets()?;
        let look = Look {
            size,
            samples,
            float: false,
            exposure: 0.0,
            tonemap: halfway::Tonemap::None,
            background: [0.0; 4],
            point_size: 1.0,
            line_width: 1.0,
            shadows: shadows::shadows_of(shadows)?,
        };
        let pictures =
            (0..cameras.len()).map(|i| datasets::picture(images, i, cameras.len())).collect::<PyResult<Vec<_>>>()?;
        let uploaded = self.uploaded(py, scene)?;
        let labels = std::sync::Arc::new(Self::labels_of(py, &uploaded, labels)?);
        let views: Vec<View> = cameras.into_iter().map(|c| look.view_of(c)).collect();
        self.with_state(py, &uploaded, |backend, state| {
            let written = match (backend, &mut state.prepared) {
                (Backend::Gpu(r), Prepared::Gpu(p)) => datasets::write_views(
                    r.as_ref(),
                    p,
                    &mut state.lights,
                    &state.scene,
                    &views,
                    &pictures,
                    &labels,
                    &mut sets,
                ),
                (Backend::Cpu(r), Prepared::Cpu(p)) => {
                    datasets::write_views(r, p, &mut state.lights, &state.scene, &views, &pictures, &labels, &mut sets)
                }
                _ => return Err(error("scene: it was uploaded to a renderer of the other backend")),
            };
            written.map_err(error)
        })?;
        Ok(datasets::names(&pictures))
    }
}

/// The adapters wgpu sees, best first, numbered as `halfway adapters` numbers them (the index
/// `Renderer(adapter=i)` takes): one dict each, of `index`, `name`, `api`, `device_type`,
/// `driver`, `software`, `pci_bus_id` (lowercase `domain:bus:device.function`, None where the
/// driver states none) and `description` (the line `halfway adapters` prints, and
/// `Renderer.adapter` says). `api` restricts the list (and its numbering) as `--api` does.
#[pyfunction]
#[pyo3(signature = (api=None))]
pub(crate) fn adapters<'py>(py: Python<'py>, api: Option<&str>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let api = api.map(|a| a.parse::<Api>().map_err(PyValueError::new_err)).transpose()?;
    let listed = py.detach(|| list_adapters(api));
    listed
        .iter()
        .enumerate()
        .map(|(index, a)| {
            let d = PyDict::new(py);
            d.set_item("index", index)?;
            d.set_item("name", &a.name)?;
            d.set_item("api", a.api.map(|api| api.to_string()))?;
            d.set_item("device_type", format!("{:?}", a.device_type))?;
            d.set_item("driver", &a.driver)?;
            d.set_item("software", a.is_software)?;
            d.set_item("pci_bus_id", &a.pci_bus_id)?;
            d.set_item("description", a.to_string())?;
            Ok(d)
        })
        .collect()
}

pub(crate) enum Prepared {
    Gpu(Box<GpuScene>),
    Cpu(Box<CpuScene>),
}

/// What an uploaded scene holds between renders.
pub(crate) struct State {
    prepared: Prepared,
    /// The lights the prepared scene has now.
    lights: Vec<RsLight>,
    /// The scene as uploaded (its lights and materials), with the poses last written.
    scene: RsScene,
    /// The source's pose count when its pose was last written.
    poses: u64,
}

/// A scene uploaded to a renderer (`Renderer.upload`): render it many times without uploading
/// again. Changes of pose follow (instances moved or hidden, `Scene.pose`): the next render
/// writes them into the uploaded buffers. Anything else (lights, materials, new meshes) is a
/// snapshot of the upload: a change needs a new upload. Where the scene has no lights, each view
/// gets the headlight for its camera.
#[pyclass(module = "halfway", frozen)]
pub(crate) struct Uploaded {
    /// Not dropped in a child of a fork (`Renderer::process`).
    state: ManuallyDrop<Mutex<State>>,
    source: Py<Scene>,
    /// The process it was uploaded in, and whether to a GPU renderer (whose device a fork's
    /// child does not have).
    process: u32,
    gpu: bool,
}

impl Drop for Uploaded {
    fn drop(&mut self) {
        if self.process == std::process::id() {
            // SAFETY: dropped once, here, and never used after.
            unsafe { ManuallyDrop::drop(&mut self.state) }
        }
    }
}

/// The `HalfwayError` of a GPU object used in a child of the fork that copied it: its device is
/// the parent's (`Renderer::process`).
pub(crate) fn forked(what: &str, process: u32) -> PyErr {
    error(format!(
        "this {what} was made in process {process} and copied into process {} by a fork: a GPU device does not \
         survive a fork (its driver's threads and its handles stay with the parent); make a new halfway.Renderer \
         in this process (a worker makes its own, in __init__)",
        std::process::id()
    ))
}

impl Uploaded {
    /// The state, in the process it was uploaded in (a GPU one only there).
    fn here(&self) -> PyResult<&Mutex<State>> {
        if self.gpu && self.process != std::process::id() {
            return Err(forked("Uploaded scene", self.process));
        }
        Ok(&self.state)
    }
}

#[pymethods]
impl Uploaded {
    fn __reduce__(&self) -> PyResult<()> {
        Err(not_picklable("Uploaded", "upload the scene in the worker, to the worker's own Renderer"))
    }

    /// Waits (the GIL released) until no compile of the scene's own pipelines is under way: the
    /// GPU renderer draws a scene's first frames with the generic pipelines of its structure and
    /// compiles its own, faster ones in the background after 4 frames; the frames after this
    /// call use them. For benchmarks that measure the steady state. Nothing to wait for on the
    /// CPU backend.
    fn wait_for_bake(&self, py: Python<'_>) -> PyResult<()> {
        let state = self.here()?;
        py.detach(|| {
            let state = state.lock().unwrap_or_else(|e| e.into_inner());
            if let Prepared::Gpu(p) = &state.prepared {
                p.wait_for_bake();
            }
        });
        Ok(())
    }
}
