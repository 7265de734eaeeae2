"""Error against mean edge length h: fitted orders per method and metric, and Gouraud's
pre-asymptotic regime predicted from the shininess (docs/bench.md#convergence).

Gouraud interpolates the equation's values between vertices; near the highlight that is the
linear interpolation of a lobe. Along the surface the specular term falls off like
cos^α(2φ) ≈ exp(−2αφ²) with the normal's angle φ from the peak normal (the reflected vector
turns twice as fast as the normal): a Gaussian of width s = 1/(2√α) in normal angle. Linear
interpolation over an edge spanning Δ of normal angle errs by about (Δ²/8)·f'' = Δ²/(8s²) of
the lobe's height when Δ ≪ s, and misses the lobe (an O(1) error) when Δ ≫ s; the two meet
at Δ = 2√2·s = √(2/α). Only once the edges' normal angle is below that does the error fall
at the asymptotic O(h²) rate.
"""

from __future__ import annotations

import numpy as np

from app.bench.uncertainty import loglog_slope

FIT_LEVELS = 4  # the finest tessellations are fitted (the asymptotic range)
METRICS = {"highlight_rms": ("highlight_float", "rms"), "surface_rms": ("float", "rms")}
ASYMPTOTIC_ORDER = 1.5  # a local order at or above this counts as the asymptotic regime


def mean_edge_length(obj) -> float:
    """Mean length of the mesh's edges in world units (through the model matrix, so the
    ellipsoid's stretched edges count as drawn)."""
    faces = obj.mesh.faces
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]],
                                              faces[:, [2, 0]]]), axis=1), axis=0)
    world = obj.mesh.positions @ obj.model[:3, :3].T
    return float(np.linalg.norm(world[edges[:, 0]] - world[edges[:, 1]], axis=1).mean())


def crossover_angle(shininess: float) -> float:
    """The normal angle an edge may span before Gouraud misses the highlight: √(2/α)."""
    return float(np.sqrt(2.0 / shininess))


def metric_of(record: dict, metric: str) -> float:
    group, key = METRICS[metric]
    return record["error"][group][key]


def local_orders(h: list[float], errors: list[float]) -> list[float | None]:
    """log(e_k-1 / e_k) / log(h_k-1 / h_k) between consecutive tessellations."""
    out = []
    for k in range(1, len(h)):
        ok = errors[k] > 0 and errors[k - 1] > 0 and h[k] != h[k - 1]
        out.append(float(np.log(errors[k - 1] / errors[k]) / np.log(h[k - 1] / h[k]))
                   if ok else None)
    return out


def convergence(sweeps: list[dict], *, size, placement: str, shininess: float) -> list[dict]:
    """Per surface, normals, method and metric: h, the errors, the local orders and the order
    fitted over the FIT_LEVELS finest tessellations."""
    out = []
    chosen = [r for r in sweeps if tuple(r["size"]) == tuple(size)
              and r["placement"] == placement and r["shininess"] == shininess]
    keys = dict.fromkeys((r["surface"], r["normals"], r["mode"]) for r in chosen)
    for surface, normals, mode in keys:
        mine = sorted((r for r in chosen if (r["surface"], r["normals"], r["mode"])
                       == (surface, normals, mode)), key=lambda r: -r["edge_length"])
        h = [r["edge_length"] for r in mine]
        for metric in METRICS:
            errors = [metric_of(r, metric) for r in mine]
            fitted = [(x, e) for x, e in zip(h, errors, strict=True)][-FIT_LEVELS:]
            fitted = [(x, e) for x, e in fitted if e > 0]
            order, order_se = (loglog_slope(*zip(*fitted, strict=True)) if len(fitted) >= 2
                               else (0.0, 0.0))
            out.append({"surface": surface, "normals": normals, "mode": mode,
                        "metric": metric, "size": list(size), "placement": placement,
                        "shininess": shininess,
                        "parameters": [next(iter(r["parameter"].values())) for r in mine],
                        "edge_length": h, "error": errors,
                        "local_orders": local_orders(h, errors),
                        "fitted_levels": len(fitted), "order": order, "order_se": order_se})
    return out


def gouraud_regime(sweeps: list[dict], highlights: list[dict], *, surface: str, size,
                   placement: str, gouraud: str = "gouraud") -> list[dict]:
    """Per shininess, on `surface` (a unit sphere: an edge's length is its normal angle) with
    exact normals: the predicted first tessellation whose edges span less than √(2/α), the
    measured first tessellation from which Gouraud's highlight error falls at a local order
    of ASYMPTOTIC_ORDER or more, and the measured width of the highlight."""
    out = []
    for alpha in sorted({r["shininess"] for r in sweeps}):
        mine = sorted((r for r in sweeps if r["surface"] == surface and r["mode"] == gouraud
                       and r["normals"] == "exact" and r["placement"] == placement
                       and r["shininess"] == alpha and tuple(r["size"]) == tuple(size)),
                      key=lambda r: -r["edge_length"])
        if len(mine) < 3:
            continue
        values = [next(iter(r["parameter"].values())) for r in mine]
        h = [r["edge_length"] for r in mine]
        errors = [metric_of(r, "highlight_rms") for r in mine]
        orders = local_orders(h, errors)
        limit = crossover_angle(alpha)
        predicted = next((v for v, x in zip(values, h, strict=True) if x < limit), None)
        measured = None
        for k in range(len(orders)):
            if all(o is not None and o >= ASYMPTOTIC_ORDER for o in orders[k:]):
                measured = values[k + 1]
                break
        width = next((x for x in highlights if x["surface"] == surface
                      and x["placement"] == placement and x["shininess"] == alpha
                      and tuple(x["size"]) == tuple(size)), None)
        out.append({"surface": surface, "shininess": alpha, "size": list(size),
                    "crossover_angle": limit,
                    "lobe_width": 1.0 / (2.0 * np.sqrt(alpha)),
                    "measured_half_max_width": None if width is None
                    else width["half_max_width"],
                    "parameters": values, "edge_length": h, "error": errors,
                    "local_orders": orders, "predicted": predicted, "measured": measured})
    return out
