"""`Renderer.render_many` of N views against N `Renderer.render` calls, side by side in one run.

    python python/bench/render_many.py [SCENE] [--views 100] [--size 256] [--rounds 3] [--depth]

SCENE defaults to assets/spheres.gltf. Both sides render the same N cameras of a turntable of the
same uploaded scene, each frame read back into numpy; the rounds alternate the two sides, and
each side's figure is its best round. Prints the time of each and the ratio (issue 24's target:
render_many at least 1.5x faster).
"""

import argparse
import math
import time
from pathlib import Path

import halfway

ROOT = Path(__file__).resolve().parents[2]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(ROOT / "assets" / "spheres.gltf"))
    parser.add_argument("--views", type=int, default=100)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--samples", type=int, default=4)
    parser.add_argument("--depth", action="store_true", help="read the depth back too")
    parser.add_argument("--backend", default="gpu")
    args = parser.parse_args()

    renderer = halfway.Renderer(args.backend)
    up = renderer.upload(halfway.load(args.scene))
    cameras = [
        halfway.Camera.look_at((6 * math.sin(a), 2.0, 6 * math.cos(a)), (0, 0, 0), yfov=0.7)
        for a in (2 * math.pi * i / args.views for i in range(args.views))
    ]
    size = (args.size, args.size)
    options = dict(size=size, samples=args.samples, depth=args.depth)

    def calls():
        return [renderer.render(up, camera=c, **options).color for c in cameras]

    def many():
        return renderer.render_many(up, cameras, **options).color

    many(), calls()  # warm-up: targets allocated, pipelines compiled
    best = {"render x N": math.inf, "render_many": math.inf}
    for _ in range(args.rounds):
        for name, run in (("render x N", calls), ("render_many", many)):
            start = time.perf_counter()
            run()
            best[name] = min(best[name], time.perf_counter() - start)
    print(f"{args.views} views at {args.size}x{args.size}, {args.samples} samples, adapter: {renderer.adapter}")
    for name, seconds in best.items():
        print(f"  {name:12} {seconds * 1e3:9.1f} ms  ({seconds / args.views * 1e3:.2f} ms a view)")
    print(f"  render_many is {best['render x N'] / best['render_many']:.2f}x the speed of {args.views} render calls")


if __name__ == "__main__":
    main()
