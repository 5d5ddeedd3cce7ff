//! `halfway._halfway`: the compiled half of the `halfway` Python package.
//!
//! A thin layer over the Rust library: scenes, cameras, lights and materials as Python objects,
//! a renderer made once (device and pipelines), scenes uploaded once, renders as numpy arrays.
//! The GIL is released while a frame renders. Errors from the library are `halfway.HalfwayError`
//! with the library's message; arguments Python can check are `ValueError`s.

use std::sync::Mutex;

use glam::{Mat4, Vec3};
use halfway::{
    Aov, AovData, Attenuation, Camera as RsCamera, Color, ColorFormat, CpuRenderer, CpuScene, Frame, GpuOptions,
    GpuRenderer, GpuScene, ImportOptions, Light as RsLight, Material as RsMaterial, Mesh, Motion, Projection,
    Scene as RsScene, SpotCone, Tonemap, View, ViewSpec, defaults,
};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

create_exception!(_halfway, HalfwayError, PyException, "An error from halfway: a file, scene, view or device problem.");

fn error(e: impl std::fmt::Display) -> PyErr {
    HalfwayError::new_err(e.to_string())
}

fn vec3(v: [f32; 3]) -> Vec3 {
    Vec3::from_array(v)
}

/// A scene: meshes, materials, lights, cameras and ambient light, from a glTF file or built in
/// code. Animated files keep their animations: `pose` sets the scene to a time.
#[pyclass(module = "halfway")]
#[derive(Clone)]
struct Scene {
    inner: RsScene,
    motion: Motion,
}

/// Imports a glTF file (.gltf or .glb); `scene` picks a glTF scene by index or name.
#[pyfunction]
#[pyo3(signature = (path, scene=None, allow_outside=false, max_texture_size=ImportOptions::MAX_TEXTURE_SIZE))]
fn load(
    py: Python<'_>,
    path: std::path::PathBuf,
    scene: Option<String>,
    allow_outside: bool,
    max_texture_size: u32,
) -> PyResult<Scene> {
    let options = ImportOptions::default()
        .with_scene(scene)
        .with_allow_outside(allow_outside)
        .with_max_texture_size(max_texture_size);
    let imported = py.detach(|| halfway::load_gltf(&path, &options)).map_err(error)?;
    Ok(Scene { inner: imported.scene, motion: imported.motion })
}

#[pymethods]
impl Scene {
    /// An empty scene (no ambient light).
    #[new]
    fn new() -> Self {
        Scene { inner: RsScene::new(), motion: Motion::default() }
    }

    /// I_La, the ambient intensity, linear RGB.
    #[getter]
    fn ambient(&self) -> [f32; 3] {
        self.inner.ambient.to_array()
    }

    #[setter]
    fn set_ambient(&mut self, rgb: [f32; 3]) {
        self.inner.ambient = vec3(rgb);
    }

    /// The lights (a copy; assign a list to replace them).
    #[getter]
    fn lights(&self) -> Vec<Light> {
        self.inner.lights.iter().cloned().map(|inner| Light { inner }).collect()
    }

    #[setter]
    fn set_lights(&mut self, lights: Vec<Light>) {
        self.inner.lights = lights.into_iter().map(|l| l.inner).collect();
    }

    /// The materials (a copy; assign a list of the same length to replace them).
    #[getter]
    fn materials(&self) -> Vec<Material> {
        self.inner.materials.iter().cloned().map(|inner| Material { inner }).collect()
    }

    #[setter]
    fn set_materials(&mut self, materials: Vec<Material>) -> PyResult<()> {
        if materials.len() != self.inner.materials.len() {
            return Err(PyValueError::new_err(format!(
                "the scene has {} materials, not {} (add new ones with add_material)",
                self.inner.materials.len(),
                materials.len()
            )));
        }
        self.inner.materials = materials.into_iter().map(|m| m.inner).collect();
        Ok(())
    }

    /// The file's cameras.
    #[getter]
    fn cameras(&self) -> Vec<Camera> {
        self.inner.cameras.iter().cloned().map(|inner| Camera { inner }).collect()
    }

    /// The names of the file's animations (None for unnamed ones).
    #[getter]
    fn animations(&self) -> Vec<Option<String>> {
        self.motion.animations().iter().map(|a| a.name.clone()).collect()
    }

