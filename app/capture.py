"""``shadelab render``: headless capture to .png / .npz / .npy, or the labelled triptych."""

from __future__ import annotations

import sys

from app.errors import ShadelabError
from app.heap import keep_freed_memory
from app.io import check_output_path
from app.outputs import panel_names, write_frames
from app.render_options import check_samples
from app.rendering import render_modes, requested_panels


def check_render_arguments(args) -> None:
    """Refuse contradictory or missing outputs before any work (exit status 2)."""
    check_samples(args.samples, args.engine)  # before anything is loaded
    if args.output is not None and args.out_dir is not None:
        raise ShadelabError("give -o OUT (one output file) or --out-dir DIR (a folder for "
                            "many), not both")
    if args.output is None and args.out_dir is None:
        raise ShadelabError("render needs -o OUT (one input) or --out-dir DIR (any number "
                            "of inputs)")
    if args.output is not None and len(args.paths) > 1:
        raise ShadelabError(f"{len(args.paths)} inputs need --out-dir DIR (-o names one "
                            "output file)")
    if getattr(args, "error_map", False) and args.out_dir is not None:
        raise ShadelabError("--error-map writes one file: give -o OUT.png or -o OUT.npz, "
                            "not --out-dir")
    if args.output is not None and args.jobs is not None:
        raise ShadelabError("--jobs needs --out-dir DIR (one input renders in one process)")


def render_main(args) -> int:
    check_render_arguments(args)
    keep_freed_memory()  # a capture's big temporaries reuse each other's pages (app/heap.py)
    if args.out_dir is not None:
        from app.batch import batch_main

        return batch_main(args)
    out = check_output_path(args.output)
    modes, models = requested_panels(args.mode, args.specular_model)
    if args.error_map:
        return _render_error_map(args, out, modes, models)
    # A PNG needs only GL's 8-bit image: the lean target skips the float, id and depth reads.
    analysis = out.suffix.lower() != ".png"
    path = args.paths[0] if args.paths else None
    prepared, frames = render_modes(path, modes, args.size, args.engine, args.samples,
                                    analysis, models, keep_meshes=False)
    write_frames(out, prepared, frames, args.engine)
    w, h = frames[0].size
    print(f"shadelab: wrote {out} ({w}x{h}, {'; '.join(panel_names(frames))}, "
          f"{args.engine})", file=sys.stderr)
    return 0


def _render_error_map(args, out, modes, models) -> int:
    from app.error_map import lsb_text
    from app.error_output import check_error_map_request, error_maps, write_error_maps

    check_error_map_request(out, args.samples)
    path = args.paths[0] if args.paths else None
    prepared, frames, maps, truths = error_maps(path, modes, args.size, args.engine, models)
    write_error_maps(out, prepared, frames, maps, truths, args.engine)
    w, h = frames[0].size
    numbers = "; ".join(f"{name} p99 {lsb_text(m.p99)} LSB" for name, m in
                        zip(panel_names(frames), maps, strict=True))
    print(f"shadelab: wrote {out} ({w}x{h} error map against {maps[0].truth_label}: "
          f"{numbers}; {args.engine})", file=sys.stderr)
    return 0
