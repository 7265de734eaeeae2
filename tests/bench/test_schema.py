"""The results-schema checker (app/bench/schema.py) on parts of a results document: what it
accepts, what it names, and that the method lists come from the table."""

from __future__ import annotations

from app.bench.schema import results_schema, validate
from app.shading import CLASSIC, MODE_NAMES


def _part(name: str) -> dict:
    """A schema for one of the results schema's definitions, its references resolvable."""
    root = results_schema()
    return {"$defs": root["$defs"], "$ref": f"#/$defs/{name}"}


def _timing(median=1.0):
    measure = {"median": median, "ci_low": 0.9, "ci_high": 1.2, "min": 0.8, "max": 1.5,
               "samples": 4, "visits": 4}
    return {"source": "wall", "draw": measure, "draw_readback": dict(measure),
            "schedules": [{"median": 1.0, "ci_low": 0.9, "ci_high": 1.1}]}


def test_a_valid_timing_passes_and_each_violation_is_named():
    assert validate(_timing(), _part("timing")) == []
    bad = _timing(float("nan"))
    bad["draw"]["extra"] = 1
    del bad["draw_readback"]
    problems = validate(bad, _part("timing"))
    assert any("$.draw.median: not a finite" in p for p in problems)
    assert any("$.draw: unexpected key 'extra'" in p for p in problems)
    assert any("missing required key 'draw_readback'" in p for p in problems)


def test_methods_come_from_the_table():
    assert results_schema()["$defs"]["mode"]["enum"] == list(MODE_NAMES)
    assert validate(MODE_NAMES[0], _part("mode")) == []
    assert "not one of" in validate("wireframe", _part("mode"))[0]
    per_mode = dict.fromkeys(CLASSIC)
    assert validate(per_mode, _part("per_mode")) == []
    missing = dict(list(per_mode.items())[1:])
    assert any(f"missing required key {CLASSIC[0]!r}" in p
               for p in validate(missing, _part("per_mode")))
    response = {"max": 1.0, "median": 0.5}
    assert validate({"truth": response, **dict.fromkeys(CLASSIC, response)},
                    _part("per_profile")) == []
    assert validate(dict.fromkeys(CLASSIC, response), _part("per_profile")) != []


def test_unknown_schema_keywords_are_refused():
    problems = validate(1, {"type": "number", "exclusiveMinimum": 0})
    assert problems and "unsupported keyword" in problems[0]
