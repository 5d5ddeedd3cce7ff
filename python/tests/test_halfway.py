"""The Python package against the command line, hand-computed pixels and bad input."""

import json
import importlib
import os
import re
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import halfway

ROOT = Path(__file__).resolve().parents[2]
SPHERES = ROOT / "assets" / "spheres.gltf"


@pytest.fixture(scope="module")
def gpu():
    return halfway.Renderer("gpu")


def in_ci():
    """Whether this run is CI's (CI set, as the Rust tests read it): there nothing may be skipped."""
    return os.environ.get("CI", "").lower() not in ("", "0", "false")


def skip(why):
    """Skips the test, saying why (pytest -rs prints it), where the machine lacks what it needs;
    fails instead where CI is set, as a skipped check is not a passed one."""
    if in_ci():
        pytest.fail(f"CI must not skip: {why}")
    pytest.skip(why)


def import_or_skip(name, why):
    """The module `name`, or a skip (a failure in CI: python/test.sh installs it) saying `why`."""
    try:
        return importlib.import_module(name)
    except ImportError as e:
        skip(f"{name} cannot be imported ({e}): {why}")


def cli():
    """The halfway binary: $HALFWAY_CLI, else the checkout's debug or release build."""
    for candidate in [os.environ.get("HALFWAY_CLI"), ROOT / "target/debug/halfway", ROOT / "target/release/halfway"]:
        if candidate and Path(candidate).is_file():
            return str(candidate)
    skip("no halfway binary built (cargo build; CI runs cargo test first, which builds target/debug/halfway)")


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
    img = gpu.render(halfway.load(SPHERES), size=(160, 90)).color
    assert img.shape == (90, 160, 4) and img.dtype == np.uint8
    assert np.array_equal(img, expected)


def readme_python_example():
    """The README's Python example, as printed there (docs/python.md's Ray example is run by
    test_ray.py)."""
    text = (ROOT / "README.md").read_text()
    blocks = text.split("```python\n")
    assert len(blocks) == 2, "README.md has one Python example"
    return blocks[1].split("```")[0]


def test_the_packages_own_readme_example_runs(tmp_path, monkeypatch):
    # python/README.md is the package's page (its `readme`): its one example runs anywhere (it
    # builds its scene in code, as a user of the wheel, without this checkout, would), and its
    # last comment's figures hold: k_d (N.L) = 0.5 at the center, 4 m away.
    blocks = (ROOT / "python" / "README.md").read_text().split("```python\n")
    assert len(blocks) == 2, "python/README.md has one Python example"
    monkeypatch.chdir(tmp_path)
    names = {}
    exec(compile(blocks[1].split("```")[0], "python/README.md", "exec"), names)
    assert names["img"].shape == (101, 101, 4) and names["img"].dtype == np.uint8
    np.testing.assert_allclose(names["center"], [0.5, 0.5, 0.5, 1.0], atol=1e-3)
    np.testing.assert_allclose(names["depth"], 4.0, rtol=1e-5)
    assert list(tmp_path.iterdir()) == []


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


def test_the_python_guides_example_runs(monkeypatch):
    # docs/python.md's first example, from the checkout, then what its comments promise: three
    # views stacked, the square's instance id at the middle view's center, the point cloud's
    # points drawn beside it, and the square drawn smaller after its instance was moved.
    blocks = (ROOT / "docs" / "python.md").read_text().split("```python\n")
    # "Datasets"' is test_the_python_guides_dataset_example_runs's; "Python past one machine"'s
    # is test_ray.py's.
    assert len(blocks) == 4 and "write_dataset" in blocks[2] and "halfway.ray" in blocks[3], "docs/python.md has three Python examples"
    monkeypatch.chdir(ROOT)
    names = {}
    exec(compile(blocks[1].split("```")[0], "docs/python.md", "exec"), names)
    out, small = names["out"], names["small"]
    assert out.color.shape == (3, 48, 64, 4) and out.color.dtype == np.uint8
    assert out.instance.shape == (3, 48, 64) and out.instance.dtype == np.uint32
    assert out.instance[1, 24, 32] == 0 and out.instance[1, 24, 44] == 0  # the square, 1 wide
    assert (out.instance[1] == 1).any()  # the points
    assert small.shape == (48, 64, 4) and small[24, 32, 3] == 255 and small[24, 44, 3] == 0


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


def shadow_scene():
    """A unit sphere 3 m over a floor (k_d 0.5, no ambient), lit by a directional light at 45°
    along +x: the sphere's shadow is centered 3 m along +x of the point under it."""
    scene = halfway.Scene()
    m = scene.add_material(halfway.Material(k_d=(0.5, 0.5, 0.5)))
    floor = np.array([[-8, 0, -8], [8, 0, -8], [8, 0, 8], [-8, 0, 8]], np.float32)
    scene.add_instance(scene.add_mesh(floor, np.array([[0, 2, 1], [0, 3, 2]]), m, normals=np.tile([0, 1, 0], (4, 1))))
    up_3m = np.eye(4)
    up_3m[1, 3] = 3.0
    scene.add_instance(scene.add_sphere(1.0, m), up_3m)
    scene.lights = [halfway.Light.directional((1, -1, 0))]
    # Straight down onto the shadow's center, from above the sphere's side of it.
    return scene, halfway.Camera.look_at((3, 10, 0), (3, 0, 0), up=(0, 0, -1), yfov=0.3)


@pytest.mark.parametrize("backend", ["gpu", "cpu"])
def test_shadows_in_each_form_darken_the_shadow_and_nothing_else(backend):
    scene, camera = shadow_scene()
    r = halfway.Renderer(backend)

    def center(shadows, **kw):
        out = r.render(scene, size=(33, 33), camera=camera, samples=1, float=True, shadows=shadows, **kw)
        return out

    # Unshadowed: the floor's k_d (N.L) = 0.5 cos 45° at the center; shadowed: nothing (no ambient).
    lit = 0.5 * np.cos(np.pi / 4)
    for off in [None, False, halfway.RenderFlags.NONE, "none", [], halfway.RenderFlags.SHADOWS_SPOT, "point"]:
        np.testing.assert_allclose(center(off).color[16, 16, :3], lit, atol=1e-3, err_msg=repr(off))
    forms = [
        True,
        "all",
        "directional",
        "0",
        [0],
        halfway.RenderFlags.SHADOWS_DIRECTIONAL,
        halfway.RenderFlags.SHADOWS_DIRECTIONAL | halfway.RenderFlags.SHADOWS_SPOT,
        halfway.RenderFlags.SHADOWS_ALL,
        "SHADOWS_DIRECTIONAL",
        "SHADOWS_SPOT|SHADOWS_DIRECTIONAL",
        {"lights": "all", "map_size": 512, "filter": 1, "bias": (0.5, 1.0, 0.5)},
        {},
    ]
    pictures = []
    for form in forms:
        out = center(form, aovs=["shadow"])
        np.testing.assert_allclose(out.color[16, 16, :3], 0.0, atol=1e-4, err_msg=repr(form))
        # The shadow AOV: none of the light arrives at the center; all of it at the image's
        # corner, 1 m or more outside the ellipse (x from 1.59 to 4.41 m, z within 1 m).
        assert out.shadow.shape == (33, 33) and out.shadow[16, 16] == 0.0 and out.shadow[0, 0] == 1.0, repr(form)
        np.testing.assert_allclose(out.color[0, 0, :3], lit, atol=1e-3, err_msg=repr(form))
        if not isinstance(form, dict):
            pictures.append(out.color)
    # The same lights casting, the same maps: the same bytes, whatever the form.
    assert all(np.array_equal(p, pictures[0]) for p in pictures)
    many = r.render_many(scene, [camera, camera], size=(33, 33), samples=1, float=True, shadows="all")
    assert np.array_equal(many.color[1], pictures[0])


