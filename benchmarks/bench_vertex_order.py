"""Whole `shadelab render` processes on one ico-sphere written with three vertex numberings:
as trimesh's subdivision numbers it, shuffled at random, and in first-use order. shadelab
renumbers every file in first-use order (docs/scale.md#vertices-in-first-use-order), so the
three should cost the same and draw the same pixels; --before CHECKOUT runs another checkout
too (main before the change), interleaved round by round.

    python benchmarks/bench_vertex_order.py [--subdivisions 9] [--rounds 4] [--before DIR]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from bench_scale import REPO, load, run_process, spread
from PIL import Image
from timing import machine_line

NUMBERINGS = ("file", "shuffled", "first-use")


def write_numberings(subdivisions: int, folder: Path) -> None:
    """The three files (in a child process: a parent that held the sphere would show its own
    memory in every child's peak RSS, which counts the pages it had at fork)."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    count = len(sphere.vertices)
    shuffled = np.random.default_rng(0).permutation(count)  # new number -> old vertex
    # (computed here, not by app.meshes.vertex_order: the control must not come from the code
    # it checks)
    first_use = np.unique(sphere.faces.ravel(), return_index=True)[1].argsort()
    numberings = dict(zip(NUMBERINGS, (np.arange(count), shuffled, first_use), strict=True))
    for name, order in numberings.items():
        new_number = np.empty(count, dtype=np.int64)
        new_number[order] = np.arange(count)
        mesh = trimesh.Trimesh(sphere.vertices[order], new_number[sphere.faces], process=False)
        (folder / f"sphere-{name}.ply").write_bytes(trimesh.exchange.ply.export_ply(
            mesh, encoding="binary", vertex_normal=False))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--subdivisions", type=int, default=9)  # 5,242,880 faces
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--before", type=Path, help="another checkout, run interleaved")
    parser.add_argument("--write", type=Path, help=argparse.SUPPRESS)  # the child's job
    args = parser.parse_args()
    if args.write:
        write_numberings(args.subdivisions, args.write)
        return 0
    codes = {"this": REPO, **({"before": args.before.resolve()} if args.before else {})}
    print(machine_line())
    with tempfile.TemporaryDirectory() as work:
        folder = Path(work)
        subprocess.run([sys.executable, __file__, "--subdivisions", str(args.subdivisions),
                        "--write", str(folder)], check=True)
        paths = {name: folder / f"sphere-{name}.ply" for name in NUMBERINGS}
        runs = [(code, name) for code in codes for name in paths]

        def render(code, name):
            out = folder / f"{code}-{name}.png"
            cmd = [sys.executable, "-m", "app", "render", str(paths[name]), "-o", str(out)]
            result = run_process(cmd, code=codes[code])
            if result["rc"] != 0:
                raise SystemExit(f"{code} {name} failed: {result['stderr'].strip()}")
            return result, out

        for run in runs:  # warm-up: byte code cached, the library built, the files in cache
            render(*run)
        print(f"{4 ** args.subdivisions * 20:,} faces, {args.rounds} rounds; {load()}")
        times: dict = {run: [] for run in runs}
        rss: dict = {run: [] for run in runs}
        images = {}
        for r in range(args.rounds):
            for run in runs[r % len(runs):] + runs[:r % len(runs)]:  # each takes each place
                result, out = render(*run)
                times[run].append(result["wall"])
                rss[run].append(result["rss"] / 1e6)
                images[run] = np.asarray(Image.open(out))
        print(f"end {load()}")
        print("| checkout | numbering | seconds | x this/file (paired) | peak MB | pixels as "
              "this/file |")
        print("| --- | --- | --- | --- | --- | --- |")
        base = times[("this", "file")]
        for run in runs:
            paired = [t / b for t, b in zip(times[run], base, strict=True)]
            same = np.array_equal(images[run], images[("this", "file")])
            print(f"| {run[0]} | {run[1]} | {spread(times[run])} | {spread(paired)} | "
                  f"{statistics.median(rss[run]):.0f} | {'same' if same else 'DIFFERENT'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
