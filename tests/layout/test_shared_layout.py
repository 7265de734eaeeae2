"""The shared-vertex layout and which layout each mode draws (app/layout/shared.py, per_mode.py)."""

from __future__ import annotations

import numpy as np
import pytest

from app import api
from app.layout import ATTRIBUTES, COLOR_ATTRIBUTES, VERTEX_ATTRIBUTES
from app.layout.per_mode import MeshLayouts
from app.layout.shared import NORMAL_MARGIN, build_shared_layout, normals_never_vanish
from app.shading import MODES
from tests.helpers import array_scene, directional, mesh_with_normals
from tests.paths import REPO


def sphere_mesh():
    return api.prepare(api.load("builtin:icosphere?subdivisions=2")).objects[0].mesh


def test_shared_layout_is_the_prepared_mesh_in_float32_in_its_own_order():
    mesh = sphere_mesh()
    shared = build_shared_layout(mesh)
    np.testing.assert_array_equal(shared.position, mesh.positions.astype(np.float32))
    np.testing.assert_array_equal(shared.normal, mesh.normals.astype(np.float32))
    np.testing.assert_array_equal(shared.indices, mesh.faces)  # same triangles, same corners
    assert shared.indices.dtype == np.uint32 and not shared.has_face_slot
    assert shared.vertex_count == len(mesh.positions) < MeshLayouts(mesh).provoking.vertex_count
    packed = shared.interleaved()
    # every per-vertex attribute of the one vertex format (the colour only where the mesh has
    # colours: this one has none), and none of the face slot
    assert shared.attributes == tuple(a for a in VERTEX_ATTRIBUTES
                                      if a[0] not in COLOR_ATTRIBUTES)
    widths = [n for _, n, _ in shared.attributes]
    assert packed.shape == (shared.vertex_count, sum(widths))
    assert [a[0] for a in VERTEX_ATTRIBUTES] == [a[0] for a in ATTRIBUTES if a[2] == "vertex"]
    assert all(kind == "face" for _, _, kind in ATTRIBUTES if kind != "vertex")


def test_a_coloured_mesh_shares_its_colours_too():
    mesh = sphere_mesh()
    colors = np.random.default_rng(5).random((len(mesh.positions), 3))
    shared = build_shared_layout(mesh.__class__(**{**mesh.__dict__, "colors": colors}))
    assert shared.attributes == VERTEX_ATTRIBUTES
    np.testing.assert_array_equal(shared.color, colors.astype(np.float32))
    np.testing.assert_array_equal(shared.interleaved()[:, 6:9], shared.color)


def test_the_upload_takes_the_host_copy_and_a_later_reader_gets_the_same_bits():
    """take_interleaved hands the buffer over and keeps none; the counts and attributes do
    not make it again; the next reader of a field gets it made again from the mesh, equal bit
    for bit (and kept for the readers after it)."""
    mesh = sphere_mesh()
    shared = build_shared_layout(mesh)
    attributes = shared.attributes
    uploaded = shared.take_interleaved()
    assert shared._buffer is None
    assert (shared.vertex_count, shared.face_count, shared.attributes) == (
        len(mesh.positions), len(mesh.faces), attributes)
    assert shared._buffer is None  # none of those made it again
    again = shared.position
    assert not np.shares_memory(again, uploaded)
    np.testing.assert_array_equal(shared.interleaved().view(np.uint32), uploaded.view(np.uint32))
    assert np.shares_memory(shared.interleaved(), shared.normal)  # made once, then kept


def test_a_gl_capture_hands_the_shared_layout_s_copy_to_the_driver(monkeypatch):
    """The renderer uploads the shared layout through take_interleaved, so that the host copy
    is free before the first frame; the image is the one drawn from a kept copy."""
    from app.layout import shared as shared_module

    taken = []
    original = shared_module.SharedLayout.take_interleaved
    monkeypatch.setattr(shared_module.SharedLayout, "take_interleaved",
                        lambda self: taken.append(self) or original(self))
    from app.prepared import MeshCache, prepare_scene

    scene = api.load("builtin:icosphere?subdivisions=2")
    image = api.render(prepare_scene(scene, MeshCache()), mode="gouraud", size=(64, 64))
    assert len(taken) == 1 and taken[0]._buffer is None
    monkeypatch.setattr(shared_module.SharedLayout, "take_interleaved",
                        shared_module.SharedLayout.interleaved)  # the copy kept, as before
    kept = api.render(prepare_scene(scene, MeshCache()), mode="gouraud", size=(64, 64))
    assert len(taken) == 1
    np.testing.assert_array_equal(kept.color8, image.color8)
    np.testing.assert_array_equal(kept.color, image.color)


