"""Fuzzed mesh arrays: through app.meshes.mesh_from_arrays (the API every loader ends in) and
through mesh files written from them, rendered by `shadelab render` (docs/numerics.md#fuzzing).

Arrays: NaN, ±inf, magnitudes up to 1e300, out-of-range and negative indices, float and
unsigned index types, wrong shapes and types, empty arrays, and views that claim a billion
rows without the memory. Files: OBJ, OFF, ASCII PLY, ASCII and binary STL holding those
values, with counts in their headers that lie (0, one more, a billion, negative).
"""

from __future__ import annotations

import math
import struct
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from app.errors import ShadelabError
from app.meshes import mesh_from_arrays, with_normals
from app.meshes.mesh_data import ZERO_AREA_SINE
from tests.hard_cases.fuzz import (
    check,
    hypothesis_settings,
    memory_guard,
    prepare_output,
    render_args,
    run_in_process,
)

pytestmark = pytest.mark.gl

SETTINGS = hypothesis_settings()
SPECIAL = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e18, -1e18, 1e19, 5e-324, 1e-30, 0.0,
           -0.0, 1e6, 1e-6]
HUGE_ROWS = 10 ** 9


def inject(draw, array: np.ndarray, bad) -> np.ndarray:
    """Most examples valid, some with a few bad entries: both outcomes get exercised."""
    array = array.copy()
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2]))):
        if array.size:
            array.flat[draw(st.integers(0, array.size - 1))] = draw(bad)
    return array


@st.composite
def good_positions(draw, count):
    # seeded values (hypothesis's own arrays shrink towards all-equal, i.e. zero area), or
    # small integers, which make exact ties, collinear corners and coincident vertices
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    if draw(st.booleans()):
        positions = rng.uniform(-1, 1, (count, 3))
    else:
        positions = rng.integers(-2, 3, (count, 3)).astype(np.float64)
    scale = draw(st.sampled_from([1.0, 1.0, 1e-6, 1e6, 1e17, 1e-30]))  # extreme magnitudes
    return inject(draw, positions * scale, st.sampled_from(SPECIAL))


@st.composite
def good_faces(draw, vertices, count):
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    faces = rng.integers(0, max(vertices, 1), (count, 3))
    return inject(draw, faces, st.sampled_from([-1, vertices, 2 ** 40, -(2 ** 40), 2 ** 63 - 1]))


@st.composite
def position_arrays(draw):
    kind = draw(st.sampled_from(["good"] * 6 + ["shape", "type", "empty", "huge", "list"]))
    count = draw(st.integers(1, 12))
    if kind == "good":
        return draw(good_positions(count))
    if kind == "shape":
        return np.zeros(draw(st.sampled_from([(count, 2), (count, 4), (count, 3, 1), (3,), ()])))
    if kind == "type":
        return draw(st.sampled_from([np.array([["a", "b", "c"]]), np.ones((3, 3), bool),
                                     np.ones((3, 3), complex), np.array([[0, 0, 0]], object),
                                     None, "0 0 0", 7]))
    if kind == "empty":
        return np.zeros((0, 3))
    if kind == "huge":
        return np.broadcast_to(np.arange(3.0), (HUGE_ROWS, 3))  # no memory behind it
    return [[0, 0, 0], [1, 0], [0, 1, 0]]  # ragged


@st.composite
def face_arrays(draw, vertices: int):
    kind = draw(st.sampled_from(["good"] * 6 + ["float", "unsigned", "shape", "empty", "huge"]))
    count = draw(st.integers(1, 12))
    if kind == "good":
        return draw(good_faces(vertices, count))
    if kind == "float":
        return draw(hnp.arrays(np.float64, (count, 3), elements=st.one_of(
            st.integers(0, max(vertices - 1, 0)).map(float), st.sampled_from(SPECIAL + [0.5]))))
    if kind == "unsigned":
        return draw(hnp.arrays(np.uint64, (count, 3), elements=st.one_of(
            st.integers(0, max(vertices - 1, 0)), st.just(2 ** 64 - 1))))
    if kind == "shape":
        return np.zeros(draw(st.sampled_from([(count, 4), (count,), (count, 3, 2)])), np.int64)
    if kind == "empty":
        return np.zeros((0, 3), np.int64)
    return np.broadcast_to(np.array([0, 1, 2]), (HUGE_ROWS, 3))


@st.composite
def meshes(draw):
    positions = draw(position_arrays())
    vertices = len(positions) if isinstance(positions, np.ndarray) and positions.ndim == 2 else 3
    faces = draw(face_arrays(min(vertices, 64)))
    normals = draw(st.one_of(st.none(), st.just("zeros"), st.just("nan"), st.just("shape")))
    if normals is not None and isinstance(positions, np.ndarray) and positions.ndim == 2 \
            and len(positions) < HUGE_ROWS:
        normals = {"zeros": np.zeros(positions.shape), "nan": np.full(positions.shape, np.nan),
                   "shape": np.ones((len(positions) + 1, 3))}[normals]
    else:
        normals = None
    return positions, faces, normals


def assert_valid(mesh) -> None:
    """What mesh_from_arrays promises when it returns."""
    positions, faces = mesh.positions, mesh.faces
    assert positions.dtype == np.float64 and positions.ndim == 2 and positions.shape[1] == 3
    assert np.isfinite(positions).all()
    assert faces.dtype == np.int32 and faces.shape[1] == 3 and len(faces) > 0
    assert faces.min() >= 0 and faces.max() < len(positions)
    corners = positions[faces]
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    area2 = np.linalg.norm(np.cross(e1, e2), axis=1)
    assert (area2 > ZERO_AREA_SINE * np.linalg.norm(e1, axis=1)
            * np.linalg.norm(e2, axis=1)).all()


