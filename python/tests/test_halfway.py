"""The Python package against the command line, hand-computed pixels and bad input."""

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import halfway

ROOT = Path(__file__).resolve().parents[2]
SPHERES = ROOT / "assets" / "spheres.gltf"


@pytest.fixture(scope="module")
def gpu():
    return halfway.Renderer("gpu")


def cli():
    """The halfway binary: $HALFWAY_CLI, else the checkout's debug or release build."""
    for candidate in [os.environ.get("HALFWAY_CLI"), ROOT / "target/debug/halfway", ROOT / "target/release/halfway"]:
        if candidate and Path(candidate).is_file():
            return str(candidate)
    if os.environ.get("CI"):
        pytest.fail("CI runs cargo test first, which builds target/debug/halfway")
    pytest.skip("no halfway binary built (cargo build)")


def quad_scene(material=None):
    """A 4x4 quad in z = 0 facing +Z, built from arrays."""
    scene = halfway.Scene()
    m = scene.add_material(material or halfway.Material(k_d=(0.5, 0.5, 0.5)))
    positions = np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]], dtype=np.float32)
    normals = np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1))
    indices = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    scene.add_instance(scene.add_mesh(positions, indices, m, normals=normals))
    return scene


def test_the_array_equals_the_command_lines_png(gpu, tmp_path):
    from PIL import Image

    png = tmp_path / "spheres.png"
    run = subprocess.run([cli(), "render", str(SPHERES), "-o", str(png), "--size", "160x90", "-q"], capture_output=True)
    assert run.returncode == 0, run.stderr.decode()
    expected = np.asarray(Image.open(png).convert("RGBA"))
    img = gpu.render(halfway.load(SPHERES), size=(160, 90))
    assert img.shape == (90, 160, 4) and img.dtype == np.uint8
    assert np.array_equal(img, expected)


def readme_python_example():
    """The README's one Python example, as printed there."""
    text = (ROOT / "README.md").read_text()
    blocks = text.split("```python\n")
    assert len(blocks) == 2, "README.md has one Python example"
    return blocks[1].split("```")[0]


def test_the_readme_example_runs(tmp_path, monkeypatch):
    # Run as a user would, from the checkout (it loads assets/spheres.gltf), then check what its
    # comments promise of the arrays.
    monkeypatch.chdir(ROOT)
    names = {}
    exec(compile(readme_python_example(), "README.md", "exec"), names)
    img, out = names["img"], names["out"]
    assert img.shape == (360, 640, 4) and img.dtype == np.uint8
    assert out.color.shape == (360, 640, 4) and out.color.dtype == np.float32
    assert out.depth.shape == (360, 640) and out.normal.shape == (360, 640, 3)
    assert out.instance.shape == (360, 640) and out.instance.dtype == np.uint32
    assert np.isfinite(out.depth).any() and (img[..., 3] == 255).any()
    assert len(names["scene"].lights) == 1


@pytest.mark.parametrize("backend", ["gpu", "cpu"])
def test_shading_md_worked_check(backend):
    # A unit sphere, a camera 5 units away on +Z, one directional light along -Z, k_d = 0.5, no
    # ambient: N = L = V at the center, so I = k_d (N.L) = 0.5.
    scene = halfway.Scene()
    m = scene.add_material(halfway.Material(k_d=(0.5, 0.5, 0.5)))
    scene.add_instance(scene.add_sphere(1.0, m))
    scene.lights = [halfway.Light.directional((0, 0, -1))]
    camera = halfway.Camera.look_at((0, 0, 5), (0, 0, 0), yfov=0.6, znear=0.1)
    out = halfway.Renderer(backend).render(scene, size=(33, 33), camera=camera, samples=1, float=True)
    assert out.color.dtype == np.float32
    np.testing.assert_allclose(out.color[16, 16], [0.5, 0.5, 0.5, 1.0], atol=1e-3)


