"""shadelab's mesh readers against trimesh on the same files: time and peak memory.

    python benchmarks/bench_readers.py [--meshes ico3,ico5,ico7] [--large ico8] [--rounds 5]
                                       [--memory-sizes 16,64,256] [--skip-speed] [--skip-memory]

Speed: every file is read by a fresh child process per (file, reader, round), as a user's
process pays it: the import (numpy and the reader's modules; trimesh with scipy for trimesh)
and the read. The rounds interleave the readers, so machine load hits both alike; the table
gives medians and the min..max spread, the ratio of medians, and each child's peak RSS.
Readers: shadelab `app.meshes.files.read_mesh_file`; trimesh `trimesh.load(path,
process=False, force="mesh")` (its own minimal path: no validation, no normals).

The files: the floor's icospheres (`make_meshes.py` in ../shared/tools/floor, from
$PEERBENCH_MESH_DIR) as binary PLY and OBJ when present, else icospheres generated here; from
each of --meshes, this script writes the same mesh as ASCII PLY, binary and ASCII STL and
OFF; the --large ones are read only as the floor's binary PLY and OBJ (their ASCII STL would
be hundreds of MB).

Memory: the peak RSS of a child that reads a text file (OBJ, OFF, ASCII PLY, ASCII STL) minus
the same child's RSS before reading, divided by the file size: the readers' stated multiple
(docs/mesh-readers.md#memory). Besides the real meshes it reads the worst cases: files of the
shortest possible lines ("v 0 0 0", "f 1 2 3": the most numbers per byte) and sparse all-zero
files of the given sizes in MiB (the size of the input the reader must survive).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from benchmarks.timing import machine_line  # noqa: E402

FLOOR_MESHES = Path(os.environ.get("PEERBENCH_MESH_DIR",
                                   Path(tempfile.gettempdir()) / "peerbench" / "meshes"))

# One child: import the reader, read the file, report times and memory. VmHWM is this
# process's own peak RSS (ru_maxrss would include the high-water mark of the parent it was
# forked from, which keeps across exec).
_CHILD = r"""
import json, sys, time
def peak_mib():
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmHWM")) / 1024
reader, path = sys.argv[1], sys.argv[2]
start = time.perf_counter()
import numpy
if reader == "shadelab":
    from app.meshes.files import read_mesh_file
    read = lambda: read_mesh_file(path)
else:
    import trimesh
    read = lambda: trimesh.load(path, process=False, force="mesh")
imported = time.perf_counter()
before = peak_mib()
error = None
try:
    mesh = read()
    faces = int(len(mesh.faces))
except Exception as exc:
    faces, error = 0, f"{type(exc).__name__}: {str(exc)[:200]}"
done = time.perf_counter()
print(json.dumps({"import_s": imported - start, "read_s": done - imported, "faces": faces,
                  "rss_before_mib": before, "peak_mib": peak_mib(),
                  "error": error}))