    /// The number of triangles drawn.
    #[getter]
    fn triangles(&self) -> usize {
        self.inner.triangle_count()
    }

    /// Poses the scene at `time` seconds of an animation (by index or name, "all", or "none"
    /// for the rest pose; None: the first).
    #[pyo3(signature = (animation=None, time=0.0))]
    fn pose(&mut self, animation: Option<String>, time: f32) -> PyResult<()> {
        self.motion.pose_by_key(&mut self.inner, animation.as_deref(), time).map_err(error)
    }

    /// Adds a material; returns its index.
    fn add_material(&mut self, material: Material) -> usize {
        self.inner.add_material(material.inner)
    }

    /// Adds a triangle mesh from arrays: `positions` (N, 3) and `indices` (M, 3) (counter-clockwise
    /// is the front), optional `normals` (N, 3) (flat shading without them); returns its index.
    #[pyo3(signature = (positions, indices, material, normals=None))]
    fn add_mesh(
        &mut self,
        positions: PyReadonlyArray2<'_, f32>,
        indices: PyReadonlyArray2<'_, u32>,
        material: usize,
        normals: Option<PyReadonlyArray2<'_, f32>>,
    ) -> PyResult<usize> {
        let rows3 = |a: &numpy::ndarray::ArrayView2<'_, f32>, what: &str| -> PyResult<Vec<Vec3>> {
            if a.ncols() != 3 {
                return Err(PyValueError::new_err(format!("{what} must have shape (N, 3), not {:?}", a.shape())));
            }
            Ok(a.rows().into_iter().map(|r| Vec3::new(r[0], r[1], r[2])).collect())
        };
        let positions = rows3(&positions.as_array(), "positions")?;
        let normals = match &normals {
            Some(n) => rows3(&n.as_array(), "normals")?,
            None => Vec::new(),
        };
        if !normals.is_empty() && normals.len() != positions.len() {
            return Err(PyValueError::new_err("normals must have one row per position"));
        }
        let indices = indices.as_array();
        if indices.ncols() != 3 {
            return Err(PyValueError::new_err(format!("indices must have shape (M, 3), not {:?}", indices.shape())));
        }
        let mesh = Mesh { positions, normals, indices: indices.iter().copied().collect(), material, ..Mesh::default() };
        Ok(self.inner.add_mesh(mesh))
    }

    /// Adds a UV sphere mesh of `radius`; returns its index.
    #[pyo3(signature = (radius, material, segments=64, rings=32))]
    fn add_sphere(&mut self, radius: f32, material: usize, segments: u32, rings: u32) -> usize {
        self.inner.add_mesh(halfway::shapes::uv_sphere(radius, segments, rings, material))
    }

    /// Places mesh `mesh` in the world with a 4x4 `world_from_model` matrix (identity if None).
    #[pyo3(signature = (mesh, world_from_model=None))]
    fn add_instance(&mut self, mesh: usize, world_from_model: Option<PyReadonlyArray2<'_, f32>>) -> PyResult<()> {
        let m = match world_from_model {
            Some(m) => matrix(&m.as_array())?,
            None => Mat4::IDENTITY,
        };
        self.inner.add_instance(mesh, m);
        Ok(())
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Scene({} meshes, {} instances, {} triangles, {} materials, {} lights, {} cameras)",
            s.meshes.len(),
            s.instances.len(),
            s.triangle_count(),
            s.materials.len(),
            s.lights.len(),
            s.cameras.len()
        )
    }
}

/// A 4x4 numpy matrix (rows) as glam's (columns).
fn matrix(a: &numpy::ndarray::ArrayView2<'_, f32>) -> PyResult<Mat4> {
    if a.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!("a matrix must have shape (4, 4), not {:?}", a.shape())));
    }
    Ok(Mat4::from_cols_array_2d(&std::array::from_fn(|c| std::array::from_fn(|r| a[[r, c]]))))
}

/// A Blinn-Phong material: k_d, k_s, n_s, k_a (default min(k_d + k_s, 1)), k_e.
#[pyclass(module = "halfway", from_py_object)]
#[derive(Clone)]
struct Material {
    inner: RsMaterial,
}

