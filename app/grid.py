"""An image grid of shading methods: their renders side by side and, below, their error
heat maps against the best truth where one exists. What app.show returns; a notebook
displays it through _repr_png_."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.engines import engine
from app.error_map import ErrorMap, error_map
from app.error_output import panel_caption
from app.errors import ShadelabError
from app.frame import Frame, assert_finite
from app.io import png_bytes, write_png
from app.outputs import drawable, label_font, labelled_row, panel_labels
from app.prepared import PreparedScene
from app.rendering import render_frame
from app.truth.choice import best_truth


@dataclass(frozen=True)
class ImageGrid:
    image: np.ndarray  # (H, W, 3) uint8: the grid as shown
    frames: list[Frame]  # one per method, in order
    error_maps: list[ErrorMap] = field(default_factory=list)  # empty: no truth
    truth_label: str = ""  # which truth the errors are against, or why there is none

    def _repr_png_(self) -> bytes:
        return png_bytes(self.image)

    def save(self, path) -> None:
        """The grid as a PNG file (written atomically)."""
        write_png(path, self.image)


def method_grid(prepared: PreparedScene, modes, size=None, *, engine_name: str = "gl",
                camera=None, error: bool = True) -> ImageGrid:
    """Each of `modes` rendered; with `error`, each one's heat map below against the best
    truth (the analytic one, or the stand-in, labelled), when one can be had."""
    frames = [render_frame(prepared, mode, size, engine_name=engine_name, camera=camera)
              for mode in modes]
    for frame in frames:
        assert_finite(frame)
    labels = panel_labels(frames)
    rows = [labelled_row([frame.color8 for frame in frames], labels)]
    maps, note = [], ""
    if error:
        try:
            truth, note = best_truth(prepared, engine(engine_name).render, camera,
                                     frames[0].size)
        except ShadelabError as exc:
            note = f"no truth: {exc}"
        else:
            maps = [error_map(frame, truth, note) for frame in frames]
            rows.append(labelled_row([m.image for m in maps],
                                     [panel_caption(label, m) for label, m in
                                      zip(labels, maps, strict=True)]))
        rows.append(caption(rows[0].shape[1], note))
    return ImageGrid(np.concatenate(rows, axis=0), frames, maps, note)


def caption(width: int, text: str) -> np.ndarray:
    """A strip of text under a figure."""
    from PIL import Image, ImageDraw

    size = 13
    strip = Image.new("RGB", (width, size + 10), (32, 32, 32))
    ImageDraw.Draw(strip).text((6, 5), drawable(text), fill=(235, 235, 235), font=label_font(size))
    return np.asarray(strip)
