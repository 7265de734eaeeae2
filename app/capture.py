"""``shadelab render``: headless capture to .png / .npz / .npy, or the labelled triptych."""

from __future__ import annotations

import sys

from app.errors import ShadelabError
from app.io import check_output_path
from app.outputs import panel_names, write_frames
from app.rendering import render_modes
from app.shading import CLASSIC, SPECULAR_MODELS


def render_main(args) -> int:
    out = check_output_path(args.output)
    if args.engine == "numpy" and args.samples:
        raise ShadelabError("--samples needs --engine gl (the reference renders no MSAA)")
    modes = list(CLASSIC) if args.mode == "all" else [args.mode]
    models = (list(SPECULAR_MODELS) if args.specular_model == "all"
              else [args.specular_model])
    # A PNG needs only GL's 8-bit image: the lean target skips the float, id and depth reads.
    analysis = out.suffix.lower() != ".png"
    prepared, frames = render_modes(args.path, modes, args.size, args.engine, args.samples,
                                    analysis, models)
    write_frames(out, prepared, frames, args.engine)
    w, h = frames[0].size
    print(f"shadelab: wrote {out} ({w}x{h}, {'; '.join(panel_names(frames))}, "
          f"{args.engine})", file=sys.stderr)
    return 0
