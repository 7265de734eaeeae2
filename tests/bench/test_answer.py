"""The answer on synthetic timings and errors: the cheapest configuration meeting a budget,
ties by overlapping intervals, the strict criterion against the whole-surface one, and the
agreement of two schedules."""

from __future__ import annotations

from app.bench.answer import (
    answers,
    cheapest_with_ties,
    pareto_front,
    repeatability,
    schedules_agree,
)
from app.bench.uncertainty import Interval
from app.shading import CLASSIC

FIRST, SECOND, THIRD = CLASSIC[:3]


def test_overlapping_intervals_tie_and_separated_ones_do_not():
    items = [("a", Interval(10.0, 9.0, 11.0)), ("b", Interval(11.5, 10.8, 12.0)),
             ("c", Interval(12.5, 11.2, 13.0)), ("d", Interval(8.0, 7.9, 8.1))]
    assert cheapest_with_ties(items) == ("d", [])  # d's interval touches nobody's
    best, ties = cheapest_with_ties(items[:3])
    assert best == "a" and ties == ["b"]  # c starts above a's interval: not a tie
    assert cheapest_with_ties([]) == (None, [])
    # touching end points count as overlap
    assert cheapest_with_ties([("x", Interval(1, 0.5, 2)), ("y", Interval(3, 2, 4))]) == (
        "x", ["y"])


def _error(surface_p99, union_p99, highlight_p99):
    return {"lsb": {"p99": surface_p99}, "union_lsb": {"p99": union_p99},
            "highlight_lsb": {"p99": highlight_p99}}


def _record(mode, value, error):
    return {"surface": "sphere", "placement": "key", "shininess": 64.0, "normals": "computed",
            "size": [64, 64], "mode": mode, "parameter": {"subdivisions": value},
            "faces": 20 * 4 ** value, "error": error}


def _timing(median, half_width, schedules=None):
    interval = {"median": median, "ci_low": median - half_width, "ci_high": median + half_width}
    per_schedule = schedules or [interval, interval]
    return {"source": "wall", "draw": {**interval, "min": 0, "max": 0, "samples": 4,
                                       "visits": 2},
            "schedules": per_schedule}


def _key(record):
    return (record["surface"], tuple(record["size"]), record["parameter"]["subdivisions"],
            record["mode"])


def test_strict_criterion_refuses_a_hidden_highlight_miss():
    # SECOND at level 2 meets 4 LSB over the surface but misses the highlight by 9 LSB
    sweeps = [_record(SECOND, 2, _error(3, 3, 9)), _record(THIRD, 2, _error(2, 3, 3)),
              _record(FIRST, 3, _error(30, 40, 40))]
    timings = {_key(sweeps[0]): _timing(2.0, 0.1), _key(sweeps[1]): _timing(5.0, 0.1),
               _key(sweeps[2]): _timing(1.0, 0.1)}
    items = {(a["criterion"], a["budget_lsb"]): a for a in answers(sweeps, timings, 2)}
    assert items["surface", 4]["best"]["mode"] == SECOND
    assert items["strict", 4]["best"]["mode"] == THIRD
    assert items["strict", 4]["per_mode"][SECOND] is None
    assert items["strict", 16]["per_mode"][SECOND]["parameter"] == {"subdivisions": 2}
    assert items["strict", 1]["best"] is None
    assert items["strict", 4]["best"]["time_ms"] == {"median": 5.0, "ci_low": 4.9,
                                                      "ci_high": 5.1}


def test_ties_are_reported_with_the_answer():
    sweeps = [_record(SECOND, 3, _error(1, 1, 1)), _record(THIRD, 2, _error(1, 1, 1))]
    timings = {_key(sweeps[0]): _timing(10.0, 1.0), _key(sweeps[1]): _timing(10.5, 1.0)}
    item = next(a for a in answers(sweeps, timings, 2)
                if a["criterion"] == "strict" and a["budget_lsb"] == 1)
    assert item["best"]["mode"] == SECOND
    assert [c["mode"] for c in item["ties"]] == [THIRD]
    assert item["schedules"][0] == {"best": f"{SECOND}@3", "ties": [f"{THIRD}@2"]}


def test_schedules_agree_when_each_cheapest_is_within_the_others_ties():
    same = {"schedules": [{"best": "a", "ties": []}, {"best": "a", "ties": ["b"]}]}
    tied = {"schedules": [{"best": "a", "ties": ["b"]}, {"best": "b", "ties": ["a"]}]}
    apart = {"schedules": [{"best": "a", "ties": []}, {"best": "b", "ties": ["a"]}]}
    assert schedules_agree(same) == (True, True)
    assert schedules_agree(tied) == (True, False)
    assert schedules_agree(apart) == (False, False)
    summary = repeatability([{**x, "criterion": "strict"} for x in (same, tied, apart)])
    assert summary["strict"] == {"answers": 3, "consistent": 2, "same_cheapest": 1}


def test_schedule_answers_use_only_their_own_timings():
    sweeps = [_record(SECOND, 3, _error(1, 1, 1)), _record(THIRD, 2, _error(1, 1, 1))]
    fast = {"median": 1.0, "ci_low": 0.9, "ci_high": 1.1}
    slow = {"median": 9.0, "ci_low": 8.9, "ci_high": 9.1}
    timings = {_key(sweeps[0]): _timing(5.0, 4.5, [fast, slow]),
               _key(sweeps[1]): _timing(5.0, 4.5, [slow, fast])}
    item = next(a for a in answers(sweeps, timings, 2)
                if a["criterion"] == "strict" and a["budget_lsb"] == 1)
    assert [s["best"] for s in item["schedules"]] == [f"{SECOND}@3", f"{THIRD}@2"]
    assert schedules_agree(item) == (False, False)


def test_pareto_front_keeps_only_undominated_points():
    points = [(1.0, 10.0), (2.0, 5.0), (2.5, 7.0), (3.0, 1.0), (4.0, 1.0), (0.5, 20.0)]
    assert pareto_front(points) == [5, 0, 1, 3]
