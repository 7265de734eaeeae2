"""Bench scenes built straight from arrays (tests/helpers), so the truth and the error metrics
are tested without depending on the builtin mesh loaders."""

from __future__ import annotations

import numpy as np
import trimesh

from app.bench.cases import AMBIENT, FILL_LIGHT, KEY_LIGHT, MATERIAL, SPHERE_CAMERA
from tests.helpers import array_scene, mesh_with_normals


def icosphere(subdivisions: int):
    """A unit icosphere with its exact (radial) vertex normals, named as the builtin is."""
    mesh = trimesh.creation.icosphere(subdivisions)
    return mesh_with_normals(mesh.vertices, mesh.faces, normals=np.asarray(mesh.vertices),
                         name=f"builtin:icosphere?subdivisions={subdivisions}")


def torus(major: float, minor: float, sections: int, tube_sections: int):
    mesh = trimesh.creation.torus(major, minor, major_sections=sections,
                                  minor_sections=tube_sections)
    return mesh_with_normals(mesh.vertices, mesh.faces, name=(
        f"builtin:torus?major={major:g}&minor={minor:g}&sections={sections}"
        f"&tube_sections={tube_sections}"))


def sphere_scene(subdivisions: int, size, *, camera=SPHERE_CAMERA, lights=(KEY_LIGHT, FILL_LIGHT),
                 material=MATERIAL, ambient=AMBIENT, **options):
    """The bench's sphere scene (camera, lights, material) on an array-built icosphere."""
    return array_scene([(icosphere(subdivisions), material)], lights=list(lights),
                       camera=camera, size=size, ambient=ambient, **options)
