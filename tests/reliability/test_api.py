"""The Python API under hostile arguments: the CLI's checks with the CLI's words, targets the
driver would refuse refused before allocating, and memory that stays flat.

Every case runs under a hang alarm and an address-space cap (tests/reliability/bounded.py).
"""

from __future__ import annotations

import os

import pytest

import app
from app import api
from app.errors import ShadelabError
from app.gpu.engine import TARGET_CACHE, GLEngine
from app.gpu.limits import DriverLimits
from app.gpu.offscreen import OffscreenTarget
from app.scene import Camera
from tests.reliability.bounded import bounded, in_process

pytestmark = pytest.mark.gl

CUBE = "builtin:cube"


def rss_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


@pytest.fixture(scope="module")
def scene():
    return app.load(CUBE)


def api_error(scene, **kwargs) -> str:
    with bounded(), pytest.raises(ShadelabError) as caught:
        app.render(scene, **kwargs)
    return str(caught.value)


@pytest.mark.parametrize("kwargs, cli", [
    (dict(size=(0, 0)), ["--size", "0x0"]),
    (dict(size=(-5, 10)), ["--size=-5x10"]),
    (dict(size=(10 ** 6, 10)), ["--size", "1000000x10"]),
    (dict(samples=3), ["--samples", "3"]),
    (dict(samples=-1), ["--samples=-1"]),
    (dict(samples=32), ["--samples", "32"]),
    (dict(samples=8), ["--samples", "8"]),  # a power of two the driver does not offer
    (dict(samples=4, engine_name="numpy"), ["--samples", "4", "--engine", "numpy"]),
])
def test_the_api_refuses_what_the_cli_refuses_in_the_same_words(egl_ctx, scene, tmp_path,
                                                                 kwargs, cli):
    message = api_error(scene, **kwargs)
    result = in_process("render", CUBE, "-o", tmp_path / "x.npz", *cli)
    assert result.status == 2 and len(result.lines) == 1, result.stderr
    assert message in result.lines[0], (message, result.lines[0])


def test_the_driver_maximum_is_named(egl_ctx, scene):
    maximum = DriverLimits.of(egl_ctx).max_samples
    message = api_error(scene, samples=2 * maximum if maximum < 16 else 32)
    assert f"at most {maximum}" in message or "power of two up to 16" in message


@pytest.mark.parametrize("fov_y", [180, 200, 0, -1, float("nan"), "wide"])
def test_a_camera_the_scene_loader_would_refuse_is_refused(egl_ctx, scene, fov_y):
    message = api_error(scene, camera=Camera(eye=(0.0, 0.0, 3.0), fov_y=fov_y))
    assert "fov_y: must be in (0, 180)" in message


@pytest.mark.parametrize("camera, words", [
    (Camera(eye=(float("inf"), 0.0, 3.0)), "eye: expected 3 finite numbers"),
    (Camera(eye=(0.0, 0.0, 3.0), up=(0.0, 0.0)), "up: expected 3 finite numbers"),
    ("not a camera", "camera must be an app.scene.Camera"),
])
def test_odd_cameras_and_sizes_are_shadelab_errors(egl_ctx, scene, camera, words):
    assert words in api_error(scene, camera=camera)
    assert "two whole numbers" in api_error(scene, size=(1.5, 2))
    assert "(width, height)" in api_error(scene, size="512x512")


def test_a_target_beyond_the_driver_is_refused_before_allocating(egl_ctx, scene):
    limits = DriverLimits.of(egl_ctx)
    if not limits.llvmpipe:
        pytest.skip("the per-buffer storage limit is llvmpipe's")
    before = rss_mb()
    for _ in range(5):  # the attack run's case: 20 s and 5 GB, then INCOMPLETE_ATTACHMENT
        message = api_error(scene, size=(5800, 5800), samples=4)
        assert "llvmpipe allocates at most 2,048 MB per buffer" in message
    assert rss_mb() - before < 50


def test_the_target_cache_is_a_small_lru(egl_ctx, scene):
    engine = GLEngine(egl_ctx)
    prepared = api.prepare(scene)
    from app.uniforms import frame_uniforms

    made = []
    try:
        with bounded():
            for side in range(16, 16 + 4 * (TARGET_CACHE + 3), 4):
                uniforms = frame_uniforms(prepared, size=(side, side))
                made.append(engine.draw(prepared, uniforms, "phong"))
                assert len(engine._targets) <= TARGET_CACHE
        kept = list(engine._targets.values())
        assert kept == made[-TARGET_CACHE:]  # the most recently used are kept
        for target in made[:-TARGET_CACHE]:
            assert target._owned == []  # evicted targets gave their GL objects back
        uniforms = frame_uniforms(prepared, size=(made[-TARGET_CACHE].size))
        engine.draw(prepared, uniforms, "phong")  # a hit moves it to the back
        assert list(engine._targets.values())[-1] is made[-TARGET_CACHE]
    finally:
        engine.release()


class Recording:
    """The context, recording every GL object a target makes."""

    def __init__(self, ctx):
        self._ctx, self.made = ctx, []

    def __getattr__(self, name):
        value = getattr(self._ctx, name)
        if name not in ("texture", "depth_texture", "renderbuffer", "depth_renderbuffer",
                        "framebuffer"):
            return value

        def make(*args, **kwargs):
            obj = value(*args, **kwargs)
            self.made.append(obj)
            return obj
        return make


def test_a_target_that_fails_half_way_releases_what_it_made(egl_ctx, monkeypatch):
    monkeypatch.setattr("app.gpu.offscreen.check_target", lambda *args: None)  # let it try
    recording = Recording(egl_ctx)
    with bounded(), pytest.raises(ShadelabError, match="cannot allocate a 64x64, 8-sample"):
        OffscreenTarget(recording, (64, 64), samples=8, analysis=True)
    assert len(recording.made) >= 4  # the single-sample buffers came first
    assert all(type(obj.mglo).__name__ == "InvalidObject" for obj in recording.made)
    assert egl_ctx.error == "GL_NO_ERROR"


def test_memory_stays_flat_over_renders_of_varying_sizes(egl_ctx, scene):
    """A smaller version of benchmarks/bench_api_memory.py (500 renders): 12 sizes about
    700 x 700, 48 renders. One target kept per size grew RSS by 70 MB here (measured with
    the cache unbounded); the LRU keeps it flat (-2 MB)."""
    prepared = api.prepare(scene)
    sizes = [(640 + 16 * k, 720 - 8 * k) for k in range(12)]
    with bounded():
        for size in sizes[:TARGET_CACHE + 1]:  # warm up: the cache full, the heap grown
            app.render(prepared, size=size)
        before = rss_mb()
        for k in range(48):
            app.render(prepared, size=sizes[k % len(sizes)], analysis=k % 2 == 0)
        grown = rss_mb() - before
    assert grown < 30, f"RSS grew by {grown:.0f} MB over 48 renders"