#[pymethods]
impl Material {
    #[new]
    #[pyo3(signature = (k_d, k_s=(0.0, 0.0, 0.0), n_s=32.0, k_a=None, k_e=(0.0, 0.0, 0.0)))]
    fn new(k_d: [f32; 3], k_s: (f32, f32, f32), n_s: f32, k_a: Option<[f32; 3]>, k_e: (f32, f32, f32)) -> Self {
        let mut inner = RsMaterial::new(vec3(k_d), Vec3::new(k_s.0, k_s.1, k_s.2), n_s);
        if let Some(k_a) = k_a {
            inner.k_a = vec3(k_a);
        }
        inner.k_e = Vec3::new(k_e.0, k_e.1, k_e.2);
        Material { inner }
    }

    /// The material's name, if any.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }
    /// k_d.
    #[getter]
    fn k_d(&self) -> [f32; 3] {
        self.inner.k_d.to_array()
    }
    #[setter]
    fn set_k_d(&mut self, v: [f32; 3]) {
        self.inner.k_d = vec3(v);
    }
    /// k_s.
    #[getter]
    fn k_s(&self) -> [f32; 3] {
        self.inner.k_s.to_array()
    }
    #[setter]
    fn set_k_s(&mut self, v: [f32; 3]) {
        self.inner.k_s = vec3(v);
    }
    /// k_a.
    #[getter]
    fn k_a(&self) -> [f32; 3] {
        self.inner.k_a.to_array()
    }
    #[setter]
    fn set_k_a(&mut self, v: [f32; 3]) {
        self.inner.k_a = vec3(v);
    }
    /// k_e.
    #[getter]
    fn k_e(&self) -> [f32; 3] {
        self.inner.k_e.to_array()
    }
    #[setter]
    fn set_k_e(&mut self, v: [f32; 3]) {
        self.inner.k_e = vec3(v);
    }
    /// n_s.
    #[getter]
    fn n_s(&self) -> f32 {
        self.inner.n_s
    }
    #[setter]
    fn set_n_s(&mut self, v: f32) {
        self.inner.n_s = v;
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!("Material(k_d={:?}, k_s={:?}, n_s={}, k_a={:?}, k_e={:?})", m.k_d, m.k_s, m.n_s, m.k_a, m.k_e)
    }
}

/// A light: `Light.directional`, `Light.point` or `Light.spot`.
#[pyclass(module = "halfway", from_py_object)]
#[derive(Clone)]
struct Light {
    inner: RsLight,
}

#[pymethods]
impl Light {
    /// Parallel light travelling along `direction`, of intensity I_L = color x intensity.
    #[staticmethod]
    #[pyo3(signature = (direction, color=(1.0, 1.0, 1.0), intensity=1.0))]
    fn directional(direction: [f32; 3], color: (f32, f32, f32), intensity: f32) -> Self {
        let i_l = Vec3::new(color.0, color.1, color.2) * intensity;
        Light { inner: RsLight::directional(vec3(direction).normalize_or_zero(), i_l) }
    }

    /// A point light at `position`; attenuation (a, b, c) of 1 / (a + b r + c r^2).
    #[staticmethod]
    #[pyo3(signature = (position, color=(1.0, 1.0, 1.0), intensity=1.0, attenuation=(0.0, 0.0, 1.0)))]
    fn point(position: [f32; 3], color: (f32, f32, f32), intensity: f32, attenuation: (f32, f32, f32)) -> Self {
        let i_l = Vec3::new(color.0, color.1, color.2) * intensity;
        let a = Attenuation::new(attenuation.0, attenuation.1, attenuation.2);
        Light { inner: RsLight::point(vec3(position), i_l, a) }
    }

