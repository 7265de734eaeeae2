"""Test helpers: scenes built straight from arrays (exact control of positions and normals)."""

from __future__ import annotations

import numpy as np

from app.layout.per_mode import MeshLayouts
from app.meshes import MeshData, MeshWithNormals
from app.prepared import PreparedObject, PreparedScene
from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject
from app.transforms import model_matrix


def mesh_with_normals(positions, faces, normals=None, name="arrays") -> MeshWithNormals:
    """A MeshWithNormals as given (no welding, no recentring); normals default to the
    normalised sum of incident face normals."""
    positions = np.asarray(positions, np.float64)
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    if normals is None:
        p = positions[faces]
        face_n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        normals = np.zeros_like(positions)
        np.add.at(normals, faces, face_n[:, None, :])
    normals = np.asarray(normals, np.float64)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    source = MeshData(positions, faces, normals, name, len(positions), len(faces), 0)
    return MeshWithNormals(positions, normals, faces, np.zeros(3), "given", len(positions), 0,
                        False, source)


def array_scene(objects, *, lights, camera: Camera, size=(64, 64), ambient=(0.0, 0.0, 0.0),
                two_sided=False, specular="stable", background=(0.0, 0.0, 0.0),
                mode="phong", specular_model=RenderSettings.specular_model) -> PreparedScene:
    """objects: list of (MeshWithNormals, Material) or (MeshWithNormals, Material, dict of
    translate/rotate/scale)."""
    prepared_objects, specs, offset = [], [], 0
    for entry in objects:
        mesh, material, *rest = entry
        transform = rest[0] if rest else {}
        spec = SceneObject(mesh=mesh.source.name, material=material,
                           translate=tuple(transform.get("translate", (0, 0, 0))),
                           rotate=tuple(transform.get("rotate", (0, 0, 0))),
                           scale=tuple(transform.get("scale", (1, 1, 1))))
        model = model_matrix(spec.translate, spec.rotate, spec.scale, mesh.center)
        radius = float(np.sqrt((mesh.positions ** 2).sum(axis=1).max()))
        prepared_objects.append(PreparedObject(spec, mesh, MeshLayouts(mesh), model, offset,
                                               radius))
        specs.append(spec)
        offset += len(mesh.faces)
    scene = Scene(camera=camera, objects=tuple(specs), lights=tuple(lights), ambient=ambient,
                  render=RenderSettings(size=size, background=background, mode=mode,
                                        two_sided=two_sided, specular=specular,
                                        specular_model=specular_model))
    centers = np.array([o.model[:3, 3] for o in prepared_objects])
    radius = max(float(np.linalg.norm(c)) + o.radius * max(map(abs, o.spec.scale))
                 for c, o in zip(centers, prepared_objects, strict=True))
    return PreparedScene(scene, tuple(prepared_objects), np.zeros(3), radius)


def directional(direction, diffuse=(1, 1, 1), specular=(1, 1, 1)) -> Light:
    d = np.asarray(direction, np.float64)
    return Light(kind="directional", direction=tuple(d / np.linalg.norm(d)),
                 diffuse=tuple(diffuse), specular=tuple(specular))


def point(position, diffuse=(1, 1, 1), specular=(1, 1, 1)) -> Light:
    return Light(kind="point", position=tuple(position), diffuse=tuple(diffuse),
                 specular=tuple(specular))


MATTE = Material(ka=(0.1, 0.1, 0.1), kd=(0.7, 0.6, 0.5), ks=(0.0, 0.0, 0.0), shininess=1.0)
SHINY = Material(ka=(0.1, 0.1, 0.1), kd=(0.6, 0.5, 0.4), ks=(0.5, 0.5, 0.5), shininess=8.0)
