"""A capture that only writes its frames uploads everything they draw, then lets the prepared
meshes' arrays go before the first draw, so that the driver's drawing reuses their memory
(docs/scale.md#host-arrays-let-go-once-uploaded). The frames and the PNG text are those of a
render that keeps the meshes; what the scene keeps of a mesh is its counts and flags."""

from __future__ import annotations

import weakref

import numpy as np
import pytest
import trimesh

import app.gpu.renderer as renderer_module
import app.prepared as prepared_module
from app.errors import ShadelabError
from app.meshes import mesh_from_arrays, with_normals
from app.png_metadata import metadata
from app.rendering import render_modes
from app.resources import scenes_dir
from app.shading import CLASSIC, SPECULAR_MODELS
from app.uniforms import frame_uniforms


def _coloured_sphere(tmp_path):
    """A binary PLY with per-vertex colours, and a scene drawing it twice beside a builtin."""
    sphere = trimesh.creation.icosphere(3)
    sphere.visual.vertex_colors = (np.abs(sphere.vertices) * 255).astype(np.uint8)
    mesh = tmp_path / "sphere.ply"
    mesh.write_bytes(trimesh.exchange.ply.export_ply(sphere, encoding="binary"))
    scene = tmp_path / "scene.toml"
    scene.write_text(f'''[camera]
eye = [0.0, 0.5, 5.0]

[[light]]
kind = "point"
position = [2.0, 3.0, 4.0]

[[object]]
mesh = "{mesh}"
translate = [-1.2, 0.0, 0.0]

[[object]]
mesh = "{mesh}"
translate = [1.2, 0.0, 0.0]
rotate = [0.0, 40.0, 0.0]

[[object]]
mesh = "builtin:torus"
scale = 0.5
translate = [0.0, -1.2, 0.0]
''')
    return str(scene)


def _watching(monkeypatch):
    """Weak references to every prepared mesh and its arrays, and how many of them are alive
    at each draw."""
    refs, alive_at_draws = [], []
    original_prepare, original_draw = prepared_module.with_normals, renderer_module.Renderer.draw

    def preparing(*args, **kwargs):
        mesh = original_prepare(*args, **kwargs)
        refs.extend(weakref.ref(value) for value in
                    (mesh, mesh.positions, mesh.normals, mesh.faces, mesh.colors)
                    if value is not None)
        return mesh

    def drawing(self, *args, **kwargs):
        alive_at_draws.append(sum(ref() is not None for ref in refs))
        return original_draw(self, *args, **kwargs)

    monkeypatch.setattr(prepared_module, "with_normals", preparing)
    monkeypatch.setattr(renderer_module.Renderer, "draw", drawing)
    return refs, alive_at_draws


@pytest.mark.parametrize("analysis", [False, True])
def test_the_meshes_are_freed_before_the_first_draw(tmp_path, monkeypatch, analysis):
    """Every method and both specular models (flat draws the provoking layout, the others the
    shared one; two scenes share the meshes), three objects of two meshes, one with colours."""
    scene = _coloured_sphere(tmp_path)
    refs, alive_at_draws = _watching(monkeypatch)
    render_modes(scene, list(CLASSIC), (48, 32), "gl", 0, analysis, list(SPECULAR_MODELS),
                 keep_meshes=False)
    # the sphere's mesh and its four arrays (colours too), the torus's mesh and three
    assert len(refs) == 5 + 4 and len(alive_at_draws) == len(CLASSIC) * 2
    assert alive_at_draws == [0] * len(alive_at_draws)


def test_kept_meshes_are_alive_at_the_draws(tmp_path, monkeypatch):
    """The check above can fail: a render that keeps its meshes draws with them alive."""
    refs, alive_at_draws = _watching(monkeypatch)
    render_modes(_coloured_sphere(tmp_path), [None], (48, 32), "gl", 0, False)
    assert alive_at_draws == [len(refs)] and len(refs) > 0


@pytest.mark.parametrize("scene", ["coloured", "cornell"])
@pytest.mark.parametrize("analysis", [False, True])
def test_the_frames_and_the_png_text_are_those_of_a_render_that_keeps_them(
        tmp_path, scene, analysis):
    path = _coloured_sphere(tmp_path) if scene == "coloured" else str(
        scenes_dir() / "cornell.toml")
    results = [render_modes(path, list(CLASSIC), (64, 48), "gl", 0, analysis,
                            list(SPECULAR_MODELS), keep_meshes=keep) for keep in (True, False)]
    (kept, kept_frames), (lean, lean_frames) = results
    for old, new in zip(kept_frames, lean_frames, strict=True):
        for name in ("color8", "color", "depth", "face"):
            if getattr(old, name) is None:
                assert getattr(new, name) is None
            else:
                np.testing.assert_array_equal(getattr(new, name), getattr(old, name))
        assert (new.mode, new.info) == (old.mode, old.info)
    assert (metadata(lean, frame_uniforms(lean), "phong", "gl", "r")
            == metadata(kept, frame_uniforms(kept), "phong", "gl", "r"))
    for old, new in zip(kept.objects, lean.objects, strict=True):
        assert (new.mesh.positions.shape, new.mesh.faces.shape) == (
            old.mesh.positions.shape, old.mesh.faces.shape)
        assert new.vertex_colors == old.vertex_colors and new.two_sided == old.two_sided
    assert lean.face_count == kept.face_count


def test_a_bad_mode_is_refused_in_the_same_words(tmp_path):
    scene = _coloured_sphere(tmp_path)
    messages = []
    for keep in (True, False):
        with pytest.raises(ShadelabError) as caught:
            render_modes(scene, ["gloss"], (16, 16), "gl", 0, False, keep_meshes=keep)
        messages.append(str(caught.value))
    assert messages[0] == messages[1] and "gloss" in messages[0]


def test_a_mesh_without_its_arrays_keeps_its_shapes_and_shows_any_use():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    mesh = with_normals(mesh_from_arrays(positions, faces, colors=positions / 2))
    hollow = mesh.without_arrays()
    for name in ("positions", "normals", "faces", "colors"):
        old, new = getattr(mesh, name), getattr(hollow, name)
        assert (new.shape, new.dtype) == (old.shape, old.dtype)
        assert not new.flags.writeable and new.strides == (0, 0)  # no memory of its own
    assert np.isnan(hollow.positions).all() and np.isnan(hollow.normals).all()
    with pytest.raises(IndexError):  # the faces index no vertex
        np.take(mesh.positions, hollow.faces, axis=0)
    assert hollow.without_arrays().faces.shape == mesh.faces.shape
    bare = with_normals(mesh_from_arrays(positions, faces)).without_arrays()
    assert bare.colors is None
    for field in ("center", "normal_source", "welded_vertices", "crease_splits", "watertight",
                  "closed", "signed_volume", "winding_reversed", "warnings"):
        np.testing.assert_array_equal(getattr(hollow, field), getattr(mesh, field))
