"""Stand-in truth for meshes with no analytic form: Phong shading of a Loop subdivision that
keeps the mesh's creases (each level has 4x the faces), with the same camera, lights and
materials.

It is a stand-in, not the truth: Loop subdivision smooths (and slightly shrinks) the surface
between the creases, so silhouettes differ and the fine image carries Phong's own (small)
error. The creases (the edges the object's crease angle splits its normals along, and its
boundary) stay sharp, and a flat face stays flat. Whoever shows it says so
(docs/error-view.md#truth).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from app.errors import ShadelabError
from app.meshes.subdivision import loop_subdivide_creased
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.truth.analytic import TruthImage, file_positions
from app.uniforms import frame_uniforms

STAND_IN_MODE = "phong"  # the method the stand-in is shaded with
MAX_STAND_IN_FACES = 4_000_000  # the finer mesh's faces: bounded time and memory


def add_subdivided(cache: MeshCache, mesh: str, positions, faces, levels: int,
                   crease_angle: float) -> str:
    """Put into `cache` the mesh `mesh` (its `positions` and `faces`) welded by position (UV
    seams and crease splits would cut it apart) and Loop-subdivided `levels` times, keeping
    its creases of `crease_angle` degrees; returns the finer mesh's spec."""
    fine_spec = f"{mesh}#loop{levels}@{float(crease_angle):g}"
    if fine_spec not in cache.loaded:
        cache.put_arrays(fine_spec, *loop_subdivide_creased(positions, faces, levels,
                                                            crease_angle))
    return fine_spec


def subdivided_scene(prepared: PreparedScene, levels: int) -> PreparedScene:
    """The scene with every object's mesh Loop-subdivided `levels` times, its creases kept;
    placement, normal settings, crease angle and material kept. CPU only (no GL): runs on
    any thread. Refused (ShadelabError) when the finer mesh would pass MAX_STAND_IN_FACES."""
    fine_faces = prepared.face_count * 4 ** levels
    if fine_faces > MAX_STAND_IN_FACES:
        raise ShadelabError(f"a {4 ** levels}x finer stand-in of {prepared.face_count:,} faces "
                            f"would have {fine_faces:,} (at most {MAX_STAND_IN_FACES:,})")
    cache = MeshCache()
    specs = []
    for obj in prepared.objects:
        parts = obj.spec.parts  # a file's parts are objects of their own: each its own mesh
        named = "-".join(map(str, parts)) if isinstance(parts, tuple) else str(parts)
        fine_spec = add_subdivided(cache, f"{obj.spec.mesh}#parts{named}", file_positions(obj),
                                   obj.mesh.faces, levels, obj.spec.crease_angle)
        specs.append(replace(obj.spec, mesh=fine_spec, parts=(1,)))  # the finer mesh: one part
    return prepare_scene(replace(prepared.scene, objects=tuple(specs)), cache)


def restaged(fine: PreparedScene, prepared: PreparedScene) -> PreparedScene:
    """The stand-in with `prepared`'s current lights, materials and render options (its
    geometry unchanged: `prepared` must have the geometry `fine` was subdivided from)."""
    specs = tuple(replace(obj.spec, mesh=fine_obj.spec.mesh, parts=fine_obj.spec.parts)
                  for obj, fine_obj in zip(prepared.objects, fine.objects, strict=True))
    objects = tuple(replace(fine_obj, spec=spec)
                    for fine_obj, spec in zip(fine.objects, specs, strict=True))
    return replace(fine, scene=replace(prepared.scene, objects=specs), objects=objects)


def truth_views(fine: PreparedScene, camera=None, size=None, *, term_view: str = "full",
                show_normals: bool = False) -> tuple:
    """The two renders of the finer mesh under Phong a stand-in truth is made of: the
    uniforms of the image as shown and of its specular term alone."""
    return (frame_uniforms(fine, camera, size, term_view=term_view, show_normals=show_normals),
            frame_uniforms(fine, camera, size, term_view="specular"))


def truth_from_renders(frame, specular) -> TruthImage:
    """The stand-in truth from its two renders (truth_views, STAND_IN_MODE). CPU only."""
    nan = np.full((*frame.face.shape, 3), np.nan)
    return TruthImage(frame.color.astype(np.float64), frame.face >= 0,
                      specular.color.max(axis=2).astype(np.float64), nan, nan)


def rendered_truth(render, fine: PreparedScene, camera=None, size=None, *,
                   term_view: str = "full", show_normals: bool = False) -> TruthImage:
    """The finer mesh under Phong (float32 image) and its specular term alone, as a
    TruthImage. `render(prepared, uniforms, mode)` is an engine's render (GL: main thread)."""
    shown, specular = truth_views(fine, camera, size, term_view=term_view,
                                  show_normals=show_normals)
    return truth_from_renders(render(fine, shown, STAND_IN_MODE),
                              render(fine, specular, STAND_IN_MODE))