def test_shadows_arguments_are_refused_naming_what_is_wrong(gpu):
    scene, camera = shadow_scene()
    for bad, kind, match in [
        (halfway.RenderFlags.SHADOWS_POINT | 2, ValueError, "flags other than pyrender's"),
        ("SHADOWS_EVERYTHING", ValueError, "not one of pyrender's shadow flags"),
        ("sideways", ValueError, "shadows:"),
        ({"map_size": 0}, ValueError, "map size"),
        ({"filter": 9}, ValueError, "filter"),
        ({"bias": (1, 2)}, ValueError, "bias must be three numbers"),
        ({"lamps": "all"}, ValueError, "unknown key 'lamps'"),
        ([True], TypeError, "not bool"),
        ([-1], ValueError, "count from 0"),
        (1.5, TypeError, "not float"),
    ]:
        with pytest.raises(kind, match=match):
            gpu.render(scene, size=(8, 8), camera=camera, shadows=bad)
    # An index past the scene's lights is the library's error, at the render.
    with pytest.raises(halfway.HalfwayError, match="light"):
        gpu.render(scene, size=(8, 8), camera=camera, shadows=[3])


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
    a = gpu.render(scene, size=(48, 32), camera=look).color
    b = gpu.render(scene, size=(48, 32), camera=matrix).color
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
        lit = np.argwhere(out.color[..., 3] > 127)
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
    with pytest.raises(ValueError, match="'flow' is a flow, from two moments"):
        gpu.render(scene, size=(8, 8), aovs=["flow"])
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


def test_check_file_name_is_the_rule_the_command_line_holds_names_to(tmp_path):
    plain = ["front", "Camera.001", "Kamera_ü", "Main Camera", "Cube (1)", "obj_000001"]
    for name in plain:
        assert halfway.check_file_name(name) == name
    # The names a file of the library's own keeps (the spheres' cameras) pass as they are.
    for camera in halfway.load(SPHERES).cameras:
        assert halfway.check_file_name(camera.name) == camera.name
    bad = [
        ("../../escaped-list", "it holds '/', a path separator"),
        ("a\\b", "a path separator"),
        ("..", "'.' and '..' name a folder"),
        (".hidden", "it starts with '.'"),
        ("C:", "a drive prefix (C:)"),
        ("a\0b", "U+0000, a control character"),
        ("", "it is empty"),
        ("NUL", "a device on Windows"),
        ("a*b", "outside the safe set"),
    ]
    for name, problem in bad:
        with pytest.raises(ValueError, match=re.escape(problem)) as raised:
            halfway.check_file_name(name)
        assert halfway.FILE_NAME_RULE in str(raised.value)
    # The same rule as halfway render's {camera}: a name refused here stops the command's batch
    # before anything is written, and a plain one renders.
    work = tmp_path / "work"
    work.mkdir()
    for names, code in [(["front", "../escaped"], 2), (plain, 0)]:
        cams = [{"name": n, "eye": [0, 0, 8], "target": [0, 0, 0], "yfov": 0.8} for n in names]
        (work / "cams.json").write_text(json.dumps(cams))
        args = [cli(), "render", str(SPHERES), "-o", "out/{camera}.png", "--cameras", "cams.json", "--size", "8x8", "-q"]
        run = subprocess.run(args, cwd=work, capture_output=True)
        assert run.returncode == code, run.stderr.decode()
        if code == 2:
            with pytest.raises(ValueError) as raised:
                halfway.check_file_name("../escaped")
            assert str(raised.value) in run.stderr.decode()
            assert sorted(p.name for p in work.iterdir()) == ["cams.json"]
    assert sorted(p.name for p in (work / "out").iterdir()) == sorted(f"{n}.png" for n in plain)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]


def python_runs_while_in_flight(*calls):
    """Runs `calls` one after another on one thread of their own and says, for each, whether the
    main thread ran Python while it was in flight; and their results. No clock: with the switch
    interval far longer than any call, a thread holding the GIL is never made to give it up, so
    the main thread, woken by a call's `entered`, can get the GIL before that call's `returned`
    is set only if the call released the GIL itself. (Held throughout, `returned` is set first,
    every time.)"""
    entered = [threading.Event() for _ in calls]
    returned = [threading.Event() for _ in calls]
    results = []

    def worker():
        for call, start, end in zip(calls, entered, returned):
            start.set()
            try:
                results.append(call())
            except BaseException as e:  # raised again in the main thread, below
                results.append(e)
            end.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        thread = threading.Thread(target=worker)
        thread.start()
        in_flight = []
        for start, end in zip(entered, returned):
            start.wait()
            in_flight.append(not end.is_set())
            end.wait()
        thread.join()
    finally:
        sys.setswitchinterval(interval)
    for r in results:
        if isinstance(r, BaseException):
            raise r
    return in_flight, results


def test_the_gil_is_released_while_rendering(gpu):
    scene = gpu.upload(halfway.load(SPHERES))
    render = lambda: gpu.render(scene, size=(1024, 1024))  # noqa: E731
    # Once first, so that what a first call does once is done: numpy's lazy import there reads
    # files, which lets other threads run whether or not the render holds the GIL.
    render()
    in_flight, outs = python_runs_while_in_flight(render, render)
    assert in_flight == [True, True], "the main thread could not run while a render was in flight: the GIL was held"
    assert all(out.color.shape == (1024, 1024, 4) and out.color[..., 3].any() for out in outs)


def resident_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_a_thousand_renders_keep_memory_flat(gpu):
    if not Path("/proc/self/statm").exists():
        skip("resident memory is read from /proc, which this system lacks")
    scene = gpu.upload(halfway.load(SPHERES))
    rss = {}
    for i in range(1, 1501):
        img = gpu.render(scene, size=(64, 64), samples=1, orbit=(i % 360, 20)).color
        assert img.shape == (64, 64, 4)
        if i == 100:
            # The scene's own pipelines, compiled in the background after its fourth frame, are
            # driver code that stays (20-30 MiB on lavapipe): wait for them. Their first frames
            # still add 0-31 MiB up to about frame 300, however the views turn (lavapipe,
            # 2026-12-23, 8 runs of 1,440 frames: flat from frame 300 on in each), which a
            # window from frame 100 caught or not by chance: the thousand frames measured are
            # those from 500.
            scene.wait_for_bake()
        if i in (500, 1500):
            rss[i] = resident_bytes()
    growth = rss[1500] - rss[500]
    assert growth < 16 * 2**20, f"resident memory grew {growth / 2**20:.1f} MiB from render 500 to 1500"


def emissive_square(scene, center, half, material=None):
    """A square facing +Z of half-side `half` around `center`, lit by its own k_e; returns its mesh."""
    m = scene.add_material(material or halfway.Material(k_d=(0, 0, 0), k_e=(1, 1, 1)))
    (x, y, z), h = center, half
    positions = np.array([[x - h, y - h, z], [x + h, y - h, z], [x + h, y + h, z], [x - h, y + h, z]])
    return scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]]), m)


