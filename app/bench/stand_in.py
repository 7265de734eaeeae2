"""Stand-in truth for meshes with no analytic form (the bunny, Spot): Phong shading of a much
finer Loop subdivision of the same mesh, same camera and lights.

It is a stand-in, not the truth: Loop subdivision smooths (and slightly shrinks) the surface,
so silhouettes differ and the fine image carries Phong's own (small) error. The report says so.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from app.bench.truth import TruthImage
from app.loading import load
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.uniforms import frame_uniforms


@dataclass(frozen=True)
class MeshCase:
    name: str
    coarse: PreparedScene
    fine: PreparedScene
    loop_levels: int

    @property
    def truth_kind(self) -> str:
        return f"phong of loop-subdivided x{self.loop_levels} ({self.fine.face_count} faces)"

    def truth(self, engine, size) -> TruthImage:
        """The fine mesh under Phong (float32 GPU image) and its specular term alone."""
        frame = engine.render(self.fine, frame_uniforms(self.fine, size=size), "phong")
        specular = engine.render(self.fine, frame_uniforms(self.fine, size=size,
                                                           term_view="specular"), "phong")
        nan = np.full((*frame.face.shape, 3), np.nan)
        return TruthImage(frame.color.astype(np.float64), frame.face >= 0,
                          specular.color.max(axis=2).astype(np.float64), nan, nan)


def loop_subdivided(positions, faces, levels: int):
    """Loop subdivision of the mesh welded by position (UV seams would split it)."""
    import trimesh

    welded = trimesh.Trimesh(positions, faces, process=True)
    return trimesh.remesh.subdivide_loop(welded.vertices, welded.faces, iterations=levels)


def mesh_case(path: Path, levels: int, cache: MeshCache) -> MeshCase:
    scene = load(path, cache)  # the scene fitted around the mesh, as `shadelab render` has it
    spec = scene.objects[0].mesh
    source = cache.part_mesh(spec)
    fine_spec = f"{spec}#loop{levels}"
    if fine_spec not in cache.loaded:
        cache.put_arrays(fine_spec, *loop_subdivided(source.positions, source.faces, levels))
    fine_scene = replace(scene, objects=tuple(replace(obj, mesh=fine_spec)
                                              for obj in scene.objects))
    return MeshCase(path.name, prepare_scene(scene, cache), prepare_scene(fine_scene, cache),
                    levels)


def mesh_files(plan, meshes_dir: Path | None) -> list[Path]:
    """The plan's shared meshes that are present (a fresh clone may have no ../shared)."""
    if meshes_dir is None or not meshes_dir.is_dir():
        return []
    return [meshes_dir / name for name in plan.meshes if (meshes_dir / name).is_file()]