def test_depth_of_a_plane_at_a_known_distance(gpu):
    scene = quad_scene()
    scene.lights = [halfway.Light.directional((0, 0, -1))]
    for camera, distance in [
        (halfway.Camera.look_at((0, 0, 5), (0, 0, 0), yfov=0.5), 5.0),
        (halfway.Camera.look_at((0, 0, 7), (0, 0, 0), ymag=1.5, zfar=20.0), 7.0),
    ]:
        out = gpu.render(scene, size=(8, 6), camera=camera, samples=1, aovs=["depth", "normal", "instance"])
        assert out.depth.shape == (6, 8) and out.depth.dtype == np.float32
        np.testing.assert_allclose(out.depth, distance, rtol=1e-5)
        np.testing.assert_allclose(out.normal[..., 2], 1.0, atol=1e-6)
        assert out.instance.dtype == np.uint32 and (out.instance == 0).all()
    # Seen from far enough, the quad is small: the background's depth is +inf.
    far = gpu.render(scene, size=(16, 16), camera=halfway.Camera.look_at((0, 0, 50), (0, 0, 0), yfov=0.5), aovs=["depth"])
    assert np.isinf(far.depth[0, 0]) and np.isclose(far.depth[8, 8], 50.0)


def test_a_matrix_camera_is_the_look_at_camera(gpu):
    scene = halfway.load(SPHERES)
    look = halfway.Camera.look_at((1, 2, 6), (0, 0, 0), yfov=0.7)
    matrix = halfway.Camera.from_matrix(look.world_from_camera, yfov=0.7)
    assert np.allclose(matrix.world_from_camera, look.world_from_camera)
    a = gpu.render(scene, size=(48, 32), camera=look)
    b = gpu.render(scene, size=(48, 32), camera=matrix)
    assert np.array_equal(a, b)


def test_intrinsics_place_a_point_at_fx_x_over_z_plus_cx(gpu):
    # A 0.2 m square 4 m in front, its center at OpenCV camera coordinates (0.5, -0.25, 4): with
    # fx 60, fy 40, cx 12, cy 20 it lands at (60 * 0.5 / 4 + 12, 40 * -0.25 / 4 + 20) = (19.5, 17.5),
    # and, 1.5 px either side in x and 0.75 px in y, covers the centers of pixels 18..=20 of row 17.
    scene = halfway.Scene()
    m = scene.add_material(halfway.Material(k_d=(0, 0, 0), k_e=(1, 1, 1)))
    hx, hy = 1.5 * 4 / 60, 0.75 * 4 / 40
    x, y, z = 0.5, 0.25, -4.0  # glTF's camera axes: y up, looking down -z
    positions = np.array([[x - hx, y - hy, z], [x + hx, y - hy, z], [x + hx, y + hy, z], [x - hx, y + hy, z]], dtype=np.float32)
    normals = np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1))
    scene.add_instance(scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32), m, normals=normals))
    k = np.array([[60, 0, 12], [0, 40, 20], [0, 0, 1]], dtype=np.float32)
    opencv = np.diag([1, -1, -1, 1]).astype(np.float32)
    for camera in [
        halfway.Camera.from_intrinsics(np.eye(4, dtype=np.float32), k, 32, 24),
        halfway.Camera.from_intrinsics(opencv, k, 32, 24, convention="opencv"),
    ]:
        out = gpu.render(scene, size=(32, 24), camera=camera, samples=1)
        lit = np.argwhere(out[..., 3] > 127)
        assert sorted(map(tuple, lit)) == [(17, 18), (17, 19), (17, 20)], lit
    with pytest.raises(ValueError, match="fx 0"):
        halfway.Camera.from_intrinsics(np.eye(4, dtype=np.float32), np.array([[0, 0, 12], [0, 40, 20], [0, 0, 1]], dtype=np.float32), 32, 24)
    with pytest.raises(ValueError, match="convention 'vulkan'"):
        halfway.Camera.from_intrinsics(np.eye(4, dtype=np.float32), k, 32, 24, convention="vulkan")


def test_terms_sum_to_the_float_picture(gpu):
    scene = halfway.load(SPHERES)
    up = gpu.upload(scene)
    terms = ["emissive", "ambient", "diffuse", "specular"]
    out = gpu.render(up, size=(64, 36), float=True, aovs=terms)
    total = sum(out.aovs[t] for t in terms)
    np.testing.assert_allclose(total, out.color[..., :3], atol=1e-5, rtol=1e-5)


