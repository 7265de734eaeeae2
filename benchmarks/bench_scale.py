"""Big meshes and many meshes: shadelab against the bare-moderngl floor and its peers.

    python benchmarks/bench_scale.py [--quick] [--floor DIR] [--sections whole frames batch]
                                     [--rounds N] [--big-rounds N] [--leave-out NAME...]
                                     [--json FILE]

Sections (each interleaved: every round runs every contender once, in a rotating order, so
load drift on a shared machine hits all of them alike; medians with min..max spreads, and the
load average at the start and end of each section). Children cache their byte code in the run's
temporary folder (PYTHONPYCACHEPREFIX, PYTHONDONTWRITEBYTECODE dropped), and each whole-process
contender runs once untimed first, so no timed run compiles sources a user's install has
compiled:

whole   One whole process, start to PNG written, per mesh (icospheres of 1,280 to 5.2M faces):
        `shadelab render` on the binary PLY in the floor's scene (one point light, 1024x1024),
        the floor reading its .npy buffers, the floor reading the PLY through trimesh, and
        pyrender and pyvista where --peer-python has them (benchmarks/peers/). Wall time and
        peak RSS (the child's own, from wait4) per run; shadelab's ratios to the .npy floor are
        paired by round. Then the per-phase breakdown of one instrumented shadelab process
        per mesh and round (benchmarks/scale_phases.py) and the floor's own phase marks.
        Meshes above 4M faces run --big-rounds rounds (by default --rounds, at most 3: a
        round there takes about 15 s with every contender); from 5 rounds on, each paired
        ratio also gets a 95 % bootstrap interval for its median (app/bench/uncertainty.py).
        --leave-out floor-trimesh (9-12 s a run at 5.2M faces), pyrender or pyvista shortens
        a run that asks only about the .npy floor.
frames  Per frame, in one process and one context: every shading method against the floor's
        own renderer on the same mesh, size and light (benchmarks/scale_frames.py); ratios
        are paired frame by frame.
batch   Meshes per second on the set of benchmarks/make_batch_set.py (50 PLY files, 1k-50k
        faces): one `shadelab render` process per mesh, one process through the Python API,
        and `shadelab render FILES --out-dir DIR --jobs 2` where the command has --out-dir.

--quick: meshes up to 328k faces, 2 rounds, frames at 20k and 328k faces, 12 batch meshes.
The floor is ../shared/tools/floor by default; without it the floor rows are left out (and
said so) and shadelab renders its fitted scene for each file.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from scale_setup import (
    REPO,
    ensure_meshes,
    floor_dir,
    floor_scene_toml,
    mesh_dir,
    mesh_meta,
)
from timing import machine_line

from app.bench.uncertainty import median_interval

HERE = Path(__file__).resolve().parent
FULL_MESHES = ["ico3", "ico5", "ico7", "ico8", "ico9"]
QUICK_MESHES = ["ico3", "ico5", "ico7"]
FRAME_MESHES, QUICK_FRAME_MESHES = ["ico5", "ico7", "ico8"], ["ico5", "ico7"]
BIG_FACES = 4_000_000  # meshes above this get --big-rounds (at most 3 unless told)
LEAVE_OUT = {"floor-trimesh": "floor trimesh", "pyrender": "pyrender", "pyvista": "pyvista"}


def load() -> str:
    return "load {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def child_env(code: Path = REPO) -> dict:
    """The environment a child runs in: shadelab's code from `code` (this checkout, or the
    --before checkout), and this folder's helpers."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(code), str(HERE)])}


