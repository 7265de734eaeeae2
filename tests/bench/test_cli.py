"""`shadelab bench --quick` through the CLI, as CI runs it: every file, finite numbers, a
results.json that validates against the documented schema (docs/bench-schema.md), answers
that meet their budgets, and the refusals."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from datetime import UTC, datetime

import pytest
from PIL import Image

from app.bench.answer import answers as answers_of
from app.bench.answer import meets
from app.bench.readme import END, START, check_readme, update_readme
from app.bench.schema import validate
from app.errors import ShadelabError
from app.shading import CLASSIC
from tests.paths import REPO

QUICK_LIMIT_S = 240  # --quick is documented to take under a minute on 2 cores: 4x is a hang
FIGURES = {"headline.png", "error_vs_time.png", "convergence.png", "mach_bands.png",
           "temporal.png", "cost_model.png", "heatmaps_sphere.png", "heatmaps_ellipsoid.png",
           "heatmaps_torus.png"}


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
    launched = datetime.now(UTC)
    result = subprocess.run([sys.executable, "-m", "app", "bench", "--quick", "--out", str(out),
                             "--json"], cwd=REPO, capture_output=True, text=True,
                            timeout=QUICK_LIMIT_S)
    assert result.returncode == 0, result.stderr[-2000:]
    results = json.loads((out / "results.json").read_text())
    return out, result, results, launched


def test_quick_bench_writes_every_file(quick_run):
    out, _, results, _ = quick_run
    assert FIGURES | {"report.md", "results.json"} <= set(results["files"])
    for name in results["files"]:
        assert (out / name).stat().st_size > 0, name
        if name.endswith(".png"):
            with Image.open(out / name) as image:
                assert image.format == "PNG" and min(image.size) > 100
    assert not list(out.glob(".*.tmp")), "a temporary file was left behind"


def test_quick_results_validate_and_are_finite(quick_run):
    _, run, results, _ = quick_run
    assert validate(results) == []
    assert json.loads(run.stdout) == results  # --json prints the same document
    numbers = list(_numbers(results))
    assert numbers and all(math.isfinite(x) for x in numbers)
    assert {r["mode"] for r in results["sweeps"]} == set(CLASSIC)
    assert {r["surface"] for r in results["sweeps"]} == {"sphere", "ellipsoid", "torus"}
    assert {r["normals"] for r in results["sweeps"]} == {"computed", "exact"}
    assert {r["shininess"] for r in results["sweeps"]} == {8.0, 64.0, 512.0}
    assert {r["placement"] for r in results["sweeps"]} == {"key", "rim"}
    assert all(t["time_ms"]["draw"]["median"] > 0 for t in results["timings"])
    assert len(results["timings"][0]["time_ms"]["schedules"]) == 2


def test_every_answer_meets_its_budget_and_no_cheaper_one_is_missed(quick_run):
    _, _, results, _ = quick_run
    sweeps = [r for r in results["sweeps"] if r["normals"] == "computed"]
    assert results["answers"]
    for item in results["answers"]:
        budget = item["budget_lsb"]
        for choice in [item["best"], *item["ties"], *item["per_mode"].values()]:
            if choice is None:
                continue
            if item["criterion"] == "strict":  # both halves of the criterion
                assert choice["union_p99_lsb"] <= budget
                assert choice["highlight_p99_lsb"] <= budget
            else:
                assert choice["surface_p99_lsb"] <= budget
        group = [r for r in sweeps if (r["surface"], r["placement"], r["shininess"],
                                       r["size"]) == (item["surface"], item["placement"],
                                                      item["shininess"], item["size"])]
        meeting = [r for r in group if meets(r["error"], budget, item["criterion"])]
        assert (item["best"] is None) == (not meeting)
    # recomputing the answers from the stored records gives the stored answers
    timings = {(t["surface"], tuple(t["size"]), next(iter(t["parameter"].values())),
                t["mode"]): t["time_ms"] for t in results["timings"]}
    assert answers_of(results["sweeps"], timings, 2) == results["answers"]


def test_started_utc_is_the_start_and_the_machine_is_recorded(quick_run):
    _, _, results, launched = quick_run
    started = datetime.fromisoformat(results["started_utc"])
    assert -2 <= (started - launched).total_seconds() <= 15  # interpreter start, imports
    assert results["duration_s"] > 0
    machine = results["machine"]
    assert machine["cores"] >= 1 and "lp_num_threads" in machine
    assert len(results["load"]["before"]) == len(results["load"]["after"]) == 3
    assert results["repeatability"]["strict"]["answers"] > 0


def test_quick_report_states_machine_renderer_command_and_answer(quick_run):
    out, _, results, _ = quick_run
    report = (out / "report.md").read_text()
    assert f"`{results['command']}`" in report
    assert results["gl"]["renderer"] in report and "usable cores" in report
    assert "No hardware GPU" in report and "LP_NUM_THREADS" in report
    answer = report.split("\n## The answer\n", 1)[1].split("\n## ", 1)[0]
    for budget in (1, 4, 16):
        assert f", {budget} LSB:" in answer
    assert "Repeatability:" in answer
    if any(a["ties"] for a in results["answers"] if a["criterion"] == "strict"):
        assert "tie" in report
    for name in results["files"]:
        if name.endswith(".png"):
            assert f"({name})" in report, name


def test_readme_section_is_regenerated_from_the_results(quick_run, tmp_path):
    out, _, results, _ = quick_run
    (tmp_path / "docs").mkdir()
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\nbefore\n{START}\nold answer\n{END}\nafter\n")
    update_readme(check_readme(readme), results, out / "headline.png")
    text = readme.read_text()
    assert text.startswith("# title\n\nbefore\n") and text.endswith(f"{END}\nafter\n")
    assert "old answer" not in text and results["started_utc"] in text
    assert results["gl"]["renderer"] in text and "No hardware GPU" in text
    assert (tmp_path / "docs" / "bench-headline.png").read_bytes() == (
        out / "headline.png").read_bytes()
    update_readme(readme, results, out / "headline.png")
    assert readme.read_text() == text  # regenerating is idempotent


def test_a_readme_without_its_markers_is_refused(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    with pytest.raises(ShadelabError, match="needs exactly one answer section"):
        check_readme(readme)
    with pytest.raises(ShadelabError, match="no such README"):
        check_readme(tmp_path / "absent.md")


def _bench(*args):
    return subprocess.run([sys.executable, "-m", "app", "bench", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=60)


def test_bench_refuses_an_output_path_that_is_a_file(tmp_path):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    result = _bench("--quick", "--out", str(target))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"shadelab: error: {target}: exists and is not a folder"]
    assert target.read_text() == "not a folder"


def test_bench_refuses_a_bad_readme_before_any_work(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    result = _bench("--out", str(tmp_path / "out"), "--readme", str(readme))
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"shadelab: error: {readme}: needs exactly one answer section")
    assert not (tmp_path / "out").exists() and readme.read_text() == "# no markers\n"
    result = _bench("--quick", "--out", str(tmp_path / "out"), "--readme", str(readme))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "shadelab: error: --readme takes the full run's answer; run it without --quick"]
