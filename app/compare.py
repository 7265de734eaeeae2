"""GPU against the NumPy reference: agreement statistics, verdicts, heat maps; ``shadelab compare``.

What compare tolerates, and why, is app/tolerance.py (every constant a verdict uses) and
docs/reference.md#tolerances.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from app import tolerance
from app.frame import Frame
from app.tolerance import (
    EQUAL8_MIN,
    EQUAL8_SHARE,
    FACE_MISMATCH_MIN,
    FACE_MISMATCH_SHARE,
    MAX_LSB,
    colour_tolerance,
    material_images,
    rounding_explains,
)


@dataclass
class Agreement:
    mode: str
    covered: int  # pixels covered in the GPU frame
    covered_reference: int
    face_mismatch: int  # pixels whose face id differs (coverage included)
    agreeing: int  # covered pixels with equal face ids
    max_error: float  # float32 colour, over agreeing pixels
    rms_error: float
    p999_error: float
    over_tolerance: int  # agreeing pixels beyond the per-pixel colour tolerance
    worst_ratio: float  # max of error / tolerance
    equal8_share: float  # share of equal 8-bit channels over agreeing pixels
    unequal8: int  # 8-bit channels that differ, over agreeing pixels
    unexplained8: int  # of those, channels with no rounding boundary within the tolerance
    max_lsb: int
    nonfinite_gl: int
    nonfinite_reference: int
    depth_max_error: float

    def failures(self) -> list[str]:
        allowed = max(FACE_MISMATCH_MIN, FACE_MISMATCH_SHARE * max(self.covered, 1))
        out = []
        if self.nonfinite_gl or self.nonfinite_reference:
            out.append(f"non-finite values (gl {self.nonfinite_gl}, reference "
                       f"{self.nonfinite_reference})")
        if self.face_mismatch > allowed:
            out.append(f"{self.face_mismatch} face-id mismatches (allowed {allowed:.0f})")
        if self.over_tolerance:
            out.append(f"{self.over_tolerance} pixels beyond the colour tolerance (worst "
                       f"{self.worst_ratio:.2f}x)")
        if self.equal8_share < EQUAL8_SHARE and self.unequal8 > EQUAL8_MIN:
            out.append(f"8-bit equal on {self.equal8_share:.4%} of channels (need "
                       f"{EQUAL8_SHARE:.2%})")
        if self.unexplained8:
            out.append(f"{self.unexplained8} 8-bit channels differ where no rounding boundary "
                       "lies within the colour tolerance")
        if self.max_lsb > MAX_LSB:
            out.append(f"8-bit difference of {self.max_lsb} LSB (allowed {MAX_LSB})")
        return out


def agreement(gl: Frame, ref: Frame, prepared) -> tuple[Agreement, np.ndarray]:
    """Statistics and the per-pixel colour error image (NaN where faces disagree)."""
    covered = gl.face >= 0
    agree = covered & (gl.face == ref.face)
    error = np.abs(gl.color.astype(np.float64) - ref.color.astype(np.float64)).max(axis=-1)
    alpha, diffuse_scale, specular_scale, colour_scale = material_images(prepared, ref.face)
    tolerance = colour_tolerance(ref.color, gl.mode, alpha, diffuse_scale, specular_scale,
                                 colour_scale, prepared.scene.render.specular)
    e = error[agree]
    ratio = (error / tolerance)[agree]
    d8 = np.abs(gl.color8.astype(np.int16) - ref.color8.astype(np.int16))[agree]
    explained = rounding_explains(ref.color, tolerance)[agree]
    stats = Agreement(
        mode=gl.mode,
        covered=int(covered.sum()), covered_reference=int((ref.face >= 0).sum()),
        face_mismatch=int((gl.face != ref.face).sum()), agreeing=int(agree.sum()),
        max_error=float(e.max()) if e.size else 0.0,
        rms_error=float(np.sqrt(np.mean(e ** 2))) if e.size else 0.0,
        p999_error=float(np.percentile(e, 99.9)) if e.size else 0.0,
        over_tolerance=int((ratio > 1).sum()),
        worst_ratio=float(ratio.max()) if ratio.size else 0.0,
        equal8_share=float(np.mean(d8 == 0)) if d8.size else 1.0,
        unequal8=int(np.count_nonzero(d8)),
        unexplained8=int(np.count_nonzero((d8 != 0) & ~explained)),
        max_lsb=int(d8.max()) if d8.size else 0,
        nonfinite_gl=int((~np.isfinite(gl.color)).sum() + (~np.isfinite(gl.depth)).sum()),
        nonfinite_reference=int((~np.isfinite(ref.color)).sum()
                                + (~np.isfinite(ref.depth)).sum()),
        depth_max_error=float(np.abs(gl.depth - ref.depth)[agree].max()) if agree.any() else 0.0,
    )
    return stats, np.where(agree, error, np.nan)


def heat_map(error: np.ndarray, face_mismatch: np.ndarray) -> np.ndarray:
    """RGB: log10 error from 1e-8 (dark) to 1e-3 (bright), face-id mismatches in magenta."""
    from matplotlib import colormaps

    with np.errstate(divide="ignore", invalid="ignore"):
        level = (np.log10(np.maximum(error, 1e-8)) + 8) / 5
    rgb = colormaps["inferno"](np.clip(np.nan_to_num(level, nan=0.0), 0, 1))[..., :3]
    rgb[np.isnan(error)] = 0.08
    rgb[face_mismatch] = (1.0, 0.0, 1.0)
    return (rgb * 255).round().astype(np.uint8)


def _table(results: list[Agreement]) -> str:
    rows = [("mode", "covered", "face ≠", "max err", "rms err", "p99.9 err", "8-bit =",
             "max LSB", "non-finite", "verdict")]
    for r in results:
        failures = r.failures()
        rows.append((r.mode, str(r.covered), str(r.face_mismatch), f"{r.max_error:.2e}",
                     f"{r.rms_error:.2e}", f"{r.p999_error:.2e}", f"{r.equal8_share:.4%}",
                     str(r.max_lsb), str(r.nonfinite_gl + r.nonfinite_reference),
                     "ok" if not failures else "FAIL: " + "; ".join(failures)))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]) - 1)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False))
                     + "  " + row[-1] for row in rows)


def tolerances() -> dict[str, float]:
    """The constants every verdict uses (in --json output, so a report names them)."""
    return {"face_mismatch_share": FACE_MISMATCH_SHARE, "face_mismatch_min": FACE_MISMATCH_MIN,
            "equal8_share": EQUAL8_SHARE, "equal8_min": EQUAL8_MIN, "max_lsb": MAX_LSB,
            "eval_abs": tolerance.EVAL_ABS, "attribute_abs": tolerance.ATTRIBUTE_ABS,
            "stable_rel": tolerance.STABLE_REL,
            "naive_rel_per_alpha": tolerance.NAIVE_REL_PER_ALPHA}


def _output_folder(path) -> Path | None:
    """The heat-map folder, created if missing; refused before any rendering if unusable."""
    from app.errors import ShadelabError

    if not path:
        return None
    from app.io import check_name_length
    from app.paths import os_error_text

    out = Path(path)
    check_name_length(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ShadelabError("--out must be a folder, and this is a file", out) from None
    except OSError as exc:
        raise ShadelabError(f"cannot create the --out folder: {os_error_text(exc)}",
                            out) from None
    return out


def compare_main(args) -> int:
    from app.engines import engine
    from app.frame import assert_finite
    from app.io import write_png
    from app.loading import load
    from app.prepared import MeshCache, prepare_scene
    from app.render_options import check_reference_size
    from app.shading import MODE_NAMES
    from app.uniforms import frame_uniforms

    cache = MeshCache()
    scene = load(args.path, cache).with_render(size=args.size and tuple(args.size),
                                               specular_model=args.specular_model)
    check_reference_size(scene.render.size)  # before the mesh is prepared or a pixel drawn
    out = _output_folder(args.out)
    prepared = prepare_scene(scene, cache)
    uniforms = frame_uniforms(prepared)
    gl_engine, ref_engine = engine("gl"), engine("numpy")
    modes = list(MODE_NAMES) if args.mode == "all" else [args.mode]
    results = []
    for mode in modes:
        gl = gl_engine.render(prepared, uniforms, mode)
        ref = ref_engine.render(prepared, uniforms, mode)
        assert_finite(ref)  # the reference must never produce NaN: that is a bug
        stats, error = agreement(gl, ref, prepared)
        results.append(stats)
        if out is not None:
            write_png(out / f"{mode}-error.png", heat_map(error, gl.face != ref.face))
    failed = any(r.failures() for r in results)
    if args.json:
        print(json.dumps({"scene": scene.source, "size": list(uniforms.size),
                          "renderer": gl_engine.renderer_string,
                          "tolerances": tolerances(),
                          "results": [{**asdict(r), "failures": r.failures()} for r in results],
                          "ok": not failed}, indent=2))
    else:
        print(f"{scene.source}  {uniforms.size[0]}x{uniforms.size[1]}  "
              f"GL: {gl_engine.renderer_string}")
        print(_table(results))
    if failed:
        print("shadelab: compare: tolerances exceeded", file=sys.stderr)
    return 1 if failed else 0