def test_shared_layout_copies_nothing_it_can_share():
    """The VBO is uploaded from the interleaved array the fields view (until the upload takes
    it), and the index buffer from the prepared faces themselves (int32 indices are
    non-negative: same bits)."""
    mesh = sphere_mesh()
    shared = build_shared_layout(mesh)
    packed = shared.interleaved()
    assert packed.flags.c_contiguous and packed.dtype == np.float32
    assert np.shares_memory(packed, shared.position) and np.shares_memory(packed, shared.normal)
    assert np.shares_memory(shared.indices, mesh.faces)
    np.testing.assert_array_equal(packed, np.hstack([shared.position, shared.normal]))


def triangle_with_normals(normals):
    positions = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    mesh = mesh_with_normals(positions, [[0, 1, 2]], normals=np.ones((3, 3)))
    return mesh.__class__(**{**mesh.__dict__, "normals": np.asarray(normals, np.float64)})


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("normals, safe", [
    ([[0, 0, 1], [0, 0, 1], [0, 0, 1]], True),
    ([unit([1, 0, 1]), unit([-1, 0, 1]), unit([0, 1, 1])], True),  # 90° apart: a fan
    ([[0, 0, 1], [0, 0, -1], [0, 0, 1]], False),  # two cancel: the interpolated normal is 0
    ([[1, 0, 0], [-0.5, 0.866, 0], [-0.5, -0.866, 0]], False),  # 0 inside their triangle
    ([[0, 0, 1], [0, 0, 0], [0, 0, 1]], False),  # a zero normal (a cone's apex)
    ([[0, 0, 1], [np.nan, 0, 0], [0, 0, 1]], False),  # never trusted
])
def test_normals_never_vanish(normals, safe):
    assert normals_never_vanish(build_shared_layout(triangle_with_normals(normals))) is safe


def test_the_margin_is_on_the_sum_direction():
    # Two normals at ±(90° - t) from +z and the third at +z: s·n for the outer ones is
    # about sin(t)·|s| for small t, so the margin decides between t just above and below it.
    for t, safe in ((3 * NORMAL_MARGIN, True), (NORMAL_MARGIN / 3, False)):
        a = [np.cos(t), 0.0, np.sin(t)]
        b = [-np.cos(t), 0.0, np.sin(t)]
        mesh = triangle_with_normals([a, b, [0, 0, 1]])
        assert normals_never_vanish(build_shared_layout(mesh)) is safe, t


def test_each_mode_draws_the_layout_its_face_slot_asks_for_built_on_first_use():
    safe = MeshLayouts(sphere_mesh())
    assert safe.built() == []  # nothing until a mode asks
    for mode, entry in MODES.items():
        layout = safe.for_mode(mode)
        assert layout.has_face_slot == (entry.face_slot == "always"), mode
    unsafe = MeshLayouts(triangle_with_normals([[0, 0, 1], [0, 0, -1], [0, 0, 1]]))
    for mode, entry in MODES.items():
        assert unsafe.for_mode(mode).has_face_slot == (entry.face_slot != "never"), mode
    # a Phong-only use of a safe mesh never builds the provoking layout
    fresh = MeshLayouts(sphere_mesh())
    fresh.for_mode(next(m for m, e in MODES.items() if e.face_slot == "fallback"))
    assert [layout.has_face_slot for layout in fresh.built()] == [False]


def test_the_gpu_suites_draw_both_layouts_for_the_fallback_mode():
    """The GPU-against-reference suites cover both of Phong's layouts: the bundled scenes draw
    the shared vertices, the hard cases with cancelling normals the provoking layout."""
    fallback = next(m for m, e in MODES.items() if e.face_slot == "fallback")
    bundled = api.prepare(api.load(REPO / "assets" / "scenes" / "sphere.toml"))
    assert not bundled.objects[0].layout_for(fallback).has_face_slot
    mesh = triangle_with_normals([[0, 0, 1], [0, 0, -1], [0, 0, 1]])
    from app.scene import Camera, Material

    scene = array_scene([(mesh, Material())], lights=[directional((0, 0, 1))],
                        camera=Camera(eye=(0.3, 0.3, 3.0), target=(0.3, 0.3, 0.0)))
    assert scene.objects[0].layout_for(fallback).has_face_slot
