"""A real viewer window for tests: Xvfb on a display of its own, `shadelab view` in it, and
bounded xdotool helpers (keys, titles, screenshots, resizes). Every wait is bounded; the
viewer and Xvfb are stopped however a test ends.
"""

from __future__ import annotations

import os
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.cli_util import REPO

START_SECONDS = 60  # imports, mesh preparation and the first JIT-compiled frame
STEP_SECONDS = 20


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

    def __init__(self, display: str, folder: Path, path: str, size: tuple[int, int]):
        """`shadelab view PATH --size WxH` on `display`, screenshots to folder/shots, its
        output to folder/viewer.log."""
        self.env = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(REPO)}
        self.env.pop("WAYLAND_DISPLAY", None)
        self.shots = folder / "shots"
        self.log = folder / "viewer.log"
        with self.log.open("w") as log:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "app", "view", str(path), "--size",
                 "{}x{}".format(*size), "--screenshot-dir", str(self.shots)],
                cwd=folder, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        self.window = self._find_window()

    def said(self, text: str) -> int:
        """How many times the viewer's output holds `text` (its HUD messages are printed)."""
        return self.log.read_text(errors="replace").count(text)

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

    def quit(self) -> None:
        """Esc, and the viewer must end with status 0 within STEP_SECONDS."""
        self.key("Escape")
        try:
            status = self.proc.wait(timeout=STEP_SECONDS)
        except subprocess.TimeoutExpired:
            self.fail("Esc did not end the viewer")
        assert status == 0, self.log.read_text()

    def close(self) -> None:
        stop(self.proc)


def read_png(path) -> tuple[np.ndarray, dict]:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).astype(np.int16), dict(image.text)
