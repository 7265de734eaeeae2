"""Viewer parts without GL: frame timing sources, screenshot naming, HUD text."""

from __future__ import annotations

import errno
import os

import numpy as np
import pytest
from PIL import Image

from app.errors import ShadelabError
from app.gpu.drivers import is_software
from app.viewer.hud import frame_time_line, listed
from app.viewer.shot import save_new_png, screenshot_stem
from app.viewer.timing import FrameTimer


class FakeQuery:
    def __init__(self, elapsed_ns):
        self.elapsed = elapsed_ns
        self.runs = 0

    def __enter__(self):
        self.runs += 1

    def __exit__(self, *exc):
        return False


class FakeContext:
    """Records finish() calls; hands out timer queries that report fixed times."""

    def __init__(self):
        self.finished = 0
        self.queries = [FakeQuery(4_000_000), FakeQuery(6_000_000)]

    def query(self, time=False):
        assert time
        return self.queries.pop(0)

    def finish(self):
        self.finished += 1


@pytest.mark.parametrize(("renderer", "meaningful"), [
    ("llvmpipe (LLVM 15.0.6, 256 bits) (4.5 (Core Profile) Mesa 22.3.6)", False),
    ("softpipe (3.3 (Core Profile) Mesa 22.3.6)", False),
    ("lavapipe (LLVM 15.0.6, 256 bits)", False),
    ("SwiftShader Device (LLVM 10.0.0)", False),
    ("Apple Software Renderer", False),
    ("NVIDIA H100/PCIe/SSE2 (4.6.0 NVIDIA 550.54)", True),
    ("AMD Radeon RX 7900 (radeonsi, navi31) (4.6 Mesa 24.0)", True),
])
def test_timer_queries_only_where_the_driver_gives_real_numbers(renderer, meaningful):
    """One list for the HUD and the bench: app/gpu/drivers.py."""
    assert is_software(renderer) is not meaningful


def test_wall_clock_timing_finishes_the_draw():
    ctx = FakeContext()
    timer = FrameTimer(ctx, "llvmpipe")
    assert timer.source == "wall clock" and timer.median_ms is None
    timer.measure(lambda: None)
    assert ctx.finished == 1 and timer.median_ms >= 0


def test_gpu_timer_queries_are_read_a_frame_late_and_never_finish():
    ctx = FakeContext()
    timer = FrameTimer(ctx, "NVIDIA H100")
    assert timer.source == "GPU timer"
    draws = []
    timer.measure(lambda: draws.append(1))  # query 0 issued
    timer.measure(lambda: draws.append(2))  # query 1 issued
    assert timer.median_ms is None  # neither read yet: reading would stall the pipeline
    timer.measure(lambda: draws.append(3))  # query 0 read (4 ms), then reused
    assert timer.median_ms == pytest.approx(4.0)
    timer.measure(lambda: draws.append(4))  # query 1 read (6 ms)
    assert timer.median_ms == pytest.approx(5.0)
    assert draws == [1, 2, 3, 4] and ctx.finished == 0


def rgb(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (6, 8, 3), dtype=np.uint8)


def test_screenshots_keep_their_pixels_and_text_and_never_overwrite(tmp_path):
    text = {"mode": "phong", "size": "8x6"}
    first = save_new_png(tmp_path / "new-folder", "shot", rgb(1), text)
    second = save_new_png(tmp_path / "new-folder", "shot", rgb(2), text)
    assert (first.name, second.name) == ("shot.png", "shot-2.png")
    with Image.open(first) as image:
        assert np.array_equal(np.asarray(image), rgb(1))
        assert image.text == text
    with Image.open(second) as image:
        assert np.array_equal(np.asarray(image), rgb(2))
    assert sorted(p.name for p in first.parent.iterdir()) == ["shot-2.png", "shot.png"]


def test_without_hard_links_names_are_still_taken_exclusively(tmp_path, monkeypatch):
    def no_links(src, dst):
        raise OSError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "link", no_links)
    (tmp_path / "shot.png").write_bytes(b"keep me")
    path = save_new_png(tmp_path, "shot", rgb(3), {})
    assert path.name == "shot-2.png"
    assert (tmp_path / "shot.png").read_bytes() == b"keep me"
    with Image.open(path) as image:
        assert np.array_equal(np.asarray(image), rgb(3))


def test_an_unusable_folder_is_a_shadelab_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ShadelabError, match="screenshot folder"):
        save_new_png(blocker / "sub", "shot", rgb(4), {})


def test_screenshot_stems_are_safe_file_names():
    stem = screenshot_stem("builtin:torus?major=1&minor=0.3", "phong", 7)
    assert stem.startswith("builtin-torus-major-1-minor-0-3-phong-")
    assert stem.endswith("-007")
    assert "/" not in screenshot_stem("../../etc", "flat", 1)


def test_hud_text():
    assert listed([30.0, 30.0, 40.0], "°") == "30°, 40°"
    assert listed(["file", "angle"]) == "file, angle"
    line = frame_time_line(20.0, "wall clock", "llvmpipe")
    assert "20.0 ms" in line and "50 fps" in line and "wall clock" in line
    assert "GPU timer" in frame_time_line(2.0, "GPU timer", "NVIDIA")
    assert "measuring" in frame_time_line(None, "wall clock", "llvmpipe")


def test_objects_are_named_by_their_parts_and_the_hud_says_the_mesh_warnings(tmp_path):
    from app import api
    from app.viewer.parts import object_label, scene_warnings, warning_line
    from tests.material_files import three_materials_obj

    prepared = api.prepare(api.load(three_materials_obj(tmp_path)))
    labels = [object_label(obj, i) for i, obj in enumerate(prepared.objects)]
    assert labels == ["1: three.obj: floor", "2: three.obj: red", "3: three.obj: green",
                      "4: three.obj: blue"]
    assert scene_warnings(prepared) == ["three.mtl: ignored (outside the Phong model): Ke"]
    assert warning_line(prepared) == "warning: three.mtl: ignored (outside the Phong model): Ke"
    single = api.prepare(api.load("builtin:cube"))
    assert object_label(single.objects[0], 0) == "1: cube"
    assert warning_line(single) is None
