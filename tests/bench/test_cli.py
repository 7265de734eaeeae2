"""`shadelab bench --quick` through the CLI, as CI runs it: every file, finite numbers, and a
results.json that validates against the documented schema (docs/bench-schema.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
from PIL import Image

from app.bench.schema import validate
from app.shading import CLASSIC
from tests.paths import REPO

QUICK_LIMIT_S = 240  # the brief's budget is 2 minutes on 2 cores; twice that is a hang


def _numbers(value):
    if isinstance(value, dict):
        for item in value.values():
            yield from _numbers(item)
    elif isinstance(value, list):
        for item in value:
            yield from _numbers(item)
    elif isinstance(value, int | float) and not isinstance(value, bool):
        yield value


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, _session_ctx):
    out = tmp_path_factory.mktemp("bench") / "out"
    result = subprocess.run([sys.executable, "-m", "app", "bench", "--quick", "--out", str(out),
                             "--json"], cwd=REPO, capture_output=True, text=True,
                            timeout=QUICK_LIMIT_S)
    assert result.returncode == 0, result.stderr[-2000:]
    return out, result


def test_quick_bench_writes_every_file(quick_run):
    out, _ = quick_run
    results = json.loads((out / "results.json").read_text())
    expected = {"report.md", "results.json", "headline.png", "error_vs_time.png",
                "error_vs_faces.png", "heatmaps_sphere.png", "heatmaps_torus.png",
                "mach_bands.png"}
    assert expected <= set(results["files"])
    for name in results["files"]:
        assert (out / name).stat().st_size > 0, name
        if name.endswith(".png"):
            with Image.open(out / name) as image:
                assert image.format == "PNG" and min(image.size) > 100
    assert not list(out.glob(".*.tmp")), "a temporary file was left behind"


def test_quick_results_validate_and_are_finite(quick_run):
    out, run = quick_run
    results = json.loads((out / "results.json").read_text())
    assert validate(results) == []
    assert json.loads(run.stdout) == results  # --json prints the same document
    numbers = list(_numbers(results))
    assert numbers and all(math.isfinite(x) for x in numbers)
    modes = {r["mode"] for r in results["sweeps"]}
    sizes = {tuple(r["size"]) for r in results["sweeps"]}
    assert modes == set(CLASSIC) and len(sizes) >= 2
    assert {r["surface"] for r in results["sweeps"]} == {"sphere", "torus"}
    assert all(r["time_ms"]["median"] > 0 for r in results["sweeps"])


def test_quick_report_states_machine_renderer_command_and_answer(quick_run):
    out, _ = quick_run
    results = json.loads((out / "results.json").read_text())
    report = (out / "report.md").read_text()
    assert f"`{results['command']}`" in report
    assert results["gl"]["renderer"] in report and "cores" in report
    answer = report.split("\n## The answer\n", 1)[1]
    assert "\n## " not in answer  # the report ends with the answer
    for budget in (1, 4, 16):
        assert f", {budget} LSB:" in answer
    for name in results["files"]:
        if name.endswith(".png"):
            assert f"({name})" in report, name


def test_bench_refuses_an_output_path_that_is_a_file(tmp_path):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    result = subprocess.run([sys.executable, "-m", "app", "bench", "--quick", "--out",
                             str(target)], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"shadelab: error: {target}: exists and is not a folder"]
    assert target.read_text() == "not a folder"