"""


def child(reader: str, path: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, "-c", _CHILD, reader, str(path)],
                            capture_output=True, text=True, env=env, timeout=1800)
    if result.returncode != 0:
        return {"error": result.stderr.strip()[-300:], "read_s": float("nan"), "faces": 0,
                "import_s": float("nan"), "peak_mib": float("nan"), "rss_before_mib": 0}
    return json.loads(result.stdout.strip().splitlines()[-1])


def icosphere_files(names: list[str], folder: Path, convert: bool = True):
    """{mesh name: {format: path}}: the floor's PLY/OBJ and this script's conversions."""
    import trimesh

    files = {}
    for name in names:
        ply, obj = FLOOR_MESHES / f"{name}.ply", FLOOR_MESHES / f"{name}.obj"
        if ply.is_file() and obj.is_file():
            mesh = trimesh.load(ply, process=False, force="mesh")
            formats = {"ply (binary)": ply, "obj": obj}
        else:
            subdivisions = int(name.removeprefix("ico"))
            mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
            formats = {"ply (binary)": folder / f"{name}.ply", "obj": folder / f"{name}.obj"}
            formats["ply (binary)"].write_bytes(trimesh.exchange.ply.export_ply(mesh))
            formats["obj"].write_text(trimesh.exchange.obj.export_obj(
                mesh, include_normals=False, include_color=False, include_texture=False))
        if not convert:
            files[name] = formats
            print(f"  {name}: {len(mesh.faces)} faces (binary PLY and OBJ only)", flush=True)
            continue
        conversions = {
            "ply (ascii)": (".ascii.ply", lambda m: trimesh.exchange.ply.export_ply(
                m, encoding="ascii", vertex_normal=False)),
            "stl (binary)": (".stl", trimesh.exchange.stl.export_stl),
            "stl (ascii)": (".ascii.stl",
                            lambda m: trimesh.exchange.stl.export_stl_ascii(m).encode()),
            "off": (".off", lambda m: trimesh.exchange.off.export_off(m).encode()),
        }
        for label, (suffix, export) in conversions.items():
            path = folder / f"{name}{suffix}"
            path.write_bytes(export(mesh))
            formats[label] = path
        files[name] = formats
        print(f"  {name}: {len(mesh.faces)} faces", flush=True)
    return files


def speed(files, rounds: int) -> list[dict]:
    rows = []
    jobs = [(name, label, path) for name, formats in files.items()
            for label, path in formats.items()]
    samples = {(name, label, reader): [] for name, label, _ in jobs
               for reader in ("shadelab", "trimesh")}
    for round_index in range(rounds):  # interleaved: every file and reader in each round
        order = ("shadelab", "trimesh") if round_index % 2 == 0 else ("trimesh", "shadelab")
        for name, label, path in jobs:
            for reader in order:
                samples[(name, label, reader)].append(child(reader, path))
        print(f"  round {round_index + 1}/{rounds} done ({os.getloadavg()[0]:.1f} load)",
              flush=True)
    for name, label, path in jobs:
        row = {"mesh": name, "format": label, "bytes": path.stat().st_size}
        for reader in ("shadelab", "trimesh"):
            runs = samples[(name, label, reader)]
            reads = [r["read_s"] for r in runs]
            totals = [r["read_s"] + r["import_s"] for r in runs]
            row[reader] = {"read_median_s": statistics.median(reads),
                           "read_min_s": min(reads), "read_max_s": max(reads),
                           "total_median_s": statistics.median(totals),
                           "peak_mib": statistics.median(r["peak_mib"] for r in runs),
                           "faces": runs[0]["faces"], "error": runs[0].get("error")}
        row["read_ratio"] = row["shadelab"]["read_median_s"] / row["trimesh"]["read_median_s"]
        row["total_ratio"] = (row["shadelab"]["total_median_s"]
                              / row["trimesh"]["total_median_s"])
        rows.append(row)
    return rows


def worst_case_files(folder: Path, sizes_mib: list[int]) -> dict[str, Path]:
    """The most numbers per byte each text format allows, and sparse all-zero files."""
    files = {}
    side = 600  # a 600 x 600 grid: 360k vertices, 718k triangles
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1)
    index = (grid[:, :, 0] * side + grid[:, :, 1])[:-1, :-1].ravel()
    faces = np.concatenate([np.stack([index, index + 1, index + side], 1),
                            np.stack([index + 1, index + side + 1, index + side], 1)])
    coordinates = grid.reshape(-1, 2) % 10  # one-digit numbers: the densest text there is
    vertex_text = "".join(f"{x} {y} 0\n" for x, y in coordinates)
    face_text = "".join(f"{a} {b} {c}\n" for a, b, c in faces)
    face_text_1 = "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
    files["obj (short lines)"] = folder / "dense.obj"
    files["obj (short lines)"].write_text("".join(f"v {line}" for line in
                                                  vertex_text.splitlines(True)) + face_text_1)
    files["off (short lines)"] = folder / "dense.off"
    files["off (short lines)"].write_text(f"OFF\n{len(coordinates)} {len(faces)} 0\n"
                                          + vertex_text + "".join(
                                              f"3 {line}" for line in face_text.splitlines(True)))
    header = (f"ply\nformat ascii 1.0\nelement vertex {len(coordinates)}\nproperty float x\n"
              f"property float y\nproperty float z\nelement face {len(faces)}\n"
              "property list uchar int vertex_indices\nend_header\n")
    files["ply ascii (short lines)"] = folder / "dense.ply"
    files["ply ascii (short lines)"].write_text(header + vertex_text + "".join(
        f"3 {line}" for line in face_text.splitlines(True)))
    for size in sizes_mib:
        for suffix in ("obj", "off", "ply", "stl"):
            path = folder / f"zero{size}.{suffix}"
            with open(path, "wb") as handle:
                handle.truncate(size << 20)  # sparse: no disk used, all bytes zero
            files[f"{suffix} all-zero {size} MiB"] = path
    return files


def memory(files, text_meshes) -> list[dict]:
    rows = []
    for label, path in list(text_meshes.items()) + list(files.items()):
        size = path.stat().st_size
        run = child("shadelab", path)
        growth = run["peak_mib"] - run["rss_before_mib"]
        rows.append({"file": label, "mib": size / 2 ** 20, "growth_mib": growth,
                     "multiple": growth * 2 ** 20 / size, "peak_mib": run["peak_mib"],
                     "seconds": run["read_s"], "outcome": run.get("error") or
                     f"{run['faces']} faces"})
        print(f"  {label}: {rows[-1]['multiple']:.2f}x", flush=True)
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--meshes", default="ico3,ico5,ico7")
    parser.add_argument("--large", default="ico8",
                        help="meshes read only as binary PLY and OBJ ('' for none)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--memory-sizes", default="16,64,256",
                        help="sizes in MiB of the all-zero files")
    parser.add_argument("--skip-speed", action="store_true")
    parser.add_argument("--skip-memory", action="store_true")
    parser.add_argument("--json", default=None, help="also write the results here")
    args = parser.parse_args()
    print(machine_line())
    print(f"load average at start: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    floor = "the floor's" if FLOOR_MESHES.is_dir() else "generated (no floor meshes found)"
    print(f"meshes: {floor} icospheres in {FLOOR_MESHES}")
    results = {}
    with tempfile.TemporaryDirectory(prefix="shadelab-bench-readers-") as tmp:
        folder = Path(tmp)
        files = icosphere_files(args.meshes.split(","), folder)
        large = icosphere_files([n for n in args.large.split(",") if n], folder, convert=False)
        if not args.skip_speed:
            results["speed"] = speed({**files, **large}, args.rounds)
            print_speed(results["speed"], args.rounds)
        if not args.skip_memory:
            largest = list(files)[-1]
            text = {f"{largest} {label}": path for label, path in files[largest].items()
                    if label in ("obj", "off", "ply (ascii)", "stl (ascii)")}
            worst = worst_case_files(folder, [int(s) for s in args.memory_sizes.split(",")])
            results["memory"] = memory(worst, text)
            print_memory(results["memory"])
    print(f"load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


def print_speed(rows, rounds: int) -> None:
    print(f"\nread time per file, fresh process each, {rounds} interleaved rounds: median "
          "(min..max); total = import + read; peak RSS median")
    print(f"{'mesh':6} {'format':13} {'MiB':>7} | {'shadelab read s':>22} {'total':>6} "
          f"{'peak':>6} | {'trimesh read s':>22} {'total':>6} {'peak':>6} | read x  total x")
    for row in rows:
        cells = []
        for reader in ("shadelab", "trimesh"):
            r = row[reader]
            if r["error"]:
                cells.append(f"{'error: ' + r['error'][:30]:>37}")
                continue
            cells.append(f"{r['read_median_s']:8.3f} ({r['read_min_s']:.3f}..{r['read_max_s']:.3f})"
                         f" {r['total_median_s']:6.2f} {r['peak_mib']:6.0f}")
        print(f"{row['mesh']:6} {row['format']:13} {row['bytes'] / 2 ** 20:7.1f} | "
              f"{cells[0]} | {cells[1]} | {row['read_ratio']:6.2f} {row['total_ratio']:6.2f}")


def print_memory(rows) -> None:
    print("\nshadelab reader memory: (peak RSS - RSS before reading) / file size")
    print(f"{'file':28} {'MiB':>7} {'growth MiB':>11} {'multiple':>9} {'s':>6}  outcome")
    for row in rows:
        print(f"{row['file']:28} {row['mib']:7.1f} {row['growth_mib']:11.1f} "
              f"{row['multiple']:9.2f} {row['seconds']:6.2f}  {row['outcome'][:70]}")


if __name__ == "__main__":
    time.sleep(0)
    sys.exit(main())
