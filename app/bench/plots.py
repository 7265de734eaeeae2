"""The report's figures (matplotlib, Agg, imported here only): error against time with the
Pareto front, error against face count, error heat-maps, and the Mach-band scanline."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from app.bench.answer import BUDGETS_LSB, error_of, pareto_front, time_of
from app.bench.metrics import error_image, highlight_row, scanline
from app.io import atomic_write
from app.shading import CLASSIC, MODES

ZERO_FLOOR = 0.5  # an error of 0 LSB is drawn at 0.5 on the log axes


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    _pyplot().close(fig)
    return atomic_write(path, lambda f: f.write(buffer.getvalue()))


def _plain_log_axes(ax) -> None:
    """Log axes labelled 1, 2, 5, 10, 20, ... rather than 2x10^1 (the minor labels collide)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        axis.set_minor_formatter(NullFormatter())


def _faces_label(faces: int) -> str:
    return f"{faces / 1000:.3g}k" if faces >= 1000 else str(faces)


def _groups(sweeps):
    surfaces = list(dict.fromkeys(r["surface"] for r in sweeps))
    sizes = sorted({tuple(r["size"]) for r in sweeps}, key=lambda s: s[0] * s[1])
    return surfaces, sizes


def error_vs_time(sweeps: list[dict], path: Path, sizes=None) -> Path:
    """Log-log p99 8-bit error against ms/frame, one panel per surface and size."""
    plt = _pyplot()
    surfaces, all_sizes = _groups(sweeps)
    sizes = sizes or all_sizes
    fig, axes = plt.subplots(len(sizes), len(surfaces), figsize=(5.6 * len(surfaces),
                             4.6 * len(sizes)), squeeze=False, layout="constrained")
    for col, surface in enumerate(surfaces):
        for row, size in enumerate(sizes):
            ax = axes[row][col]
            group = [r for r in sweeps if r["surface"] == surface and tuple(r["size"]) == size]
            points = [(time_of(r), max(error_of(r), ZERO_FLOOR)) for r in group]
            for mode in CLASSIC:
                mine = sorted((r for r in group if r["mode"] == mode), key=lambda r: r["faces"])
                xs = [time_of(r) for r in mine]
                ys = [max(error_of(r), ZERO_FLOOR) for r in mine]
                ax.plot(xs, ys, "o-", color=MODES[mode].color, label=MODES[mode].label, ms=4, lw=1)
                for r, x, y in zip(mine, xs, ys, strict=True):
                    ax.annotate(_faces_label(r["faces"]), (x, y), fontsize=6,
                                xytext=(3, 3), textcoords="offset points", color=MODES[mode].color)
            front = [points[i] for i in pareto_front(points)]
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="k",
                    lw=2.2, alpha=0.35, label="Pareto front")
            ax.plot([p[0] for p in front], [p[1] for p in front], "o", mfc="none", mec="k",
                    ms=9)
            for budget in BUDGETS_LSB:
                ax.axhline(budget, color="grey", ls=":", lw=0.8)
            ax.set_xscale("log")
            ax.set_yscale("log")
            _plain_log_axes(ax)
            ax.set_xlabel("time per frame, ms (median)")
            ax.set_ylabel("99th-percentile error, 8-bit LSB")
            ax.set_title(f"{surface}, {size[0]}x{size[1]} (labels: faces)", fontsize=10)
            ax.grid(True, which="both", alpha=0.2)
            ax.legend(fontsize=7)
    fig.suptitle("Error against cost: dotted lines are the 1, 4 and 16 LSB budgets; "
                 f"0 LSB drawn at {ZERO_FLOOR}", fontsize=10)
    return _save(fig, path)


def error_vs_faces(sweeps: list[dict], path: Path) -> Path:
    """p99 8-bit error and highlight RMS against face count, per method and size."""
    plt = _pyplot()
    surfaces, sizes = _groups(sweeps)
    fig, axes = plt.subplots(len(surfaces), 2, figsize=(11, 4.2 * len(surfaces)),
                             squeeze=False, layout="constrained")
    styles = ["-", "--", ":", "-."]
    panels = (("99th-percentile error, 8-bit LSB", lambda r: max(error_of(r), ZERO_FLOOR)),
              ("highlight RMS error, float", lambda r: r["error"]["highlight_float"]["rms"]))
    for row, surface in enumerate(surfaces):
        for col, (label, value) in enumerate(panels):
            ax = axes[row][col]
            for k, size in enumerate(sizes):
                for mode in CLASSIC:
                    mine = sorted((r for r in sweeps if r["surface"] == surface
                                   and r["mode"] == mode and tuple(r["size"]) == size),
                                  key=lambda r: r["faces"])
                    ax.plot([r["faces"] for r in mine], [max(value(r), 1e-7) for r in mine],
                            "o", ls=styles[k % len(styles)], color=MODES[mode].color, ms=3, lw=1,
                            label=f"{MODES[mode].label} {size[0]}x{size[1]}")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("faces")
            ax.set_ylabel(label)
            ax.set_title(surface, fontsize=10)
            ax.grid(True, which="both", alpha=0.2)
            ax.legend(fontsize=6, ncol=2)
    return _save(fig, path)


