"""The answer, from the measured numbers: for each error budget, the cheapest method and
tessellation that meets it; and the Pareto front of time against error."""

from __future__ import annotations

from app.shading import CLASSIC, MODES

BUDGETS_LSB = (1, 4, 16)
TIE = 1.10  # a runner-up within 10 % of the cheapest time is called a tie (timing noise)
CRITERIA = ("p99", "max")  # of the per-pixel 8-bit error over the pixels both cover


def error_of(record: dict, criterion: str = "p99") -> float:
    return record["error"]["lsb"][criterion]


def time_of(record: dict) -> float:
    return record["time_ms"]["median"]


def _choice(record: dict | None) -> dict | None:
    if record is None:
        return None
    return {"mode": record["mode"], "parameter": record["parameter"], "faces": record["faces"],
            "time_ms": time_of(record), "error_lsb": error_of(record, "p99"),
            "max_lsb": error_of(record, "max")}


def _cheapest(records: list[dict], budget: float, criterion: str) -> dict | None:
    meeting = [r for r in records if error_of(r, criterion) <= budget]
    return min(meeting, key=lambda r: (time_of(r), r["faces"])) if meeting else None


def answers(sweeps: list[dict]) -> list[dict]:
    """Per surface, size, criterion and budget: the cheapest configuration overall and per
    method (None where no measured configuration meets the budget)."""
    out = []
    groups = sorted({(r["surface"], tuple(r["size"])) for r in sweeps})
    for surface, size in groups:
        group = [r for r in sweeps if r["surface"] == surface and tuple(r["size"]) == size]
        for criterion in CRITERIA:
            for budget in BUDGETS_LSB:
                per_mode = {mode: _choice(_cheapest([r for r in group if r["mode"] == mode],
                                                    budget, criterion)) for mode in CLASSIC}
                out.append({"surface": surface, "size": list(size), "criterion": criterion,
                            "budget_lsb": budget,
                            "best": _choice(_cheapest(group, budget, criterion)),
                            "per_mode": per_mode})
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


def _describe(choice: dict) -> str:
    (name, value), = choice["parameter"].items()
    return (f"{MODES[choice['mode']].label} at {name} {value} ({choice['faces']:,} faces, "
            f"{choice['time_ms']:.2f} ms/frame, p99 {choice['error_lsb']:.0f} LSB)")


def answer_sentences(items: list[dict], criterion: str = "p99") -> list[str]:
    """One sentence per surface, size and budget."""
    lines = []
    for item in items:
        if item["criterion"] != criterion:
            continue
        where = f"the {item['surface']} at {item['size'][0]}x{item['size'][1]}"
        budget = item["budget_lsb"]
        best = item["best"]
        if best is None:
            lines.append(f"- {where}, {budget} LSB: no measured method and tessellation meets "
                         "it.")
            continue
        others = []
        for mode, choice in item["per_mode"].items():
            if mode == best["mode"]:
                continue
            label = MODES[mode].label
            if choice is None:
                others.append(f"{label} never does")
                continue
            tie = " — within 10 %: a tie" if choice["time_ms"] <= TIE * best["time_ms"] else ""
            others.append(f"{label} needs {choice['faces']:,} faces "
                          f"({choice['time_ms']:.2f} ms{tie})")
        lines.append(f"- {where}, {budget} LSB: {_describe(best)}; " + "; ".join(others) + ".")
    return lines
