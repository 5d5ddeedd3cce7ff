"""Type stubs of halfway (the compiled module halfway._halfway)."""

from os import PathLike
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

AOVS: Tuple[str, ...]
RGB = Tuple[float, float, float]

class HalfwayError(Exception):
    """An error from halfway: a file, scene, view or device problem, with the library's message."""

def load(
    path: Union[str, PathLike[str]],
    scene: Optional[str] = None,
    allow_outside: bool = False,
    max_texture_size: int = 4096,
) -> Scene:
    """Imports a glTF file (.gltf or .glb); `scene` picks a glTF scene by index or name."""

class Material:
    """A Blinn-Phong material; k_a defaults to min(k_d + k_s, 1)."""
    def __init__(
        self, k_d: RGB, k_s: RGB = (0.0, 0.0, 0.0), n_s: float = 32.0, k_a: Optional[RGB] = None, k_e: RGB = (0.0, 0.0, 0.0)
    ) -> None: ...
    name: Optional[str]
    k_d: RGB
    k_s: RGB
    k_a: RGB
    k_e: RGB
    n_s: float

class Light:
    """A light; I_L = color x intensity."""
    @staticmethod
    def directional(direction: RGB, color: RGB = (1.0, 1.0, 1.0), intensity: float = 1.0) -> Light: ...
    @staticmethod
    def point(
        position: RGB, color: RGB = (1.0, 1.0, 1.0), intensity: float = 1.0, attenuation: RGB = (0.0, 0.0, 1.0)
    ) -> Light: ...
    @staticmethod
    def spot(
        position: RGB,
        direction: RGB,
        color: RGB = (1.0, 1.0, 1.0),
        intensity: float = 1.0,
        attenuation: RGB = (0.0, 0.0, 1.0),
        inner: float = 0.0,
        outer: float = 0.7853982,
        cutoff: Optional[float] = None,
        exponent: float = 0.0,
    ) -> Light: ...
    name: Optional[str]
    intensity: RGB

class Camera:
    """A camera (glTF's convention: it looks down its -Z, +Y up)."""
    @staticmethod
    def look_at(
        eye: RGB,
        target: RGB,
        up: RGB = (0.0, 1.0, 0.0),
        yfov: Optional[float] = None,
        ymag: Optional[float] = None,
        znear: Optional[float] = None,
        zfar: Optional[float] = None,
    ) -> Camera: ...
    @staticmethod
    def from_matrix(
        world_from_camera: npt.NDArray[np.float32],
        yfov: Optional[float] = None,
        ymag: Optional[float] = None,
        znear: Optional[float] = None,
        zfar: Optional[float] = None,
    ) -> Camera: ...
    @staticmethod
    def from_intrinsics(
        world_from_camera: npt.NDArray[np.float32],
        k: npt.NDArray[np.float32],
        width: int,
        height: int,
        convention: str = "opengl",
        znear: Optional[float] = None,
        zfar: Optional[float] = None,
    ) -> Camera: ...
    world_from_camera: npt.NDArray[np.float32]
    name: Optional[str]

class Scene:
    """A scene from a glTF file or built in code."""
    def __init__(self) -> None: ...
    ambient: RGB
    # Copies: assign a whole list to change them (scene.lights = [...]).
    lights: list[Light]
    materials: list[Material]
    cameras: list[Camera]
    animations: list[Optional[str]]
    triangles: int
    def pose(self, animation: Optional[str] = None, time: float = 0.0) -> None: ...
    def add_material(self, material: Material) -> int: ...
    def add_mesh(
        self,
        positions: npt.NDArray[np.float32],
        indices: npt.NDArray[np.uint32],
        material: int,
        normals: Optional[npt.NDArray[np.float32]] = None,
    ) -> int: ...
    def add_sphere(self, radius: float, material: int, segments: int = 64, rings: int = 32) -> int: ...
    def add_instance(self, mesh: int, world_from_model: Optional[npt.NDArray[np.float32]] = None) -> None: ...

class Uploaded:
    """A scene uploaded to a renderer, for many renders: a snapshot (changes to the Scene
    afterwards need a new upload)."""

class Output:
    """A render's color and AOVs (attributes by AOV name)."""
    color: npt.NDArray[np.generic]
    aovs: dict[str, npt.NDArray[np.generic]]
    depth: npt.NDArray[np.float32]
    normal: npt.NDArray[np.float32]
    position: npt.NDArray[np.float32]
    instance: npt.NDArray[np.uint32]
    material: npt.NDArray[np.uint32]
    emissive: npt.NDArray[np.float32]
    ambient: npt.NDArray[np.float32]
    diffuse: npt.NDArray[np.float32]
    specular: npt.NDArray[np.float32]

class Renderer:
    """The device and pipelines, made once; backend "gpu" or "cpu"."""
    def __init__(self, backend: str = "gpu", adapter: Optional[str] = None) -> None: ...
    adapter: str
    def upload(self, scene: Scene) -> Uploaded: ...
    def render(
        self,
        scene: Union[Scene, Uploaded],
        size: Optional[Tuple[int, int]] = None,
        camera: Optional[Camera] = None,
        samples: int = 4,
        float: bool = False,
        aovs: Optional[Sequence[str]] = None,
        exposure: float = 0.0,
        tonemap: str = "none",
        background: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
        orbit: Optional[Tuple[float, float]] = None,
    ) -> Union[npt.NDArray[np.uint8], Output]: ...
