"""report.md (and the README's answer section) from the results: the answer first, then how
it is measured, then every table behind it."""

from __future__ import annotations

from app.bench.answer import CRITERIA, answer_sentence
from app.bench.cases import PRIMARY_PLACEMENT, PRIMARY_SHININESS
from app.bench.convergence import ASYMPTOTIC_ORDER, FIT_LEVELS
from app.shading import CLASSIC, MODES
from app.truth.metrics import BUDGETS_LSB

NO_DEVICE = ("No hardware GPU was available to this run: every time here is Mesa llvmpipe, a "
             "software rasteriser on the CPU cores listed. On a hardware GPU the costs differ "
             "(per-pixel work is far cheaper there, so finer meshes and Phong shading cost "
             "relatively less): rerun `shadelab bench` on that machine for its answer.")


def _table(header: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines + [""]


def _ci(t: dict) -> str:
    return f"{t['median']:.2f} [{t['ci_low']:.2f}–{t['ci_high']:.2f}]"


def _size(size) -> str:
    return f"{size[0]}x{size[1]}"


def _largest(results):
    return max((tuple(s) for s in results["settings"]["sizes"]), key=lambda v: v[0] * v[1])


def _primary(item: dict) -> bool:
    return item["placement"] == PRIMARY_PLACEMENT and item["shininess"] == PRIMARY_SHININESS


def _value(record) -> int:
    return next(iter(record["parameter"].values()))


def machine_line(results: dict) -> str:
    m, load = results["machine"], results["load"]
    threads = m["lp_num_threads"] or "unset (llvmpipe's default: one thread per core)"
    return (f"{m['cpu']}, {m['cores']} usable cores (of {m['cpu_count']}), LP_NUM_THREADS "
            f"{threads}; load average {load['before'][0]:.2f} before, {load['after'][0]:.2f} "
            f"after; {m['platform']}; Python {m['python']}, NumPy {m['numpy']}")


def repeatability_line(results: dict) -> str:
    r = results["repeatability"]["strict"]
    n = results["settings"]["timing"]["schedules"]
    return (f"Repeatability: the timing schedule ran {n} times, independently shuffled; "
            f"{r['consistent']} of {r['answers']} answers (every surface, size, light "
            f"placement, shininess and budget, strict criterion) agree between the first two "
            f"(each one's cheapest configuration is the other's cheapest or tied with it), "
            f"{r['same_cheapest']} name the very same cheapest configuration.")


def headline_answers(results: dict) -> list[dict]:
    largest = _largest(results)
    return [a for a in results["answers"] if tuple(a["size"]) == largest and _primary(a)
            and a["criterion"] == "strict"]


def readme_block(results: dict) -> str:
    """The README's answer section (between its markers): figure, answer, provenance."""
    largest = _largest(results)
    lines = [
        "![Error against time per frame for each method and tessellation, "
        f"{_size(largest)}](docs/bench-headline.png)", "",
        f"**The answer** for this renderer, at {_size(largest)}: the cheapest method and "
        "tessellation whose 99th-percentile 8-bit error meets each budget both over the whole "
        "silhouette (GPU and true coverage together) and inside the highlight, with every "
        "configuration whose 95 % time interval overlaps it (**tie**: this measurement cannot "
        "tell them apart). Time per frame is the median draw on the lean target (no readback), "
        "with its bootstrap interval.", "",
        *[answer_sentence(a) for a in headline_answers(results)], "",
        repeatability_line(results), "",
        f"From `{results['command']}`, started {results['started_utc']}, "
        f"{results['duration_s'] / 60:.1f} minutes; {machine_line(results)}; GL renderer "
        f"`{results['gl']['renderer']}`.", "",
        f"*{NO_DEVICE}*",
    ]
    return "\n".join(lines)


# ----------------------------------------------------------------------- sections


def _answer_tables(results: dict) -> list[str]:
    rows = []
    for a in results["answers"]:
        best = a["best"]
        cell = "none" if best is None else (
            f"{MODES[best['mode']].label} {_value(best)}, {best['faces']:,} f, "
            f"{_ci(best['time_ms'])} ms")
        ties = ", ".join(f"{MODES[c['mode']].label} {_value(c)}" for c in a["ties"]) or "–"
        rows.append([a["surface"], a["placement"], f"{a['shininess']:g}", _size(a["size"]),
                     a["criterion"], a["budget_lsb"], cell, ties,
                     *["–" if c is None else f"{_value(c)} ({c['time_ms']['median']:.2f} ms)"
                       for c in a["per_mode"].values()]])
    return _table(["surface", "light", "α", "size", "criterion", "budget LSB", "cheapest",
                   "tied", *[f"cheapest {MODES[m].label}" for m in CLASSIC]], rows)


def _criteria_section(results: dict) -> list[str]:
    largest = _largest(results)
    rows = []
    for a in results["answers"]:
        if tuple(a["size"]) != largest or not _primary(a) or a["criterion"] != "strict":
            continue
        other = next(b for b in results["answers"] if b["criterion"] == "surface"
                     and (b["surface"], b["size"], b["placement"], b["shininess"],
                          b["budget_lsb"]) == (a["surface"], a["size"], a["placement"],
                                               a["shininess"], a["budget_lsb"]))

        def cell(best):
            return "none" if best is None else f"{MODES[best['mode']].label} {_value(best)}"

        rows.append([a["surface"], a["budget_lsb"], cell(a["best"]), cell(other["best"]),
                     "same" if cell(a["best"]) == cell(other["best"]) else "**differs**"])
    return ["The answer's criterion (strict) against the first bench's (surface: p99 over the "
            f"pixels both cover), {_size(largest)}:", "",
            *_table(["surface", "budget LSB", "strict", "surface only", ""], rows)]


def _sweep_table(results: dict, surface: str, size) -> list[str]:
    rows = []
    for r in results["sweeps"]:
        if (r["surface"], tuple(r["size"]), r["normals"]) != (surface, tuple(size), "computed") \
                or not _primary(r):
            continue
        e = r["error"]
        over = e["highlight_over_budget"]
        rows.append([_value(r), f"{r['faces']:,}", MODES[r["mode"]].label,
                     f"{e['lsb']['p99']:.0f}", f"{e['union_lsb']['p99']:.0f}",
                     f"{e['highlight_lsb']['p99']:.0f}", f"{100 * over['1']:.0f} %",
                     f"{100 * over['4']:.0f} %", f"{e['peak']['signed_lsb']:+.1f}",
                     f"{e['signed_lsb']['min']:+.0f} / {e['signed_lsb']['max']:+.0f}",
                     f"{e['union_srgb']['p99']:.0f}", f"{e['highlight_srgb']['p99']:.0f}",
                     f"{e['float']['rms']:.5f}", f"{e['highlight_float']['rms']:.5f}",
                     e["silhouette_pixels"]])
    return _table(["tess.", "faces", "method", "surface p99", "union p99", "highlight p99",
                   "highlight > 1 LSB", "> 4 LSB", "peak (signed LSB)", "signed min / max",
                   "sRGB union p99", "sRGB highlight p99", "RMS float", "highlight RMS",
                   "silhouette px"], rows)


def _timing_table(results: dict, surface: str, size) -> list[str]:
    rows = []
    for t in results["timings"]:
        if (t["surface"], tuple(t["size"])) != (surface, tuple(size)):
            continue
        draw, read = t["time_ms"]["draw"], t["time_ms"]["draw_readback"]
        schedules = " / ".join(f"{s['median']:.2f}" for s in t["time_ms"]["schedules"])
        rows.append([_value(t), f"{t['faces']:,}", MODES[t["mode"]].label,
                     f"{t['covered_pixels']:,}", _ci(draw), _ci(read), schedules,
                     draw["visits"], draw["samples"]])
    return _table(["tess.", "faces", "method", "covered px", "draw ms", "draw + readback ms",
                   "per schedule (draw)", "visits", "runs"], rows)


def _normals_section(results: dict) -> list[str]:
    rows = [[s["surface"], _value(s), f"{s['faces']:,}", MODES[s["mode"]].label,
             f"{s['normal_error_deg']:.2f}°",
             f"{s['highlight_rms']['computed']:.5f}", f"{s['highlight_rms']['exact']:.5f}",
             f"{100 * s['highlight_rms']['share']:.0f} %",
             f"{s['surface_rms']['computed']:.5f}", f"{s['surface_rms']['exact']:.5f}",
             f"{100 * s['surface_rms']['share']:.0f} %"] for s in results["normal_share"]]
    return ["Every sweep ran twice: with the mesh's computed (angle-weighted) vertex normals and "
            "with the exact analytic normal at every vertex. The share is (computed − exact) / "
            "computed: the part of the error due to the normal estimate, not to the shading "
            "method. Flat shading uses face normals only, so its share is 0 by construction "
            f"(a check). Primary scene, {_size(_largest(results))}:", "",
            *_table(["surface", "tess.", "faces", "method", "largest normal error",
                     "highlight RMS computed", "exact", "share", "RMS computed", "exact",
                     "share"], rows)]


def _convergence_section(results: dict) -> list[str]:
    rows = []
    for c in results["convergence"]:
        used = c["parameters"][-c["fitted_levels"]:]
        rows.append([c["surface"], c["normals"], MODES[c["mode"]].label,
                     c["metric"].replace("_", " "), f"{c['order']:.2f} ± {c['order_se']:.2f}",
                     ", ".join(map(str, used)),
                     " ".join("–" if o is None else f"{o:.2f}" for o in c["local_orders"])])
    lines = [f"Order p of error ∝ h^p, least squares in log-log over the {FIT_LEVELS} finest "
             "tessellations (± its standard error), and the local orders between consecutive "
             "tessellations (coarse to fine). Flat shading is O(h) (a constant per facet); "
             "Gouraud and Phong interpolate, O(h²) once h resolves the highlight.", "",
             *_table(["surface", "normals", "method", "metric", "order", "fitted tessellations",
                      "local orders"], rows), "![convergence](convergence.png)", ""]
    regime = results["gouraud_regime"]
    if regime:
        lines += ["**Gouraud's pre-asymptotic regime.** The specular lobe falls off like "
                  "exp(−2αφ²) with the normal's angle φ from the peak: a Gaussian of width "
                  "s = 1/(2√α) in normal angle. Gouraud interpolates between vertices; while an "
                  "edge spans more normal angle than about 2√2·s = √(2/α) it misses the lobe "
                  "(an O(1) error that shrinks slowly, if at all), and only below that does the "
                  "error fall as h² (on the unit sphere an edge's length is its normal angle). "
                  f"Measured with exact normals on the sphere at "
                  f"{_size(regime[0]['size'])}; 'measured' is the first tessellation from which "
                  f"every local order is ≥ {ASYMPTOTIC_ORDER}:", ""]
        rows = []
        for g in regime:
            width = g["measured_half_max_width"]
            rows.append([f"{g['shininess']:g}", f"{g['lobe_width']:.3f}",
                         "–" if width is None else f"{width:.3f}",
                         f"{g['crossover_angle']:.3f}", g["predicted"] if g["predicted"]
                         is not None else "beyond the sweep",
                         g["measured"] if g["measured"] is not None else "beyond the sweep",
                         " ".join(f"{h:.3f}" for h in g["edge_length"]),
                         " ".join("–" if o is None else f"{o:.2f}" for o in g["local_orders"])])
        lines += _table(["α", "lobe s = 1/(2√α)", "measured half-max width (rad)",
                         "√(2/α)", "predicted first asymptotic tessellation", "measured",
                         "h per tessellation", "Gouraud local orders"], rows)
        lines += [_regime_sentence(g) for g in regime] + [""]
    return lines


def _regime_sentence(g: dict) -> str:
    """What the numbers say for one shininess: the edges against the lobe before and after
    the predicted crossover, and Gouraud's local orders there."""
    values, h, orders = g["parameters"], g["edge_length"], g["local_orders"]
    width = g["measured_half_max_width"]
    if g["predicted"] is None:
        return (f"- α = {g['shininess']:g}: even the finest edges ({h[-1]:.3f}) span more than "
                f"√(2/α) = {g['crossover_angle']:.3f}: the sweep never leaves the "
                "pre-asymptotic regime.")
    k = values.index(g["predicted"])

    def order_at(i):  # the local order from tessellation i - 1 to i
        return "–" if i < 1 or orders[i - 1] is None else f"{orders[i - 1]:.2f}"

    before = (f"at {values[k - 1]} the edges span {h[k - 1]:.3f} rad"
              + (f", {h[k - 1] / width:.1f}x the half-maximum width {width:.3f}" if width
                 else "") + f", and Gouraud's error falls at order {order_at(k - 1)}; "
              if k > 0 else "")
    agree = (g["measured"] is not None
             and abs(values.index(g["measured"]) - k) <= 1)
    return (f"- α = {g['shininess']:g}: {before}at {values[k]} they span {h[k]:.3f} < √(2/α) "
            f"= {g['crossover_angle']:.3f} (order {order_at(k)}, then "
            f"{', '.join(order_at(i) for i in range(k + 1, len(values))) or 'nothing finer'}); "
            f"measured start of the O(h²) regime: "
            f"{g['measured'] if g['measured'] is not None else 'beyond the sweep'} — "
            f"{'within one tessellation of the prediction' if agree else 'not where predicted'}.")


def _cost_section(results: dict) -> list[str]:
    rows, checks = [], []
    for mode, fit in results["cost_model"].items():
        rows.append([MODES[mode].label, f"{fit['a_ms']:.3f} ± {fit['a_ms_se']:.3f}",
                     f"{1e3 * fit['b_ms_per_face']:.4f} ± {1e3 * fit['b_ms_per_face_se']:.4f}",
                     f"{1e5 * fit['c_ms_per_pixel']:.3f} ± {1e5 * fit['c_ms_per_pixel_se']:.3f}",
                     fit["configurations"], f"{100 * fit['relative_residual_rms']:.0f} %"])
        h = fit["held_out"]
        inside = h["ci_low"] <= h["predicted_ms"] <= h["ci_high"]
        checks.append(f"- {MODES[mode].label}: held out {h['label']} ({h['faces']:,} faces, "
                      f"{h['covered_pixels']:,} px): predicted {h['predicted_ms']:.2f} ms, "
                      f"measured {h['measured_ms']:.2f} [{h['ci_low']:.2f}–{h['ci_high']:.2f}] "
                      f"ms ({100 * h['relative_error']:+.0f} %, "
                      f"{'inside' if inside else 'outside'} the interval)")
    return ["time = a + b·faces + c·covered pixels per method, weighted least squares "
            "(relative residuals) on every primary configuration's median draw time; ± is the "
            "standard error of each coefficient.", "",
            *_table(["method", "a, ms", "b, ms per 1000 faces", "c, ms per 100k pixels",
                     "configurations", "relative residual RMS"], rows),
            *checks, "", "![cost model](cost_model.png)", ""]


def _breadth_section(results: dict) -> list[str]:
    rows = [[h["surface"], h["placement"], f"{h['shininess']:g}", _size(h["size"]),
             f"{h['peak_view_angle_deg']:.1f}°", f"{h['peak_to_silhouette_px']:.0f}",
             f"{h['half_max_width']:.3f}", h["highlight_pixels"]] for h in results["highlights"]]
    return ["Where each scene's true highlight is (the rim placement puts the key light behind "
            "the object so the peak sits near the silhouette):", "",
            *_table(["surface", "light", "α", "size", "peak from view direction",
                     "peak to silhouette, px", "half-max width, rad", "half-max pixels"], rows),
            "The answers for every light placement and shininess are in the table at the end "
            "(their times are the primary scene's at the same size: the geometry, coverage and "
            "program are the same; only the light and α differ).", ""]


def _temporal_section(results: dict) -> list[str]:
    rows = [[t["surface"], _value(t), f"{t['faces']:,}", f"{t['span_deg']:.1f}°",
             MODES[t["mode"]].label, f"{t['true_peak_lsb']:.1f}", f"{t['peak_mean_lsb']:.1f}",
             f"{t['peak_std_lsb']:.2f}", f"{t['peak_step_rms_lsb']:.2f}",
             f"{t['peak_step_max_lsb']:.2f}", f"{t['position_step_rms_px']:.2f}",
             f"{t['position_step_max_px']:.2f}", f"{t['distance_from_true_rms_px']:.2f}"]
            for t in results["temporal"]]
    first = results["temporal"][0] if results["temporal"] else None
    intro = "" if first is None else (
        f"The object turned about its symmetry axis in {first['frames']} steps spanning two "
        f"mean edge lengths (the turn column), at {_size(first['size'])}; the true "
        "image does not change, so every movement is the method's. The specular term alone "
        "is rendered; the highlight nearest the true peak (its connected pixels within half of "
        "its peak) gives the peak value (8-bit LSB, the truth's beside it) and position.")
    return [intro, "", *_table(["surface", "tess.", "faces", "turn", "method", "true peak",
                                "mean peak", "peak spread (std, LSB)",
                                "peak step RMS, LSB", "largest peak step", "position step "
                                "RMS, px", "largest position step, px",
                                "distance from the true peak, RMS px"], rows),
            "![temporal](temporal.png)", ""]


def _mach_section(results: dict) -> list[str]:
    rows = []
    for m in results["mach_bands"]:
        for name in ("truth", *CLASSIC):
            response = m["response"][name]
            artefact = m["artefact"].get(name)
            rows.append([_size(m["size"]), f"{m['pixels_per_sigma']:.1f}", m["edges_used"],
                         "truth" if name == "truth" else MODES[name].label,
                         f"{response['median']:.3f}", f"{response['max']:.3f}",
                         "–" if artefact is None else f"{artefact['median']:.3f}",
                         "–" if artefact is None else f"{artefact['max']:.3f}"])
    first = results["mach_bands"][0]
    return [f"The {first['faces']}-face sphere, at every size. Luminance along "
            f"{len(first['rows'])} image rows is parameterised by the true surface angle and "
            f"filtered with the second derivative of a Gaussian of σ = {first['sigma_deg']:g}° "
            "(a centre-surround response, in luminance per radian²): a step at an edge "
            "(flat) and a slope jump (Gouraud, and Phong's smaller kinks) both show as a spike. "
            "At each triangle edge crossed (facing the eye within 55°, clear of the highlight) "
            "the largest response of the image and of its error (method − truth: the artefact) "
            "is taken; median and largest over the edges. The numbers do not depend on the "
            "resolution (compare the sizes).", "",
            *_table(["size", "pixels per σ", "edges", "profile", "response median",
                     "response max", "artefact median", "artefact max"], rows),
            "![Mach bands](mach_bands.png)", ""]


def _programs(records: list[dict]) -> list[str]:
    if not records:
        return []
    first = records[0]
    rows = [[MODES[r["mode"]].label, r["variant"], _ci(r["time_ms"]["draw"]),
             f"{r['max_difference_from_specialised']:.2e}"] for r in records]
    return [f"Sphere `{first['mesh']}` ({first['faces']:,} faces) at {_size(first['size'])}, "
            "lean target, interleaved: the specialised program (light counts, terms and the "
            "specular form compiled in) against the general one (uniform light arrays, a loop). "
            "The images must agree.", "",
            *_table(["method", "program", "draw ms", "max |general − specialised|"], rows)]


def _specular(records: list[dict]) -> list[str]:
    if not records:
        return []
    first = records[0]
    rows = [[f"{r['shininess']:g}", r["form"], _ci(r["time_ms"]["draw"]),
             f"{r['error']['highlight_float']['max']:.2e}",
             f"{r['error']['highlight_lsb']['max']:.0f}", f"{r['error']['union_lsb']['p99']:.0f}",
             f"{r['max_difference_between_forms']:.2e}"] for r in records]
    return [f"Phong on `{first['mesh']}` ({first['faces']:,} faces) at {_size(first['size'])}, "
            "against the exact float64 truth (the same for both forms).", "",
            *_table(["α", "form", "draw ms", "highlight max error (float)", "highlight max LSB",
                     "union p99 LSB", "max |naive − stable|"], rows)]


def _meshes(records: list[dict], meshes_dir) -> list[str]:
    if not records:
        return [f"Skipped: no shared meshes found (looked in `{meshes_dir}`).", ""]
    rows = [[r["mesh"], r["truth"], f"{r['faces']:,}", MODES[r["mode"]].label,
             _ci(r["time_ms"]["draw"]), f"{r['error']['float']['rms']:.5f}",
             f"{r['error']['union_lsb']['p99']:.0f}", f"{r['error']['highlight_float']['rms']:.5f}",
             r["error"]["silhouette_pixels"]] for r in records]
    return ["There is no analytic truth for these: the stand-in is **Phong shading of a "
            "copy Loop-subdivided with its creases kept** (between the creases Loop smooths "
            "and slightly shrinks the surface, so silhouettes differ, and the stand-in has "
            "Phong's own small error; docs/error-view.md#truth).", "",
            *_table(["mesh", "stand-in truth", "faces", "method", "draw ms", "RMS (float)",
                     "union p99 LSB", "highlight RMS (float)", "silhouette px"], rows)]


def _method_section(results: dict) -> list[str]:
    s = results["settings"]
    t = s["timing"]
    return [
        "- **Ground truth** (`app/truth/analytic.py`): for every pixel centre a float64 ray "
        "through the same camera; the first hit of the true sphere, ellipsoid (the sphere "
        "under the object's non-uniform scale) or torus, with its true normal, shaded in "
        "float64 by `app/reference/shade.py` (the mirror of lighting.glsl) with the exact "
        "specular power. "
        "docs/bench.md#ground-truth.",
        "- **Error**, per pixel the largest channel error, GPU − truth, in float intensity, "
        "8-bit LSB (GL's 8-bit output against the truth rounded as GL rounds) and sRGB LSB (the "
        "values taken as linear light, sRGB-encoded, 8-bit: docs/bench.md#perceptual-units). "
        "Regions: *union* (GPU or truth covers: a wrong silhouette counts), *highlight* (true "
        f"specular ≥ {s['highlight_fraction']:g} of its peak), *surface* (both cover).",
        f"- **Criterion** (strict): p{s['percentile']:g} over the union and p{s['percentile']:g}"
        " over the highlight both within the budget; the *surface* criterion (p99 over the "
        "pixels both cover) is kept beside it.",
        "- **Time**: the lean target (8-bit colour and a depth renderbuffer: what `shadelab "
        "render` and the viewer draw into; no face ids, no float target), the draw alone and "
        "the draw with the 8-bit readback, wall time with `ctx.finish()` on llvmpipe (its "
        "timer queries read ~27x low), GPU timer queries on a hardware GPU. Every "
        "configuration of one surface and size is timed in one schedule of "
        f"{t['passes']} passes, each visiting every configuration in a new seeded random order "
        f"({t['warmup']} warm-up draw, then {t['repeats']} timed runs of each measure per "
        f"visit); the schedule runs {t['schedules']} times. Each time is the median of all "
        f"runs with a {100 * t['confidence']:g} % bootstrap interval (visits resampled, "
        f"{t['bootstrap_resamples']} times). A configuration whose interval overlaps the "
        "cheapest one's is **tied** with it. docs/bench.md#timing.",
        "- **Error frames** are rendered separately, on analysis targets (float colour, face "
        "ids), never while the clock runs.",
    ]


def render_report(results: dict) -> str:
    s = results["settings"]
    largest = _largest(results)
    sizes = [tuple(x) for x in s["sizes"]]
    surfaces = list(s["surfaces"])
    lines = [
        "# shadelab bench: speed against error", "",
        f"- Command: `{results['command']}` ({s['plan']} plan), started "
        f"{results['started_utc']}, took {results['duration_s']:.1f} s",
        f"- Machine: {machine_line(results)}",
        f"- GL renderer: {results['gl']['renderer']} (timing: {results['gl']['timing']})",
        "- Where the time went (wall / CPU seconds; CPU counts llvmpipe's threads): "
        + ", ".join(f"{name} {t['wall']:.0f} / {t['cpu']:.0f}"
                    for name, t in results["phases_s"].items()),
        f"- {NO_DEVICE}", "",
        "## The answer", "",
        f"Cheapest method and tessellation meeting each budget ({', '.join(map(str, BUDGETS_LSB))}"
        f" LSB) under the strict criterion, at {_size(largest)}, key light, α = "
        f"{PRIMARY_SHININESS:g}; ties named:", "",
        *[answer_sentence(a) for a in headline_answers(results)], "",
        repeatability_line(results), "",
        "![error against time](headline.png)", "",
        *_criteria_section(results),
        "## How it is measured", "", *_method_section(results), "",
        "## Error against cost, every size", "", "![error against time](error_vs_time.png)", "",
        "## Heat maps at the answers", "",
        *[f"![{name}](heatmaps_{name}.png)" for name in surfaces], "",
        "## Two sources of error: the method and the normal estimate", "",
        *_normals_section(results),
        "## Convergence", "", *_convergence_section(results),
        "## Cost model", "", *_cost_section(results),
        "## Light placements and shininess", "", *_breadth_section(results),
        "## Popping", "", *_temporal_section(results),
        "## Mach bands", "", *_mach_section(results),
        "## Specialised against general programs", "", *_programs(results["programs"]),
        "## Stable against naive specular", "", *_specular(results["specular_forms"]),
        "## Meshes with no analytic form", "", *_meshes(results["meshes"], s["meshes_dir"]),
        "## Ground-truth images", "",
        *_table(["case", "kind", "size", "covered pixels", "seconds"],
                [[t["case"], t["kind"], _size(t["size"]), t["covered_pixels"],
                  f"{t['seconds']:.2f}"] for t in results["truth"]]),
        "## Errors, per size (primary scene, computed normals)", "",
    ]
    for surface in surfaces:
        for size in sizes:
            lines += [f"### {surface}, {_size(size)}", "", *_sweep_table(results, surface, size)]
    lines += ["## Times, per size", ""]
    for surface in surfaces:
        for size in sizes:
            lines += [f"### {surface}, {_size(size)}", "", *_timing_table(results, surface, size)]
    lines += ["## Every answer", "",
              f"Every surface, light placement, shininess, size, criterion ({', '.join(CRITERIA)})"
              " and budget:", "", *_answer_tables(results)]
    return "\n".join(lines).rstrip() + "\n"
