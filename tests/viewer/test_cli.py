"""`shadelab view` from the command line: no display, bad input, a headless run, and
window code kept off the headless paths."""

from __future__ import annotations

import subprocess
import sys

from tests.cli_util import REPO, assert_clean_error, run_cli

NO_DISPLAY = {"DISPLAY": "", "WAYLAND_DISPLAY": ""}


def test_without_a_display_view_says_so_and_points_at_render():
    result = run_cli("view", "builtin:cube", env=NO_DISPLAY)
    line = assert_clean_error(result, "no display", "shadelab render")
    assert line.count("shadelab render") == 1


def test_unknown_window_backend_is_a_clean_error():
    assert_clean_error(run_cli("view", "--window", "nosuch", env=NO_DISPLAY),
                       "unknown window backend", "pyglet")


def test_a_bad_path_fails_before_any_window_opens(tmp_path):
    missing = tmp_path / "missing.obj"
    assert_clean_error(run_cli("view", str(missing), "--window", "headless"), str(missing))


def _python(code: str, tmp_path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=180, env={"PYTHONPATH": str(REPO),
                                                       "PATH": "/usr/bin:/bin"})


def test_the_viewer_runs_headless_and_exits_cleanly(tmp_path):
    # moderngl-window's headless window (EGL): the whole frame path (3D image, copy, HUD and
    # panel through imgui) runs for a few frames, then the loop ends and cleans up.
    code = ("from app.viewer.window import run_viewer\n"
            "raise SystemExit(run_viewer('builtin:cube', window='headless', size=(96, 64), "
            "frames=4, screenshot_dir='shots'))\n")
    result = _python(code, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "imgui.ini").exists()  # nothing left in the user's folder


def test_the_viewer_shows_a_file_of_parts_and_vertex_colours_headless(tmp_path):
    """The panel's part choice and material section (vertex colours, lighting kinds) drawn
    through imgui for a few frames, on a file of parts with materials and a coloured mesh."""
    from tests.material_files import painted_ply, three_materials_obj

    for path in (three_materials_obj(tmp_path), painted_ply(tmp_path)[0]):
        code = ("from app.viewer.window import run_viewer\n"
                f"raise SystemExit(run_viewer({str(path)!r}, window='headless', "
                "size=(96, 64), frames=3, screenshot_dir='shots'))\n")
        result = _python(code, tmp_path)
        assert result.returncode == 0, result.stderr
        assert "Traceback" not in result.stderr
