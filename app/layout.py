"""Provoking-vertex layout: one vertex buffer and one index buffer serving all three modes.

Each triangle's index triple is rotated so that its provoking vertex is a vertex that no
other triangle uses as provoking; that vertex's face slot carries the triangle's face normal
and centroid. Flat mode reads the face slot through a `flat` output; smooth modes ignore it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.meshes import PreparedMesh

# The provoking-vertex convention, recorded once: GL's default, LAST_VERTEX_CONVENTION, so
# corner 2 of every index triple is the provoking vertex. The GPU renderer sets it on the
# context explicitly and the reference reads PROVOKING_CORNER.
PROVOKING = "last"
PROVOKING_CORNER = 2

# Interleaved vertex format: name, components (float32 each).
ATTRIBUTES = (
    ("in_position", 3),
    ("in_normal", 3),
    ("in_face_normal", 3),
    ("in_face_centroid", 3),
)
VERTEX_FORMAT = " ".join(f"{n}f" for _, n in ATTRIBUTES)  # moderngl buffer format


@dataclass(frozen=True)
class Layout:
    position: np.ndarray  # (N, 3) float32, model space (recentred)
    normal: np.ndarray  # (N, 3) float32, smooth unit normal
    face_normal: np.ndarray  # (N, 3) float32, face slot: meaningful at provoking vertices
    face_centroid: np.ndarray  # (N, 3) float32, face slot
    indices: np.ndarray  # (F, 3) uint32, rows rotated so row[PROVOKING_CORNER] is provoking
    source_vertex: np.ndarray  # (N,) int64, the prepared-mesh vertex each one copies

    @property
    def vertex_count(self) -> int:
        return len(self.position)

    @property
    def face_count(self) -> int:
        return len(self.indices)

    def interleaved(self) -> np.ndarray:
        """(N, 12) float32 in ATTRIBUTES order, ready for one VBO."""
        return np.ascontiguousarray(
            np.hstack([self.position, self.normal, self.face_normal, self.face_centroid]),
            dtype=np.float32)


def build_layout(mesh: PreparedMesh) -> Layout:
    raise NotImplementedError
