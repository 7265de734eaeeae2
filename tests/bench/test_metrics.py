"""Error statistics, the budget answer, the Pareto front and the results-schema checker, on
hand-made inputs with known answers."""

from __future__ import annotations

import copy

import numpy as np

from app.bench.answer import answers, pareto_front
from app.bench.metrics import HIGHLIGHT_FRACTION, error_stats
from app.bench.schema import validate
from app.bench.truth import TruthImage
from app.frame import Frame, to_unorm8
from app.shading import CLASSIC


def _truth(color, covered, specular):
    nan = np.full((*covered.shape, 3), np.nan)
    return TruthImage(color, covered, specular, nan, nan)


def _frame(color, face):
    color32 = color.astype(np.float32)
    return Frame(color=color32, depth=np.ones(face.shape, np.float32), face=face,
                 color8=to_unorm8(color32), mode="phong", engine="test")


def test_error_stats_on_a_known_difference():
    h, w = 10, 10
    covered = np.zeros((h, w), bool)
    covered[2:8, 2:8] = True  # 36 truth pixels
    truth_color = np.where(covered[..., None], 0.5, 0.0) * np.ones(3)
    specular = np.where(covered, 0.01, 0.0)
    specular[4, 4] = 1.0  # the highlight: one pixel at the peak
    face = np.where(covered, 0, -1).astype(np.int32)
    face[2, 2] = -1  # one truth pixel the GPU misses
    face[0, 0] = 0  # one GPU pixel off the true surface
    gpu = truth_color.copy()
    gpu[4, 4, 1] += 10 / 255  # 10 LSB on the highlight pixel, one channel
    stats = error_stats(_frame(gpu, face), _truth(truth_color, covered, specular))
    assert stats["compared_pixels"] == 35
    assert stats["silhouette_pixels"] == 2
    assert stats["highlight_pixels"] == 1  # 0.01 < HIGHLIGHT_FRACTION of the peak
    assert HIGHLIGHT_FRACTION > 0.01
    assert stats["lsb"]["max"] == 10 and stats["highlight_lsb"]["max"] == 10
    assert stats["lsb"]["p99"] > 0  # the 99th percentile of 35 pixels reaches the outlier
    np.testing.assert_allclose(stats["float"]["max"], 10 / 255, rtol=1e-6)
    # RMS over channels: one channel of 35 x 3 differs by 10/255
    np.testing.assert_allclose(stats["float"]["rms"], np.sqrt((10 / 255) ** 2 / 105),
                               rtol=1e-6)


def test_pareto_front_keeps_only_undominated_points():
    points = [(1.0, 10.0), (2.0, 5.0), (2.5, 7.0), (3.0, 1.0), (4.0, 1.0), (0.5, 20.0)]
    assert pareto_front(points) == [5, 0, 1, 3]


def _record(mode, faces, ms, p99, maximum=None):
    return {"surface": "sphere", "size": [64, 64], "mode": mode, "faces": faces,
            "parameter": {"subdivisions": faces}, "time_ms": {"median": ms},
            "error": {"lsb": {"p99": p99, "max": p99 if maximum is None else maximum}}}


def test_answer_is_the_cheapest_configuration_meeting_each_budget():
    sweeps = [_record("flat", 1, 1.0, 30), _record("flat", 2, 5.0, 10),
              _record("gouraud", 1, 1.2, 12), _record("gouraud", 2, 4.0, 3),
              _record("phong", 1, 2.0, 4), _record("phong", 2, 8.0, 1)]
    by_budget = {a["budget_lsb"]: a for a in answers(sweeps) if a["criterion"] == "p99"}
    assert by_budget[16]["best"]["mode"] == "gouraud"  # 1.2 ms beats phong's 2.0
    assert by_budget[4]["best"]["mode"] == "phong" and by_budget[4]["best"]["time_ms"] == 2.0
    assert by_budget[4]["per_mode"]["flat"] is None
    assert by_budget[1]["best"]["faces"] == 2 and by_budget[1]["best"]["mode"] == "phong"


def _minimal_results():
    timing = {"median": 1.0, "min": 0.9, "max": 1.2, "wall_median": 1.0, "source": "wall",
              "repeats": 3}
    summary = {"rms": 0.1, "max": 0.2, "p99": 0.15}
    error = {"compared_pixels": 10, "highlight_pixels": 2, "silhouette_pixels": 1,
             "silhouette_fraction": 0.1, "float": summary, "lsb": summary,
             "highlight_float": summary, "highlight_lsb": summary}
    per_profile = {"truth": 0.1, **dict.fromkeys(CLASSIC, 0.2)}
    return {
        "schema_version": 1, "command": "shadelab bench --quick --out x", "quick": True,
        "started_utc": "2026-01-01T00:00:00+00:00", "duration_s": 1.0,
        "machine": {"cpu": "x", "cores": 2, "platform": "p", "python": "3.11", "numpy": "2"},
        "gl": {"renderer": "llvmpipe", "timing": "wall"},
        "settings": {"plan": "quick", "sizes": [[8, 8]], "warmup": 1, "repeats": 3, "passes": 1,
                     "highlight_fraction": 0.1, "percentile": 99.0, "budgets_lsb": [1, 4, 16],
                     "meshes_dir": None},
        "truth": [{"case": "sphere", "kind": "analytic", "size": [8, 8], "covered_pixels": 30,
                   "seconds": 0.1}],
        "sweeps": [{"surface": "sphere", "mesh": "builtin:icosphere", "parameter":
                    {"subdivisions": 1}, "faces": 80, "vertices": 80, "buffer_bytes": 100,
                    "normal_source": "angle", "vertex_normal_error_deg": 0.0, "size": [8, 8],
                    "mode": "flat", "time_ms": timing, "error": error}],
        "programs": [], "specular_forms": [], "meshes": [],
        "mach_bands": {"faces": 80, "row": 3, "edge_crossings": 2, "max_step": per_profile,
                       "max_slope_jump": per_profile},
        "answers": [{"surface": "sphere", "size": [8, 8], "criterion": "p99", "budget_lsb": 1,
                     "best": None, "per_mode": dict.fromkeys(CLASSIC)}],
        "files": ["report.md"],
    }


def test_schema_accepts_valid_results_and_names_each_violation():
    good = _minimal_results()
    assert validate(good) == []
    bad = copy.deepcopy(good)
    bad["sweeps"][0]["time_ms"]["median"] = float("nan")
    bad["sweeps"][0]["mode"] = "wireframe"
    del bad["machine"]["cores"]
    bad["extra"] = 1
    problems = validate(bad)
    assert any("$.sweeps[0].time_ms.median: not a finite" in p for p in problems)
    assert any("$.sweeps[0].mode: 'wireframe' not one of" in p for p in problems)
    assert any("$.machine: missing required key 'cores'" in p for p in problems)
    assert any("unexpected key 'extra'" in p for p in problems)
