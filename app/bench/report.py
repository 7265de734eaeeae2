"""report.md from the results: the answer, the method, the tables, the figures."""

from __future__ import annotations

from app.bench.answer import BUDGETS_LSB, answer_sentences
from app.bench.metrics import HIGHLIGHT_FRACTION, PERCENTILE
from app.shading import CLASSIC, MODES

TIMING_NOTE = {
    "wall": ("wall time per frame: `GLEngine.draw` (target clear and every object, no "
             "readback) then `ctx.finish()`, `time.perf_counter` around both. This is a software "
             "rasteriser, where GL timer queries read ~27x low (they count per-tile work), so "
             "they are not used; the CPU cores are shared with whatever else runs."),
    "gpu-timer": ("GPU time per frame from GL_TIME_ELAPSED queries around `GLEngine.draw`, "
                  "with `ctx.finish()` after each; wall time is recorded beside it."),
}


def _table(header: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines + [""]


def _ms(record) -> str:
    return f"{record['time_ms']['median']:.3f}"


def _sweep_tables(sweeps: list[dict]) -> list[str]:
    lines = []
    groups = list(dict.fromkeys((r["surface"], tuple(r["size"])) for r in sweeps))
    for surface, size in groups:
        rows = []
        for r in (r for r in sweeps if r["surface"] == surface and tuple(r["size"]) == size):
            (name, value), = r["parameter"].items()
            e = r["error"]
            rows.append([f"{name} {value}", f"{r['faces']:,}", f"{r['vertices']:,}",
                         f"{r['buffer_bytes'] / 1024:,.1f}", MODES[r["mode"]].label, _ms(r),
                         f"{e['float']['rms']:.5f}", f"{e['lsb']['p99']:.0f}",
                         f"{e['lsb']['max']:.0f}", f"{e['highlight_float']['rms']:.5f}",
                         f"{e['highlight_lsb']['max']:.0f}", e["silhouette_pixels"]])
        lines += [f"### {surface}, {size[0]}x{size[1]}", ""]
        lines += _table(["tessellation", "faces", "vertices", "buffers KiB", "method",
                         "ms/frame", "RMS (float)", "p99 LSB", "max LSB",
                         "highlight RMS (float)", "highlight max LSB", "silhouette px"], rows)
    return lines


def _answer_table(answers: list[dict]) -> list[str]:
    rows = []
    for a in answers:
        best = a["best"]
        cell = "none" if best is None else (
            f"{MODES[best['mode']].label}, {best['faces']:,} faces, {best['time_ms']:.2f} ms")
        per_mode = ["–" if c is None else f"{c['faces']:,} f, {c['time_ms']:.2f} ms"
                    for c in a["per_mode"].values()]
        rows.append([a["surface"], "{}x{}".format(*a["size"]), a["criterion"],
                     a["budget_lsb"], cell, *per_mode])
    return _table(["surface", "size", "criterion", "budget LSB", "cheapest",
                   *[f"cheapest {MODES[m].label}" for m in CLASSIC]], rows)


def _programs(records: list[dict]) -> list[str]:
    if not records:
        return []
    first = records[0]
    rows = [[MODES[r["mode"]].label, r["variant"], _ms(r),
             f"{r['max_difference_from_specialised']:.2e}"] for r in records]
    lines = [f"Sphere `{first['mesh']}` ({first['faces']:,} faces) at "
             "{}x{}: the specialised program (light counts, terms and the specular form "
             "compiled in) against the general one (uniform light arrays of the maximum size, "
             "a loop with run-time counts). The images must agree.".format(*first["size"]), ""]
    lines += _table(["method", "program", "ms/frame", "max |general − specialised|"], rows)
    for mode in CLASSIC:
        pair = {r["variant"]: r["time_ms"]["median"] for r in records if r["mode"] == mode}
        if len(pair) == 2 and pair["specialised"] > 0:
            lines.append(f"- {MODES[mode].label}: general / specialised time = "
                         f"{pair['general'] / pair['specialised']:.2f}")
    return lines + [""]


def _specular(records: list[dict]) -> list[str]:
    if not records:
        return []
    first = records[0]
    rows = [[f"{r['shininess']:g}", r["form"], _ms(r),
             f"{r['error']['highlight_float']['max']:.2e}",
             f"{r['error']['highlight_lsb']['max']:.0f}", f"{r['error']['lsb']['p99']:.0f}",
             f"{r['max_difference_between_forms']:.2e}"] for r in records]
    return [f"Phong on `{first['mesh']}` ({first['faces']:,} faces) at "
            "{}x{}, against the exact float64 truth (which is the same for both forms).".format(
                *first["size"]), "",
            *_table(["shininess α", "form", "ms/frame", "highlight max error (float)",
                     "highlight max LSB", "p99 LSB", "max |naive − stable| (float)"], rows)]


def _meshes(records: list[dict], meshes_dir) -> list[str]:
    if not records:
        return [f"Skipped: no shared meshes found (looked in `{meshes_dir}`).", ""]
    lines = ["There is no analytic truth for these: the stand-in is **Phong shading of a "
             "Loop-subdivided copy** (Loop smooths and slightly shrinks the surface, so "
             "silhouettes differ and the stand-in has Phong's own small error).", ""]
    rows = [[r["mesh"], r["truth"], f"{r['faces']:,}", MODES[r["mode"]].label, _ms(r),
             f"{r['error']['float']['rms']:.5f}", f"{r['error']['lsb']['p99']:.0f}",
             f"{r['error']['highlight_float']['rms']:.5f}", r["error"]["silhouette_pixels"]]
            for r in records]
    return lines + _table(["mesh", "stand-in truth", "faces", "method", "ms/frame",
                           "RMS (float)", "p99 LSB", "highlight RMS (float)", "silhouette px"],
                          rows)


def _ratio(mach: dict, key: str, mode: str) -> str:
    truth = mach[key]["truth"]
    return f"{mach[key][mode] / truth:.1f}x" if truth > 0 else "n/a (truth 0)"


def _mach(mach: dict) -> list[str]:
    rows = [[label, f"{mach['max_step'][key]:.4f}", f"{mach['max_slope_jump'][key]:.4f}"]
            for key, label in (*((m, MODES[m].label) for m in CLASSIC), ("truth", "truth"))]
    return [f"Row {mach['row']} (through the true highlight) across the {mach['faces']}-face "
            f"sphere, at its {mach['edge_crossings']} crossings of a triangle edge inside the "
            "silhouette: the largest jump of intensity across an edge, |p[k+1] − p[k]|, and of "
            "its slope, |(p[k+2] − p[k+1]) − (p[k] − p[k−1])|; the truth's row shows what the "
            "smooth surface does at the same columns. A jump in intensity is a visible edge; "
            "a jump in slope alone is seen as a Mach band.", "",
            *[f"- {MODES[m].label}: intensity jump {_ratio(mach, 'max_step', m)}, slope jump "
              f"{_ratio(mach, 'max_slope_jump', m)} the truth's" for m in CLASSIC], "",
            *_table(["", "max intensity jump at an edge", "max slope jump at an edge"], rows),
            "![Mach bands](mach_bands.png)", ""]


def render_report(results: dict) -> str:
    s = results["settings"]
    largest = max((tuple(x) for x in s["sizes"]), key=lambda v: v[0] * v[1])
    headline = [a for a in results["answers"] if tuple(a["size"]) == largest]
    m = results["machine"]
    lines = [
        "# shadelab bench: speed against error", "",
        f"- Command: `{results['command']}` ({s['plan']} plan), started {results['started_utc']}, "
        f"took {results['duration_s']:.1f} s",
        f"- Machine: {m['cpu']}, {m['cores']} cores; {m['platform']}; Python {m['python']}, "
        f"NumPy {m['numpy']}",
        f"- GL renderer: {results['gl']['renderer']}",
        f"- Timing: {TIMING_NOTE[results['gl']['timing']]} The draws of one tessellation "
        f"are timed round-robin; every block is visited {s['passes']} times (warm-up "
        f"{s['warmup']}, then {s['repeats']} runs each time) and the median is over the "
        f"{s['passes'] * s['repeats']} pooled runs.", "",
        "The answer (the cheapest method and tessellation for each error budget) is the last "
        "section.", "",
        "## How it is measured", "",
        "- **Ground truth** (`app/bench/truth.py`): for every pixel centre (i + 0.5, j + 0.5) "
        "a float64 ray from the eye through the same perspective and view; the first hit of "
        "the true sphere (quadratic) or torus (quartic: batched companion-matrix "
        "eigenvalues, Newton-polished, verified on the exact distance function) with its "
        "true normal; shaded by "
        "`app/reference/shade.py`'s `Lighting` (the mirror of lighting.glsl) fed with the "
        "view-space uniforms of `frame_uniforms`, in float64, with the exact specular power.",
        "- **Error** over the pixels both the GPU and the truth cover. A pixel's error is its "
        "largest channel error. Float: |GPU float32 colour − truth| (unclamped). 8-bit: "
        "|GL's 8-bit output − the truth rounded as GL rounds| in LSB (1/255). RMS is over "
        f"channels, p{PERCENTILE:g} and max over pixels. **Highlight region**: pixels where the "
        f"true specular term is at least {HIGHLIGHT_FRACTION:g} of its peak. **Silhouette "
        "disagreement**: pixels covered by exactly one of GPU and truth.",
        "- **Cost**: time per frame as above; vertices (the provoking-vertex layout) and "
        "buffer bytes (vertex + index buffer) from the layout.", "",
        "## Error against cost", "",
        "![error against time](headline.png)", "",
        "All sizes: ![error against time, all sizes](error_vs_time.png)", "",
        "![error against face count](error_vs_faces.png)", "",
        "## Heat-maps", "",
        *[f"![{name}](heatmaps_{name}.png)" for name in ("sphere", "torus")], "",
        "## Mach bands", "", *_mach(results["mach_bands"]),
        "## Specialised against general programs", "", *_programs(results["programs"]),
        "## Stable against naive specular", "", *_specular(results["specular_forms"]),
        "## Meshes with no analytic form", "",
        *_meshes(results["meshes"], s["meshes_dir"]),
        "## Ground-truth images", "",
        *_table(["case", "kind", "size", "covered pixels", "seconds"],
                [[t["case"], t["kind"], "{}x{}".format(*t["size"]), t["covered_pixels"],
                  f"{t['seconds']:.2f}"] for t in results["truth"]]),
        "## Sweep tables", "", *_sweep_tables(results["sweeps"]),
        "## The answer", "",
        f"Cheapest method and tessellation whose 99th-percentile 8-bit error is within each "
        f"budget ({', '.join(map(str, BUDGETS_LSB))} LSB), at {largest[0]}x{largest[1]}:", "",
        *answer_sentences(headline), "",
        "All sizes, and the stricter criterion (the maximum error over the compared pixels):",
        "", *_answer_table(results["answers"]),
    ]
    return "\n".join(lines).rstrip() + "\n"
