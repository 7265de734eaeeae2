"""load_mesh: a mesh file (shadelab's own readers for OBJ, OFF, PLY, STL and glTF; every
other format trimesh reads) or a builtin, as validated MeshData. Nothing here imports GL."""

from __future__ import annotations

from dataclasses import replace

from app.errors import ShadelabError
from app.meshes.mesh_data import MeshData, validated


def load_mesh(spec: str) -> MeshData:
    """Load a mesh file (any format trimesh reads) or a builtin ("builtin:torus?major=1")."""
    from app.meshes import builtins as mesh_builtins

    if not isinstance(spec, str) or not spec.strip():
        raise ShadelabError(f"a mesh must be a file path or builtin:NAME, got {spec!r}")
    if mesh_builtins.is_builtin(spec):
        positions, faces = mesh_builtins.builtin_arrays(spec)
        return validated(positions, faces, None, spec, ())
    from app.meshes import files as mesh_files
    from app.meshes.parts import part_summaries

    raw = mesh_files.read_mesh_file(spec)
    mesh = validated(raw.positions, raw.faces, raw.normals, spec, raw.warnings)
    return replace(mesh, parts=part_summaries(raw))
