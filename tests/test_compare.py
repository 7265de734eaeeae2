"""``shadelab compare``: the table, --json, --out heat maps, --mode, exit statuses.

Agreement runs the real CLI in a subprocess. Failure (exit 1) is made honestly: in-process,
the reference engine's output is perturbed after it renders, by an amount each check must see,
and app.cli.main must report exactly that failure.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from app.compare import FACE_MISMATCH_MIN, MAX_LSB
from app.reference.render import ReferenceEngine
from app.shading import MODE_NAMES
from tests.cli_util import REPO, assert_clean_error, run_cli

pytestmark = pytest.mark.gl

SIZE = "192x108"  # the default scene's 16:9, small enough for a quick run
SPHERE = REPO / "assets" / "scenes" / "sphere.toml"
RESULT_FIELDS = {"mode", "covered", "covered_reference", "face_mismatch", "agreeing",
                 "max_error", "rms_error", "p999_error", "over_tolerance", "worst_ratio",
                 "equal8_share", "unequal8", "unexplained8", "max_lsb", "nonfinite_gl",
                 "nonfinite_reference", "depth_max_error", "failures"}


def test_table_on_the_default_scene_agrees_and_exits_0():
    result = run_cli("compare", "--size", SIZE)
    assert result.returncode == 0, result.stderr
    header, columns, *rows = result.stdout.strip().splitlines()
    assert "default.toml" in header and "192x108" in header and "GL: " in header
    assert columns.split()[:2] == ["mode", "covered"]
    assert [row.split()[0] for row in rows] == list(MODE_NAMES)
    for row in rows:
        assert row.split()[-1] == "ok", row
        assert int(row.split()[1]) > 1000  # covered pixels: the comparison saw the objects
    assert result.stderr == ""


def test_json_has_the_documented_fields(tmp_path):
    result = run_cli("compare", SPHERE, "--size", "128x128", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["ok"] is True
    assert report["scene"].endswith("sphere.toml") and report["size"] == [128, 128]
    assert report["renderer"]  # the GL_RENDERER and GL_VERSION strings
    assert {"attribute_abs", "eval_abs", "equal8_share", "max_lsb"} <= set(report["tolerances"])
    assert [r["mode"] for r in report["results"]] == list(MODE_NAMES)
    for r in report["results"]:
        assert set(r) == RESULT_FIELDS
        assert r["failures"] == [] and r["covered"] == r["covered_reference"] > 1000
        assert r["face_mismatch"] == 0 and r["max_lsb"] <= MAX_LSB
        assert 0 <= r["rms_error"] <= r["p999_error"] <= r["max_error"] < 1e-3


def test_out_writes_one_heat_map_per_mode(tmp_path):
    out = tmp_path / "maps" / "nested"  # created, parents included
    result = run_cli("compare", SPHERE, "--size", "96x64", "--out", out)
    assert result.returncode == 0, result.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(f"{mode}-error.png" for mode in MODE_NAMES)
    for name in names:
        image = np.asarray(Image.open(out / name))
        assert image.shape == (64, 96, 3)
        assert len(np.unique(image.reshape(-1, 3), axis=0)) > 2  # background plus errors


@pytest.mark.parametrize("make", ["three_materials_obj", "materials_gltf", "painted_obj"])
def test_compare_passes_on_files_with_materials_and_vertex_colours(tmp_path, make):
    """`shadelab compare` as a user runs it: every method agrees, face ids equal."""
    import tests.material_files as files

    path = getattr(files, make)(tmp_path)
    result = run_cli("compare", path, "--size", "160x120", "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    report = json.loads(result.stdout)
    assert report["ok"] is True
    assert [r["mode"] for r in report["results"]] == list(MODE_NAMES)
    assert all(r["failures"] == [] and r["face_mismatch"] == 0 and r["covered"] > 1000
               for r in report["results"])


def test_the_specular_model_option_is_compared_too():
    result = run_cli("compare", SPHERE, "--size", "96x64", "--mode", "phong",
                     "--specular-model", "blinn", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["ok"] and [r["mode"] for r in report["results"]] == ["phong"]


def test_mode_single_compares_one_mode():
    result = run_cli("compare", SPHERE, "--size", "96x64", "--mode", "gouraud", "--json")
    assert result.returncode == 0, result.stderr
    assert [r["mode"] for r in json.loads(result.stdout)["results"]] == ["gouraud"]


@pytest.mark.parametrize("args, fragments", [
    (["compare", "missing.toml"], ["missing.toml", "no such file"]),
    (["compare", "--size", "0x4"], ["--size"]),
    (["compare", "--mode", "wire"], ["--mode", "wire"]),
    (["compare", "builtin:nosuchshape"], ["nosuchshape"]),
])
def test_bad_input_is_one_clean_line(args, fragments):
    assert_clean_error(run_cli(*args), *fragments)


def test_out_that_is_a_file_is_one_clean_line(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("not a folder")
    assert_clean_error(run_cli("compare", "--out", taken), "--out", "taken")
    assert taken.read_text() == "not a folder"


# ---------------------------------------------------------------------------- exit 1, in-process

def _perturbed_reference(monkeypatch, perturb):
    """Make ReferenceEngine.render apply perturb(frame) to what it returns."""
    original = ReferenceEngine.render

    def render(self, prepared, uniforms, mode):
        frame = original(self, prepared, uniforms, mode)
        perturb(frame)
        return frame

    monkeypatch.setattr(ReferenceEngine, "render", render)


def _first_covered(frame):
    ys, xs = np.nonzero(frame.face >= 0)
    return ys[len(ys) // 2], xs[len(xs) // 2]


def _compare_in_process(capsys, *args):
    from app.cli import main

    status = main(["compare", str(SPHERE), "--size", "128x128", *map(str, args)])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_one_pixel_off_by_a_hundredth_fails_with_exit_1(egl_ctx, monkeypatch, capsys, tmp_path):
    def perturb(frame):
        y, x = _first_covered(frame)
        frame.color[y, x, 1] += np.float32(0.01)  # float only: the 8-bit image is untouched

    _perturbed_reference(monkeypatch, perturb)
    status, out, err = _compare_in_process(capsys, "--mode", "flat", "--out", tmp_path)
    assert status == 1
    assert "1 pixels beyond the colour tolerance" in out and "FAIL" in out
    assert err.strip() == "shadelab: compare: tolerances exceeded"
    heat = np.asarray(Image.open(tmp_path / "flat-error.png")).astype(int)
    # the perturbed pixel is the brightest: log10(0.01) is past the top of the scale
    assert (heat.sum(axis=-1) == heat.sum(axis=-1).max()).sum() == 1


def test_two_lsb_in_8_bit_fails(egl_ctx, monkeypatch, capsys):
    def perturb(frame):
        y, x = _first_covered(frame)
        frame.color8[y, x, 0] = np.uint8(frame.color8[y, x, 0] ^ 2)  # 2 LSB away

    _perturbed_reference(monkeypatch, perturb)
    # flat: its colour tolerance (float32 evaluation only) is far below half an LSB, so no
    # rounding boundary can explain the difference either
    status, out, _ = _compare_in_process(capsys, "--mode", "flat", "--json")
    report = json.loads(out)
    assert status == 1 and report["ok"] is False
    (failures,) = [r["failures"] for r in report["results"]]
    assert any("8-bit difference of 2 LSB" in f for f in failures), failures
    assert any("no rounding boundary" in f for f in failures), failures


def test_face_ids_off_on_more_than_the_allowance_fail(egl_ctx, monkeypatch, capsys):
    def perturb(frame):
        covered = np.nonzero((frame.face >= 0).ravel())[0][:FACE_MISMATCH_MIN + 1]
        frame.face.ravel()[covered] += 1

    _perturbed_reference(monkeypatch, perturb)
    status, out, _ = _compare_in_process(capsys, "--mode", "gouraud")
    assert status == 1
    assert f"{FACE_MISMATCH_MIN + 1} face-id mismatches (allowed {FACE_MISMATCH_MIN})" in out


def test_a_handful_of_face_mismatches_is_tolerated(egl_ctx, monkeypatch, capsys):
    # What clipped edges and depth ties produce (and another driver's tie rule may): passes.
    def perturb(frame):
        covered = np.nonzero((frame.face >= 0).ravel())[0][:3]
        frame.face.ravel()[covered] += 1

    _perturbed_reference(monkeypatch, perturb)
    status, out, _ = _compare_in_process(capsys, "--mode", "gouraud")
    assert status == 0, out
