"""The peer turntable of ../shared/peers/README.md from Python: halfway's package against pyrender.

    python python/bench/peer_turntable.py PEER_SCENES [--rounds N] [--size S] [--pyrender]

PEER_SCENES is the folder that ../shared/peers/gen_scenes.py wrote (sphere_2k.glb, sphere_100k.glb,
sphere_1m.glb). Each side loads the mesh, adds the README's lights, renders 5 warm-up frames and
then 100 frames of the camera path, each read back into a numpy array before the next starts, and
reports the median frame time. With --pyrender, pyrender (OSMesa: PYOPENGL_PLATFORM=osmesa) runs
too, alternating with halfway in the same process, so the two figures are a ratio of one run.
"""

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np

import halfway

YFOV = math.radians(45.0)
DIRECTIONAL = ((-0.4, -0.6, -0.7), (1.0, 1.0, 1.0), 1.5)
POINTS = [
    ((2.5, 1.5, 2.0), (1.0, 0.9, 0.8)),
    ((-2.5, 1.0, 2.0), (0.6, 0.7, 1.0)),
    ((0.0, -2.5, 1.5), (0.8, 1.0, 0.8)),
    ((0.0, 2.5, -2.5), (1.0, 1.0, 1.0)),
]


def eye(i):
    a = 2.0 * math.pi * i / 100.0
    return (3.5 * math.sin(a), 0.6, 3.5 * math.cos(a))


def look_at_matrix(eye_, target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)):
    e, t, u = (np.array(v, dtype=np.float64) for v in (eye_, target, up))
    forward = (t - e) / np.linalg.norm(t - e)
    right = np.cross(forward, u)
    right /= np.linalg.norm(right)
    up2 = np.cross(right, forward)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up2, -forward, e
    return m


def frames(render):
    for i in range(5):
        render(i)
    times = []
    for i in range(100):
        start = time.perf_counter()
        render(i)
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times)


def halfway_side(renderer, path, size):
    scene = halfway.load(path)
    direction, color, intensity = DIRECTIONAL
    scene.lights = [halfway.Light.directional(direction, color, intensity)] + [
        halfway.Light.point(p, c, 3.0) for p, c in POINTS
    ]
    scene.ambient = (0.03, 0.03, 0.03)
    uploaded = renderer.upload(scene)
    cameras = [halfway.Camera.look_at(eye(i), (0, 0, 0), yfov=YFOV, znear=0.1) for i in range(100)]

    def render(i):
        img = renderer.render(uploaded, size=(size, size), camera=cameras[i], samples=1).color
        assert img.shape == (size, size, 4)

    # The steady state, as the library's harness measures it: the scene's own pipelines, which
    # the renderer compiles in the background after 4 frames, ready before the timed frames.
    for i in range(5):
        render(i)
    uploaded.wait_for_bake()
    return frames(render)


def pyrender_side(path, size):
    import pyrender
    import trimesh

    mesh = trimesh.load(path, force="mesh")
    scene = pyrender.Scene(ambient_light=(0.03, 0.03, 0.03), bg_color=(0, 0, 0, 0))
    scene.add(pyrender.Mesh.from_trimesh(mesh))
    direction, color, intensity = DIRECTIONAL
    # pyrender's directional light shines down its node's -Z.
    scene.add(pyrender.DirectionalLight(color=color, intensity=intensity), pose=look_at_matrix((0, 0, 0), direction))
    for p, c in POINTS:
        pose = np.eye(4)
        pose[:3, 3] = p
        scene.add(pyrender.PointLight(color=c, intensity=3.0), pose=pose)
    camera = scene.add(pyrender.PerspectiveCamera(yfov=YFOV, znear=0.1))
    renderer = pyrender.OffscreenRenderer(size, size)
    poses = [look_at_matrix(eye(i)) for i in range(100)]

    def render(i):
        scene.set_pose(camera, poses[i])
        color, _depth = renderer.render(scene)
        assert color.shape[:2] == (size, size)

    try:
        return frames(render)
    finally:
        renderer.delete()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenes", type=Path)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--pyrender", action="store_true")
    args = parser.parse_args()
    renderer = halfway.Renderer("gpu")
    print(f"halfway on {renderer.adapter}; {args.size}x{args.size}, median of 100 frames, {args.rounds} rounds")
    for name in ["sphere_2k", "sphere_100k", "sphere_1m"]:
        path = args.scenes / f"{name}.glb"
        ours, theirs = [], []
        for _ in range(args.rounds):
            ours.append(halfway_side(renderer, path, args.size))
            if args.pyrender:
                theirs.append(pyrender_side(path, args.size))
        line = f"{name}: halfway {statistics.median(ours):.1f} ms ({', '.join(f'{t:.1f}' for t in ours)})"
        if theirs:
            ratio = statistics.median(ours) / statistics.median(theirs)
            line += f", pyrender {statistics.median(theirs):.1f} ms ({', '.join(f'{t:.1f}' for t in theirs)}), halfway / pyrender {ratio:.2f}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
