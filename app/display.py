"""Whether a window can open here: the one display check the viewer and the demo share."""

from __future__ import annotations

import os

NO_DISPLAY = ("no display (neither DISPLAY nor WAYLAND_DISPLAY is set), so no window can "
              "open; use shadelab render [PATH] -o image.png to render without a window")


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