def run_process(cmd: list[str], cwd=None, code: Path = REPO) -> dict:
    """Run to completion; wall seconds, the child's peak RSS (bytes, from wait4) and stdout.
    The child runs in `code` unless told otherwise: `python -m app` puts its working folder
    first on sys.path, ahead of PYTHONPATH, so running elsewhere would import that folder's app."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        process = subprocess.Popen(cmd, stdout=out, stderr=err, cwd=code if cwd is None else cwd,
                                   env=child_env(code))
        _, status, usage = os.wait4(process.pid, 0)
        wall = time.perf_counter() - start
        process.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return {"wall": wall, "rss": usage.ru_maxrss * 1024, "rc": process.returncode,
                "stdout": out.read().decode(errors="replace"),
                "stderr": err.read().decode(errors="replace")}


def tagged(stdout: str, tag: str) -> dict | None:
    for line in stdout.splitlines():
        if line.startswith(tag + " "):
            return json.loads(line[len(tag) + 1:])
    return None


def spread(values) -> str:
    values = list(values)
    if not values:
        return "n/a"
    return f"{statistics.median(values):.3g} ({min(values):.3g}..{max(values):.3g})"


def ratio_line(ratios) -> str:
    """The median of per-round ratios with its spread, and from 5 rounds on a 95 % bootstrap
    interval for the median (each round one cluster: its ratio is one paired draw)."""
    ratios = list(ratios)
    text = spread(ratios) + "x"
    if len(ratios) >= 5:
        interval = median_interval([[r] for r in ratios])
        text += f", 95 % interval {interval.low:.3g}..{interval.high:.3g}"
    return text


def has_module(python: str, module: str) -> bool:
    return subprocess.run([python, "-c", f"import {module}"], capture_output=True).returncode == 0


# ------------------------------------------------------------------------------ whole process
def whole_contenders(mesh: str, floor: Path | None, peer_python: str, work: Path,
                     before: Path | None) -> dict:
    ply = mesh_dir() / f"{mesh}.ply"
    out = str(work / "out.png")
    contenders = {}
    if floor is not None:
        scene = work / f"{mesh}.toml"
        scene.write_text(floor_scene_toml(floor, ply, mesh_meta(mesh)["radius"]))
        target = [str(scene)]
    else:
        target = [str(ply), "--size", "1024x1024"]
    contenders["shadelab"] = [sys.executable, "-m", "app", "render", *target, "-o", out]
    if before is not None:
        contenders["shadelab before"] = (contenders["shadelab"], before)
    if floor is not None:
        floor_cmd = [sys.executable, str(floor / "floor_mgl.py"), "--mode", "png", "--mesh",
                     mesh, "--out", out, "--png-level", "1", "--source"]
        contenders["floor .npy"] = [*floor_cmd, "npy"]
        contenders["floor trimesh"] = [*floor_cmd, "ply"]
        for peer in ("pyrender", "pyvista"):
            if has_module(peer_python, peer):
                contenders[peer] = [peer_python, str(HERE / "peers" / f"{peer}_png.py"),
                                    "--floor", str(floor), "--mesh", mesh, "--out", out]
    contenders["shadelab phases"] = [sys.executable, str(HERE / "scale_phases.py"), *target,
                                     "-o", out]
    return contenders


def whole_section(meshes, rounds, floor, peer_python, work, results, before,
                  big_rounds=3, leave_out=()) -> None:
    print(f"\n## Whole process, start to PNG written ({load()})")
    if floor is None:
        print("(no floor found: floor rows left out; shadelab renders its fitted scene)")
    absent = [peer for peer in ("pyrender", "pyvista") if not has_module(peer_python, peer)]
    if absent:
        print(f"({', '.join(absent)} not installed for {peer_python}: left out)")
    runs: dict[str, dict[str, list[dict]]] = {}
    for mesh in meshes:
        contenders = whole_contenders(mesh, floor, peer_python, work, before)
        for key in leave_out:
            contenders.pop(LEAVE_OUT[key], None)
        runs[mesh] = {name: [] for name in contenders}
        mesh_rounds = big_rounds if mesh_meta(mesh)["faces"] > BIG_FACES else rounds
        if mesh == meshes[0]:  # untimed: every contender's byte code cached, files read once
            for cmd in contenders.values():
                cmd, code = cmd if isinstance(cmd, tuple) else (cmd, REPO)
                run_process(cmd, code=code)
        for round_no in range(mesh_rounds):
            names = list(contenders)
            names = names[round_no % len(names):] + names[:round_no % len(names)]
            for name in names:
                cmd, code = (contenders[name] if isinstance(contenders[name], tuple)
                             else (contenders[name], REPO))
                result = run_process(cmd, code=code)
                if result["rc"] != 0:
                    print(f"  {mesh} {name}: exit {result['rc']}: "
                          f"{result['stderr'].strip()[-300:]}")
                runs[mesh][name].append(result)
        print(f"  {mesh} done ({load()})", flush=True)
    results["whole"] = {m: {n: [{k: r[k] for k in ("wall", "rss", "rc")} for r in rs]
                            for n, rs in by_name.items()} for m, by_name in runs.items()}
    names = [n for n in next(iter(runs.values())) if n != "shadelab phases"]
    print("\nseconds, median (min..max); peak RSS in MB, median")
    print("| faces | " + " | ".join(names) + " |")
    print("| --- " * (len(names) + 1) + "|")
    for mesh, by_name in runs.items():
        cells = [f"{spread(r['wall'] for r in by_name[n])} s, "
                 f"{statistics.median(r['rss'] for r in by_name[n]) / 1e6:.0f} MB"
                 for n in names]
        print(f"| {mesh_meta(mesh)['faces']:,} | " + " | ".join(cells) + " |")
    if floor is not None:
        print("\nshadelab / floor .npy, paired by round: time, peak memory (target <= 1.5 both)")
        for variant in [n for n in ("shadelab", "shadelab before") if n in names]:
            for mesh, by_name in runs.items():
                pairs = list(zip(by_name[variant], by_name["floor .npy"], strict=False))
                print(f"  {variant:16} {mesh_meta(mesh)['faces']:>10,} faces: time "
                      f"{ratio_line(a['wall'] / b['wall'] for a, b in pairs)}; memory "
                      f"{ratio_line(a['rss'] / b['rss'] for a, b in pairs)}")
    if "shadelab before" in names:
        print("\nshadelab / shadelab before, paired by round: time, peak memory")
        for mesh, by_name in runs.items():
            pairs = list(zip(by_name["shadelab"], by_name["shadelab before"], strict=False))
            print(f"  {mesh_meta(mesh)['faces']:>10,} faces: time "
                  f"{ratio_line(a['wall'] / b['wall'] for a, b in pairs)}; memory "
                  f"{ratio_line(a['rss'] / b['rss'] for a, b in pairs)}")
    phases_table(runs, floor)


def phases_table(runs, floor) -> None:
    print("\nshadelab per phase, seconds (median over rounds; exclusive times; "
          "benchmarks/scale_phases.py)")
    parsed = {mesh: [p for p in (tagged(r["stdout"], "PHASES") for r in by_name["shadelab phases"])
                     if p] for mesh, by_name in runs.items()}
    phase_names = next((list(p[0]["phases"]) for p in parsed.values() if p), [])
    print("| phase | " + " | ".join(f"{mesh_meta(m)['faces']:,}" for m in parsed) + " |")
    print("| --- " * (len(parsed) + 1) + "|")
    for phase in phase_names:
        cells = [f"{statistics.median(p['phases'][phase] for p in ps):.3f}" if ps else "n/a"
                 for ps in parsed.values()]
        print(f"| {phase} | " + " | ".join(cells) + " |")
    cells = [f"{statistics.median(p['total'] for p in ps):.3f}" if ps else "n/a"
             for ps in parsed.values()]
    print("| total (instrumented) | " + " | ".join(cells) + " |")
    cells = [f"{statistics.median(r['rss'] for r in by_name['shadelab phases']) / 1e6:.0f}"
             for by_name in runs.values()]
    print("| peak RSS, MB | " + " | ".join(cells) + " |")
    missing = sorted({name for ps in parsed.values() for p in ps for name in p["missing"]})
    if missing:
        print(f"  (phase functions not found, not timed: {', '.join(missing)})")
    unused = sorted(set.intersection(*[{n for p in ps for n in p["unused"]}
                                       for ps in parsed.values() if ps] or [set()]))
    if unused:
        print(f"  (modules never imported by any run, so not timed: {', '.join(unused)})")
    if floor is None:
        return
    print("\nfloor .npy, its own marks, seconds (median)")
    for mesh, by_name in runs.items():
        marks = [tagged(r["stdout"], "PEERBENCH_RESULT") for r in by_name["floor .npy"]]
        marks = [m["parts"] for m in marks if m]
        if marks:
            parts = ", ".join(f"{k} {statistics.median(m[k] for m in marks):.3f}"
                              for k in marks[0])
            print(f"  {mesh_meta(mesh)['faces']:>10,} faces: {parts}")


# ------------------------------------------------------------------------------ per frame
def frames_section(meshes, frames, floor, results, before) -> None:
    print(f"\n## Per frame: draw + finish + readback, 1024x1024, one point light ({load()})")
    if floor is None:
        print("(no floor found: the per-frame section needs it; left out)")
        return
    results["frames"] = {}
    codes = [("", REPO)] + ([(" (before)", before)] if before is not None else [])
    for mesh, (tag, code) in [(m, c) for m in meshes for c in codes]:
        result = run_process([sys.executable, str(HERE / "scale_frames.py"), mesh, "--floor",
                              str(floor), "--frames", str(frames)], code=code)
        data = tagged(result["stdout"], "FRAMES")
        if data is None:
            print(f"  {mesh}{tag}: failed: {result['stderr'].strip()[-400:]}")
            continue
        results["frames"][mesh + tag] = data
        times = data["times"]
        base = times["floor"]["frame"]
        drawn = ", ".join(f"{mode} {count:,}" for mode, count in data["shadelab_vertices"].items())
        print(f"\n{data['faces']:,} faces{tag}; vertices drawn: floor {data['floor_vertices']:,}, "
              f"{drawn}; peak RSS {result['rss'] / 1e6:.0f} MB; {data['gl_error']}; {load()}")
        print("| variant | frame ms | draw+finish ms | readback ms | x floor (paired) |")
        print("| --- | --- | --- | --- | --- |")
        for name, t in times.items():
            ratio = spread(a / b for a, b in zip(t["frame"], base, strict=True))
            print(f"| {name} | {spread(x * 1e3 for x in t['frame'])} | "
                  f"{spread(x * 1e3 for x in t['draw'])} | {spread(x * 1e3 for x in t['read'])}"
                  f" | {ratio} |")


# ------------------------------------------------------------------------------ batch
API_LOOP = """
import sys
from pathlib import Path
import app
from app.capture import render_modes, write_frames
out = Path(sys.argv[1])
for path in sys.argv[2:]:
    prepared, frames = render_modes(path, [None], None, "gl", 0, analysis=False)
    write_frames(out / (Path(path).stem + ".png"), prepared, frames, "gl")