def covered(color):
    """The (row, column) of the pixels drawn (alpha above half)."""
    return sorted(map(tuple, np.argwhere(color[..., 3] > 127)))


def block(rows, columns):
    return sorted((r, c) for r in rows for c in columns)


# fx = fy = 40, cx = cy = 16 for a 32 x 32 image: a point at OpenCV camera coordinates
# (X, Y, Z) lands at (40 X / Z + 16, 40 Y / Z + 16).
K32 = np.array([[40, 0, 16], [0, 40, 16], [0, 0, 1]], dtype=np.float64)


def intrinsics_camera():
    # At the origin, glTF's axes (looking down -Z): world (x, y, -z) is OpenCV's (x, -y, z).
    return halfway.Camera.from_intrinsics(np.eye(4), K32, 32, 32)


def test_render_returns_one_output_rgb_or_rgba_with_depth_as_asked(gpu):
    # A square 4 m away whose center (0.05, -0.05, -4) lands at pixel (16.5, 16.5), 1.5 px to
    # each side: it covers the centers of columns and rows 15..=17, and nothing else.
    scene = halfway.Scene()
    scene.add_instance(emissive_square(scene, (0.05, -0.05, -4.0), 0.15))
    out = gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), samples=1)
    assert isinstance(out, halfway.Output) and out.depth is None
    assert out.color.shape == (32, 32, 4) and out.color.dtype == np.uint8
    assert covered(out.color) == block(range(15, 18), range(15, 18))
    rgb = gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), samples=1, rgba=False)
    assert rgb.color.shape == (32, 32, 3) and np.array_equal(rgb.color, out.color[..., :3])
    color, depth = gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), samples=1, depth=True)
    assert np.array_equal(color, out.color)
    assert depth.shape == (32, 32) and depth.dtype == np.float32
    drawn = np.zeros((32, 32), bool)
    drawn[15:18, 15:18] = True
    np.testing.assert_allclose(depth[drawn], 4.0, rtol=1e-6)
    assert np.isinf(depth[~drawn]).all()
    zero = gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), samples=1, aovs=["depth"], depth_background=0.0)
    assert (zero.depth[~drawn] == 0).all() and np.array_equal(zero.depth[drawn], depth[drawn])
    assert zero.aovs["depth"] is zero.depth


def test_an_instance_moved_between_renders_moves_in_the_picture(gpu):
    # The square of the test above, moved 0.4 m right and 0.2 m up at 4 m: 40 * 0.4 / 4 = 4 px
    # right and 40 * 0.2 / 4 = 2 px up, through the same upload.
    scene = halfway.Scene()
    square = scene.add_instance(emissive_square(scene, (0.05, -0.05, -4.0), 0.15))
    assert isinstance(square, halfway.Instance) and square.index == 0 and square.visible
    up = gpu.upload(scene)
    camera = intrinsics_camera()

    def picture():
        return covered(gpu.render(up, size=(32, 32), camera=camera, samples=1).color)

    assert picture() == block(range(15, 18), range(15, 18))
    moved = np.eye(4)
    moved[:3, 3] = [0.4, 0.2, 0.0]
    square.world_from_model = moved
    assert np.array_equal(square.world_from_model, moved.astype(np.float32))
    assert picture() == block(range(13, 16), range(19, 22))
    square.visible = False
    assert picture() == [] and not scene.instances[0].visible
    # Moved while hidden: it shows where it was put last.
    moved[:3, 3] = [-0.4, 0.0, 0.0]
    square.world_from_model = moved
    assert picture() == []
    scene.instances[0].visible = True
    assert picture() == block(range(15, 18), range(11, 14))
    # The CPU reference takes the same pose without a new upload too.
    cpu = halfway.Renderer("cpu")
    cpu_up = cpu.upload(scene)
    square.world_from_model = np.eye(4)
    assert covered(cpu.render(cpu_up, size=(32, 32), camera=camera, samples=1).color) == block(range(15, 18), range(15, 18))


def test_a_change_beyond_a_pose_asks_for_a_new_upload(gpu):
    scene = halfway.Scene()
    mesh = emissive_square(scene, (0, 0, -4.0), 0.15)
    scene.add_instance(mesh)
    up = gpu.upload(scene)
    scene.add_instance(mesh)
    with pytest.raises(halfway.HalfwayError, match="upload the scene again"):
        gpu.render(up, size=(32, 32), camera=intrinsics_camera())


def quad(material_index, scene, **arrays):
    """The quad [-1, 1]^2 in z = 0 facing +Z, its first vertex the top-left one."""
    positions = np.array([[-1, 1, 0], [-1, -1, 0], [1, -1, 0], [1, 1, 0]], dtype=np.float32)
    scene.add_instance(scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]]), material_index, **arrays))


def lit_from_the_front(scene):
    # k_d = 1, N = L: I = k_d (N.L) = 1 times whatever multiplies k_d (vertex colors, texture).
    scene.lights = [halfway.Light.directional((0, 0, -1))]
    return halfway.Camera.look_at((0, 0, 5), (0, 0, 0), ymag=1.0, zfar=10.0)


def test_vertex_colors_multiply_k_d(tmp_path):
    cpu = halfway.Renderer("cpu")
    rgb = np.array([0.25, 0.5, 0.75])
    for colors, expected in [
        (np.tile(rgb, (4, 1)), rgb),
        (np.tile(np.array([64, 128, 191, 255], dtype=np.uint8), (4, 1)), np.array([64, 128, 191]) / 255),
    ]:
        scene = halfway.Scene()
        quad(scene.add_material(halfway.Material(k_d=(1, 1, 1))), scene, colors=colors)
        camera = lit_from_the_front(scene)
        out = cpu.render(scene, size=(4, 4), camera=camera, samples=1, float=True)
        np.testing.assert_allclose(out.color[..., :3], np.broadcast_to(expected, (4, 4, 3)), atol=1e-6)


def srgb_decode(byte):
    c = np.asarray(byte, dtype=np.float64) / 255
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def test_a_numpy_texture_maps_its_first_row_to_v_0(tmp_path):
    # A 2 x 2 texture on the quad seen as a 2 x 2 picture: each pixel center is a texel center,
    # so each pixel is its texel decoded from sRGB, (0, 0) at the top-left vertex: row 0 on top.
    texels = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [128, 64, 32]]], dtype=np.uint8)
    uvs = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], dtype=np.float32)
    cpu = halfway.Renderer("cpu")
    pictures = []
    for image in [texels, texels / 255.0, np.dstack([texels, np.full((2, 2), 255, np.uint8)])]:
        scene = halfway.Scene()
        quad(scene.add_material(halfway.Material(k_d=(1, 1, 1), texture=image)), scene, uvs=uvs)
        camera = lit_from_the_front(scene)
        pictures.append(cpu.render(scene, size=(2, 2), camera=camera, samples=1, float=True).color)
    np.testing.assert_allclose(pictures[0][..., :3], srgb_decode(texels), atol=1e-5)
    assert np.array_equal(pictures[0], pictures[1]) and np.array_equal(pictures[0], pictures[2])


