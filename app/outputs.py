"""Frames to one output file: a PNG (a single image or the labelled triptych), an NPZ or an
NPY, written atomically. Shared by `shadelab render` and the demo."""

from __future__ import annotations

import json

import numpy as np

from app.frame import Frame
from app.io import write_npy, write_npz, write_png
from app.png_metadata import metadata
from app.prepared import PreparedScene
from app.shading import MODES, SPECULAR_MODEL_TABLE
from app.uniforms import frame_uniforms

# Pillow's built-in font has no glyph for these (it draws a box): their ASCII stand-ins
_UNDRAWN = str.maketrans({"\u2212": "-", "\u00d7": "x", "\u2192": "->", "\u00b7": "|"})


def drawable(text: str) -> str:
    """`text` as label_font can draw it."""
    return text.translate(_UNDRAWN)


def label_font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has a single bitmap size
        return ImageFont.load_default()


def triptych(frames: list[Frame], labels: list[str]) -> np.ndarray:
    """The panels side by side, each under a label bar (the classic comparison figure).

    Panel i occupies columns [i·W, (i+1)·W) and rows [bar, bar + H): pixel for pixel the
    single-mode image."""
    return labelled_row([frame.color8 for frame in frames], labels)


def labelled_row(images: list[np.ndarray], labels: list[str]) -> np.ndarray:
    """(H, W, 3) uint8 images of one size side by side, each under its label."""
    from PIL import Image, ImageDraw

    labels = [drawable(label) for label in labels]
    height, width = images[0].shape[:2]
    bar = max(18, round(height * 0.07))
    canvas = Image.new("RGB", (width * len(images), height + bar), (32, 32, 32))
    draw = ImageDraw.Draw(canvas)
    size = max(10, round(bar * 0.7))
    font = label_font(size)
    while size > 6 and max(draw.textlength(label, font=font) for label in labels) > width - 4:
        size -= 1  # long labels (method and model) on narrow panels: a smaller font
        font = label_font(size)
    for i, (image, label) in enumerate(zip(images, labels, strict=True)):
        canvas.paste(Image.fromarray(np.ascontiguousarray(image), "RGB"), (i * width, bar))
        draw.text((i * width + width / 2, bar / 2), label, fill=(235, 235, 235), font=font,
                  anchor="mm")
    return np.asarray(canvas)


def panel_labels(frames: list[Frame]) -> list[str]:
    """Each panel's label in a figure: its method, its specular model, or both, whichever
    vary from panel to panel."""
    return _panels(frames, lambda mode: MODES[mode].label,
                   lambda model: f"{SPECULAR_MODEL_TABLE[model].label} specular")


def panel_names(frames: list[Frame]) -> list[str]:
    """The same, by name: 'phong', or 'phong, blinn' where the specular models vary."""
    return _panels(frames, str, str)


def _panels(frames, method, model) -> list[str]:
    modes = [frame.mode for frame in frames]
    models = [frame.info["specular_model"] for frame in frames]
    if len(set(models)) == 1:
        return [method(m) for m in modes]
    if len(set(modes)) == 1:
        return [model(m) for m in models]
    return [f"{method(a)}, {model(b)}" for a, b in zip(modes, models, strict=True)]


def write_frames(out, prepared: PreparedScene, frames: list[Frame], engine: str) -> None:
    """One file: a PNG (single image or labelled panels side by side), an NPZ or an NPY. With
    several frames the arrays gain a leading panel axis and the NPZ `modes` and
    `specular_models` arrays say what each panel is."""
    modes = [frame.mode for frame in frames]
    models = [frame.info["specular_model"] for frame in frames]
    meta = metadata(prepared, frame_uniforms(prepared), ",".join(modes), engine,
                    frames[0].info.get("renderer", "shadelab NumPy reference"))
    if len(set(models)) > 1:
        meta["specular_model"] = ",".join(models)
    several = len(frames) > 1

    def stacked(name):
        arrays = [getattr(frame, name) for frame in frames]
        return np.stack(arrays) if several else arrays[0]

    suffix = out.suffix.lower()
    if suffix == ".png":
        image = triptych(frames, panel_labels(frames)) if several else stacked("color8")
        write_png(out, image, meta)
    elif suffix == ".npz":
        write_npz(out, color=stacked("color"), depth=stacked("depth"), face=stacked("face"),
                  modes=np.array(modes), specular_models=np.array(models),
                  metadata=np.array(json.dumps(meta)))
    else:
        write_npy(out, stacked("color"))
