"""``shadelab demo``: the viewer on the default scene, or the triptych when there is no display."""

from __future__ import annotations

import sys

from app.display import display_available
from app.errors import ShadelabError


def demo_main(args) -> int:
    reason = "no display"
    if display_available():
        from app.viewer.window import run_viewer

        try:
            return run_viewer(path=None, window=None, size=None, samples=0,
                              screenshot_dir="screenshots", mode=None)
        except ShadelabError as exc:  # a display is set but no window opens (no X server...)
            reason = f"the viewer could not start ({exc})"
    from app.io import check_output_path
    from app.outputs import write_frames
    from app.rendering import render_modes
    from app.shading import CLASSIC, MODES

    out = check_output_path(args.output, kinds=(".png",))
    prepared, frames = render_modes(None, list(CLASSIC), None, "gl", 0, analysis=False)
    write_frames(out, prepared, frames, "gl")
    labels = " | ".join(MODES[m].label for m in CLASSIC)
    print(f"shadelab: {reason}, so no viewer; wrote the {labels} triptych of the default "
          f"scene to {out}", file=sys.stderr)
    return 0
