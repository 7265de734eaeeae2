"""Meshes: loading (files and builtins), validation, welding and normals, crease splitting,
and Loop subdivision that keeps the creases (subdivision.py).

file / builtin -> load_mesh -> MeshData (validated arrays) -> with_normals -> MeshWithNormals.
Everything here is NumPy float64 on the CPU; nothing imports GL.
"""

from app.meshes.load import load_mesh
from app.meshes.mesh_data import MeshData, mesh_from_arrays
from app.meshes.with_normals import MeshWithNormals, with_normals

__all__ = ["MeshData", "MeshWithNormals", "load_mesh", "mesh_from_arrays", "with_normals"]