def test_bad_arrays_raise_value_errors_naming_the_argument():
    scene = halfway.Scene()
    m = scene.add_material(halfway.Material(k_d=(1, 1, 1)))
    p = np.zeros((4, 3))
    tri = np.array([[0, 1, 2]])
    cases = [
        (lambda: scene.add_mesh(np.zeros((4, 2)), tri, m), r"positions must have shape \(N, 3\), not \[4, 2\]"),
        (lambda: scene.add_mesh(p, tri.astype(np.float32), m), "indices must be an array of integers, not of dtype float32"),
        (lambda: scene.add_mesh(p.astype(str), tri, m), "positions must be an array of numbers"),
        (lambda: scene.add_mesh(np.array([[0, 0, 0], [1, np.nan, 0], [0, 1, 0]]), tri, m), r"positions has a value that is not finite \(NaN\) at \[1, 1\]"),
        (lambda: scene.add_mesh(p, np.array([[0, 1, 4]]), m), r"indices\[0, 2\] is 4, not a vertex: there are 4 \(0 to 3\)"),
        (lambda: scene.add_mesh(p, np.array([[0, -1, 2]]), m), r"indices\[0, 1\] is -1"),
        (lambda: scene.add_mesh(p, np.array([[0, 1]]), m), r"indices must have shape \(M, 3\)"),
        (lambda: scene.add_mesh(p, tri, m, normals=np.zeros((3, 3))), "normals has 3 rows for 4 positions"),
        (lambda: scene.add_mesh(p, tri, m, normals=np.zeros((4, 3))), r"normals\[0\] is zero"),
        (lambda: scene.add_mesh(p, tri, m, colors=np.zeros((4, 5))), r"colors must have shape \(N, 3\) or \(N, 4\)"),
        (lambda: scene.add_mesh(p, tri, m, uvs=np.full((4, 2), np.inf)), "uvs has a value that is not finite"),
        (lambda: halfway.Material(k_d=(1, 1, 1), texture=np.zeros((2, 2))), r"texture must have shape \(H, W, 3\) or \(H, W, 4\)"),
        (lambda: halfway.Material(k_d=(1, 1, 1), texture=np.full((2, 2, 3), 1.5)), r"texture is a float image, in \[0, 1\], but has 1.5"),
        (lambda: halfway.Material(k_d=(1, 1, 1), texture=np.zeros((2, 2, 3), np.int32)), "texture must be a uint8 or float image, not of dtype int32"),
        (lambda: scene.add_instance(0, np.eye(3)), r"world_from_model must have shape \(4, 4\)"),
        (lambda: halfway.Camera.from_matrix(np.full((4, 4), np.nan)), "world_from_camera has a value that is not finite"),
        (lambda: halfway.Camera.from_matrix(np.eye(4), convention="vulkan"), "convention 'vulkan'"),
        (lambda: halfway.Camera.from_intrinsics(np.eye(4), np.eye(2), 32, 32), r"K must have shape \(3, 3\), not \[2, 2\]"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()


def test_flat_shading_without_normals():
    # A quad tilted 60 degrees about x, given without normals: its face normal is (0, -sin 60, cos 60),
    # so a light along -Z gives I = k_d (N.L) = cos 60 = 0.5 everywhere on it.
    scene = halfway.Scene()
    m = scene.add_material(halfway.Material(k_d=(1, 1, 1)))
    c, s = np.cos(np.pi / 3), np.sin(np.pi / 3)
    positions = np.array([[-1, -c, -s], [1, -c, -s], [1, c, s], [-1, c, s]])
    scene.add_instance(scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]]), m))
    camera = lit_from_the_front(scene)
    out = halfway.Renderer("cpu").render(scene, size=(4, 4), camera=camera, samples=1, float=True)
    np.testing.assert_allclose(out.color[1:3, 1:3, :3], 0.5, atol=1e-6)


def test_an_opencv_matrix_camera_is_the_opengl_one_turned(gpu):
    scene = halfway.load(SPHERES)
    look = halfway.Camera.look_at((1, 2, 6), (0, 0, 0), yfov=0.7)
    opencv = look.world_from_camera @ np.diag([1.0, -1.0, -1.0, 1.0])
    turned = halfway.Camera.from_matrix(opencv, yfov=0.7, convention="opencv")
    np.testing.assert_allclose(turned.world_from_camera, look.world_from_camera, atol=1e-6)
    a = gpu.render(scene, size=(48, 32), camera=look).color
    b = gpu.render(scene, size=(48, 32), camera=turned).color
    assert np.array_equal(a, b)


def test_render_many_stacks_the_views_of_n_render_calls(gpu):
    scene = halfway.load(SPHERES)
    up = gpu.upload(scene)
    cameras = [halfway.Camera.look_at((6 * np.sin(a), 2, 6 * np.cos(a)), (0, 0, 0), yfov=0.7) for a in np.linspace(0, 3, 5)]
    many = gpu.render_many(up, cameras, size=(40, 24), rgba=False, depth=True, depth_background=0.0, aovs=["instance"])
    assert many.color.shape == (5, 24, 40, 3) and many.color.dtype == np.uint8
    assert many.depth.shape == (5, 24, 40) and many.instance.shape == (5, 24, 40)
    for i, camera in enumerate(cameras):
        one = gpu.render(up, size=(40, 24), camera=camera, rgba=False, depth=True, depth_background=0.0, aovs=["instance"])
        assert np.array_equal(many.color[i], one.color)
        assert np.array_equal(many.depth[i], one.depth)
        assert np.array_equal(many.instance[i], one.instance)
    # The views differ (the cameras do), and float pictures stack too.
    assert not np.array_equal(many.color[0], many.color[4])
    floats = halfway.Renderer("cpu").render_many(scene, cameras[:2], size=(8, 6), float=True, samples=1)
    assert floats.color.shape == (2, 6, 8, 4) and floats.color.dtype == np.float32
    with pytest.raises(ValueError, match="no cameras"):
        gpu.render_many(up, [])
    with pytest.raises(ValueError, match="differ in size"):
        gpu.render_many(up, [cameras[0], halfway.Camera.from_intrinsics(np.eye(4), K32, 32, 32)])


def test_render_many_releases_the_gil_throughout(gpu):
    # As test_the_gil_is_released_while_rendering, over one call of several views.
    scene = gpu.upload(halfway.load(SPHERES))
    cameras = [halfway.Camera.look_at((0, 1, 6 + i), (0, 0, 0)) for i in range(6)]
    render_many = lambda: gpu.render_many(scene, cameras, size=(512, 512))  # noqa: E731
    render_many()  # once first, as above
    in_flight, [out] = python_runs_while_in_flight(render_many)
    assert in_flight == [True], "the main thread could not run while render_many was in flight: the GIL was held"
    assert out.color.shape == (6, 512, 512, 4)


def trimesh_or_skip():
    return import_or_skip("trimesh", "Scene.from_trimesh is not tested")


def the_same_picture(a, b, tmp_path, camera):
    """a (from_trimesh) and b (trimesh's glTF export of the same, loaded) render alike."""
    cpu = halfway.Renderer("cpu")
    pictures = []
    for scene in (a, b):
        scene.lights = [halfway.Light.directional((-0.3, -0.5, -1))]
        scene.ambient = (0.1, 0.1, 0.1)
        pictures.append(cpu.render(scene, size=(48, 40), camera=camera, samples=1, float=True, depth=True))
    assert np.array_equal(pictures[0].color, pictures[1].color)
    assert np.array_equal(pictures[0].depth, pictures[1].depth)
    return pictures[0]