"""


def batch_section(count, rounds, work, results) -> None:
    from make_batch_set import DEFAULT_DIR, make_set

    paths = [str(p) for p in make_set(DEFAULT_DIR)[:count]]
    print(f"\n## Batch: {len(paths)} meshes of benchmarks/make_batch_set.py ({DEFAULT_DIR}), "
          f"default scene and size ({load()})")
    help_text = subprocess.run([sys.executable, "-m", "app", "render", "--help"],
                               capture_output=True, text=True, env=child_env()).stdout
    out = work / "batch"
    shadelab = [sys.executable, "-m", "app", "render"]

    def per_process():
        for path in paths:
            subprocess.run([*shadelab, path, "-o", str(out / (Path(path).stem + ".png"))],
                           check=True, env=child_env(), capture_output=True)

    def api_loop():
        subprocess.run([sys.executable, "-c", API_LOOP, str(out), *paths], check=True,
                       env=child_env(), capture_output=True)

    variants = {"one process per mesh": per_process, "one process, Python API": api_loop}
    if "--out-dir" in help_text:
        for jobs in (1, 2):
            variants[f"render --out-dir --jobs {jobs}"] = (
                lambda jobs=jobs: subprocess.run(
                    [*shadelab, *paths, "--out-dir", str(out), "--jobs", str(jobs)],
                    check=True, env=child_env(), capture_output=True))
    else:
        print("(shadelab render has no --out-dir: batch capture rows left out)")
    seconds = {name: [] for name in variants}
    for round_no in range(rounds):
        names = list(variants)
        for name in names[round_no % len(names):] + names[:round_no % len(names)]:
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir(parents=True)
            start = time.perf_counter()
            variants[name]()
            seconds[name].append(time.perf_counter() - start)
    results["batch"] = {"meshes": len(paths), "seconds": seconds}
    print("| variant | seconds | meshes/s |")
    print("| --- | --- | --- |")
    for name, values in seconds.items():
        print(f"| {name} | {spread(values)} | {spread(len(paths) / v for v in values)} |")
    print(f"({load()})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--floor", default=None, help="the floor folder "
                        "(default ../shared/tools/floor beside the repository)")
    parser.add_argument("--sections", nargs="+", default=["whole", "frames", "batch"],
                        choices=["whole", "frames", "batch"])
    parser.add_argument("--meshes", nargs="+", default=None, help="override the mesh list")
    parser.add_argument("--rounds", type=int, default=None)
    parser.add_argument("--big-rounds", type=int, default=None,
                        help="rounds for meshes above 4M faces (default: --rounds, at most 3)")
    parser.add_argument("--leave-out", nargs="+", default=[], choices=sorted(LEAVE_OUT),
                        help="whole-process contenders not to run")
    parser.add_argument("--peer-python", default=sys.executable,
                        help="the Python that has pyrender / pyvista (default: this one)")
    parser.add_argument("--json", default=None, help="write every raw number here")
    parser.add_argument("--before", default=None, metavar="CHECKOUT",
                        help="also run shadelab from this checkout (e.g. main before a change), "
                        "interleaved with this one: the before/after ratios of one run")
    args = parser.parse_args()
    floor = floor_dir(args.floor)
    before = Path(args.before).resolve() if args.before else None
    meshes = args.meshes or (QUICK_MESHES if args.quick else FULL_MESHES)
    rounds = args.rounds or (2 if args.quick else 5)
    big_rounds = args.big_rounds or min(rounds, 3)
    print("# bench_scale" + (" --quick" if args.quick else ""))
    print(machine_line())
    print(f"floor: {floor or 'not found (' + str(args.floor or 'default') + ')'}; "
          f"meshes in {mesh_dir()}; {rounds} rounds ({big_rounds} above 4M faces); "
          f"{load()}")
    results: dict = {"machine": machine_line()}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        # Children cache their byte code (here, outside the checkouts), as a user's installed
        # or checked-out shadelab has its .pyc files: a shell that sets PYTHONDONTWRITEBYTECODE
        # would bill every process for compiling shadelab's sources (~0.15 s on 2 cores).
        os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
        os.environ["PYTHONPYCACHEPREFIX"] = str(work / "pycache")
        if "whole" in args.sections:
            ensure_meshes(meshes, floor)
            whole_section(meshes, rounds, floor, args.peer_python, work, results, before,
                          big_rounds, args.leave_out)
        if "frames" in args.sections:
            frame_meshes = [m for m in (QUICK_FRAME_MESHES if args.quick else FRAME_MESHES)]
            ensure_meshes(frame_meshes, floor)
            frames_section(frame_meshes, 8 if args.quick else 20, floor, results, before)
        if "batch" in args.sections:
            batch_section(12 if args.quick else 50, 1 if args.quick else 2, work, results)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