    /// A spot light at `position` along `direction`: glTF's smooth cone (`inner`, `outer`,
    /// radians) or, with `cutoff` (radians) and `exponent`, the lecture's.
    #[staticmethod]
    #[pyo3(signature = (position, direction, color=(1.0, 1.0, 1.0), intensity=1.0, attenuation=(0.0, 0.0, 1.0), inner=0.0, outer=std::f32::consts::FRAC_PI_4, cutoff=None, exponent=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn spot(
        position: [f32; 3],
        direction: [f32; 3],
        color: (f32, f32, f32),
        intensity: f32,
        attenuation: (f32, f32, f32),
        inner: f32,
        outer: f32,
        cutoff: Option<f32>,
        exponent: f32,
    ) -> Self {
        let i_l = Vec3::new(color.0, color.1, color.2) * intensity;
        let a = Attenuation::new(attenuation.0, attenuation.1, attenuation.2);
        let cone = match cutoff {
            Some(cutoff) => SpotCone::Lecture { cutoff, exponent },
            None => SpotCone::Smooth { inner, outer },
        };
        Light { inner: RsLight::spot(vec3(position), vec3(direction).normalize_or_zero(), i_l, a, cone) }
    }

    /// The light's name, if any.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }

    /// I_L, linear RGB.
    #[getter]
    fn intensity(&self) -> [f32; 3] {
        self.inner.intensity.to_array()
    }

    fn __repr__(&self) -> String {
        format!("Light({:?}, I_L={:?})", self.inner.kind, self.inner.intensity)
    }
}

/// A camera: `Camera.look_at`, `Camera.from_matrix`, or one of a file's.
#[pyclass(module = "halfway", from_py_object)]
#[derive(Clone)]
struct Camera {
    inner: RsCamera,
}

fn projection(yfov: Option<f32>, ymag: Option<f32>, znear: Option<f32>, zfar: Option<f32>) -> PyResult<Projection> {
    match (yfov, ymag) {
        (Some(yfov), None) => {
            Ok(Projection::Perspective { yfov, aspect_ratio: None, znear: znear.unwrap_or(0.01), zfar })
        }
        (None, Some(ymag)) => {
            let zfar = zfar.ok_or_else(|| PyValueError::new_err("an orthographic camera (ymag) needs zfar"))?;
            Ok(Projection::Orthographic { xmag: ymag, ymag, znear: znear.unwrap_or(0.0), zfar })
        }
        (None, None) => {
            Ok(Projection::Perspective { yfov: defaults::YFOV, aspect_ratio: None, znear: znear.unwrap_or(0.01), zfar })
        }
        (Some(_), Some(_)) => Err(PyValueError::new_err("give yfov (perspective) or ymag (orthographic), not both")),
    }
}

#[pymethods]
impl Camera {
    /// A camera at `eye` looking at `target`; perspective with `yfov` (radians; default 45°), or
    /// orthographic with `ymag` (half the view's height) and `zfar`.
    #[staticmethod]
    #[pyo3(signature = (eye, target, up=(0.0, 1.0, 0.0), yfov=None, ymag=None, znear=None, zfar=None))]
    fn look_at(
        eye: [f32; 3],
        target: [f32; 3],
        up: (f32, f32, f32),
        yfov: Option<f32>,
        ymag: Option<f32>,
        znear: Option<f32>,
        zfar: Option<f32>,
    ) -> PyResult<Self> {
        let projection = projection(yfov, ymag, znear, zfar)?;
        Ok(Camera { inner: RsCamera::look_at(vec3(eye), vec3(target), Vec3::new(up.0, up.1, up.2), projection) })
    }

    /// A camera placed by a 4x4 `world_from_camera` matrix (glTF's convention: the camera looks
    /// down its -Z, +Y up), as `look_at` projects.
    #[staticmethod]
    #[pyo3(signature = (world_from_camera, yfov=None, ymag=None, znear=None, zfar=None))]
    fn from_matrix(
        world_from_camera: PyReadonlyArray2<'_, f32>,
        yfov: Option<f32>,
        ymag: Option<f32>,
        znear: Option<f32>,
        zfar: Option<f32>,
    ) -> PyResult<Self> {
        let m = matrix(&world_from_camera.as_array())?;
        Ok(Camera {
            inner: RsCamera { name: None, projection: projection(yfov, ymag, znear, zfar)?, world_from_view: m },
        })
    }

