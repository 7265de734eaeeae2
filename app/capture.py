"""``shadelab render``: headless capture to .png / .npz / .npy, and the labelled triptych."""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, replace

import numpy as np

from app import __version__, api
from app.frame import Frame, assert_finite
from app.io import check_output_path, write_npy, write_npz, write_png
from app.prepared import PreparedScene
from app.render_options import check_samples
from app.shading import MODE_NAMES, MODES
from app.uniforms import FrameUniforms, frame_uniforms


def metadata(prepared: PreparedScene, uniforms: FrameUniforms, mode: str, engine: str,
             renderer: str) -> dict[str, str]:
    """PNG text chunks: enough to reproduce the image."""
    scene = prepared.scene
    camera = {**asdict(uniforms.camera), "near": uniforms.near, "far": uniforms.far}
    return {
        "Software": f"shadelab {__version__}",
        "mode": mode,
        "scene": scene.source or "(in memory)",
        "size": "{}x{}".format(*uniforms.size),
        "camera": json.dumps(camera),
        "material": json.dumps([{"mesh": obj.spec.mesh, **asdict(obj.spec.material)}
                                for obj in prepared.objects]),
        "lights": json.dumps([asdict(light) for light in scene.lights]),
        "ambient": json.dumps(list(scene.ambient)),
        "options": json.dumps({"two_sided": scene.render.two_sided,
                               "specular": scene.render.specular}),
        "engine": engine,
        "renderer": renderer,
    }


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
    from PIL import Image, ImageDraw

    height, width = frames[0].color8.shape[:2]
    bar = max(18, round(height * 0.07))
    canvas = Image.new("RGB", (width * len(frames), height + bar), (32, 32, 32))
    draw = ImageDraw.Draw(canvas)
    font = label_font(max(10, round(bar * 0.7)))
    for i, (frame, label) in enumerate(zip(frames, labels, strict=True)):
        canvas.paste(Image.fromarray(frame.color8, "RGB"), (i * width, bar))
        draw.text((i * width + width / 2, bar / 2), label, fill=(235, 235, 235), font=font,
                  anchor="mm")
    return np.asarray(canvas)


def render_modes(path, modes: list[str | None], size, engine_name: str, samples: int,
                 analysis: bool = True):
    """Load, prepare and render each mode (None: the scene's own). Analysis frames (float
    colour, depth, ids) are checked finite; analysis=False renders only GL's 8-bit image."""
    scene = api.load(path)
    if size is not None:
        scene = replace(scene, render=replace(scene.render, size=tuple(size)))
    prepared = api.prepare(scene)
    frames = [api.render(prepared, mode, engine_name=engine_name, samples=samples,
                         analysis=analysis) for mode in modes]
    for frame in frames:
        if frame.color is not None:
            assert_finite(frame)
    return prepared, frames


def write_frames(out, prepared: PreparedScene, frames: list[Frame], engine: str) -> None:
    """One file: a PNG (single image or labelled triptych), an NPZ or an NPY. With several
    modes the arrays gain a leading mode axis and the NPZ a `modes` array."""
    modes = [frame.mode for frame in frames]
    meta = metadata(prepared, frame_uniforms(prepared), ",".join(modes), engine,
                    frames[0].info.get("renderer", "shadelab NumPy reference"))
    several = len(frames) > 1

    def stacked(name):
        arrays = [getattr(frame, name) for frame in frames]
        return np.stack(arrays) if several else arrays[0]

    suffix = out.suffix.lower()
    if suffix == ".png":
        image = triptych(frames, [MODES[m].label for m in modes]) if several else stacked("color8")
        write_png(out, image, meta)
    elif suffix == ".npz":
        write_npz(out, color=stacked("color"), depth=stacked("depth"), face=stacked("face"),
                  modes=np.array(modes), metadata=np.array(json.dumps(meta)))
    else:
        write_npy(out, stacked("color"))


def render_main(args) -> int:
    out = check_output_path(args.output)
    check_samples(args.samples, args.engine)
    modes = list(MODE_NAMES) if args.mode == "all" else [args.mode]
    # A PNG needs only GL's 8-bit image: the lean target skips the float, id and depth reads.
    analysis = out.suffix.lower() != ".png"
    prepared, frames = render_modes(args.path, modes, args.size, args.engine, args.samples,
                                    analysis)
    write_frames(out, prepared, frames, args.engine)
    w, h = frames[0].size
    print(f"shadelab: wrote {out} ({w}x{h}, {', '.join(f.mode for f in frames)}, "
          f"{args.engine})", file=sys.stderr)
    return 0