def exported(obj, tmp_path, **options):
    import trimesh

    path = tmp_path / "exported.glb"
    path.write_bytes(trimesh.exchange.gltf.export_glb(obj, include_normals=True, **options))
    return halfway.load(path)


def test_from_trimesh_of_a_vertex_colored_mesh_is_its_gltf_export(tmp_path):
    trimesh = trimesh_or_skip()
    mesh = trimesh.creation.icosphere(subdivisions=2)
    mesh.visual.vertex_colors = (np.abs(mesh.vertices) * 255).astype(np.uint8)
    camera = halfway.Camera.look_at((1, 1.5, 4), (0, 0, 0), yfov=0.8)
    out = the_same_picture(halfway.Scene.from_trimesh(mesh), exported(mesh, tmp_path), tmp_path, camera)
    assert (out.color[..., 3] == 1).sum() > 300  # the sphere is there
    # Flat shading (smooth=False) is the export without normals.
    flat = halfway.Scene.from_trimesh(mesh, smooth=False)
    path = tmp_path / "flat.glb"
    path.write_bytes(trimesh.exchange.gltf.export_glb(mesh, include_normals=False))
    the_same_picture(flat, halfway.load(path), tmp_path, camera)


def test_from_trimesh_of_a_textured_mesh_is_its_gltf_export(tmp_path):
    trimesh = trimesh_or_skip()
    from PIL import Image

    mesh = trimesh.creation.box(extents=(2, 2, 2))
    uv = np.random.RandomState(0).rand(len(mesh.vertices), 2)
    image = Image.fromarray(np.random.RandomState(1).randint(0, 256, (8, 8, 3)).astype(np.uint8))
    mesh.visual = trimesh.visual.TextureVisuals(uv=uv, image=image)
    camera = halfway.Camera.look_at((2.5, 2, 4), (0, 0, 0), yfov=0.8)
    the_same_picture(halfway.Scene.from_trimesh(mesh), exported(mesh, tmp_path), tmp_path, camera)
    # Unflipped v (v' = 1 - v) gives another picture: the comparison above sees the convention.
    flipped = np.column_stack([uv[:, 0], 1 - uv[:, 1]])
    wrong = trimesh.Trimesh(mesh.vertices, mesh.faces, visual=trimesh.visual.TextureVisuals(uv=flipped, image=image))
    cpu = halfway.Renderer("cpu")
    a = cpu.render(halfway.Scene.from_trimesh(mesh), size=(48, 40), camera=camera, samples=1).color
    b = cpu.render(halfway.Scene.from_trimesh(wrong), size=(48, 40), camera=camera, samples=1).color
    assert not np.array_equal(a, b)


def test_from_trimesh_of_a_scene_keeps_its_graph_and_camera(tmp_path):
    trimesh = trimesh_or_skip()
    box = trimesh.creation.box()
    scene = trimesh.Scene()
    move = trimesh.transformations.translation_matrix
    scene.add_geometry(box, geom_name="box", node_name="left", transform=move((-1.5, 0, 0)))
    scene.graph.update(frame_to="right", geometry="box", matrix=move((1.5, 0, 0)))  # one mesh, twice
    scene.set_camera(angles=(0.3, 0.2, 0), distance=8, center=(0, 0, 0), fov=(60, 45))
    ours = halfway.Scene.from_trimesh(scene)
    assert len(ours.instances) == 2 and {i.mesh for i in ours.instances} == {0}
    np.testing.assert_allclose([i.world_from_model[0, 3] for i in ours.instances], [-1.5, 1.5])
    np.testing.assert_allclose(ours.cameras[0].world_from_camera, scene.camera_transform, atol=1e-6)
    camera = halfway.Camera.look_at((0, 2, 7), (0, 0, 0), yfov=0.8)
    the_same_picture(ours, exported(scene, tmp_path), tmp_path, camera)


def test_halfway_imports_trimesh_only_when_asked():
    run = subprocess.run([sys.executable, "-c", "import sys, halfway; print('trimesh' in sys.modules)"], capture_output=True)
    assert run.stdout.decode().strip() == "False", run.stderr.decode()


def test_the_python_guides_pyrender_script_runs_in_its_halfway_column():
    trimesh = trimesh_or_skip()
    text = (ROOT / "docs" / "python.md").read_text().split("## Coming from pyrender", 1)[1]
    table = next(chunk for chunk in text.split("\n\n") if chunk.startswith("| pyrender"))
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    script = "\n".join(row.split(" | ")[1].strip(" |`") for row in rows)
    assert len(rows) == 5, script
    camera_pose = halfway.Camera.look_at((0, 1, 6), (0, 0, 0)).world_from_camera
    names = {"halfway": halfway, "trimesh": trimesh, "camera_pose": camera_pose}
    exec(compile(script.replace('"model.glb"', repr(str(SPHERES))), "docs/python.md", "exec"), names)
    color, depth = names["color"], names["depth"]
    assert color.shape == (480, 640, 3) and color.dtype == np.uint8 and depth.shape == (480, 640)
    drawn = depth > 0
    assert drawn.any() and not drawn.all() and np.isfinite(depth).all()
    assert (color[0, 0] == 0).all() and color[drawn].mean() > 10  # black background, lit spheres


def test_an_off_center_intrinsics_cameras_depth_is_trimeshs_ray_casting(gpu):
    # Each pixel center's ray, (u + 0.5 - cx) / fx and (v + 0.5 - cy) / fy in OpenCV's camera
    # axes, cast by trimesh at the same triangles: where it hits, the depth is the hit's distance
    # along the camera's forward axis; where it misses, nothing is drawn.
    trimesh = trimesh_or_skip()
    import_or_skip("rtree", "trimesh casts no rays without it")
    sphere = trimesh.creation.icosphere(subdivisions=3)
    fx, fy, cx, cy, w, h = 50.0, 45.0, 13.3, 9.7, 32, 24
    k = np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]])
    world_from_camera = np.diag([1.0, -1.0, -1.0, 1.0])  # OpenCV's axes, looking down world -Z
    world_from_camera[:3, 3] = (0.3, -0.2, 4.0)
    camera = halfway.Camera.from_intrinsics(world_from_camera, k, w, h, convention="opencv")
    out = gpu.render(halfway.Scene.from_trimesh(sphere), size=(w, h), camera=camera, samples=1, depth=True)

    u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    rays = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)], axis=-1).reshape(-1, 3)
    rotation, origin = world_from_camera[:3, :3], world_from_camera[:3, 3]
    directions = rays @ rotation.T
    hits, ray, _ = sphere.ray.intersects_location(np.tile(origin, (len(rays), 1)), directions, multiple_hits=False)
    expected = np.full(w * h, np.inf)
    expected[ray] = (hits - origin) @ rotation[:, 2]
    expected = expected.reshape(h, w)
    assert np.array_equal(np.isfinite(out.depth), np.isfinite(expected))
    assert np.isfinite(expected).sum() > 100 and not np.isfinite(expected).all()
    np.testing.assert_allclose(out.depth[np.isfinite(expected)], expected[np.isfinite(expected)], rtol=1e-5)


