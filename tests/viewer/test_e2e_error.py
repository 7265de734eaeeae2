"""The error view in a real window (Xvfb, `shadelab view`, xdotool): C then E shows three
panels with their own numbers, E in the single view the heat map and the HUD's numbers, and
the window keeps drawing while the truth is computed (the frame times meanwhile are
printed; benchmarks/bench_error_view.py measures them). What the HUD shows is read from the
screenshots' text chunks (the viewer writes its HUD lines there), the heat map against
`shadelab render --error-map` of the same scene, mode and size."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from app.cli import main as cli_main
from app.resources import scenes_dir
from app.shading import CLASSIC
from tests.viewer.xsession import START_SECONDS, STEP_SECONDS, Session, read_png, start_xvfb, stop

pytestmark = [
    pytest.mark.xvfb,
    pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("xdotool")),
                       reason="needs Xvfb and xdotool (apt-get install xvfb xdotool)"),
]

SIZE = (384, 256)  # the torus's truth takes about a second here: frames are drawn meanwhile
TRUTH_SECONDS = 120  # bounded wait for a truth on a loaded machine
LINE = r"error: p99 [\d.]+ LSB, highlight p99 [\d.]+ LSB, max [\d.]+ · draw [\d.]+ ms"


def test_error_view_in_a_window(tmp_path):
    scene = str(scenes_dir() / "torus.toml")
    server, display = start_xvfb()
    session = None
    try:
        session = Session(display, tmp_path, scene, SIZE)
        session.wait(lambda: "Phong" in session.title(), START_SECONDS, "the first frame")
        session.select("c", "Comparison")
        session.key("e")
        session.wait(lambda: "error view (ready)" in session.title(), TRUTH_SECONDS,
                     "the comparison panels' truth")
        compare = session.screenshot()
        session.key("c")  # the single view, the error view still on: its own truth
        session.wait(lambda: "Comparison" not in session.title()
                     and "error view (ready)" in session.title(), TRUTH_SECONDS,
                     "the single view's truth")
        single = session.screenshot()
        session.key("e")
        session.wait(lambda: "error view" not in session.title(), STEP_SECONDS,
                     "the error view to close")
        session.quit()
    finally:
        if session is not None:
            session.close()
        stop(server)

    image, text = read_png(single)
    record = json.loads(text["error_view"])
    (panel,) = record["panels"]
    assert re.fullmatch(LINE, panel["line"]) and record["hud"][0] == panel["line"]
    assert record["hud"][1] == "truth: analytic"
    job = record["jobs"]["truth"]
    assert job["frames_meanwhile"] >= 3, job  # the loop went on drawing during the cast
    print(f"while the truth was computed ({job['seconds']:.2f} s): {job['frames_meanwhile']} "
          f"frames, median {job['median_frame_ms']:.1f} ms, longest "
          f"{job['longest_frame_ms']:.1f} ms")
    rendered_path = tmp_path / "render.png"
    assert cli_main(["render", scene, "-o", str(rendered_path), "--mode", "phong",
                     "--size", "{}x{}".format(*SIZE), "--error-map"]) == 0
    rendered, render_text = read_png(rendered_path)
    (expected,) = json.loads(render_text["error_map"])
    # the window draws through GLX, the render through EGL (both llvmpipe): the numbers and
    # the heat map agree exactly here; an 8-bit step between driver paths would show as a
    # differing pixel or a p99 one LSB off, which the contract allows
    for key in ("p99_lsb", "highlight_p99_lsb", "max_lsb"):
        assert abs(panel[key] - expected[key]) <= 1, key
    assert np.count_nonzero(np.any(image != rendered, axis=2)) <= 0.001 * image[..., 0].size

    _, text = read_png(compare)
    record = json.loads(text["error_view"])
    assert [p["mode"] for p in record["panels"]] == list(CLASSIC)
    for panel in record["panels"]:
        assert panel["status"] == "ready" and re.fullmatch(LINE, panel["line"]), panel
        assert panel["draw_ms"] > 0
    assert len({p["highlight_p99_lsb"] for p in record["panels"]}) == len(CLASSIC)
