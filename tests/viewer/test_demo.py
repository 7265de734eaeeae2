"""`shadelab demo` without a display writes the default scene's triptych and says where."""

from __future__ import annotations

import numpy as np
from PIL import Image

from app.shading import CLASSIC
from tests.cli_util import run_cli


def test_demo_without_a_display_writes_the_triptych(tmp_path):
    result = run_cli("demo", "-o", tmp_path / "demo.png", env={"DISPLAY": "",
                                                                "WAYLAND_DISPLAY": ""})
    assert result.returncode == 0, result.stderr
    assert "no display" in result.stderr and str(tmp_path / "demo.png") in result.stderr
    image = Image.open(tmp_path / "demo.png")
    assert image.text["mode"] == ",".join(CLASSIC)
    assert image.width == len(CLASSIC) * 960


def test_demo_falls_back_when_the_display_cannot_be_opened(tmp_path):
    result = run_cli("demo", "-o", tmp_path / "demo.png", env={"DISPLAY": ":987654"},
                     timeout=120)
    assert result.returncode == 0, result.stderr
    assert "the viewer could not start" in result.stderr
    assert np.asarray(Image.open(tmp_path / "demo.png")).shape[1] == len(CLASSIC) * 960
