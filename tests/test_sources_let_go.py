"""A capture lets a file's arrays go once everything it draws is prepared: the reader's
positions and faces are freed before the first frame, so the driver's buffer copies can reuse
their memory (docs/scale.md#file-arrays-let-go-once-prepared). What a prepared mesh keeps of
its source is its names and counts."""

from __future__ import annotations

import weakref

import numpy as np
import trimesh

import app.prepared as prepared_module
import app.rendering as rendering
from app.meshes.mesh_data import MeshOrigin
from app.rendering import render_modes
from app.shading import CLASSIC


def test_the_file_s_arrays_are_freed_before_the_first_frame(tmp_path, monkeypatch):
    path = tmp_path / "sphere.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(trimesh.creation.icosphere(3),
                                                     encoding="binary"))
    read, alive_at_frames = [], []
    original_read, original_frame = prepared_module.read_mesh_parts, rendering.render_frame

    def reading(spec):
        file = original_read(spec)
        read.extend(weakref.ref(array) for part in file.raw.parts
                    for array in (part.positions, part.faces))
        return file

    def drawing(*args, **kwargs):
        alive_at_frames.append(sum(ref() is not None for ref in read))
        return original_frame(*args, **kwargs)

    monkeypatch.setattr(prepared_module, "read_mesh_parts", reading)
    monkeypatch.setattr(rendering, "render_frame", drawing)
    prepared, frames = render_modes(str(path), list(CLASSIC), (32, 32), "gl", 0, False)
    assert len(read) == 2 and alive_at_frames == [0] * len(CLASSIC)
    assert all(frame.color8 is not None for frame in frames)
    source = prepared.objects[0].mesh.source
    assert isinstance(source, MeshOrigin)
    assert (source.name, source.file_vertices, source.file_faces) == (str(path), 642, 1280)
    assert not any(isinstance(value, np.ndarray) for value in vars(source).values())


def test_without_letting_go_the_arrays_would_still_be_alive(tmp_path, monkeypatch):
    """The check above can fail: with the cache kept, the reader's arrays live on."""
    monkeypatch.setattr(prepared_module.MeshCache, "let_sources_go", lambda self: None)
    path = tmp_path / "sphere.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(trimesh.creation.icosphere(2),
                                                     encoding="binary"))
    read = []
    original_read = prepared_module.read_mesh_parts

    def reading(spec):
        file = original_read(spec)
        read.append(weakref.ref(file.raw.parts[0].positions))
        return file

    seen = []
    original_frame = rendering.render_frame
    monkeypatch.setattr(prepared_module, "read_mesh_parts", reading)
    monkeypatch.setattr(rendering, "render_frame",
                        lambda *a, **k: seen.append(read[0]() is not None) or
                        original_frame(*a, **k))
    render_modes(str(path), [None], (32, 32), "gl", 0, False)
    assert seen == [True]
