"""load_mesh: a mesh file (shadelab's own readers for OBJ, OFF, PLY, STL and glTF; every
other format trimesh reads) or a builtin, as validated MeshData; read_mesh_parts: the same,
read once and kept as parts (app/meshes/mesh_file.py). Nothing here imports GL."""

from __future__ import annotations

from app.errors import ShadelabError
from app.meshes.mesh_data import MeshData
from app.meshes.mesh_file import MeshFile, builtin_file


def read_mesh_parts(spec: str) -> MeshFile:
    """A mesh file or a builtin ("builtin:torus?major=1"), read but not yet validated."""
    if not isinstance(spec, str) or not spec.strip():
        raise ShadelabError(f"a mesh must be a file path or builtin:NAME, got {spec!r}")
    if spec.startswith("builtin:"):  # (the shapes' module is imported only for a builtin)
        from app.meshes import builtins as mesh_builtins

        return builtin_file(spec, *mesh_builtins.builtin_arrays(spec))
    from app.meshes import files as mesh_files
    from app.meshes.vertex_order import in_first_use_order

    return MeshFile(spec, in_first_use_order(mesh_files.read_mesh_file(spec),
                                                 in_place=True))


def load_mesh(spec: str) -> MeshData:
    """Load a mesh file (any format trimesh reads) or a builtin, every part merged."""
    file = read_mesh_parts(spec)
    return file.mesh(file.every_part)