def test_points_land_where_the_intrinsics_project_them(gpu):
    # K32 projects (x, y, -z) to (40 x / z + 16, -40 y / z + 16) (rows down). Points 4 m away at
    # x = 0.05 and 0.45 land on pixel centers (16.5, 16.5) and (20.5, 16.5); at point_size 3 each
    # covers the 3 x 3 block about its pixel, in its color, unlit (no normals).
    scene = halfway.Scene()
    positions = np.array([[0.05, -0.05, -4.0], [0.45, -0.05, -4.0]], dtype=np.float32)
    colors = np.array([[255, 0, 0], [0, 0, 255]], dtype=np.uint8)
    scene.add_instance(scene.add_points(positions, colors=colors))
    out = gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), samples=1, point_size=3)
    assert covered(out.color) == sorted(block(range(15, 18), range(15, 18)) + block(range(15, 18), range(19, 22)))
    out = gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), samples=1, float=True, point_size=3)
    np.testing.assert_allclose(out.color[16, 16], [1, 0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(out.color[16, 20], [0, 0, 1, 1], atol=1e-6)
    # One pixel each at glTF's default size; a segment between them covers row 16 from 16 to 20.
    one = gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), samples=1)
    assert covered(one.color) == [(16, 16), (16, 20)]
    lines = halfway.Scene()
    lines.add_instance(lines.add_lines(positions, np.array([[0, 1]])))
    out = gpu.render(lines, size=(32, 32), camera=intrinsics_camera(), samples=1)
    assert covered(out.color) == block(range(16, 17), range(16, 20))
    with pytest.raises(ValueError, match=r"indices must have shape \(M, 2\)"):
        lines.add_lines(positions, np.array([[0, 1, 1]]))
    with pytest.raises(ValueError, match="colors has 1 rows for 2 positions"):
        scene.add_points(positions, colors=colors[:1])
    with pytest.raises(halfway.HalfwayError, match="point size 0"):
        gpu.render(scene, size=(32, 32), camera=intrinsics_camera(), point_size=0)


def test_load_many_gives_each_files_scene_in_order_and_goes_past_a_broken_one(gpu, tmp_path):
    # The files are read on a thread of their own, one ahead: each scene must still be its own
    # file's, in the order given, and a broken file an error naming it at its turn, not the end.
    broken = tmp_path / "broken.gltf"
    broken.write_text("{ not json")
    spots = ROOT / "assets" / "spots.gltf"
    loads = halfway.load_many([SPHERES, broken, spots, SPHERES])
    assert iter(loads) is loads
    first = next(loads)
    assert repr(first) == repr(halfway.load(SPHERES))
    with pytest.raises(halfway.HalfwayError, match="broken.gltf"):
        next(loads)
    assert repr(next(loads)) == repr(halfway.load(spots))
    assert repr(next(loads)) == repr(first)
    with pytest.raises(StopIteration):
        next(loads)
    with pytest.raises(StopIteration):
        next(loads)
    # The pictures of a loop over it are those of load's scenes.
    pictures = [gpu.render(s, size=(32, 24), samples=1).color for s in halfway.load_many([spots, SPHERES])]
    for picture, path in zip(pictures, [spots, SPHERES]):
        assert np.array_equal(picture, gpu.render(halfway.load(path), size=(32, 24), samples=1).color)


def test_adapters_are_numbered_as_renderer_takes_them():
    listed = halfway.adapters()
    assert [a["index"] for a in listed] == list(range(len(listed))) and listed
    for a in listed:
        # The index picks that adapter, and the name's part picks the first of that name.
        assert halfway.Renderer(adapter=a["index"]).adapter == a["description"]
    assert halfway.Renderer(adapter=listed[0]["name"]).adapter == listed[0]["description"]
    assert halfway.Renderer().adapter == listed[0]["description"]
    vulkan = halfway.adapters(api="vulkan")
    assert vulkan and all(a["api"] == "vulkan" for a in vulkan)
    with pytest.raises(halfway.HalfwayError, match=f"no adapter at index {len(listed)}; available: 0: "):
        halfway.Renderer(adapter=len(listed))
    with pytest.raises(ValueError, match="counts from 0"):
        halfway.Renderer(adapter=-1)
    with pytest.raises(TypeError, match="not float"):
        halfway.Renderer(adapter=0.0)
    with pytest.raises(TypeError, match="not bool"):
        halfway.Renderer(adapter=True)
    with pytest.raises(ValueError, match="unknown API 'metal2'"):
        halfway.adapters(api="metal2")


def test_cuda_visible_devices_is_matched_to_the_vulkan_adapter_at_its_pci_address(tmp_path, monkeypatch):
    from halfway import _gpus

    # Two identical GPUs, numbered one way by nvidia-smi and listed the other way by Vulkan.
    smi = "0, GPU-aaaa1111-0000, 00000000:3B:00.0\n1, GPU-bbbb2222-0000, 00000000:AF:00.0\n"
    listed = [
        {"index": 0, "api": "vulkan", "pci_bus_id": "0000:af:00.0", "description": "B"},
        {"index": 1, "api": "vulkan", "pci_bus_id": "0000:3b:00.0", "description": "A"},
        {"index": 2, "api": "gl", "pci_bus_id": None, "description": "A on GL"},
    ]
    gpus = _gpus.parse_nvidia_smi(smi)
    assert _gpus.match("0", gpus, listed) == 1 and _gpus.match("1", gpus, listed) == 0
    assert _gpus.match("GPU-bbbb", gpus, listed) == 0
    assert _gpus.pci_address("00000000:3B:00.0") == _gpus.pci_address("0000:3b:00.0") == (0, 0x3B, 0, 0)
    with pytest.raises(halfway.HalfwayError, match="GPU '2', which is not among"):
        _gpus.match("2", gpus, listed)
    with pytest.raises(halfway.HalfwayError, match="no Vulkan adapter is there"):
        _gpus.match("0", gpus, listed[:1])
    # No GPU named: choose as usual. One named, with a fake nvidia-smi: this machine's adapters
    # (lavapipe has no PCI address) are not it, and that is an error, not the first adapter.
    assert halfway.cuda_visible_adapter("") is None and halfway.cuda_visible_adapter("NoDevFiles") is None
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES", raising=False)
    assert halfway.cuda_visible_adapter() is None
    fake = tmp_path / "nvidia-smi"
    fake.write_text(f"#!/bin/sh\nprintf '{smi}'\n")
    fake.chmod(0o755)
    with pytest.raises(halfway.HalfwayError, match="at PCI 00000000:AF:00.0, and no Vulkan adapter is there"):
        halfway.cuda_visible_adapter("1", nvidia_smi=str(fake))
    with pytest.raises(halfway.HalfwayError, match="is not on PATH"):
        halfway.cuda_visible_adapter("1", nvidia_smi=str(tmp_path / "absent"))


def forked_child(name, queue):
    """In a child process: `name`'s outcome, ("ok", bytes) or ("error", message)."""
    try:
        queue.put(("ok", CHILD_WORK[name]().tobytes()))
    except Exception as e:  # reported to the parent, which asserts on it
        queue.put(("error", f"{type(e).__name__}: {e}"))


def spheres_picture(renderer):
    return renderer.render(halfway.load(SPHERES), size=(40, 30), orbit=(30, 20)).color


PARENTS_RENDERER = {}
CHILD_WORK = {
    "new renderer": lambda: spheres_picture(halfway.Renderer()),
    "parent's renderer": lambda: spheres_picture(PARENTS_RENDERER["gpu"]),
    "parent's cpu renderer": lambda: spheres_picture(PARENTS_RENDERER["cpu"]),
}