def heatmaps(surface: str, truth, frames: dict, caption: str, path: Path) -> Path:
    """The truth, then each method's per-pixel 8-bit error (shared scale, square-root
    colour map); pixels covered by only one of GPU and truth in magenta."""
    plt = _pyplot()
    from matplotlib.colors import PowerNorm

    maps = {mode: error_image(frame, truth) for mode, frame in frames.items()}
    vmax = max(1.0, max(float(np.nanmax(e)) for e, _ in maps.values()))
    fig, axes = plt.subplots(1, 1 + len(maps), figsize=(4.2 * (1 + len(maps)), 4.4),
                             layout="constrained")
    axes[0].imshow(np.clip(truth.color, 0, 1))
    axes[0].set_title(f"{surface}: ground truth", fontsize=9)
    image = None
    for ax, (mode, (error, silhouette)) in zip(axes[1:], maps.items(), strict=True):
        image = ax.imshow(error, cmap="magma", norm=PowerNorm(0.5, vmin=0, vmax=vmax))
        overlay = np.zeros((*silhouette.shape, 4))
        overlay[silhouette] = (1.0, 0.0, 1.0, 1.0)
        ax.imshow(overlay)
        ax.set_title(f"{MODES[mode].label}: max {np.nanmax(error):.0f}, "
                     f"p99 {np.nanpercentile(error, 99):.0f} LSB", fontsize=9)
    for ax in axes:
        ax.set_axis_off()
    fig.colorbar(image, ax=list(axes[1:]), shrink=0.8, label="|GPU − truth|, 8-bit LSB")
    fig.suptitle(caption, fontsize=9)
    return _save(fig, path)


def mach_bands(truth, frames: dict, faces: int, path: Path) -> Path:
    """The scanline through the true highlight across a coarse sphere: intensity and its
    derivative under the three methods; dotted lines where the scanline crosses an edge."""
    plt = _pyplot()
    row = highlight_row(truth)
    fig, axes = plt.subplots(3, 1, figsize=(10, 10),
                             gridspec_kw={"height_ratios": [1.1, 1.4, 1.0]})
    strip = np.concatenate([frames[m].color8 for m in CLASSIC], axis=1)
    axes[0].imshow(strip)
    axes[0].axhline(row, color="yellow", lw=0.8)
    axes[0].set_title(" | ".join(MODES[m].label for m in CLASSIC) + f" — {faces} faces, "
                      f"scanline row {row}", fontsize=9)
    axes[0].set_axis_off()
    face_row = frames["phong"].face[row]
    edges = np.flatnonzero((face_row[1:] != face_row[:-1]) & (face_row[1:] >= 0)
                           & (face_row[:-1] >= 0)) + 0.5
    x = np.arange(truth.color.shape[1])
    axes[1].plot(x, scanline(truth.color, truth.covered, row), color="k", lw=2.5, alpha=0.35,
                 label="truth")
    for mode, frame in frames.items():
        profile = scanline(frame.color, frame.face >= 0, row)
        axes[1].plot(x, profile, color=MODES[mode].color, lw=1, label=MODES[mode].label)
        axes[2].plot(x[1:] - 0.5, np.diff(profile), color=MODES[mode].color, lw=1,
                     label=MODES[mode].label)
    truth_slope = np.diff(scanline(truth.color, truth.covered, row))
    axes[2].plot(x[1:] - 0.5, truth_slope, color="k", lw=2.5, alpha=0.35, label="truth")
    # Flat's jumps would flatten everything else: clip the axis to the smooth profiles' range.
    smooth = [truth_slope, *(np.diff(scanline(f.color, f.face >= 0, row))
                             for m, f in frames.items() if m != "flat")]
    limit = 1.3 * max(float(np.nanmax(np.abs(v))) for v in smooth)
    axes[2].set_ylim(-limit, limit)
    for ax in axes[1:]:
        for edge in edges:
            ax.axvline(edge, color="grey", ls=":", lw=0.7)
        ax.set_xlabel("pixel column")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.2)
    axes[1].set_ylabel("intensity (mean of RGB)")
    axes[2].set_ylabel("d intensity / d column (flat's jumps clipped)")
    axes[1].set_title("Flat: intensity jumps at edges. Gouraud: continuous, slope jumps at "
                      "edges (Mach bands), highlight missed. Phong: catches the highlight",
                      fontsize=9)
    return _save(fig, path)
