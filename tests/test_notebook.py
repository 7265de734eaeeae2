"""The example notebook (docs/notebook.ipynb) executed through nbclient and a real IPython
kernel, headless: every cell runs, the displayed Frame is a valid PNG equal to `shadelab
render`'s capture, and app.show's grid displays as a PNG with the errors against the truth."""

from __future__ import annotations

import base64
import io

import numpy as np
import pytest
from PIL import Image

from app import api
from app.cli import main as cli_main
from app.frame import Frame
from tests.paths import REPO

NOTEBOOK = REPO / "docs" / "notebook.ipynb"
CELL_SECONDS = 300  # a cold kernel on a loaded 2-core machine, plus its EGL context


def png_pixels(data: bytes) -> np.ndarray:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(io.BytesIO(data)) as image:
        image.verify()
    with Image.open(io.BytesIO(data)) as image:
        return np.asarray(image.convert("RGB"))


def test_repr_png_is_a_valid_png_equal_to_the_capture(tmp_path):
    scene = "builtin:uvsphere?segments=12&rings=8"
    frame = api.render(api.load(scene), "gouraud", (96, 64), analysis=False)
    assert isinstance(frame, Frame)
    out = tmp_path / "capture.png"
    assert cli_main(["render", scene, "-o", str(out), "--mode", "gouraud", "--size",
                     "96x64"]) == 0
    with Image.open(out) as image:
        capture = np.asarray(image.convert("RGB"))
    assert np.array_equal(png_pixels(frame._repr_png_()), capture)
    assert np.array_equal(png_pixels(frame._repr_png_()), frame.color8)


def test_show_returns_a_grid_of_the_methods_with_their_errors():
    grid = api.show("builtin:uvsphere?segments=12&rings=8", size=(128, 96))
    assert [f.mode for f in grid.frames] == [m.mode for m in grid.error_maps]
    assert grid.truth_label == "truth: analytic"
    pixels = png_pixels(grid._repr_png_())
    assert np.array_equal(pixels, grid.image)
    assert pixels.shape[1] == 128 * len(grid.frames) and pixels.shape[0] > 2 * 96
    bar = 18  # each row's label bar (app/outputs.py: at least 18 px)
    for i, (frame, item) in enumerate(zip(grid.frames, grid.error_maps, strict=True)):
        left = 128 * i
        assert np.array_equal(grid.image[bar:bar + 96, left:left + 128], frame.color8)
        top = 2 * bar + 96  # row two: the heat maps, as the error view draws them
        assert np.array_equal(grid.image[top:top + 96, left:left + 128], item.image)
    single = api.show("builtin:cube", mode="flat", size=(128, 96), error=False)
    assert single.error_maps == [] and len(single.frames) == 1


def test_the_example_notebook_executes(monkeypatch):
    for name in ("DISPLAY", "WAYLAND_DISPLAY"):  # the kernel inherits it: EGL, no display
        monkeypatch.delenv(name, raising=False)
    nbformat = pytest.importorskip("nbformat", reason="the test extra installs nbformat")
    nbclient = pytest.importorskip("nbclient", reason="the test extra installs nbclient")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=CELL_SECONDS, kernel_name="python3",
                                     resources={"metadata": {"path": str(REPO)}})
    client.execute()
    outputs = [out for cell in notebook.cells if cell.cell_type == "code"
               for out in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [png_pixels(base64.b64decode(o.data["image/png"])) for o in outputs
              if "image/png" in o.get("data", {})]
    assert len(images) == 2  # the frame, then the grid
    frame = api.render(api.load("builtin:uvsphere?segments=12&rings=8"), "gouraud",
                       (256, 256), analysis=False)
    assert np.array_equal(images[0], frame.color8)
    assert images[1].shape[1] == 3 * 192
    printed = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert printed.count("(truth: analytic)") == 3
    texts = [o.data.get("text/plain", "") for o in outputs if o.output_type == "execute_result"]
    assert any("4× finer" in text and "not exact" in text for text in texts), texts