    /// A camera stated as datasets state it: `K` (3x3, `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`,
    /// pixels x right and y down, centers at half-integers) for a `width` x `height` image, placed
    /// by a 4x4 `world_from_camera` in `convention` "opengl" (glTF's: looking down -Z, +Y up) or
    /// "opencv" (+Z forward, +Y down). A render's size must have the image's aspect (K scales).
    #[staticmethod]
    #[pyo3(signature = (world_from_camera, k, width, height, convention="opengl", znear=None, zfar=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_intrinsics(
        world_from_camera: PyReadonlyArray2<'_, f32>,
        k: PyReadonlyArray2<'_, f32>,
        width: u32,
        height: u32,
        convention: &str,
        znear: Option<f32>,
        zfar: Option<f32>,
    ) -> PyResult<Self> {
        let m = matrix(&world_from_camera.as_array())?;
        let k = k.as_array();
        if k.shape() != [3, 3] {
            return Err(PyValueError::new_err(format!("K must have shape (3, 3), not {:?}", k.shape())));
        }
        if k[[0, 1]] != 0.0 || k[[1, 0]] != 0.0 || k.row(2).to_vec() != [0.0, 0.0, 1.0] {
            return Err(PyValueError::new_err(format!(
                "K {k} must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)"
            )));
        }
        let world_from_view = match convention {
            "opengl" => m,
            // OpenCV's camera axes in glTF's: x stays, y and z turn around.
            "opencv" => m * Mat4::from_scale(Vec3::new(1.0, -1.0, -1.0)),
            other => {
                return Err(PyValueError::new_err(format!(
                    "convention '{other}': give \"opengl\" (glTF's, the default) or \"opencv\""
                )));
            }
        };
        let projection = Projection::Intrinsics {
            fx: k[[0, 0]],
            fy: k[[1, 1]],
            cx: k[[0, 2]],
            cy: k[[1, 2]],
            width,
            height,
            znear: znear.unwrap_or(0.01),
            zfar,
        };
        let inner = RsCamera { name: None, projection, world_from_view };
        halfway::validate_camera(&inner).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Camera { inner })
    }

    /// The 4x4 world_from_camera matrix.
    #[getter]
    fn world_from_camera<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f32>> {
        let m = self.inner.world_from_view;
        Array2::from_shape_fn((4, 4), |(r, c)| m.col(c)[r]).into_pyarray(py)
    }

    /// The camera's name, if any.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }

    fn __repr__(&self) -> String {
        format!("Camera({:?}, eye={:?}, {:?})", self.inner.name, self.inner.eye(), self.inner.projection)
    }
}

enum Prepared {
    Gpu(Box<GpuScene>),
    Cpu(CpuScene),
}

/// A scene uploaded to a renderer (`Renderer.upload`): render it many times without uploading
/// again. It is a snapshot: later changes to the Scene need a new upload. Where the scene has no
/// lights, each view gets the headlight for its camera.
#[pyclass(module = "halfway")]
struct Uploaded {
    prepared: Mutex<(Prepared, Vec<RsLight>)>,
    scene: RsScene,
}

enum Backend {
    Gpu(Box<GpuRenderer>),
    Cpu(CpuRenderer),
}

/// A renderer: the device and pipelines, made once. `backend` is "gpu" (wgpu on the machine's
/// Vulkan driver, or lavapipe on a CPU-only machine) or "cpu" (the reference renderer);
/// `adapter` picks one by a part of its name.
#[pyclass(module = "halfway")]
struct Renderer {
    backend: Backend,
}

/// What a render returns when asked for floats or AOVs: `color`, and one attribute per AOV.
#[pyclass(module = "halfway")]
struct Output {
    #[pyo3(get)]
    color: Py<PyAny>,
    aovs: Py<PyDict>,
}

#[pymethods]
impl Output {
    fn __getattr__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        match self.aovs.bind(py).get_item(name)? {
            Some(v) => Ok(v.unbind()),
            None => Err(pyo3::exceptions::PyAttributeError::new_err(format!("this output has no AOV '{name}'"))),
        }
    }

    /// The AOVs rendered, by name.
    #[getter]
    fn aovs<'py>(&self, py: Python<'py>) -> Bound<'py, PyDict> {
        self.aovs.bind(py).clone()
    }
}

fn tonemap(name: &str) -> PyResult<Tonemap> {
    match name {
        "none" => Ok(Tonemap::None),
        "aces" => Ok(Tonemap::Aces),
        "khronos-neutral" => Ok(Tonemap::KhronosNeutral),
        _ => Err(PyValueError::new_err(format!("tonemap '{name}': none, aces or khronos-neutral"))),
    }
}

