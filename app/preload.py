"""Modules a command needs later, imported on a thread while the main thread reads and
prepares its meshes (docs/scale.md#imports-beside-the-preparation).

A big capture spends most of its preparation in file reads and compiled passes, which release
the GIL; the GL engine's and the PNG writer's modules (moderngl, Mesa's loader glue, Pillow and
the image plugins it loads before its first save) take tens of milliseconds of the main
thread's time if it imports them itself, after the preparation. Imported beside it, that time
overlaps. Nothing but imports happens on the thread (no GL context, no file descriptors, no
warnings filters: those are process-wide), and an import that fails there is left for the main
thread's own import of the module to report, where it would have failed anyway.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Iterator
from contextlib import contextmanager

# What `shadelab render` to an image imports after the mesh is prepared: the GL engine (and
# through it moderngl and the EGL glue), the driver-output capture, ctypes.util (EGL's library
# lookup), and Pillow with the plugins Image.save loads first (PIL.Image.preinit).
CAPTURE_MODULES = ("app.gpu.engine", "app.driver_output", "glcontext.egl", "ctypes.util",
                   "PIL.Image", "PIL.BmpImagePlugin", "PIL.GifImagePlugin",
                   "PIL.JpegImagePlugin", "PIL.PpmImagePlugin", "PIL.PngImagePlugin")


@contextmanager
def preloaded(modules: tuple[str, ...]) -> Iterator[None]:
    """Import `modules` on a thread during the block; joined when it ends (so the process
    ends with no thread of its own running: app/cli.py run)."""
    if not modules:
        yield
        return
    thread = threading.Thread(target=_import_all, args=(modules,), name="shadelab-preload",
                              daemon=True)
    thread.start()
    try:
        yield
    finally:
        thread.join()


def _import_all(modules: tuple[str, ...]) -> None:
    for name in modules:
        try:
            importlib.import_module(name)
        except BaseException:  # noqa: BLE001 - the main thread's import reports it, if it needs it
            return
