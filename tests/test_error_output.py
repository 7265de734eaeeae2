"""`shadelab render --error-map`: the heat map (PNG) and the signed errors (NPZ) against the
best truth, their numbers, and the requests it refuses (one line, exit status 2)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from app import api
from app.cli import main as cli_main
from app.heatmap import heat_map
from app.shading import CLASSIC, MODES
from app.truth.analytic import cast
from app.truth.metrics import error_stats
from app.uniforms import frame_uniforms
from tests.cli_util import assert_clean_error, run_cli

TORUS = "builtin:torus?major=1&minor=0.35&sections=16&tube_sections=8"
SIZE = (144, 108)


def test_npz_holds_the_signed_errors_against_the_analytic_truth(tmp_path):
    out = tmp_path / "torus.npz"
    assert cli_main(["render", TORUS, "-o", str(out), "--mode", "gouraud", "--size",
                     "{}x{}".format(*SIZE), "--error-map"]) == 0
    data = np.load(out)
    prepared = api.prepare(api.load(TORUS))
    frame = api.render(prepared, "gouraud", SIZE)
    truth = cast(prepared, frame_uniforms(prepared, size=SIZE))
    union = data["union"]
    assert np.array_equal(union, (frame.face >= 0) | truth.covered)
    assert np.isfinite(data["error"][union]).all() and np.isnan(data["error"][~union]).all()
    channels = frame.color.astype(np.float64) - truth.color
    # float32 storage of a float64 difference: relative rounding 6e-8 of values below ~2
    assert np.allclose(data["error_channels"][union], channels[union], rtol=0, atol=2e-7)
    largest = np.take_along_axis(channels, np.abs(channels).argmax(axis=2)[..., None],
                                 axis=2)[..., 0]
    assert np.allclose(data["error"][union], largest[union], rtol=0, atol=2e-7)
    lsb = frame.color8.astype(np.int16) - truth.color8.astype(np.int16)
    assert np.array_equal(np.abs(data["error_lsb"][union]), np.abs(lsb).max(axis=2)[union])
    (stats,) = json.loads(str(data["stats"]))
    assert stats == json.loads(json.dumps(error_stats(frame, truth)))
    assert list(data["modes"]) == ["gouraud"]  # as render writes them, one per panel
    assert json.loads(str(data["metadata"]))["truth"] == "truth: analytic"


def test_png_is_the_heat_map_of_the_8_bit_error(tmp_path):
    out = tmp_path / "torus.png"
    assert cli_main(["render", TORUS, "-o", str(out), "--mode", "flat", "--size",
                     "{}x{}".format(*SIZE), "--error-map"]) == 0
    with Image.open(out) as image:
        pixels, text = np.asarray(image.convert("RGB")), dict(image.text)
    npz = tmp_path / "torus.npz"
    assert cli_main(["render", TORUS, "-o", str(npz), "--mode", "flat", "--size",
                     "{}x{}".format(*SIZE), "--error-map"]) == 0
    (summary,) = json.loads(text["error_map"])
    assert summary["mode"] == "flat" and summary["truth"] == "truth: analytic"
    caption = (f"{MODES['flat'].label} − truth", "truth: analytic")  # drawn into its corner
    assert np.array_equal(pixels, heat_map(np.load(npz)["error_lsb"].astype(np.float64),
                                           caption))
    assert text["mode"] == "flat" and text["size"] == "{}x{}".format(*SIZE)


def test_all_methods_side_by_side_each_with_its_numbers(tmp_path):
    out = tmp_path / "all.png"
    result = run_cli("render", TORUS, "-o", out, "--mode", "all", "--size",
                     "{}x{}".format(*SIZE), "--error-map")
    assert result.returncode == 0, result.stderr
    assert "error map against truth: analytic" in result.stderr
    with Image.open(out) as image:
        assert image.size[0] == len(CLASSIC) * SIZE[0] and image.size[1] > SIZE[1]
        summaries = json.loads(image.text["error_map"])
    assert [s["mode"] for s in summaries] == list(CLASSIC)


@pytest.mark.parametrize(("extra", "fragments"), [
    (["-o", "x.npy"], ["x.npy", "--error-map writes .png", "not .npy"]),
    (["-o", "x.png", "--samples", "4"], ["leave out --samples"]),
    (["--out-dir", "maps"], ["--error-map writes one file"]),
])
def test_what_an_error_map_cannot_be_is_refused_before_any_work(tmp_path, extra, fragments):
    result = run_cli("render", TORUS, "--error-map", *extra, cwd=tmp_path)
    assert_clean_error(result, *fragments)
    assert list(tmp_path.iterdir()) == []
