"""The viewer in a real window: Xvfb, `shadelab view`, driven by xdotool.

Keys 1, 2, 3, C, W and S are sent to the window, and it is resized; the screenshots must
exist, differ where the mode differs, and equal `shadelab render` of the same scene, mode and
size within 1 LSB (the window draws through GLX, the render through EGL: both llvmpipe, and
the issue's contract allows one step of the 8-bit output between two driver paths). Esc must end the
process with status 0. Every wait is bounded; the viewer and Xvfb are killed however the
test ends.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from app import api
from app.cli import main as cli_main
from app.resources import scenes_dir
from app.shading import CLASSIC, MODE_NAMES, MODES
from app.viewer.views import comparison_viewports, panel_camera
from tests.viewer.xsession import START_SECONDS, Session, read_png, start_xvfb, stop

pytestmark = [
    pytest.mark.xvfb,
    pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("xdotool")),
                       reason="needs Xvfb and xdotool (apt-get install xvfb xdotool)"),
]

SIZE = (384, 256)  # divisible by 3: the comparison panels are 128 x 256
RESIZED = (300, 200)


def scene_path() -> str:
    bundled = scenes_dir() / "sphere.toml"
    return str(bundled) if bundled.is_file() else "builtin:uvsphere?segments=12&rings=8"


def test_viewer_window_keys_screenshots_and_clean_exit(tmp_path):
    server, display = start_xvfb()
    session = None
    try:
        session = Session(display, tmp_path, scene_path(), SIZE)
        session.wait(lambda: "Phong" in session.title(), START_SECONDS, "the first frame")
        shots = {}
        for mode in MODE_NAMES:
            session.select(MODES[mode].keys[0].lower(), MODES[mode].label)
            shots[mode] = session.screenshot()
        session.select("c", "Comparison")
        shots["compare"] = session.screenshot()
        session.key("w")  # wireframe on: not in the title, so the next shot must differ
        shots["wireframe"] = session.screenshot()
        session.key("w")
        session.select("3", "Phong")
        shots["resized"] = session.resized_screenshot(RESIZED)
        session.quit()
    finally:
        if session is not None:
            session.close()
        stop(server)

    images = {name: read_png(path) for name, path in shots.items()}
    assert len(set(shots.values())) == len(shots)  # a new file every time
    for name, mode, size in [*((m, m, SIZE) for m in MODE_NAMES), ("resized", "phong", RESIZED)]:
        image, text = images[name]
        assert image.shape == (size[1], size[0], 3)
        assert text["mode"] == mode and text["size"] == "{}x{}".format(*size)
        rendered_path = tmp_path / f"render-{name}.png"
        assert cli_main(["render", scene_path(), "-o", str(rendered_path), "--mode", mode,
                         "--size", "{}x{}".format(*size)]) == 0
        rendered, render_text = read_png(rendered_path)
        assert set(render_text) <= set(text)
        assert text["camera"] == render_text["camera"]
        assert np.abs(image - rendered).max() <= 1, name
    for i, a in enumerate(MODE_NAMES):
        for b in MODE_NAMES[:i]:
            assert np.count_nonzero(images[a][0] != images[b][0]) > 0, (a, b)

    compare, text = images["compare"]
    assert text["mode"] == ",".join(CLASSIC)
    scene = api.load(scene_path())
    viewports = comparison_viewports(SIZE, len(CLASSIC))
    camera = panel_camera(scene.camera, SIZE, viewports[0][2:])
    prepared = api.prepare(scene)
    for mode, (x, _, width, height) in zip(CLASSIC, viewports, strict=True):
        panel = api.render(prepared, mode, (width, height), camera=camera,
                           analysis=False).color8.astype(np.int16)
        assert np.abs(compare[:, x:x + width] - panel).max() <= 1, mode
    assert np.count_nonzero(images["wireframe"][0] != compare) > 0