/// The lights a view of `scene` is drawn with: the scene's, or the headlight for its camera.
fn lights_for(scene: &RsScene, camera: &RsCamera) -> Vec<RsLight> {
    let mut lit = RsScene { lights: scene.lights.clone(), ..RsScene::new() };
    defaults::light_if_unlit(&mut lit, camera);
    lit.lights
}

fn frame_array(py: Python<'_>, frame: &Frame) -> Py<PyAny> {
    let (w, h) = (frame.width as usize, frame.height as usize);
    match &frame.color {
        Color::Srgb8(d) | Color::Linear8(d) => {
            Array3::from_shape_vec((h, w, 4), d.clone()).expect("rgba").into_pyarray(py).into_any().unbind()
        }
        Color::LinearF32(d) => {
            Array3::from_shape_vec((h, w, 4), d.clone()).expect("rgba").into_pyarray(py).into_any().unbind()
        }
    }
}

fn aov_array(py: Python<'_>, aov: &halfway::AovFrame) -> Py<PyAny> {
    let (w, h) = (aov.width as usize, aov.height as usize);
    match &aov.data {
        AovData::Id(ids) => {
            Array2::from_shape_vec((h, w), ids.clone()).expect("ids").into_pyarray(py).into_any().unbind()
        }
        AovData::Float(v) if aov.aov.channels() == 1 => {
            Array2::from_shape_vec((h, w), v.clone()).expect("depth").into_pyarray(py).into_any().unbind()
        }
        AovData::Float(v) => {
            Array3::from_shape_vec((h, w, 3), v.clone()).expect("rgb").into_pyarray(py).into_any().unbind()
        }
    }
}

#[pymethods]
impl Renderer {
    #[new]
    #[pyo3(signature = (backend="gpu", adapter=None))]
    fn new(py: Python<'_>, backend: &str, adapter: Option<String>) -> PyResult<Self> {
        let backend = match backend {
            "gpu" => {
                let options = GpuOptions::default().with_adapter(adapter);
                Backend::Gpu(Box::new(py.detach(|| GpuRenderer::new(&options)).map_err(error)?))
            }
            "cpu" => Backend::Cpu(CpuRenderer::new()),
            other => return Err(PyValueError::new_err(format!("backend '{other}': 'gpu' or 'cpu'"))),
        };
        Ok(Renderer { backend })
    }

    /// The adapter in use ("cpu reference" for the CPU backend).
    #[getter]
    fn adapter(&self) -> String {
        match &self.backend {
            Backend::Gpu(r) => r.context().adapter_summary().map_or_else(|| "unknown".into(), |a| a.to_string()),
            Backend::Cpu(_) => "cpu reference".into(),
        }
    }

    /// Uploads `scene` once (validated) for many renders.
    fn upload(&self, py: Python<'_>, scene: &Scene) -> PyResult<Uploaded> {
        let scene = scene.inner.clone();
        let prepared = py.detach(|| match &self.backend {
            Backend::Gpu(r) => r.prepare(&scene).map(|p| Prepared::Gpu(Box::new(p))),
            Backend::Cpu(r) => r.prepare(&scene).map(Prepared::Cpu),
        });
        let lights = scene.lights.clone();
        Ok(Uploaded { prepared: Mutex::new((prepared.map_err(error)?, lights)), scene })
    }

