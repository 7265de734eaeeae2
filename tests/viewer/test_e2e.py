"""The viewer in a real window: Xvfb, `shadelab view`, driven by xdotool.

Keys 1, 2, 3, C, W and S are sent to the window, and it is resized; the screenshots must
exist, differ where the mode differs, and equal `shadelab render` of the same scene, mode and
size within 1 LSB (the window draws through GLX, the render through EGL: both llvmpipe, and
the issue's contract allows one step of the 8-bit output between two driver paths). Esc must end the
process with status 0. Every wait is bounded; the viewer and Xvfb are killed however the
test ends.
"""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from app import api
from app.cli import main as cli_main
from app.resources import scenes_dir
from app.shading import CLASSIC, MODE_NAMES, MODES
from app.viewer.views import comparison_viewports, panel_camera
from tests.cli_util import REPO

pytestmark = [
    pytest.mark.xvfb,
    pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("xdotool")),
                       reason="needs Xvfb and xdotool (apt-get install xvfb xdotool)"),
]

SIZE = (384, 256)  # divisible by 3: the comparison panels are 128 x 256
RESIZED = (300, 200)
START_SECONDS = 60  # imports, mesh preparation and the first JIT-compiled frame
STEP_SECONDS = 20


def scene_path() -> str:
    bundled = scenes_dir() / "sphere.toml"
    return str(bundled) if bundled.is_file() else "builtin:uvsphere?segments=12&rings=8"


def start_xvfb() -> tuple[subprocess.Popen, str]:
    """Xvfb on a display number it picks itself (-displayfd): no clash with other runs."""
    read_end, write_end = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write_end), "-screen", "0",
                               "1280x1024x24", "-nolisten", "tcp"], pass_fds=(write_end,),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_end)
    received = b""
    deadline = time.monotonic() + 20
    try:
        # Read up to the newline: closing the pipe before Xvfb has written all of
        # "N\n" kills it with SIGPIPE.
        while b"\n" not in received and time.monotonic() < deadline:
            ready, _, _ = select.select([read_end], [], [], 0.5)
            if ready:
                chunk = os.read(read_end, 64)
                if not chunk:
                    break
                received += chunk
    finally:
        os.close(read_end)
    number = received.decode().strip()
    if not number.isdigit() or server.poll() is not None:
        stop(server)
        pytest.fail(f"Xvfb did not start (reported {received!r})")
    return server, f":{number}"


def stop(process: subprocess.Popen) -> None:
    """SIGTERM first (Xvfb then removes its socket and lock), SIGKILL if it lingers."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=10)


class Session:
    """The viewer process and bounded xdotool helpers."""

    def __init__(self, display: str, tmp_path: Path):
        self.env = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(REPO)}
        self.env.pop("WAYLAND_DISPLAY", None)
        self.shots = tmp_path / "shots"
        self.log = tmp_path / "viewer.log"
        with self.log.open("w") as log:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "app", "view", scene_path(), "--size",
                 "{}x{}".format(*SIZE), "--screenshot-dir", str(self.shots)],
                cwd=tmp_path, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        self.window = self._find_window()

    def fail(self, what: str):
        pytest.fail(f"{what}; viewer log:\n{self.log.read_text()}")

    def xdotool(self, *args) -> str:
        result = subprocess.run(["xdotool", *args], env=self.env, capture_output=True,
                                text=True, timeout=10)
        return result.stdout.strip()

    def wait(self, condition, seconds: float, what: str):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            value = condition()
            if value:
                return value
            if self.proc.poll() is not None:
                self.fail(f"the viewer exited ({self.proc.returncode}) while waiting for {what}")
            time.sleep(0.1)
        self.fail(f"timed out after {seconds} s waiting for {what}")

    def _find_window(self) -> str:
        found = self.wait(lambda: self.xdotool("search", "--name", "^shadelab"), START_SECONDS,
                          "the viewer window")
        return found.split()[0]

    def title(self) -> str:
        return self.xdotool("getwindowname", self.window)

    def key(self, key: str) -> None:
        self.xdotool("key", "--window", self.window, key)

    def select(self, key: str, title_part: str) -> None:
        self.key(key)
        self.wait(lambda: title_part in self.title(), STEP_SECONDS, f"a title with {title_part}")

    def screenshot(self) -> Path:
        before = self.pngs()
        self.key("s")
        new = self.wait(lambda: self.pngs() - before, STEP_SECONDS, "a new screenshot")
        assert len(new) == 1, new
        return new.pop()

    def resized_screenshot(self, size) -> Path:
        """Resize the window, then screenshot until one has the new size (the resize event
        reaches the viewer a frame or two later)."""
        self.xdotool("windowsize", self.window, str(size[0]), str(size[1]))
        wanted = "{}x{}".format(*size)
        for _ in range(10):
            path = self.screenshot()
            if read_png(path)[1]["size"] == wanted:
                return path
            path.unlink()
        self.fail(f"the viewer never drew at {wanted}")

    def pngs(self) -> set[Path]:
        if not self.shots.is_dir():
            return set()
        return {p for p in self.shots.glob("*.png") if not p.name.startswith(".")}

    def close(self) -> None:
        stop(self.proc)


def read_png(path) -> tuple[np.ndarray, dict]:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).astype(np.int16), dict(image.text)


def test_viewer_window_keys_screenshots_and_clean_exit(tmp_path):
    server, display = start_xvfb()
    session = None
    try:
        session = Session(display, tmp_path)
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
        session.key("Escape")
        try:
            status = session.proc.wait(timeout=STEP_SECONDS)
        except subprocess.TimeoutExpired:
            session.fail("Esc did not end the viewer")
        assert status == 0, session.log.read_text()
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
