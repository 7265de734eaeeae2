"""Mesh loading (every format trimesh reads, and builtins), validation, normals, creases.

file / builtin -> trimesh -> MeshData (validated arrays) -> prepare_mesh -> PreparedMesh.
Everything here is NumPy float64 on the CPU; nothing imports GL.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeshData:
    """A loaded, validated triangle mesh, before welding and normal computation."""

    positions: np.ndarray  # (V, 3) float64, all finite
    faces: np.ndarray  # (F, 3) int64, indices in range, every face of non-zero area
    normals: np.ndarray | None  # (V, 3) float64 per-vertex normals from the file, or None
    name: str  # the spec it came from, for messages
    file_vertices: int  # vertex count as loaded, before anything was dropped
    file_faces: int  # triangle count as loaded (after triangulating polygons)
    dropped_faces: int  # zero-area triangles removed
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class PreparedMesh:
    """Welded, normals computed, creases split, recentred: what the layout consumes."""

    positions: np.ndarray  # (V, 3) float64, relative to `center`
    normals: np.ndarray  # (V, 3) float64, unit length
    faces: np.ndarray  # (F, 3) int64
    center: np.ndarray  # (3,) float64 bounding-box centre in the file's coordinates
    normal_source: str  # what was used: "file" | "angle" | "area" | "uniform"
    welded_vertices: int  # vertex count after welding by position
    crease_splits: int  # vertices added by crease splitting
    watertight: bool
    source: MeshData


def load_mesh(spec: str) -> MeshData:
    """Load a mesh file (any format trimesh reads) or a builtin ("builtin:torus?major=1")."""
    raise NotImplementedError


def mesh_from_arrays(positions, faces, normals=None, name: str = "arrays") -> MeshData:
    """Validate raw arrays (the path every loader ends in); raises ShadelabError."""
    raise NotImplementedError


def prepare_mesh(mesh: MeshData, normals: str = "file", crease_angle: float = 30.0) -> PreparedMesh:
    """Weld by position, compute or adopt normals, split creases, recentre."""
    raise NotImplementedError
