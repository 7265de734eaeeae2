"""``shadelab render --error-map``: each method's error against the best available truth,
as the heat map the viewer's error view shows (PNG) or as the signed errors (NPZ)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from app.engines import engine
from app.error_map import ErrorMap, error_map, lsb_text
from app.errors import ShadelabError
from app.io import write_npz, write_png
from app.outputs import labelled_row, panel_labels
from app.png_metadata import metadata
from app.prepared import PreparedScene
from app.rendering import render_modes
from app.truth.choice import best_truth
from app.uniforms import frame_uniforms

ERROR_MAP_KINDS = (".png", ".npz")


def check_error_map_request(out: Path, samples: int) -> None:
    """Refused before any work: what an error map cannot be."""
    if out.suffix.lower() not in ERROR_MAP_KINDS:
        raise ShadelabError("--error-map writes .png (the heat map) or .npz (the signed "
                            f"errors), not {out.suffix or 'a file without an extension'}", out)
    if samples:
        raise ShadelabError("--error-map measures the single-sample image against the truth "
                            "(leave out --samples)")


def error_maps(path, modes, size, engine_name: str, models
               ) -> tuple[PreparedScene, list, list[ErrorMap], list]:
    """Each requested method (and specular model) rendered with float targets and measured
    against its scene's best truth: (last prepared scene, frames, error maps, truths)."""
    eng = engine(engine_name)
    frames, maps, truths = [], [], []
    prepared = None
    for model in models:
        prepared, rendered = render_modes(path, modes, size, engine_name, 0, True, [model])
        truth, label = best_truth(prepared, eng.render, size=rendered[0].size)
        for frame in rendered:
            frames.append(frame)
            maps.append(error_map(frame, truth, label))
            truths.append(truth)
    return prepared, frames, maps, truths


def panel_caption(label: str, item: ErrorMap) -> str:
    return (f"{label}: p99 {lsb_text(item.p99)}, highlight {lsb_text(item.highlight_p99)}, "
            f"max {lsb_text(item.max)} LSB")


def write_error_maps(out: Path, prepared: PreparedScene, frames, maps: list[ErrorMap],
                     truths, engine_name: str) -> None:
    modes = [frame.mode for frame in frames]
    models = [frame.info["specular_model"] for frame in frames]
    meta = metadata(prepared, frame_uniforms(prepared, size=frames[0].size), ",".join(modes),
                    engine_name, frames[0].info.get("renderer", "shadelab NumPy reference"))
    if len(set(models)) > 1:
        meta["specular_model"] = ",".join(models)
    meta["truth"] = " | ".join(dict.fromkeys(m.truth_label for m in maps))
    meta["error_map"] = json.dumps([m.summary() for m in maps])
    several = len(maps) > 1
    if out.suffix.lower() == ".png":
        image = (labelled_row([m.image for m in maps],
                              [panel_caption(label, m) for label, m in
                               zip(panel_labels(frames), maps, strict=True)])
                 if several else maps[0].image)
        write_png(out, image, meta)
        return

    def stacked(arrays):
        return np.stack(arrays) if several else arrays[0]

    reports = [m.report for m in maps]
    write_npz(out,
              error=stacked([r.signed.astype(np.float32) for r in reports]),
              error_channels=stacked([r.signed_channels.astype(np.float32) for r in reports]),
              error_lsb=stacked([r.lsb.astype(np.float32) for r in reports]),
              union=stacked([r.regions.union for r in reports]),
              highlight=stacked([r.regions.highlight for r in reports]),
              truth=stacked([t.color.astype(np.float32) for t in truths]),
              color=stacked([f.color for f in frames]),
              modes=np.array(modes), specular_models=np.array(models),
              stats=np.array(json.dumps([r.stats for r in reports])),
              metadata=np.array(json.dumps(meta)))
