"""The report's figures (matplotlib, Agg, imported only here), each a job of the run.

Every time carries its bootstrap interval as an error bar; labels are placed only where they
collide with no other label; heat maps are signed (GPU − truth) on a diverging scale, averaged
down by whole blocks and drawn at an integer zoom (no resampling, so no moiré).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from app.bench.answer import pareto_front
from app.bench.cases import PRIMARY_PLACEMENT, PRIMARY_SHININESS
from app.bench.convergence import METRICS
from app.bench.mach import MACH_SIGMA_DEG, angle_profile, curvature_response
from app.frame import assert_finite
from app.io import atomic_write
from app.shading import CLASSIC, MODES
from app.truth.metrics import BUDGETS_LSB, error_image
from app.uniforms import frame_uniforms

ZERO_FLOOR = 0.5  # an error of 0 LSB is drawn at 0.5 on the log axes
HEATMAP_PIXELS = 256  # heat maps are averaged down to at most this many pixels a side
CLIP_PERCENTILE = 99.5  # the heat maps' colour scale ends here (the rest saturates)
DPI = 110


def color(mode: str) -> str:
    return MODES[mode].color


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path, tight: bool = True) -> Path:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight" if tight else None)
    _pyplot().close(fig)
    return atomic_write(path, lambda f: f.write(buffer.getvalue()))


def _plain_log_axes(ax, axes=("x", "y")) -> None:
    """Log axes labelled 1, 2, 5, 10, 20, ... rather than 2x10^1 (the minor labels collide);
    no minor ticks (matplotlib spends most of a figure's time laying out log minor ticks)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator

    for name in axes:
        axis = ax.xaxis if name == "x" else ax.yaxis
        axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        axis.set_minor_locator(NullLocator())


def place_labels(ax, labels: list[tuple[str, float, float, str]], fontsize=6.5) -> int:
    """Annotate (text, x, y, colour) points, trying four offsets each and dropping a label
    whose box would overlap one already placed or leave the axes. Text boxes are estimated
    from the font size (no text is laid out until its place is chosen). Returns how many
    were placed. Call after the axes' limits and layout are final."""
    from matplotlib.transforms import Bbox

    points_to_px = ax.figure.dpi / 72.0
    char_w, char_h = 0.62 * fontsize * points_to_px, 1.25 * fontsize * points_to_px
    gap = 4 * points_to_px
    frame = ax.get_window_extent()
    placed: list = []
    for text, x, y, colour in labels:
        px, py = ax.transData.transform((x, y))
        width, height = char_w * len(text), char_h
        for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            x0 = px + gap if sx > 0 else px - gap - width
            y0 = py + gap if sy > 0 else py - gap - height
            box = Bbox.from_bounds(x0, y0, width, height)
            inside = (box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0
                      and box.y1 <= frame.y1)
            if inside and not any(box.overlaps(other) for other in placed):
                placed.append(box)
                ax.annotate(text, (x, y), xytext=(sx * 4, sy * 4), textcoords="offset points",
                            fontsize=fontsize, color=colour, ha="left" if sx > 0 else "right",
                            va="bottom" if sy > 0 else "top")
                break
    return len(placed)


# ----------------------------------------------------------------------- error against time


def strict_error(record: dict) -> float:
    """The error the strict criterion compares with a budget: the larger of the union's and
    the highlight's 99th percentile."""
    e = record["error"]
    return max(e["union_lsb"]["p99"], e["highlight_lsb"]["p99"])


def _time_panel(ax, records, timings, title):
    points, labels = [], []
    for mode in CLASSIC:
        mine = sorted((r for r in records if r["mode"] == mode), key=lambda r: r["faces"])
        if not mine:
            continue
        t = [timings[_key(r)]["draw"] for r in mine]
        xs = np.array([x["median"] for x in t])
        xerr = np.array([[x["median"] - x["ci_low"] for x in t],
                         [x["ci_high"] - x["median"] for x in t]])
        ys = np.array([max(strict_error(r), ZERO_FLOOR) for r in mine])
        ax.errorbar(xs, ys, xerr=xerr, fmt="o-", color=color(mode), ms=3.5, lw=1, elinewidth=0.8,
                    capsize=2, label=MODES[mode].label)
        for r, x, y in zip(mine, xs, ys, strict=True):
            points.append((x, y))
            labels.append((str(next(iter(r["parameter"].values()))), x, y, color(mode)))
    front = [points[i] for i in pareto_front(points)]
    ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="k", lw=2.2,
            alpha=0.3, label="Pareto front")
    for budget in BUDGETS_LSB:
        ax.axhline(budget, color="grey", ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log_axes(ax)
    ax.set_xlabel("time per frame, ms (median, 95 % interval)")
    ax.set_ylabel("error, 8-bit LSB (p99, union and highlight)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.2)
    ax.legend(fontsize=7, loc="upper right")
    return labels


def _key(record):
    return (record["surface"], tuple(record["size"]), next(iter(record["parameter"].values())),
            record["mode"])


def error_vs_time(results: dict, path: Path, sizes) -> Path:
    plt = _pyplot()
    timings = {(t["surface"], tuple(t["size"]), next(iter(t["parameter"].values())),
                t["mode"]): t["time_ms"] for t in results["timings"]}
    surfaces = list(dict.fromkeys(t["surface"] for t in results["timings"]))
    fig, axes = plt.subplots(len(sizes), len(surfaces), squeeze=False, layout="constrained",
                             figsize=(5.2 * len(surfaces), 4.4 * len(sizes)))
    pending = []
    for col, surface in enumerate(surfaces):
        for row, size in enumerate(sizes):
            records = [r for r in results["sweeps"] if r["surface"] == surface
                       and tuple(r["size"]) == tuple(size) and r["normals"] == "computed"
                       and r["placement"] == PRIMARY_PLACEMENT
                       and r["shininess"] == PRIMARY_SHININESS]
            ax = axes[row][col]
            pending.append((ax, _time_panel(ax, records, timings, f"{surface}, {size[0]}x"
                                            f"{size[1]} (labels: tessellation)")))
    fig.suptitle("Error against cost on the lean target (no readback); dotted: the 1, 4 and 16 "
                 f"LSB budgets; 0 LSB drawn at {ZERO_FLOOR}", fontsize=10)
    fig.get_layout_engine().execute(fig)  # fix the axes positions before labels are placed
    for ax, labels in pending:
        place_labels(ax, labels)
    return _save(fig, path)


# ----------------------------------------------------------------------- convergence


def convergence_figure(results: dict, path: Path) -> Path:
    plt = _pyplot()
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullLocator

    items = results["convergence"]
    surfaces = list(dict.fromkeys(c["surface"] for c in items))
    metrics = list(METRICS)
    fig, axes = plt.subplots(len(metrics), len(surfaces), squeeze=False, layout="constrained",
                             figsize=(4.6 * len(surfaces), 3.9 * len(metrics)))
    for col, surface in enumerate(surfaces):
        for row, metric in enumerate(metrics):
            ax = axes[row][col]
            mine = [c for c in items if c["surface"] == surface and c["metric"] == metric]
            for c in mine:
                ax.plot(c["edge_length"], np.maximum(c["error"], 1e-7), "o",
                        ls="-" if c["normals"] == "computed" else "--", color=color(c["mode"]),
                        ms=3, lw=1)
            h = np.array([x for c in mine for x in c["edge_length"]])
            e = np.array([x for c in mine for x in c["error"] if x > 0])
            if h.size and e.size:
                h0, e0 = h.max(), float(np.median(e))
                span = np.array([h.min(), h.max()])
                for order, style in ((1, (0, (1, 2))), (2, (0, (5, 2)))):
                    ax.plot(span, e0 * (span / h0) ** order, color="grey", ls=style, lw=1)
            ax.set_xscale("log")
            ax.set_yscale("log")
            _plain_log_axes(ax, ("x",))
            ax.yaxis.set_minor_locator(NullLocator())
            ax.set_xlabel("mean edge length h (world units)")
            ax.set_ylabel(f"{metric.replace('_', ' ')} (float)")
            ax.set_title(f"{surface}: {metric.replace('_', ' ')}", fontsize=9)
            ax.grid(True, alpha=0.2)
    handles = [Line2D([], [], color=color(m), marker="o", ms=3, label=MODES[m].label)
               for m in CLASSIC]
    handles += [Line2D([], [], color="k", ls="-", label="computed normals"),
                Line2D([], [], color="k", ls="--", label="exact normals"),
                Line2D([], [], color="grey", ls=(0, (1, 2)), label="O(h) guide"),
                Line2D([], [], color="grey", ls=(0, (5, 2)), label="O(h²) guide")]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8)
    fig.suptitle("Error against edge length (log-log); fitted orders in the report",
                 fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------------- heat maps


def box_average(image: np.ndarray, limit: int = HEATMAP_PIXELS) -> np.ndarray:
    """Average whole factor x factor blocks (ignoring nan) down to at most `limit` a side."""
    factor = int(np.ceil(max(image.shape) / limit))
    if factor <= 1:
        return image
    h, w = (image.shape[0] // factor) * factor, (image.shape[1] // factor) * factor
    blocks = image[:h, :w].reshape(h // factor, factor, w // factor, factor)
    counts = np.isfinite(blocks).sum(axis=(1, 3))
    sums = np.nansum(blocks, axis=(1, 3))
    return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def heatmap_frames(runner, surface_name: str) -> list[tuple[int, str, dict | None, object]]:
    """(budget, mode, choice, frame) for every budget and method: the cheapest configuration
    of that method meeting the budget (strict criterion) at the largest size, re-rendered."""
    size = runner.largest
    out = []
    surface = next(s for s in runner.plan.surfaces if s.name == surface_name)
    for budget in BUDGETS_LSB:
        item = next(a for a in runner.results["answers"] if a["surface"] == surface_name
                    and tuple(a["size"]) == tuple(size) and a["criterion"] == "strict"
                    and a["budget_lsb"] == budget and a["placement"] == PRIMARY_PLACEMENT
                    and a["shininess"] == PRIMARY_SHININESS)
        for mode, choice in item["per_mode"].items():
            frame = None
            if choice is not None:
                value = next(iter(choice["parameter"].values()))
                prepared = runner.base[surface.name, value, "computed"]
                frame = runner.engine.render(prepared, frame_uniforms(prepared, size=size), mode)
                assert_finite(frame)
            out.append((budget, mode, choice, frame))
    return out


def heatmaps(runner, surface: str, path: Path) -> Path:
    plt = _pyplot()
    from matplotlib.colors import SymLogNorm

    truth = runner.artifacts.truths[surface]
    cells = heatmap_frames(runner, surface)
    maps = [(b, m, c, None if f is None else box_average(error_image(f, truth)))
            for b, m, c, f in cells]
    values = np.concatenate([np.abs(e[np.isfinite(e)]) for *_, e in maps if e is not None]
                            or [np.zeros(1)])
    vmax = max(4.0, float(np.percentile(values, CLIP_PERCENTILE)))  # silhouettes saturate
    norm = SymLogNorm(linthresh=1.0, linscale=0.8, vmin=-vmax, vmax=vmax, base=10)
    shown = box_average(truth.color[..., 0]).shape
    zoom = max(1, HEATMAP_PIXELS // max(shown))
    cell_px = np.array(shown[::-1]) * zoom  # (width, height) in screen pixels
    columns, rows = 1 + len(CLASSIC), len(BUDGETS_LSB)
    pad_x, pad_y, top, left = 24, 44, 70, 16
    width = left + columns * (cell_px[0] + pad_x) + 150
    height = top + rows * (cell_px[1] + pad_y) + 10
    fig = plt.figure(figsize=(width / DPI, height / DPI), dpi=DPI)

    def axes_at(row, col):
        x = left + col * (cell_px[0] + pad_x)
        y = height - top - (row + 1) * (cell_px[1] + pad_y) + pad_y
        return fig.add_axes((x / width, y / height, cell_px[0] / width, cell_px[1] / height))

    ax = axes_at(0, 0)
    step = int(np.ceil(max(truth.color.shape[:2]) / HEATMAP_PIXELS))
    ax.imshow(np.clip(truth.color[::step, ::step], 0, 1), interpolation="nearest")
    ax.set_title("ground truth", fontsize=8)
    ax.set_axis_off()
    image = None
    for budget, mode, choice, error in maps:
        ax = axes_at(BUDGETS_LSB.index(budget), 1 + CLASSIC.index(mode))
        ax.set_axis_off()
        if error is None:
            ax.text(0.5, 0.5, f"{MODES[mode].label}:\nno tessellation\nmeets {budget} LSB",
                    ha="center", va="center", fontsize=8, transform=ax.transAxes)
            continue
        image = ax.imshow(error, cmap="RdBu_r", norm=norm, interpolation="nearest")
        (name, value), = choice["parameter"].items()
        ax.set_title(f"{budget} LSB: {MODES[mode].label}, {name} {value}\n"
                     f"{choice['faces']:,} faces, p99 {choice['union_p99_lsb']:.0f} / "
                     f"highlight {choice['highlight_p99_lsb']:.0f}", fontsize=7.5)
    if image is not None:
        bar = fig.add_axes(((width - 125) / width, 0.15, 14 / width, 0.7))
        steps = [b for b in (1, 2, 4, 8, 16, 32, 64, 128) if b < vmax] + [vmax]
        ticks = sorted({0.0, *steps, *(-b for b in steps)})
        colorbar = fig.colorbar(image, cax=bar, extend="both", ticks=ticks,
                                label=f"GPU − truth, 8-bit LSB (red: too bright; ends at "
                                      f"the {CLIP_PERCENTILE:g}th percentile, ±{vmax:.0f})")
        colorbar.ax.set_yticklabels([f"{t:+.0f}" if t else "0" for t in ticks])
    size = runner.largest
    fig.suptitle(f"{surface} at {size[0]}x{size[1]}: each method's cheapest tessellation meeting "
                 f"each budget; signed error, {step}x{step} blocks averaged", fontsize=9,
                 y=1 - 8 / height, va="top")
    return _save(fig, path, tight=False)


# ----------------------------------------------------------------------- Mach bands


def mach_figure(runner, path: Path) -> Path:
    plt = _pyplot()
    truth, frames = runner.artifacts.mach
    profile = angle_profile(truth, frames)
    sigma = np.radians(MACH_SIGMA_DEG)
    fig, axes = plt.subplots(2 + len(frames), 1, figsize=(9, 3.0 + 1.9 * (1 + len(frames))),
                             layout="constrained",
                             gridspec_kw={"height_ratios": [1.5, 1.4, *[1.0] * len(frames)]})
    step = int(np.ceil(max(truth.color.shape[:2]) / 300))
    strip = np.concatenate([f.color8[::step, ::step] for f in frames.values()], axis=1)
    axes[0].imshow(strip, interpolation="nearest")
    axes[0].axhline(profile.row / step, color="yellow", lw=0.8)
    axes[0].set_axis_off()
    axes[0].set_title(" | ".join(MODES[m].label for m in frames)
                      + " — the row through the true highlight", fontsize=9)
    theta = np.degrees(profile.theta)
    edges = np.degrees(profile.edges)
    axes[1].plot(theta, profile.luminance["truth"], color="k", lw=2.5, alpha=0.35, label="truth")
    for mode in frames:
        axes[1].plot(theta, profile.luminance[mode], color=color(mode), lw=1,
                     label=MODES[mode].label)
    axes[1].set_ylabel("luminance")
    axes[1].legend(fontsize=8, ncol=4)
    grid, truth_response = curvature_response(profile.theta, profile.luminance["truth"], sigma)
    limit = 0.0
    responses = {}
    for mode in frames:
        _, responses[mode] = curvature_response(profile.theta, profile.luminance[mode], sigma)
        limit = max(limit, float(np.abs(responses[mode]).max()))
    for ax, mode in zip(axes[2:], frames, strict=True):
        ax.plot(np.degrees(grid), truth_response, color="k", lw=2.5, alpha=0.35, label="truth")
        ax.plot(np.degrees(grid), responses[mode], color=color(mode), lw=1.2,
                label=MODES[mode].label)
        ax.set_ylim(-1.1 * limit, 1.1 * limit)
        ax.set_ylabel("G''∗L, 1/rad²", fontsize=8)
        ax.legend(fontsize=8, loc="upper right")
    for ax in axes[1:]:
        for edge in edges:
            ax.axvline(edge, color="grey", ls=":", lw=0.7)
        ax.grid(True, alpha=0.2)
        ax.set_xlim(theta[0], theta[-1])
    axes[-1].set_xlabel("true surface angle along the row, degrees (dotted: triangle edges)")
    axes[1].set_title(f"Luminance along the row; below, its response to a centre-surround "
                      f"filter (G'' of σ = {MACH_SIGMA_DEG:g}° of surface angle): a Mach band is "
                      "a spike at an edge", fontsize=9)
    return _save(fig, path)


# ----------------------------------------------------------------------- temporal


def temporal_figure(runner, path: Path) -> Path:
    plt = _pyplot()
    tracks = runner.artifacts.temporal
    surfaces = list(dict.fromkeys(s for s, _ in tracks))
    fig, axes = plt.subplots(2, len(surfaces), squeeze=False, layout="constrained",
                             figsize=(5.0 * len(surfaces), 6.0))
    for col, surface in enumerate(surfaces):
        for mode in CLASSIC:
            if (surface, mode) not in tracks:
                continue
            peaks, positions, angles, true_peak = tracks[surface, mode]
            moved = np.linalg.norm(np.asarray(positions) - np.asarray(true_peak), axis=1)
            axes[0][col].plot(angles, np.asarray(peaks) * 255, "o-", ms=2.5, lw=1,
                              color=color(mode), label=MODES[mode].label)
            axes[1][col].plot(angles, moved, "o-", ms=2.5, lw=1, color=color(mode),
                              label=MODES[mode].label)
        axes[0][col].set_title(f"{surface} turned about its axis", fontsize=9)
        axes[0][col].set_ylabel("highlight peak, 8-bit LSB")
        axes[1][col].set_ylabel("distance from the true peak, px")
        axes[1][col].set_xlabel("turn, degrees")
        for ax in axes[:, col]:
            ax.grid(True, alpha=0.2)
            ax.legend(fontsize=7)
    fig.suptitle("Popping: the true image does not change as the object turns", fontsize=10)
    return _save(fig, path)


# ----------------------------------------------------------------------- cost model


def cost_model_figure(results: dict, path: Path) -> Path:
    plt = _pyplot()
    model = results["cost_model"]
    fig, ax = plt.subplots(figsize=(5.6, 5.0), layout="constrained")
    low, high = np.inf, 0.0
    for mode, fit in model.items():
        mine = [t for t in results["timings"] if t["mode"] == mode]
        measured = np.array([t["time_ms"]["draw"]["median"] for t in mine])
        predicted = (fit["a_ms"] + fit["b_ms_per_face"] * np.array([t["faces"] for t in mine])
                     + fit["c_ms_per_pixel"] * np.array([t["covered_pixels"] for t in mine]))
        ax.plot(measured, np.maximum(predicted, 1e-3), "o", ms=3, color=color(mode),
                alpha=0.7, label=MODES[mode].label)
        held = fit["held_out"]
        ax.plot(held["measured_ms"], held["predicted_ms"], "*", ms=12, mec="k",
                color=color(mode))
        low, high = min(low, measured.min()), max(high, measured.max())
    ax.plot([low, high], [low, high], color="grey", lw=1, ls="--", label="prediction = measure")
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log_axes(ax)
    ax.set_xlabel("measured, ms (median)")
    ax.set_ylabel("a + b·faces + c·pixels, ms")
    ax.set_title("Cost model per method (stars: held out of the fit)", fontsize=9)
    ax.grid(True, alpha=0.2)
    ax.legend(fontsize=8)
    return _save(fig, path)


# ----------------------------------------------------------------------- the list


def jobs(runner) -> list[tuple[str, float, object]]:
    """(file name, cost, draw(out) -> Path) for every figure of the run."""
    largest = [runner.largest]
    sizes = list(runner.plan.sizes)
    out = [("headline.png", 2.0, lambda d: error_vs_time(runner.results, d / "headline.png",
                                                         largest)),
           ("error_vs_time.png", 4.0, lambda d: error_vs_time(runner.results,
                                                              d / "error_vs_time.png", sizes)),
           ("convergence.png", 2.0, lambda d: convergence_figure(runner.results,
                                                                 d / "convergence.png")),
           ("mach_bands.png", 2.0, lambda d: mach_figure(runner, d / "mach_bands.png")),
           ("temporal.png", 1.5, lambda d: temporal_figure(runner, d / "temporal.png")),
           ("cost_model.png", 1.0, lambda d: cost_model_figure(runner.results,
                                                              d / "cost_model.png"))]
    pixels = largest[0][0] * largest[0][1]
    for surface in runner.plan.surfaces:
        name = f"heatmaps_{surface.name}.png"
        out.append((name, 2.0 + 9 * pixels / 1e6,
                    lambda d, s=surface.name, n=name: heatmaps(runner, s, d / n)))
    return out

