"""The GPU and the reference cannot drift apart unnoticed.

- Uniforms: for every specialisation variant of every program, each uniform the driver keeps
  active is one frame_uniforms produces (else the GPU would read 0 where the reference reads
  a value), and each uniform frame_uniforms produces is active in some variant (else the
  reference would use a value the GPU ignores: an emissive term added everywhere but the
  GLSL). The Renderer refuses to draw a program whose active uniform nothing wrote.
- Constants: every `const` of the GLSL is its Python mirror's value (or declared GPU-only
  here, with the reason), and every `#if NAME == N` branch is an id of app/shading.py's tables.

The variants cover every value of every factor (each Specialisation field, the method, the
general program, face ids) and every pair of values, from the Specialisation dataclass itself:
a new field joins the factors, and a field of a kind this file does not know fails the test.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import fields

import moderngl
import numpy as np
import pytest

from app.gpu.offscreen import OffscreenTarget
from app.gpu.renderer import MissingUniform, Renderer, active_uniforms, wire_values
from app.gpu.shaders import ProgramCache
from app.layout import ATTRIBUTES
from app.reference import shade
from app.shading import (
    MODE_NAMES,
    SPECULAR_FORM_IDS,
    SPECULAR_FORMS,
    SPECULAR_MODEL_TABLE,
    SPECULAR_MODELS,
    Specialisation,
)
from app.uniforms import frame_uniforms
from tests.helpers import MATTE, SHINY, array_scene, directional, mesh_with_normals, point
from tests.paths import REPO

pytestmark = pytest.mark.gl

# Which values each Specialisation field takes in the variants. Light counts: 0 (the arrays
# compiled out) and 2 (arrays of two).
CHOICES = {"specular_form": SPECULAR_FORMS, "specular_model": SPECULAR_MODELS,
           # True replaces the lighting by another output: the extreme with everything
           # compiled in (the last values) has them off
           "show_normals": (True, False), "unlit": (True, False)}
COUNTS = (0, 2)
# GLSL constants with no Python twin, and why.
GPU_ONLY = {"LOG1P_SERIES_LIMIT": "the reference evaluates log1p exactly in float64"}


def factors() -> dict[str, tuple]:
    table: dict[str, tuple] = {"mode": MODE_NAMES}
    for field in fields(Specialisation):
        if field.name in CHOICES:
            table[field.name] = CHOICES[field.name]
        elif field.type in ("bool", bool):
            table[field.name] = (False, True)
        elif field.type in ("int", int):
            table[field.name] = COUNTS
        else:
            pytest.fail(f"Specialisation.{field.name} ({field.type}): say in CHOICES which "
                        "values the parity variants give it")
    # face_slot: whether the buffers drawn carry the face slot (docs/buffers.md)
    return {**table, "general": (False, True), "face_ids": (False, True),
            "face_slot": (False, True)}


def pairs_of(row: dict) -> set:
    names = sorted(row)
    return {(a, row[a], b, row[b]) for a, b in itertools.combinations(names, 2)}


def variants(table: dict[str, tuple]) -> list[dict]:
    """Both extremes and every one-factor change from them, for every method, then rows added
    greedily until every pair of values of two factors occurs in some row."""
    rows = []
    for mode in table["mode"]:
        for pick in (0, -1):
            base = {name: values[pick] for name, values in table.items()} | {"mode": mode}
            rows.append(base)
            rows += [base | {name: value} for name, values in table.items() if name != "mode"
                     for value in values if value != base[name]]
    uncovered = {(a, va, b, vb) for a, b in itertools.combinations(sorted(table), 2)
                 for va in table[a] for vb in table[b]}
    for row in rows:
        uncovered -= pairs_of(row)
    while uncovered:
        a, va, b, vb = min(uncovered, key=repr)
        row = {a: va, b: vb}
        for name in sorted(table):
            if name not in row:
                row[name] = max(table[name], key=lambda v, name=name: len(
                    pairs_of(row | {name: v}) & uncovered))
        uncovered -= pairs_of(row)
        rows.append(row)
    return rows


def program(renderer: Renderer, row: dict):
    spec = Specialisation(**{k: v for k, v in row.items()
                             if k not in ("mode", "general", "face_ids", "face_slot")})
    return renderer.program_for(row["mode"], spec, general=row["general"],
                                face_ids=row["face_ids"], face_slot=row["face_slot"])


def produced_uniforms() -> set[str]:
    """Everything frame_uniforms produces for a scene with every kind of light and term, and
    the wireframe pass's own colour."""
    mesh = mesh_with_normals([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    scene = array_scene([(mesh, SHINY)], lights=[point((0, 0, 2)), directional((0, 0, 1))],
                        camera=_camera(), ambient=(0.2, 0.2, 0.2))
    uniforms = frame_uniforms(scene)
    return set(uniforms.values) | set(uniforms.objects[0].values) | set(wire_values())


def _camera():
    from app.scene import Camera

    return Camera(eye=(0.2, 0.3, 3.0))


def parity_problems(active: dict[str, frozenset], produced: set[str]) -> list[str]:
    """What breaks parity: a variant's active uniform nobody produces, a produced uniform no
    variant uses."""
    problems = [f"{variant} uses {name}, which frame_uniforms does not produce"
                for variant, names in active.items() for name in sorted(names - produced)]
    used = set().union(*active.values())
    problems += [f"frame_uniforms produces {name}, which no program uses"
                 for name in sorted(produced - used)]
    return problems


@pytest.fixture(scope="module")
def active(_session_ctx):
    """Active uniforms and attributes of every variant's program, and the wireframe's."""
    renderer = Renderer(_session_ctx)
    uniforms, attributes = {}, {}
    for row in variants(factors()):
        prog = program(renderer, row)
        label = ",".join(f"{k}={v}" for k, v in sorted(row.items()))
        uniforms[label] = active_uniforms(prog)
        attributes[label] = {name for name in prog
                             if isinstance(prog[name], moderngl.Attribute)}
    for face_ids in (0, 1):
        prog = renderer.programs.get("wireframe.vert", "wireframe.frag", {"FACE_IDS": face_ids})
        uniforms[f"wireframe,face_ids={face_ids}"] = active_uniforms(prog)
    yield uniforms, attributes, len(renderer.programs)
    renderer.release()
    assert _session_ctx.error == "GL_NO_ERROR"


def test_the_variants_cover_every_value_and_every_pair_of_values():
    table = factors()
    rows = variants(table)
    covered = set().union(*(pairs_of(row) for row in rows))
    for a, b in itertools.combinations(sorted(table), 2):
        for va, vb in itertools.product(table[a], table[b]):
            assert (a, va, b, vb) in covered, (a, va, b, vb)
    assert {"specular_model", "specular_form", "show_normals", "general"} <= set(table)


def test_every_active_uniform_is_produced_and_every_produced_one_is_used(active):
    uniforms, _, compiled = active
    assert compiled >= 3 * len(MODE_NAMES)  # really compiled: distinct programs
    assert parity_problems(uniforms, produced_uniforms()) == []


def test_the_parity_check_sees_an_unused_uniform_and_an_unproduced_one(active):
    uniforms, _, _ = active
    produced = produced_uniforms()
    problems = parity_problems(uniforms, produced | {"u_emissive"})
    assert problems == ["frame_uniforms produces u_emissive, which no program uses"]
    problems = parity_problems(uniforms, produced - {"u_point_ks_is"})
    assert problems and all("uses u_point_ks_is" in p for p in problems)


def test_every_vertex_attribute_is_read_by_some_program(active):
    _, attributes, _ = active
    used = set().union(*attributes.values())
    assert used == {name for name, _, _ in ATTRIBUTES}


def test_a_program_using_a_uniform_nothing_writes_is_refused(egl_ctx, tmp_path):
    """The emissive experiment the other way round: a term in the GLSL only."""
    for source in (REPO / "shaders").iterdir():
        (tmp_path / source.name).write_text(source.read_text())
    lighting = (tmp_path / "lighting.glsl").read_text()
    lighting = lighting.replace("uniform float u_shininess;",
                                "uniform float u_shininess;\nuniform vec3 u_emissive;")
    lighting = lighting.replace("    vec3 I = vec3(0.0);", "    vec3 I = u_emissive;")
    (tmp_path / "lighting.glsl").write_text(lighting)
    mesh = mesh_with_normals([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    scene = array_scene([(mesh, MATTE)], lights=[point((0, 0, 2))], camera=_camera())
    renderer = Renderer(egl_ctx)
    renderer.programs = ProgramCache(egl_ctx, tmp_path)
    renderer.set_scene(scene)
    target = OffscreenTarget(egl_ctx, (8, 8))  # released parked: no dangling binding
    try:
        with pytest.raises(MissingUniform, match="u_emissive"):
            renderer.draw(target.fbo, frame_uniforms(scene, size=(8, 8)), "phong")
    finally:
        renderer.release()
        target.release()


def glsl_constants() -> dict[str, float]:
    found = {}
    for path in sorted((REPO / "shaders").iterdir()):
        for match in re.finditer(r"^\s*const\s+float\s+(\w+)\s*=\s*([^;]+);",
                                 path.read_text(), re.MULTILINE):
            found[match.group(1)] = float(match.group(2))
    return found


def test_glsl_constants_are_their_python_mirrors():
    constants = glsl_constants()
    assert {"UNDEFINED_LENGTH2", "COINCIDENT_REL2"} <= set(constants)  # the parse works
    for name, value in constants.items():
        if name in GPU_ONLY:
            assert not hasattr(shade, name), f"{name} has a Python twin: compare it"
            continue
        assert hasattr(shade, name), f"shaders declare {name}; app/reference/shade.py has none"
        assert np.float32(getattr(shade, name)) == np.float32(value), name


def test_every_branch_on_a_table_define_is_an_id_of_the_table():
    lighting = (REPO / "shaders" / "lighting.glsl").read_text()
    tables = {"SPECULAR_FORM": set(SPECULAR_FORM_IDS.values()),
              "SPECULAR_MODEL": {m.define for m in SPECULAR_MODEL_TABLE.values()}}
    for name, ids in tables.items():
        branches = {int(n) for n in re.findall(rf"#(?:el)?if {name} == (\d+)", lighting)}
        assert branches == ids, (name, branches, ids)
        assert Specialisation().defines()[name] in ids
