"""`shadelab bench [--quick] [--out DIR] [--json] [--readme README.md]`: run the plan under one
progress bar, write report.md, results.json (validated against results.schema.json) and the
PNG figures, atomically; with --readme, also regenerate that README's answer section and its
headline figure (docs/bench-headline.png beside it)."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from app.bench import figures
from app.bench.cases import FULL, PRIMARY_PLACEMENT, PRIMARY_SHININESS, QUICK
from app.bench.mach import MACH_SIGMA_DEG
from app.bench.readme import check_readme, update_readme
from app.bench.report import render_report
from app.bench.run import Runner
from app.bench.schema import validate
from app.bench.stand_in import mesh_files
from app.bench.uncertainty import BOOTSTRAP_RESAMPLES, CONFIDENCE
from app.bench.work import progress_bar
from app.errors import ShadelabError
from app.gpu.drivers import is_software
from app.io import atomic_write, discard_folder, publish_folder, staging_folder
from app.machine import cpu_name, usable_cores
from app.prepared import MeshCache
from app.truth.metrics import BUDGETS_LSB, HIGHLIGHT_FRACTION, PERCENTILE

MESHES_ENV = "SHADELAB_MESHES"  # where the shared test meshes are; default ../shared/meshes


def default_meshes_dir() -> Path | None:
    if os.environ.get(MESHES_ENV):
        return Path(os.environ[MESHES_ENV])
    candidate = Path(__file__).resolve().parents[2].parent / "shared" / "meshes"
    return candidate if candidate.is_dir() else None


def load_average() -> list[float]:
    try:
        return [float(x) for x in os.getloadavg()]
    except OSError:  # not available on this platform
        return [0.0, 0.0, 0.0]


def machine() -> dict:
    return {"cpu": cpu_name(), "cores": usable_cores(), "cpu_count": int(os.cpu_count() or 1),
            "lp_num_threads": os.environ.get("LP_NUM_THREADS"),
            "platform": platform.platform(), "python": platform.python_version(),
            "numpy": np.__version__}


def command_line(args) -> str:
    return " ".join(["shadelab", "bench", *(["--quick"] if args.quick else []),
                     "--out", str(args.out), *(["--json"] if args.json else []),
                     *(["--readme", str(args.readme)] if args.readme else [])])


def output_folder(path) -> Path:
    """The report is written into a temporary sibling of the --out folder and renamed into
    place at the end (app/io.py publish_folder): a failed, interrupted or out-of-space run
    leaves no partial report, and an existing report stays whole until the new one is."""
    return staging_folder(path, "report folder")


def settings(plan, meshes_dir) -> dict:
    return {"plan": plan.name, "sizes": [list(s) for s in plan.sizes],
            "breadth_size": list(plan.breadth_size), "shininess": list(plan.shininess),
            "placements": list(plan.placements), "primary_placement": PRIMARY_PLACEMENT,
            "primary_shininess": PRIMARY_SHININESS,
            "surfaces": {s.name: {"parameter": s.parameter, "values": list(s.values)}
                         for s in plan.surfaces},
            "timing": {"warmup": plan.warmup, "repeats": plan.repeats, "passes": plan.passes,
                       "schedules": plan.schedules, "seed": plan.seed,
                       "confidence": CONFIDENCE, "bootstrap_resamples": BOOTSTRAP_RESAMPLES},
            "highlight_fraction": HIGHLIGHT_FRACTION, "percentile": PERCENTILE,
            "budgets_lsb": list(BUDGETS_LSB), "mach_sigma_deg": MACH_SIGMA_DEG,
            "temporal_steps": plan.temporal_steps,
            "meshes_dir": None if meshes_dir is None else str(meshes_dir)}


def bench_main(args) -> int:
    started_utc = datetime.now(UTC).isoformat(timespec="seconds")
    started = time.perf_counter()
    if args.readme and args.quick:
        raise ShadelabError("--readme takes the full run's answer; run it without --quick")
    readme = check_readme(args.readme) if args.readme else None
    staging = output_folder(args.out)
    try:
        return _bench(args, staging, readme, started_utc, started)
    finally:
        discard_folder(staging)  # a failed run's files; nothing once the report is published


def _bench(args, out: Path, readme: Path | None, started_utc: str, started: float) -> int:
    load_before = load_average()
    plan = QUICK if args.quick else FULL
    from app.gpu.engine import GLEngine

    engine = GLEngine()
    meshes_dir = default_meshes_dir()
    runner = Runner(plan, engine, MeshCache(), mesh_files(plan, meshes_dir))
    work = runner.build()
    results = runner.results
    written: list[str] = []
    for name, cost, draw in figures.jobs(runner):
        work.add(cost, f"figure {name}", lambda d=draw: written.append(d(out).name), "figures")
    with progress_bar() as progress:
        work.run(progress)
    results.update(
        schema_version=2, command=command_line(args), quick=bool(args.quick),
        started_utc=started_utc, machine=machine(),
        load={"before": load_before, "after": load_average()},
        gl={"renderer": engine.renderer_string,
            "timing": "wall" if is_software(engine.renderer_string) else "gpu-timer"},
        settings=settings(plan, meshes_dir))
    results["files"] = [*written, "report.md", "results.json"]
    results["phases_s"] = dict(work.seconds)
    results["duration_s"] = time.perf_counter() - started
    problems = validate(results)
    if problems:  # a bug in the bench, not bad input: fail loudly, write nothing more
        raise RuntimeError("results.json does not match its schema: " + "; ".join(problems[:5]))
    text = json.dumps(results, indent=1, allow_nan=False)
    atomic_write(out / "results.json", lambda f: f.write(text.encode("utf-8")))
    report = render_report(results)
    atomic_write(out / "report.md", lambda f: f.write(report.encode("utf-8")))
    out = publish_folder(out, args.out)
    if readme is not None:
        update_readme(readme, results, out / "headline.png")
    if args.json:
        sys.stdout.write(text + "\n")
    print(f"shadelab bench: wrote {out / 'report.md'}, results.json and {len(written)} figures "
          f"in {results['duration_s']:.1f} s"
          + (f"; updated {readme}" if readme is not None else ""), file=sys.stderr)
    return 0