    /// Renders a view of `scene` (a Scene, uploaded for this call, or an Uploaded one).
    ///
    /// Returns an (H, W, 4) uint8 sRGB array; with `float=True` or `aovs`, an Output whose
    /// `color` is (H, W, 4) (float32 linear with `float=True`) and whose attributes are the AOVs:
    /// depth (H, W) float32, normal/position and the terms (H, W, 3) float32, instance/material
    /// (H, W) uint32.
    #[pyo3(signature = (scene, size=None, camera=None, samples=4, float=false, aovs=None, exposure=0.0, tonemap="none", background=(0.0, 0.0, 0.0, 0.0), orbit=None))]
    #[allow(clippy::too_many_arguments)]
    fn render(
        &self,
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        size: Option<(u32, u32)>,
        camera: Option<Camera>,
        samples: u32,
        float: bool,
        aovs: Option<Vec<String>>,
        exposure: f32,
        tonemap: &str,
        background: (f32, f32, f32, f32),
        orbit: Option<(f32, f32)>,
    ) -> PyResult<Py<PyAny>> {
        let aovs: Vec<Aov> = aovs
            .unwrap_or_default()
            .iter()
            .map(|n| Aov::from_name(n).ok_or_else(|| PyValueError::new_err(format!("'{n}' is not an AOV"))))
            .collect::<PyResult<_>>()?;
        let uploaded_here;
        let uploaded: PyRef<'_, Uploaded> = match scene.cast::<Uploaded>() {
            Ok(u) => u.borrow(),
            Err(_) => {
                let scene: PyRef<'_, Scene> = scene.extract().map_err(|_| {
                    PyValueError::new_err("scene must be a halfway.Scene or a halfway.Uploaded (Renderer.upload)")
                })?;
                uploaded_here = Bound::new(py, self.upload(py, &scene)?)?;
                uploaded_here.borrow()
            }
        };
        let mut view = match camera {
            Some(c) => {
                let (w, h) = size.unwrap_or_else(|| c.inner.default_size());
                View::new(c.inner, w, h)
            }
            None => {
                let spec = ViewSpec::default()
                    .with_size(size)
                    .with_orbit(orbit.map(|(azimuth, elevation)| defaults::Orbit { azimuth, elevation }));
                View::resolve(&uploaded.scene, &spec).map_err(error)?
            }
        };
        view.samples = samples;
        view.exposure = exposure;
        view.tonemap = self::tonemap(tonemap)?;
        view.background = [background.0, background.1, background.2, background.3];
        view.format = if float { ColorFormat::LinearF32 } else { ColorFormat::Srgb8 };
        let lights = lights_for(&uploaded.scene, &view.camera);
        let up: &Uploaded = &uploaded;
        let result = py.detach(|| {
            let mut guard = up.prepared.lock().unwrap_or_else(|e| e.into_inner());
            let (prepared, current) = &mut *guard;
            match (&self.backend, prepared) {
                (Backend::Gpu(r), Prepared::Gpu(p)) => Some(draw(r.as_ref(), p, current, &lights, &view, &aovs)),
                (Backend::Cpu(r), Prepared::Cpu(p)) => Some(draw(r, p, current, &lights, &view, &aovs)),
                _ => None,
            }
        });
        // A mistake of the Python caller's, not an error of the library's.
        let result = result.ok_or_else(|| error("scene: it was uploaded to a renderer of the other backend"))?;
        let (frame, aov_frames) = result.map_err(error)?;
        let color = frame_array(py, &frame);
        if !float && aovs.is_empty() {
            return Ok(color);
        }
        let dict = PyDict::new(py);
        for a in &aov_frames {
            dict.set_item(a.aov.name(), aov_array(py, a))?;
        }
        Ok(Py::new(py, Output { color, aovs: dict.unbind() })?.into_any())
    }
}

/// One view's picture and AOVs, the lights set first where they changed.
fn draw<R: halfway::Renderer>(
    renderer: &R,
    prepared: &mut R::Prepared,
    current: &mut Vec<RsLight>,
    lights: &[RsLight],
    view: &View,
    aovs: &[Aov],
) -> Result<(Frame, Vec<halfway::AovFrame>), halfway::Error> {
    if current.as_slice() != lights {
        renderer.set_lights(prepared, lights)?;
        *current = lights.to_vec();
    }
    let frame = renderer.render(prepared, view)?;
    let aovs = aovs.iter().map(|&a| renderer.render_aov(prepared, view, a)).collect::<Result<_, _>>()?;
    Ok((frame, aovs))
}

/// The compiled module.
#[pymodule]
fn _halfway(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_class::<Scene>()?;
    m.add_class::<Material>()?;
    m.add_class::<Light>()?;
    m.add_class::<Camera>()?;
    m.add_class::<Renderer>()?;
    m.add_class::<Uploaded>()?;
    m.add_class::<Output>()?;
    m.add("HalfwayError", m.py().get_type::<HalfwayError>())?;
    Ok(())
}
