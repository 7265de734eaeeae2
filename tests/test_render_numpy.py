"""`shadelab render --engine numpy`: the same kinds of files as gl, and the same image.

The PNG comparison is over the whole image: background channels are equal by construction
(both clear to the same colour), surface channels may differ by 1 LSB only where GL's float32
error crosses a rounding boundary (tests/reference/test_pipeline_vs_gl.py): at least 99.99 %
equal and none more than 1 LSB apart.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from app.shading import CLASSIC, MODE_NAMES
from tests.cli_util import REPO, run_cli

pytestmark = pytest.mark.gl

SCENE = REPO / "assets" / "scenes" / "default.toml"
SIZE = "320x180"  # 172,800 channels: 0.01 % is 17 of them


def _render(tmp_path, engine, name, *extra):
    out = tmp_path / engine / name
    out.parent.mkdir(exist_ok=True)
    result = run_cli("render", SCENE, "-o", out, "--size", SIZE, "--engine", engine, *extra)
    assert result.returncode == 0, result.stderr
    assert result.stderr.rstrip().endswith(f", {engine})")  # "wrote OUT (WxH, modes, engine)"
    return out


def _assert_8bit_close(gl_image: np.ndarray, numpy_image: np.ndarray) -> None:
    assert gl_image.shape == numpy_image.shape and gl_image.dtype == numpy_image.dtype == np.uint8
    difference = np.abs(gl_image.astype(np.int16) - numpy_image.astype(np.int16))
    assert difference.max() <= 1, f"{difference.max()} LSB apart"
    assert np.mean(difference == 0) >= 0.9999, f"{np.count_nonzero(difference)} unequal"


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_numpy_png_is_within_one_lsb_of_the_gl_png(tmp_path, mode):
    gl_png = Image.open(_render(tmp_path, "gl", "out.png", "--mode", mode))
    numpy_png = Image.open(_render(tmp_path, "numpy", "out.png", "--mode", mode))
    assert numpy_png.size == gl_png.size == (320, 180) and numpy_png.mode == gl_png.mode == "RGB"
    assert set(numpy_png.text) == set(gl_png.text)
    assert numpy_png.text["engine"] == "numpy" and gl_png.text["engine"] == "gl"
    assert numpy_png.text["renderer"] == "shadelab NumPy reference"
    for key in ("mode", "scene", "size", "camera", "material", "lights", "options"):
        assert numpy_png.text[key] == gl_png.text[key], key
    gl_image, numpy_image = np.asarray(gl_png), np.asarray(numpy_png)
    assert len(np.unique(gl_image.reshape(-1, 3), axis=0)) > 20  # lit facets, not a blank
    _assert_8bit_close(gl_image, numpy_image)


def test_numpy_triptych_is_the_gl_triptych(tmp_path):
    gl_image = np.asarray(Image.open(_render(tmp_path, "gl", "all.png", "--mode", "all")))
    numpy_image = np.asarray(Image.open(_render(tmp_path, "numpy", "all.png", "--mode", "all")))
    assert gl_image.shape[1] == 3 * 320
    _assert_8bit_close(gl_image, numpy_image)  # the label bars are the same pixels


def test_numpy_npz_has_the_same_arrays_as_gl(tmp_path):
    gl_npz = np.load(_render(tmp_path, "gl", "out.npz", "--mode", "all"))
    numpy_npz = np.load(_render(tmp_path, "numpy", "out.npz", "--mode", "all"))
    assert set(numpy_npz.files) == set(gl_npz.files) == {"color", "depth", "face", "modes",
                                                         "specular_models", "metadata"}
    for name in ("color", "depth", "face"):
        assert numpy_npz[name].shape == gl_npz[name].shape, name
        assert numpy_npz[name].dtype == gl_npz[name].dtype, name
    assert list(numpy_npz["modes"]) == list(gl_npz["modes"]) == list(CLASSIC)
    assert json.loads(str(numpy_npz["metadata"]))["engine"] == "numpy"
    # the default scene has no clipped or tied triangles: the same triangle on every pixel
    np.testing.assert_array_equal(numpy_npz["face"], gl_npz["face"])
    assert np.abs(numpy_npz["color"] - gl_npz["color"]).max() < 1e-3  # the suite bounds it
    assert np.abs(numpy_npz["depth"] - gl_npz["depth"]).max() < 2e-5  # tests/reference


def test_numpy_npy_is_the_colour_alone(tmp_path):
    gl_npy = np.load(_render(tmp_path, "gl", "out.npy", "--mode", "phong"))
    numpy_npy = np.load(_render(tmp_path, "numpy", "out.npy", "--mode", "phong"))
    assert numpy_npy.shape == gl_npy.shape == (180, 320, 3)
    assert numpy_npy.dtype == gl_npy.dtype == np.float32
