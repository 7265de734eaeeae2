"""The answer, from the measured numbers: for each error budget, the cheapest method and
tessellation that meets it, with every configuration whose time interval overlaps the
cheapest one's (a tie: the measurement cannot tell them apart); how well two independent
timing schedules agree; and the Pareto front of time against error.

Criteria (docs/bench.md#criteria): **strict** (the one the answer uses): the 99th percentile
of the 8-bit error over the union of GPU and true coverage *and* over the highlight region
both within the budget; **surface**: the 99th percentile over the pixels both cover only (the
first bench's criterion, kept to show what it hides).
"""

from __future__ import annotations

from app.bench.uncertainty import Interval
from app.shading import CLASSIC, MODES
from app.truth.metrics import BUDGETS_LSB

CRITERIA = ("strict", "surface")


def meets(error: dict, budget: float, criterion: str) -> bool:
    if criterion == "strict":
        return error["union_lsb"]["p99"] <= budget and error["highlight_lsb"]["p99"] <= budget
    if criterion == "surface":
        return error["lsb"]["p99"] <= budget
    raise ValueError(f"unknown criterion {criterion!r}")


def cheapest_with_ties(items: list[tuple[object, Interval]]) -> tuple[object, list]:
    """The key with the lowest median time, and the keys of every other item whose interval
    overlaps its interval. Equal medians go to the earlier item."""
    if not items:
        return None, []
    best_key, best = min(items, key=lambda item: item[1].median)
    return best_key, [key for key, interval in items
                      if key != best_key and interval.overlaps(best)]


def config_key(record: dict) -> tuple:
    (value,) = record["parameter"].values()
    return record["surface"], tuple(record["size"]), value, record["mode"]


def _interval(timing: dict, schedule: int | None) -> Interval:
    t = timing["draw"] if schedule is None else timing["schedules"][schedule]
    return Interval(t["median"], t["ci_low"], t["ci_high"])


def _choice(record: dict, timing: dict) -> dict:
    draw = timing["draw"]
    error = record["error"]
    return {"mode": record["mode"], "parameter": record["parameter"], "faces": record["faces"],
            "time_ms": {k: draw[k] for k in ("median", "ci_low", "ci_high")},
            "union_p99_lsb": error["union_lsb"]["p99"],
            "highlight_p99_lsb": error["highlight_lsb"]["p99"],
            "surface_p99_lsb": error["lsb"]["p99"]}


def _pick(records, timings, budget, criterion, schedule=None):
    meeting = [r for r in records if meets(r["error"], budget, criterion)]
    items = [(config_key(r), _interval(timings[config_key(r)], schedule)) for r in meeting]
    return cheapest_with_ties(items)


def answer_groups(sweeps: list[dict]) -> list[tuple]:
    """(surface, placement, shininess, size) of every sweep, computed normals (what a user
    gets), in first-seen order."""
    return list(dict.fromkeys((r["surface"], r["placement"], r["shininess"], tuple(r["size"]))
                              for r in sweeps if r["normals"] == "computed"))


def answers(sweeps: list[dict], timings: dict, schedules: int, budgets=BUDGETS_LSB
            ) -> list[dict]:
    """Per group, criterion and budget: the cheapest configuration and its ties, the cheapest
    of each method, and the same answer from each timing schedule alone. `timings` maps
    config_key -> the schema's timing object; groups without timings are skipped."""
    out = []
    for surface, placement, shininess, size in answer_groups(sweeps):
        group = [r for r in sweeps if r["normals"] == "computed" and r["surface"] == surface
                 and r["placement"] == placement and r["shininess"] == shininess
                 and tuple(r["size"]) == size and config_key(r) in timings]
        if not group:
            continue
        by_key = {config_key(r): r for r in group}
        for criterion in CRITERIA:
            for budget in budgets:
                best, ties = _pick(group, timings, budget, criterion)
                per_mode = {}
                for mode in CLASSIC:
                    mine, _ = _pick([r for r in group if r["mode"] == mode], timings, budget,
                                    criterion)
                    per_mode[mode] = None if mine is None else _choice(by_key[mine],
                                                                       timings[mine])
                by_schedule = [_pick(group, timings, budget, criterion, s)
                               for s in range(schedules)]
                out.append({
                    "surface": surface, "placement": placement, "shininess": shininess,
                    "size": list(size), "criterion": criterion, "budget_lsb": budget,
                    "best": None if best is None else _choice(by_key[best], timings[best]),
                    "ties": [_choice(by_key[k], timings[k]) for k in ties],
                    "per_mode": per_mode,
                    "schedules": [{"best": None if b is None else _label(by_key[b]),
                                   "ties": [_label(by_key[k]) for k in t]}
                                  for b, t in by_schedule],
                })
    return out


def _label(record: dict) -> str:
    (value,) = record["parameter"].values()
    return f"{record['mode']}@{value}"


def choice_label(choice: dict) -> str:
    (value,) = choice["parameter"].values()
    return f"{choice['mode']}@{value}"


def schedules_agree(answer: dict) -> tuple[bool, bool]:
    """(consistent, same): the first two schedules' answers are *consistent* when each one's
    cheapest configuration is the other's cheapest or tied with it, the *same* when their
    cheapest configurations are identical."""
    a, b = answer["schedules"][:2]
    same = a["best"] == b["best"]
    consistent = same or (a["best"] in b["ties"] and b["best"] in a["ties"])
    return consistent, same


def repeatability(items: list[dict]) -> dict:
    """How many answers two independent schedules agree on, per criterion."""
    out = {}
    for criterion in CRITERIA:
        mine = [a for a in items if a["criterion"] == criterion and len(a["schedules"]) >= 2]
        verdicts = [schedules_agree(a) for a in mine]
        out[criterion] = {"answers": len(mine), "consistent": sum(c for c, _ in verdicts),
                          "same_cheapest": sum(s for _, s in verdicts)}
    return out


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats in both time and error, by time."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best_error = [], float("inf")
    for i in order:
        if points[i][1] < best_error:
            front.append(i)
            best_error = points[i][1]
    return front


def describe_choice(choice: dict, label: bool = True) -> str:
    (name, value), = choice["parameter"].items()
    t = choice["time_ms"]
    who = f"{MODES[choice['mode']].label} at " if label else ""
    return (f"{who}{name} {value} ({choice['faces']:,} faces, {t['median']:.2f} ms "
            f"[{t['ci_low']:.2f}–{t['ci_high']:.2f}])")


def answer_sentence(item: dict) -> str:
    """One line: the cheapest configuration, its ties, and the cheapest of every other method."""
    where = (f"the {item['surface']} at {item['size'][0]}x{item['size'][1]}, "
             f"{item['budget_lsb']} LSB")
    best = item["best"]
    if best is None:
        return f"- {where}: no measured method and tessellation meets it."
    parts = [f"- {where}: **{describe_choice(best)}**"]
    if item["ties"]:
        parts.append("; tie: " + ", ".join(describe_choice(c) for c in item["ties"]))
    others = []
    tied = {choice_label(c) for c in item["ties"]}
    for mode, choice in item["per_mode"].items():
        if mode == best["mode"] or (choice is not None and choice_label(choice) in tied):
            continue
        label = MODES[mode].label
        others.append(f"{label} never does" if choice is None
                      else f"{label} needs {describe_choice(choice, label=False)}")
    if others:
        parts.append("; " + "; ".join(others))
    return "".join(parts) + "."