def in_child(start, name):
    import multiprocessing

    context = multiprocessing.get_context(start)
    queue = context.Queue()
    child = context.Process(target=forked_child, args=(name, queue))
    child.start()
    try:
        return queue.get(timeout=300)
    finally:
        child.join(60)
        if child.is_alive():
            child.kill()


def test_a_renderer_made_after_a_fork_or_in_a_spawned_process_draws_the_same_bytes():
    # The parent renders first, past the 4 frames after which the bake compiles in the
    # background, so the fork copies a process with a device and driver threads.
    parent = PARENTS_RENDERER["gpu"] = halfway.Renderer()
    PARENTS_RENDERER["cpu"] = halfway.Renderer("cpu")
    up = parent.upload(halfway.load(SPHERES))
    for _ in range(6):
        parent.render(up, size=(40, 30))
    expected = spheres_picture(parent)
    for start in ["fork", "spawn"]:
        assert in_child(start, "new renderer") == ("ok", expected.tobytes()), start
    # The parent's GPU renderer in the child: a clear error (unguarded, the child hung on
    # lavapipe), and the parent's renderer still works after.
    kind, message = in_child("fork", "parent's renderer")
    assert kind == "error" and "copied into process" in message and "by a fork" in message, message
    assert kind == "error" and "make a new halfway.Renderer in this process" in message
    kind, picture = in_child("fork", "parent's cpu renderer")
    assert kind == "ok" and picture == spheres_picture(PARENTS_RENDERER["cpu"]).tobytes()
    assert np.array_equal(spheres_picture(parent), expected)
    del PARENTS_RENDERER["gpu"], PARENTS_RENDERER["cpu"]


def test_cameras_and_lights_pickle_to_the_same_value_and_the_rest_say_what_to_do():
    import pickle

    scene = halfway.load(SPHERES)
    k = np.array([[40, 0, 20], [0, 40, 15], [0, 0, 1]], dtype=np.float32)
    cameras = [
        halfway.Camera.look_at((1.1, 2.3, 6.7), (0, 0.1, 0), yfov=0.7123, znear=0.05),
        halfway.Camera.look_at((0, 0, 9), (0, 0, 0), ymag=2.5, zfar=30.0),
        halfway.Camera.from_intrinsics(np.eye(4), k, 40, 30, zfar=100.0),
        halfway.Camera.framing(scene, size=(40, 30), orbit=(33.3, 12.1)),
        *scene.cameras,
    ]
    lights = [
        halfway.Light.directional((0.3, -1, -0.2), color=(1, 0.9, 0.8), intensity=2.5),
        halfway.Light.point((1, 2, 3), intensity=40, attenuation=(1, 0.1, 0.01)),
        halfway.Light.spot((0, 3, 2), (0, -1, -0.5), intensity=30, inner=0.1, outer=0.6),
        halfway.Light.spot((0, 3, 2), (0, -1, -0.5), intensity=30, cutoff=0.5, exponent=8),
        *scene.lights,
    ]
    r = halfway.Renderer()
    up = r.upload(scene)
    for camera in cameras:
        copy = pickle.loads(pickle.dumps(camera))
        assert copy == camera and copy is not camera and copy.name == camera.name
        assert np.array_equal(r.render(up, size=(40, 30), camera=copy).color, r.render(up, size=(40, 30), camera=camera).color)
    for light in lights:
        copy = pickle.loads(pickle.dumps(light))
        assert copy == light and repr(copy) == repr(light)
    lit = halfway.load(SPHERES)
    lit.lights = [pickle.loads(pickle.dumps(light)) for light in lights[:4]]
    scene.lights = lights[:4]
    assert np.array_equal(r.render(lit, size=(40, 30)).color, r.render(scene, size=(40, 30)).color)
    assert cameras[0] != cameras[1] and lights[2] != lights[3]
    for obj, what in [(scene, "Scene"), (scene.instances[0], "Instance"), (halfway.Material(k_d=(1, 0, 0)), "Material"), (r, "Renderer"), (up, "Uploaded")]:
        with pytest.raises(TypeError, match=f"a halfway.{what} does not pickle: .*Python past one machine"):
            pickle.dumps(obj)
    with pytest.raises(ValueError, match="not a pickled halfway Camera: no 'kind'"):
        halfway._unpickle("Camera", {"name": None})


def test_framing_is_the_camera_an_orbit_renders_from(gpu):
    scene = halfway.load(SPHERES)
    for orbit in [(0, 0), (35, 25), (-120, 60)]:
        camera = halfway.Camera.framing(scene, size=(48, 32), orbit=orbit)
        a = gpu.render(scene, size=(48, 32), orbit=orbit).color
        b = gpu.render_many(scene, [camera], size=(48, 32)).color[0]
        assert np.array_equal(a, b), orbit
    assert halfway.Camera.framing(scene, size=(48, 32)) == halfway.Camera.framing(scene, size=(48, 32), orbit=(35, 25))
    with pytest.raises(ValueError, match="elevation"):
        halfway.Camera.framing(scene, orbit=(0, 90))
    with pytest.raises(ValueError, match="size 0x32 is empty"):
        halfway.Camera.framing(scene, size=(0, 32))


def test_write_dataset_writes_coco_that_pycocotools_reads_and_bop_beside_it(gpu, tmp_path):
    """The bundled spheres, labelled by mesh name, written as COCO and BOP in one call: COCO's own
    reader decodes each annotation's mask to its object's pixels in the instance AOV, and BOP's
    files give each labelled sphere the rule's id."""
    coco_module = import_or_skip("pycocotools.coco", "pycocotools reads the COCO file back (pip install pycocotools)")
    scene = halfway.load(SPHERES)
    k = np.array([[600, 0, 330], [0, 610, 230], [0, 0, 1]], dtype=np.float32)
    place = np.array([[1, 0, 0, 0], [0, -1, 0, 0.3], [0, 0, -1, 6], [0, 0, 0, 1]], dtype=np.float32)
    cameras = [halfway.Camera.from_intrinsics(place, k, 640, 480, convention="opencv")]
    shifted = place.copy()
    shifted[0, 3] = 0.5
    cameras.append(halfway.Camera.from_intrinsics(shifted, k, 640, 480, convention="opencv"))
    labels = [{"mesh": "sphere 0", "id": 1, "name": "middle"}, {"mesh": "sphere *", "id": 2, "name": "sphere"}]
    pictures = gpu.write_dataset(
        scene, cameras, str(tmp_path / "img" / "{view:03}.png"),
        coco=tmp_path / "coco.json", bop=tmp_path / "bop", labels=labels, samples=1,
    )
    assert pictures == [str(tmp_path / "img" / "000.png"), str(tmp_path / "img" / "001.png")]
    coco = coco_module.COCO(str(tmp_path / "coco.json"))
    assert sorted(c["name"] for c in coco.loadCats(coco.getCatIds())) == ["middle", "sphere"]
    for image_id, camera in zip((1, 2), cameras):
        ids = gpu.render(scene, camera=camera, samples=1, aovs=["instance"]).instance
        anns = coco.loadAnns(coco.getAnnIds(imgIds=[image_id]))
        assert len(anns) == 3
        for ann in anns:
            (instance,) = ann["halfway_instances"]
            mask = coco.annToMask(ann).astype(bool)
            assert (mask == (ids == instance)).all(), (image_id, instance)
    gt = json.loads((tmp_path / "bop" / "000000" / "scene_gt.json").read_text())
    assert sorted(g["obj_id"] for g in gt["1"]) == [1, 2, 2]
    assert (tmp_path / "bop" / "000000" / "mask" / "000001_000002.png").is_file()
    with pytest.raises(ValueError, match="a COCO file ends in .json"):
        gpu.write_dataset(scene, cameras, str(tmp_path / "{view}.png"), coco=tmp_path / "c.txt")
    with pytest.raises(ValueError, match="need \\{view\\}"):
        gpu.write_dataset(scene, cameras, str(tmp_path / "x.png"), coco=tmp_path / "c.json")
    with pytest.raises(ValueError, match="rule 0: id 0"):
        gpu.write_dataset(scene, cameras, str(tmp_path / "{view}.png"), coco=tmp_path / "c.json", labels=[{"mesh": "a", "id": 0, "name": "a"}])


