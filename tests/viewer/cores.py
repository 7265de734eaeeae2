"""A viewer core on the headless context for tests: opened on a scene at a size, its
screenshots under the test's folder, released however the test ends."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

from app.viewer.core import ViewerCore


@contextmanager
def opened_core(ctx, folder: Path, spec, size: tuple[int, int], **options):
    viewer = ViewerCore(ctx, screenshot_dir=folder / "shots", **options)
    try:
        viewer.open(spec)
        viewer.resize(size)
        yield viewer
    finally:
        viewer.release()
