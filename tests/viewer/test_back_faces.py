"""The viewer skips back faces only where they are hidden (docs/model.md#back-faces).

The mesh here is the case that defeated the rule when it judged a mesh by its total volume:
closed, consistently wound and of positive volume (a big sphere wound outwards), yet with an
inside-out part (a small sphere beside it, wound inwards) whose near side faces away from the
eye and is in plain view. The viewer must show what a capture shows."""

from __future__ import annotations

import numpy as np
import trimesh

from app import api
from app.meshes import load_mesh, with_normals

SIZE = (96, 72)


def _sphere_with_an_inside_out_sphere(path):
    big = trimesh.creation.icosphere(2, radius=1.0)
    small = trimesh.creation.icosphere(2, radius=0.35)
    small.apply_translation([0.0, 0.0, 1.6])  # between the big sphere and a front view
    small.faces = small.faces[:, [0, 2, 1]]  # wound inwards
    trimesh.util.concatenate([big, small]).export(path)


def test_the_viewer_draws_the_back_faces_a_capture_draws(egl_ctx, tmp_path):
    from app.viewer.core import ViewerCore

    path = tmp_path / "inside_out_part.ply"
    _sphere_with_an_inside_out_sphere(path)
    mesh = with_normals(load_mesh(str(path)))
    # what a rule of "closed, consistently wound, positive total volume" accepts
    assert mesh.closed and mesh.signed_volume > 0 and not mesh.winding_reversed

    core = ViewerCore(egl_ctx, screenshot_dir=tmp_path)
    try:
        core.resize(SIZE)
        core.open(str(path))
        core.frame(0.0)
        shown, culled = core.image(), core.culled
        prepared, camera = core.prepared, core.orbit.camera()
        frame = api.render(prepared, core.views()[0].mode, SIZE, camera=camera)
    finally:
        core.release()
    assert not culled
    assert np.array_equal(shown, frame.color8)

    # and back faces are what some of those pixels show: the nearest triangle faces away
    (obj,) = prepared.objects
    corners = obj.mesh.positions[obj.mesh.faces]  # recentred model space
    world = corners @ obj.model[:3, :3].T + obj.model[:3, 3]
    normal = np.cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0])
    eye = np.asarray(camera.eye, dtype=np.float64)
    facing_away = np.einsum("ij,ij->i", normal, eye - world[:, 0]) < 0
    shown_faces = frame.face[frame.face >= 0]
    assert np.count_nonzero(facing_away[shown_faces]) > 20, "no back face in view: a weak test"