def test_the_python_guides_dataset_example_runs(monkeypatch, tmp_path):
    # docs/python.md's "Datasets" example, in a folder of its own with the bundled assets: the
    # three views as pictures, in each dataset.
    block = (ROOT / "docs" / "python.md").read_text().split("## Datasets", 1)[1].split("```python\n", 1)[1].split("```")[0]
    (tmp_path / "assets").symlink_to(ROOT / "assets")
    monkeypatch.chdir(tmp_path)
    names = {}
    exec(compile(block, "docs/python.md", "exec"), names)
    assert names["pictures"] == [f"out/images/{i:06}.png" for i in range(3)]
    assert all((tmp_path / p).is_file() for p in names["pictures"])
    coco = json.loads((tmp_path / "out" / "coco.json").read_text())
    assert len(coco["images"]) == 3 and coco["images"][2]["file_name"] == "images/000002.png"
    assert {a["category_id"] for a in coco["annotations"]} == {1, 2}
    gt = json.loads((tmp_path / "out" / "bop" / "000000" / "scene_gt.json").read_text())
    assert sorted(gt) == ["0", "1", "2"] and all(len(g) == 3 for g in gt.values())
    nerf = json.loads((tmp_path / "out" / "nerf" / "transforms.json").read_text())
    assert [f["file_path"] for f in nerf["frames"]] == [f"../images/{i:06}.png" for i in range(3)]
    assert (nerf["w"], nerf["h"]) == (320, 240)


@pytest.mark.parametrize("backend", ["gpu", "cpu"])
def test_class_and_amodal_arrays_follow_the_labels(backend):
    """The bundled spheres labelled by mesh name: the class array is each instance's category
    where the instance array has it; each amodal mask holds its object's visible pixels and, for
    the floor behind the spheres, more (what they hide)."""
    renderer = halfway.Renderer(backend)
    scene = halfway.load(SPHERES)
    camera = halfway.Camera.look_at((0, 1.5, 6), (0, 0, 0), yfov=0.7)
    labels = [{"mesh": "sphere 0", "id": 1, "name": "middle"}, {"mesh": "sphere *", "id": 2, "name": "sphere"}]
    out = renderer.render(scene, size=(80, 60), camera=camera, samples=1, aovs=["instance", "class", "amodal"], labels=labels)
    names = [scene.instances[i].mesh for i in range(len(scene.instances))]
    meshes = {"sphere -2.4": 2, "sphere 0": 1, "sphere 2.4": 2}
    # The category of each instance, by its mesh's name (the file's meshes in order).
    mesh_names = ["sphere -2.4", "sphere 0", "sphere 2.4", "quad"]
    category = [meshes.get(mesh_names[m], 0) for m in names]
    expected = np.array([category[i] if i < len(category) else 0 for i in out.instance.ravel()], dtype=np.uint32)
    assert out.aovs["class"].dtype == np.uint32 and (out.aovs["class"].ravel() == expected).all()
    assert out.amodal.dtype == bool and out.amodal.shape == (len(out.amodal_objects), 60, 80)
    for k, obj in enumerate(out.amodal_objects):
        seen = out.instance == obj
        assert (out.amodal[k] >= seen).all(), obj
    floor = [k for k, obj in enumerate(out.amodal_objects) if mesh_names[names[obj]] == "quad"]
    assert floor and out.amodal[floor[0]].sum() > (out.instance == out.amodal_objects[floor[0]]).sum()
    with pytest.raises(ValueError, match="labels= is for aovs"):
        renderer.render(scene, size=(8, 6), camera=camera, labels=labels)


def test_a_lens_from_opencvs_arrays_puts_a_point_where_cv2_projects_it(gpu):
    # A small emissive square (about 6 px) seen through OpenCV's radial-tangential lens and its
    # fisheye: the picture's alpha-weighted centroid (4 samples, so that the edges' coverage is
    # not all or nothing) is where cv2.projectPoints puts the square's center, to a fifth of a
    # pixel (0.08 measured); zero coefficients are a pinhole's.
    import pickle

    cv2 = import_or_skip("cv2", "OpenCV (opencv-python-headless) is what the lens is held to")
    k = np.array([[110, 0, 81], [0, 110, 58.5], [0, 0, 1]], dtype=np.float32)
    opencv = np.diag([1, -1, -1, 1]).astype(np.float32)
    center = np.array([0.55, -0.4, 1.8])  # OpenCV camera coordinates, toward the top-right corner
    s = 0.05
    scene = halfway.Scene()
    m = scene.add_material(halfway.Material(k_d=(0, 0, 0), k_e=(1, 1, 1)))
    x, y, z = center[0], -center[1], -center[2]  # glTF's camera axes
    positions = np.array([[x - s, y - s, z], [x + s, y - s, z], [x + s, y + s, z], [x - s, y + s, z]], dtype=np.float32)
    normals = np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1))
    scene.add_instance(scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32), m, normals=normals))
    cpu = halfway.Renderer("cpu")
    for dist, fisheye in [([-0.28, 0.07, 0.0012, -0.0007, 0.0], False), ([-0.013, 0.004, -0.0006, 0.0001], True)]:
        camera = halfway.Camera.from_intrinsics(opencv, k, 160, 120, convention="opencv", dist=dist, fisheye=fisheye)
        project = cv2.fisheye.projectPoints if fisheye else cv2.projectPoints
        points = center.reshape(1, 1, 3) if fisheye else center.reshape(1, 3)
        want = project(points, np.zeros(3), np.zeros(3), k.astype(np.float64), np.array(dist))[0].reshape(2)
        for r in [gpu, cpu]:
            a = r.render(scene, size=(160, 120), camera=camera, samples=4, float=True).color[..., 3].astype(np.float64)
            js, is_ = np.mgrid[0:120, 0:160]
            got = np.array([(a * (is_ + 0.5)).sum() / a.sum(), (a * (js + 0.5)).sum() / a.sum()])
            assert np.hypot(*(got - want)) < 0.2, (dist, got, want)
        # The camera pickles with its lens.
        assert pickle.loads(pickle.dumps(camera)) == camera
    pinhole = halfway.Camera.from_intrinsics(opencv, k, 160, 120, convention="opencv")
    zeros = halfway.Camera.from_intrinsics(opencv, k, 160, 120, convention="opencv", dist=[0, 0, 0, 0])
    assert zeros == pinhole
    with pytest.raises(ValueError, match="4 or 5"):
        halfway.Camera.from_intrinsics(opencv, k, 160, 120, convention="opencv", dist=[0.1, 0.2, 0.3])
