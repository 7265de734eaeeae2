"""Fuzzed scene documents through `shadelab render` (docs/numerics.md#fuzzing).

Hypothesis starts from a valid scene and applies up to four mutations: a value replaced by
one of another type or an extreme magnitude (NaN, ±inf, 1e308, 5e-324, 10^30, -0.0, huge
and negative sizes, odd strings, nested tables), a key removed, an unknown key added, a
table replaced by a scalar or a list; sometimes the TOML text itself is cut or garbled.
Meshes come from builtins with valid, out-of-range and absurd parameters, a small file
beside the scene, a missing file and a folder. The property (tests/hard_cases/fuzz.py) is
checked for every example, on both engines; renders are 16x16 (the document's size is still
validated).
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from app.shading import MODE_NAMES
from tests.hard_cases.fuzz import (
    FUZZ_EXAMPLES,
    check,
    memory_guard,
    prepare_output,
    render_args,
    run_in_process,
    run_process,
)
from tests.hard_cases.scene_documents import BASE, toml_text, write_scene

pytestmark = pytest.mark.gl

MESHES = [
    "builtin:icosphere?subdivisions=1", "builtin:cube", "builtin:cone?sections=3",
    "builtin:torus?major=1&minor=0.3&sections=8&tube_sections=6", "builtin:plane?divisions=2",
    "builtin:uvsphere?segments=4096&rings=4096", "builtin:icosphere?subdivisions=99",
    "builtin:torus?minor=-1", "builtin:cylinder?radius=nan", "builtin:cube?size=1e300",
    "builtin:nosuchshape", "builtin:", "builtin:icosphere?subdivisions=1&subdivisions=2",
    "builtin:plane?divisions=1000000000", "tiny.obj", "missing.obj", ".", "tiny.obj?x=1",
    "", "   ", "../", "\u6708.stl",
]
EXTREME_FLOATS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 0.0, 1e-300,
                  1e8, 1e8 + 1, -1e8 - 1, 1e18, 3.4e38, 1e-45, 0.5, -0.5, 180.0, 1e6 + 1]
EXTREME_INTS = [0, -1, 1, 2, 3, 8192, 8193, -(2 ** 63), 2 ** 63 - 1, 10 ** 30, 2 ** 31]


def scalars():
    return st.one_of(
        st.booleans(), st.sampled_from(EXTREME_INTS), st.sampled_from(EXTREME_FLOATS),
        st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True, width=64),
        st.text(max_size=12), st.sampled_from(MESHES),
        st.sampled_from(["point", "directional", "spot", "phong", "flat", "all", "naive",
                         "file", "angle", "uniform", "area", "Phong"]))


def in_range_numbers():
    """Numbers the validator accepts for most keys, extreme ones included: renders happen."""
    return st.one_of(st.floats(-1e8, 1e8, allow_nan=False, width=64),
                     st.sampled_from([1e-30, -1e-30, 1e-7, 1e7, 1e8, -1e8, 179.9, 0.001, 1e6]))


def values():
    return st.recursive(scalars(), lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(st.sampled_from(["eye", "x", "kind", "mesh", "size", ""]), inner,
                        max_size=3)), max_leaves=6)


def paths(node, prefix=()):
    """Every (table-or-list, key) location in the document, tables and lists included."""
    found = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, child in items:
        found.append(prefix + (key,))
        if isinstance(child, dict | list):
            found += paths(child, prefix + (key,))
    return found


def parent(doc, path):
    node = doc
    for key in path[:-1]:
        node = node[key]
    return node


@st.composite
def documents(draw):
    doc = json.loads(json.dumps(BASE))  # a deep copy
    for _ in range(draw(st.integers(0, 4))):
        locations = paths(doc)
        if not locations:
            break
        path = draw(st.sampled_from(locations))
        node, key = parent(doc, path), path[-1]
        action = draw(st.sampled_from(["set", "set", "number", "number", "delete", "unknown",
                                       "wrap"]))
        if action == "number":  # a number, or each number of a vector, to another in range
            if isinstance(node[key], list):
                node[key] = [draw(in_range_numbers()) if isinstance(v, int | float) else v
                             for v in node[key]]
            elif isinstance(node[key], int | float) and not isinstance(node[key], bool):
                node[key] = draw(in_range_numbers())
        elif action == "set":
            node[key] = draw(values())
        elif action == "delete":
            del node[key]
        elif action == "unknown" and isinstance(node, dict):
            node[draw(st.sampled_from(["colour", "Mesh", "eye ", "near", "far", "extra"]))] = \
                draw(values())
        elif action == "wrap":
            node[key] = [node[key]]
    text = toml_text(doc)
    garble = draw(st.sampled_from([None] * 6 + ["cut", "insert", "bytes"]))
    if garble == "cut":
        text = text[:draw(st.integers(0, len(text)))]
    elif garble == "insert":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.sampled_from(["[", "]", '"', "=", "\n[[object]]\n", "\0",
                                                 "# \n", "\\"])) + text[at:]
    data = text.encode()
    if garble == "bytes":
        data = data + draw(st.binary(min_size=1, max_size=8))
    return data, draw(st.sampled_from([*MODE_NAMES, "all"])), \
        draw(st.sampled_from(["gl", "numpy"]))


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(documents())
def test_fuzzed_scene_documents_render_or_fail_cleanly(case):
    data, mode, engine = case
    with tempfile.TemporaryDirectory() as folder, memory_guard():
        scene = write_scene(Path(folder), data)
        out = prepare_output(Path(folder) / "out")
        rendered = check(run_in_process(render_args(scene, out, ["--mode", mode, "--engine",
                                                                  engine])),
                         out, data.decode("utf-8", "replace")[:2000])
        event("rendered" if rendered else "refused")  # --hypothesis-show-statistics


def test_the_unmutated_document_renders_on_both_engines(tmp_path):
    # The fuzz's starting point really renders: the property's success branch is exercised.
    scene = write_scene(tmp_path, toml_text(BASE).encode())
    for engine in ("gl", "numpy"):
        out = prepare_output(tmp_path / engine)
        assert check(run_in_process(render_args(scene, out, ["--mode", "all", "--engine",
                                                               engine])), out)


@pytest.mark.parametrize("mutation, message", [
    (lambda d: d["camera"].update(fov_y=math.nan), "fov_y"),
    (lambda d: d["camera"].update(eye=[math.inf, 0, 1]), "eye"),
    (lambda d: d["render"].update(size=[10 ** 30, 2]), "size"),
    (lambda d: d["object"][0].update(mesh="builtin:uvsphere?segments=4096&rings=4096"),
     "uvsphere"),
    (lambda d: d["object"][0].update(scale=[1e-300, 1, 1]), "scale"),
    (lambda d: d.update(extra={"x": 1}), "extra"),
    (lambda d: d["camera"].update(up=[0, 1, 0], eye=[0, 5, 0]), "parallel"),
])
def test_examples_of_bad_documents_name_the_problem(tmp_path, mutation, message):
    doc = json.loads(json.dumps(BASE))
    mutation(doc)
    scene = write_scene(tmp_path, toml_text(doc).encode())
    out = prepare_output(tmp_path / "out")
    outcome = run_in_process(render_args(scene, out))
    assert not check(outcome, out)
    assert message in outcome.stderr
    # the line names the scene file, or for a builtin's parameters the builtin spec itself
    assert str(scene) in outcome.stderr or "builtin:" in outcome.stderr


def test_fuzzed_documents_as_real_processes(tmp_path):
    # A sample through `python -m app`: what a user sees, tracebacks and stray warnings
    # included (in process, pytest would capture Python warnings before they reach stderr).
    samples = [toml_text(BASE).encode(), b"[camera]\neye = nan\n", b"\xff\xfe[camera]",
               toml_text({**BASE, "render": {"size": [0, 0]}}).encode(),
               toml_text({**BASE, "object": [{"mesh": "builtin:cube?size=1e300"}]}).encode()]
    rendered = 0
    for k, data in enumerate(samples):
        scene = write_scene(tmp_path, data)
        out = prepare_output(tmp_path / f"out{k}")
        rendered += check(run_process(render_args(scene, out)), out, data.decode("latin-1"))
    assert rendered == 1
