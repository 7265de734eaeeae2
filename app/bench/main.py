"""`shadelab bench [--quick] [--out DIR] [--json]`: run the plan, write report.md,
results.json (validated against results.schema.json) and the PNG figures, atomically."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from app.bench import plots
from app.bench.answer import BUDGETS_LSB, answers
from app.bench.cases import FULL, QUICK
from app.bench.metrics import HIGHLIGHT_FRACTION, PERCENTILE, mach_band_stats
from app.bench.report import render_report
from app.bench.run import run_plan, task_count
from app.bench.schema import validate
from app.bench.stand_in import mesh_cases
from app.gpu.drivers import is_software
from app.io import atomic_write, discard_folder, publish_folder, staging_folder
from app.machine import cpu_name, usable_cores
from app.prepared import MeshCache

MESHES_ENV = "SHADELAB_MESHES"  # where the shared test meshes are; default ../shared/meshes


def default_meshes_dir() -> Path | None:
    if os.environ.get(MESHES_ENV):
        return Path(os.environ[MESHES_ENV])
    candidate = Path(__file__).resolve().parents[2].parent / "shared" / "meshes"
    return candidate if candidate.is_dir() else None


def machine() -> dict:
    return {"cpu": cpu_name(), "cores": usable_cores(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__}


def command_line(args) -> str:
    return " ".join(["shadelab", "bench", *(["--quick"] if args.quick else []),
                     "--out", str(args.out), *(["--json"] if args.json else [])])


def output_folder(path) -> Path:
    """The report is written into a temporary sibling of the --out folder and renamed into
    place at the end (app/io.py publish_folder): a failed, interrupted or out-of-space run
    leaves no partial report, and an existing report stays whole until the new one is."""
    return staging_folder(path, "report folder")


def _progress():
    from rich import progress
    from rich.console import Console

    return progress.Progress(
        progress.TextColumn("bench"), progress.BarColumn(), progress.MofNCompleteColumn(),
        progress.TimeElapsedColumn(), progress.TextColumn("{task.description}"),
        console=Console(stderr=True), transient=False)


def write_figures(out: Path, results: dict, artifacts) -> list[str]:
    sweeps = results["sweeps"]
    largest = max((tuple(s) for s in results["settings"]["sizes"]), key=lambda v: v[0] * v[1])
    written = [plots.error_vs_time(sweeps, out / "headline.png", sizes=[largest]),
               plots.error_vs_time(sweeps, out / "error_vs_time.png"),
               plots.error_vs_faces(sweeps, out / "error_vs_faces.png")]
    for surface, (truth, frames, value, faces) in artifacts.heatmaps.items():
        written.append(plots.heatmaps(surface, truth, frames, f"{surface} at tessellation "
                                      f"{value} ({faces:,} faces), {largest[0]}x{largest[1]}",
                                      out / f"heatmaps_{surface}.png"))
    truth, frames, faces = artifacts.mach
    written.append(plots.mach_bands(truth, frames, faces, out / "mach_bands.png"))
    return [p.name for p in written]


def bench_main(args) -> int:
    staging = output_folder(args.out)
    try:
        return _bench(args, staging)
    finally:
        discard_folder(staging)  # a failed run's files; nothing once the report is published


def _bench(args, out: Path) -> int:
    started = time.perf_counter()
    plan = QUICK if args.quick else FULL
    from app.gpu.engine import GLEngine

    engine = GLEngine()
    meshes_dir = default_meshes_dir()
    cache = MeshCache()
    cases = mesh_cases(plan, meshes_dir, cache)
    with _progress() as progress:
        task = progress.add_task("", total=task_count(plan, len(cases)))
        results, artifacts = run_plan(
            plan, engine, lambda text: progress.update(task, advance=1, description=text),
            cases, cache)
    truth, frames, faces = artifacts.mach
    results.update(
        schema_version=1, command=command_line(args), quick=bool(args.quick),
        started_utc=datetime.now(UTC).isoformat(timespec="seconds"),
        machine=machine(),
        gl={"renderer": engine.renderer_string,
            "timing": "wall" if is_software(engine.renderer_string) else "gpu-timer"},
        settings={"plan": plan.name, "sizes": [list(s) for s in plan.sizes],
                  "warmup": plan.warmup, "repeats": plan.repeats, "passes": plan.passes,
                  "highlight_fraction": HIGHLIGHT_FRACTION, "percentile": PERCENTILE,
                  "budgets_lsb": list(BUDGETS_LSB),
                  "meshes_dir": None if meshes_dir is None else str(meshes_dir)},
        mach_bands=mach_band_stats(truth, frames, faces),
        answers=answers(results["sweeps"]))
    files = write_figures(out, results, artifacts)
    results["files"] = [*files, "report.md", "results.json"]
    results["duration_s"] = time.perf_counter() - started
    problems = validate(results)
    if problems:  # a bug in the bench, not bad input: fail loudly, write nothing more
        raise RuntimeError("results.json does not match its schema: " + "; ".join(problems[:5]))
    text = json.dumps(results, indent=1, allow_nan=False)
    atomic_write(out / "results.json", lambda f: f.write(text.encode("utf-8")))
    report = render_report(results)
    atomic_write(out / "report.md", lambda f: f.write(report.encode("utf-8")))
    out = publish_folder(out, args.out)
    if args.json:
        sys.stdout.write(text + "\n")
    print(f"shadelab bench: wrote {out / 'report.md'}, results.json and {len(files)} figures "
          f"in {results['duration_s']:.1f} s", file=sys.stderr)
    return 0