def render_mesh(mesh) -> None:
    """The default scene fitted around the mesh, rendered on both engines: finite."""
    from app.fitted_scene import fitted_scene
    from app.frame import assert_finite
    from app.gpu.engine import GLEngine
    from app.gpu.offscreen import shared_context
    from app.layout.per_mode import MeshLayouts
    from app.prepared import PreparedObject, PreparedScene
    from app.reference.render import ReferenceEngine
    from app.transforms import model_matrix
    from app.uniforms import frame_uniforms

    radius = float(np.sqrt((mesh.positions ** 2).sum(axis=1).max()))
    scene = fitted_scene("arrays", mesh.center, radius)
    scene = replace(scene, render=replace(scene.render, size=(16, 16)))
    model = model_matrix((0, 0, 0), (0, 0, 0), (1, 1, 1), mesh.center)
    obj = PreparedObject(scene.objects[0], mesh, MeshLayouts(mesh), model, 0, radius)
    prepared = PreparedScene(scene, (obj,), mesh.center, radius)
    uniforms = frame_uniforms(prepared)
    gl = _ENGINES.setdefault("gl", GLEngine(shared_context()))
    reference = _ENGINES.setdefault("numpy", ReferenceEngine())
    for engine in (gl, reference):
        assert_finite(engine.render(prepared, uniforms, "phong"))


_ENGINES: dict[str, object] = {}


@SETTINGS
@given(meshes())
def test_mesh_arrays_are_validated_or_refused_with_one_clean_error(case):
    positions, faces, normals = case
    with memory_guard():
        try:
            mesh = mesh_from_arrays(positions, faces, normals, name="fuzz")
        except ShadelabError as exc:
            assert "\n" not in str(exc) and str(exc).startswith("fuzz: ")
            event("refused")
            return
        assert_valid(mesh)
        smooth = with_normals(mesh, normals="file")
        assert np.isfinite(smooth.normals).all()
        np.testing.assert_allclose(np.linalg.norm(smooth.normals, axis=1), 1, rtol=1e-9)
        render_mesh(smooth)
        event("rendered")


# ------------------------------------------------------------------------- mesh files

def number_text(value: float) -> str:
    return "nan" if math.isnan(value) else repr(float(value))


def obj_text(positions, faces, lie) -> bytes:
    lines = [f"v {' '.join(number_text(c) for c in p)}" for p in positions]
    lines += [f"f {' '.join(str(int(i) + 1) for i in f)}" for f in faces]
    return ("\n".join(lines) + "\n").encode()


def off_text(positions, faces, lie) -> bytes:
    counts = f"{lie(len(positions))} {lie(len(faces))} 0"
    lines = ["OFF", counts, *(" ".join(number_text(c) for c in p) for p in positions),
             *(f"3 {' '.join(str(int(i)) for i in f)}" for f in faces)]
    return ("\n".join(lines) + "\n").encode()


def ply_text(positions, faces, lie) -> bytes:
    header = ["ply", "format ascii 1.0", f"element vertex {lie(len(positions))}",
              "property float x", "property float y", "property float z",
              f"element face {lie(len(faces))}", "property list uchar int vertex_indices",
              "end_header"]
    body = [" ".join(number_text(c) for c in p) for p in positions]
    body += [f"3 {' '.join(str(int(i)) for i in f)}" for f in faces]
    return ("\n".join(header + body) + "\n").encode()


def stl_ascii(positions, faces, lie) -> bytes:
    facets = []
    for f in faces:
        corners = [positions[i] if 0 <= i < len(positions) else (0.0, 0.0, 0.0) for i in f]
        facets.append("facet normal 0 0 0\nouter loop\n" + "".join(
            f"vertex {' '.join(number_text(c) for c in p)}\n" for p in corners)
            + "endloop\nendfacet\n")
    return ("solid fuzz\n" + "".join(facets) + "endsolid fuzz\n").encode()


def stl_binary(positions, faces, lie) -> bytes:
    out = [b"\0" * 80, struct.pack("<I", max(lie(len(faces)), 0) % 2 ** 32)]
    for f in faces:
        corners = [positions[i] if 0 <= i < len(positions) else (0.0, 0.0, 0.0) for i in f]
        with np.errstate(over="ignore"):  # 1e300 becomes inf in float32: part of the fuzz
            out.append(struct.pack("<12fH", 0, 0, 0, *np.ravel(corners).astype(np.float32), 0))
    return b"".join(out)


WRITERS = {".obj": obj_text, ".off": off_text, ".ply": ply_text, ".stl": stl_ascii,
           "-binary.stl": stl_binary}


@st.composite
def mesh_files(draw):
    count = draw(st.integers(0, 10))
    positions = draw(good_positions(count))
    faces = draw(good_faces(count, draw(st.integers(0, 10))))
    lie = draw(st.sampled_from([lambda n: n] * 4 + [lambda n: n + 1, lambda n: 0,
                                                    lambda n: 10 ** 9, lambda n: -1]))
    suffix = draw(st.sampled_from(list(WRITERS)))
    return suffix, WRITERS[suffix](positions, faces, lie)


@SETTINGS
@given(mesh_files())
def test_mesh_files_of_fuzzed_arrays_render_or_fail_cleanly(case):
    suffix, data = case
    with tempfile.TemporaryDirectory() as folder, memory_guard():
        path = Path(folder) / f"fuzz{suffix}"
        path.write_bytes(data)
        out = prepare_output(Path(folder) / "out")
        rendered = check(run_in_process(render_args(path, out)), out,
                         f"{suffix}: {data[:400]!r}")
        event("rendered" if rendered else "refused")
