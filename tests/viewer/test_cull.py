"""Back-face skipping in the viewer (a frame-time saving): only where no pixel changes (of a
mesh that does not pass through itself: docs/model.md#back-faces)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app import api
from app.gpu.offscreen import OffscreenTarget
from app.gpu.renderer import Renderer
from app.meshes import load_mesh, with_normals
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms
from app.viewer.cull import beyond_near_plane, closed_outward
from app.viewer.orbit import ORBIT_DEGREES_PER_PIXEL, OrbitCamera


def mesh_with_normals(spec, crease_angle=30.0):
    return with_normals(load_mesh(spec), normals="angle", crease_angle=crease_angle)


@pytest.mark.parametrize("spec", ["builtin:icosphere?subdivisions=2", "builtin:cube",
                                  "builtin:torus", "builtin:cylinder"])
def test_closed_builtins_are_closed_and_outward(spec):
    assert closed_outward(mesh_with_normals(spec))  # the cube is crease-split: welded back


def test_open_inside_out_or_inconsistent_meshes_are_not():
    assert not closed_outward(mesh_with_normals("builtin:plane"))
    sphere = mesh_with_normals("builtin:icosphere?subdivisions=2")
    inside_out = replace(sphere, faces=np.ascontiguousarray(sphere.faces[:, ::-1]))
    assert not closed_outward(inside_out)
    one_flipped = sphere.faces.copy()
    one_flipped[7] = one_flipped[7, ::-1]
    assert not closed_outward(replace(sphere, faces=one_flipped))


def test_each_connected_part_must_be_outward(tmp_path):
    import trimesh

    big = trimesh.creation.icosphere(2, radius=1.0)
    small = trimesh.creation.icosphere(2, radius=0.35)
    small.apply_translation([0.0, 0.0, 1.6])
    trimesh.util.concatenate([big, small]).export(tmp_path / "two.ply")
    assert closed_outward(mesh_with_normals(str(tmp_path / "two.ply")))  # both outward
    small.faces = small.faces[:, [0, 2, 1]]  # the small one inside out: total volume > 0
    trimesh.util.concatenate([big, small]).export(tmp_path / "inside_out_part.ply")
    mesh = mesh_with_normals(str(tmp_path / "inside_out_part.ply"))
    assert mesh.closed and mesh.signed_volume > 0
    assert not closed_outward(mesh)


def test_the_near_plane_rule():
    prepared = api.prepare(api.load("builtin:torus"))
    assert beyond_near_plane(prepared, frame_uniforms(prepared))
    orbit = OrbitCamera(prepared.scene.camera)
    orbit.zoom(40)  # the eye inside the torus's bounding sphere
    assert not beyond_near_plane(prepared, frame_uniforms(prepared, orbit.camera()))


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_skipping_back_faces_of_closed_meshes_changes_no_pixel(egl_ctx, mode):
    # A torus at a tilt (self-occluding, non-convex) and the default scene's two objects.
    for path in ("builtin:torus?major=1&minor=0.45", None):
        prepared = api.prepare(api.load(path))
        uniforms = frame_uniforms(prepared, None, (320, 240))
        renderer = Renderer(egl_ctx)
        target = OffscreenTarget(egl_ctx, (320, 240), 0, analysis=False)
        try:
            renderer.set_scene(prepared)
            images = []
            for cull in (False, True):
                renderer.draw(target.fbo, uniforms, mode, cull_back_faces=cull)
                images.append(target.read()["color8"])
            assert np.array_equal(*images), (path, mode)
        finally:
            target.release()
            renderer.release()


def test_the_viewer_skips_back_faces_only_when_the_rule_allows(egl_ctx, tmp_path):
    from app.viewer.core import ViewerCore

    core = ViewerCore(egl_ctx, screenshot_dir=tmp_path)
    try:
        core.resize((64, 48))
        core.open("builtin:icosphere?subdivisions=2")
        core.frame(0.0)
        assert core.culled
        core.orbit.zoom(60)  # the eye inside the sphere: its inside must show
        core.frame(0.0)
        assert not core.culled
        core.open("builtin:plane")  # open: from behind, only back faces are visible
        core.orbit.orbit(180 / ORBIT_DEGREES_PER_PIXEL, 0)  # half way round: behind the plane
        core.frame(0.0)
        assert not core.culled
        shown = core.image()
        core.renderer.draw(core.target.fbo, core.views()[0].uniforms, "phong",
                           cull_back_faces=True)
        assert np.count_nonzero(core.image() != shown) > 0  # culling here would be wrong
    finally:
        core.release()


def test_the_parts_are_scipys_connected_components():
    """The viewer's own labelling (no SciPy import at run time) against SciPy's, on meshes of
    one to five separate spheres with their triangles shuffled: the same partition, each part
    named by its smallest triangle index."""
    import trimesh
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from app.viewer.cull import _parts

    rng = np.random.default_rng(3)
    for count in range(1, 6):
        spheres = [trimesh.creation.icosphere(int(rng.integers(0, 3))) for _ in range(count)]
        for k, sphere in enumerate(spheres):
            sphere.apply_translation([3.0 * k, 0.0, 0.0])
        faces = trimesh.util.concatenate(spheres).faces
        faces = faces[rng.permutation(len(faces))]
        vertices = int(faces.max()) + 1
        start, end = faces.ravel(), faces[:, [1, 2, 0]].ravel()
        keys = start * vertices + end
        order = np.argsort(keys)
        twin = order[np.searchsorted(keys[order], end * vertices + start)]
        ours = _parts(twin)
        edges = np.arange(len(twin))
        n, theirs = connected_components(
            coo_matrix((np.ones(len(twin)), (edges // 3, twin // 3)),
                       shape=(len(faces), len(faces))), directed=False)
        assert n == count
        labels = np.unique(ours)
        assert len(set(zip(ours.tolist(), theirs.tolist(), strict=True))) == n == len(labels)
        assert all(label == np.flatnonzero(ours == label).min() for label in labels)