def test_lights_and_materials_are_settable():
    scene = quad_scene(halfway.Material(k_d=(1, 1, 1)))
    camera = halfway.Camera.look_at((0, 0, 5), (0, 0, 0), ymag=1.0, zfar=10.0)
    cpu = halfway.Renderer("cpu")
    scene.lights = [halfway.Light.directional((0, 0, -1), intensity=0.25)]
    assert np.allclose(cpu.render(scene, size=(4, 4), camera=camera, float=True, samples=1).color[2, 2, :3], 0.25, atol=1e-6)
    materials = scene.materials
    materials[0].k_d = (0.5, 0.0, 1.0)
    scene.materials = materials
    color = cpu.render(scene, size=(4, 4), camera=camera, float=True, samples=1).color
    np.testing.assert_allclose(color[2, 2, :3], [0.125, 0.0, 0.25], atol=1e-6)
    scene.ambient = (0.2, 0.2, 0.2)
    color = cpu.render(scene, size=(4, 4), camera=camera, float=True, samples=1).color
    # k_a = min(k_d + k_s, 1) was set when the material was made: (1, 1, 1).
    np.testing.assert_allclose(color[2, 2, :3], [0.325, 0.2, 0.45], atol=1e-6)


def test_bad_input_raises_clear_exceptions(gpu, tmp_path):
    with pytest.raises(halfway.HalfwayError, match="nonexistent.glb: cannot read the file"):
        halfway.load(tmp_path / "nonexistent.glb")
    broken = tmp_path / "broken.gltf"
    broken.write_text("{ not json")
    with pytest.raises(halfway.HalfwayError, match="not a valid glTF file"):
        halfway.load(broken)
    scene = halfway.load(SPHERES)
    with pytest.raises(halfway.HalfwayError, match="empty"):
        gpu.render(scene, size=(0, 10))
    with pytest.raises(halfway.HalfwayError, match="1 or 4"):
        gpu.render(scene, size=(8, 8), samples=3)
    with pytest.raises(ValueError, match="'colour' is not an AOV"):
        gpu.render(scene, size=(8, 8), aovs=["colour"])
    with pytest.raises(ValueError, match="tonemap"):
        gpu.render(scene, size=(8, 8), tonemap="filmic")
    with pytest.raises(ValueError, match="backend"):
        halfway.Renderer("opengl")
    with pytest.raises(ValueError, match="shape"):
        halfway.Scene().add_mesh(np.zeros((3, 2), np.float32), np.zeros((1, 3), np.uint32), 0)
    with pytest.raises(ValueError, match="materials"):
        scene.materials = []
    empty = halfway.Scene()
    empty.add_instance(empty.add_sphere(1.0, 5))
    with pytest.raises(halfway.HalfwayError, match="material"):
        gpu.render(empty, size=(8, 8))
    with pytest.raises(halfway.HalfwayError, match="animation"):
        scene.pose("no-such-animation")


def test_the_gil_is_released_while_rendering(gpu):
    # The main thread keeps stamping the time while another thread renders: with the GIL held
    # through a render, no stamp could fall inside the render call.
    scene = gpu.upload(halfway.load(SPHERES))
    calls = []
    done = threading.Event()

    def render():
        for _ in range(2):
            start = time.perf_counter()
            gpu.render(scene, size=(2048, 2048))
            calls.append((start, time.perf_counter()))
        done.set()

    thread = threading.Thread(target=render)
    thread.start()
    stamps = []
    while not done.is_set():
        for _ in range(1000):
            pass
        stamps.append(time.perf_counter())
    thread.join()
    # Away from the calls' ends, where the threads hand the GIL over (every 5 ms by default).
    margin = 4 * sys.getswitchinterval()
    inside = [s for s in stamps for (start, end) in calls if start + margin < s < end - margin]
    assert len(inside) > 1000, (len(inside), calls)


def resident_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="resident memory is read from /proc")
def test_a_thousand_renders_keep_memory_flat(gpu):
    scene = gpu.upload(halfway.load(SPHERES))
    rss = {}
    for i in range(1, 1001):
        img = gpu.render(scene, size=(64, 64), samples=1, orbit=(i % 360, 20))
        assert img.shape == (64, 64, 4)
        if i in (100, 1000):
            rss[i] = resident_bytes()
    growth = rss[1000] - rss[100]
    assert growth < 16 * 2**20, f"resident memory grew {growth / 2**20:.1f} MiB from render 100 to 1000"
