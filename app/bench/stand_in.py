"""The bench's stand-in cases for meshes with no analytic form (the bunny, Spot): each mesh
file with its Loop-subdivided stand-in, creases kept (app/truth/stand_in.py). The report
says it is a stand-in, not the truth.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from app.loading import load
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.truth.analytic import TruthImage
from app.truth.stand_in import add_subdivided, rendered_truth


@dataclass(frozen=True)
class MeshCase:
    name: str
    coarse: PreparedScene
    fine: PreparedScene
    loop_levels: int

    @property
    def truth_kind(self) -> str:
        return (f"phong of loop-subdivided x{self.loop_levels}, creases kept "
                f"({self.fine.face_count} faces)")

    def truth(self, engine, size) -> TruthImage:
        """The fine mesh under Phong (float32 GPU image) and its specular term alone."""
        return rendered_truth(engine.render, self.fine, size=size)


def mesh_case(path: Path, levels: int, cache: MeshCache) -> MeshCase:
    scene = load(path, cache)  # the scene fitted around the mesh, as `shadelab render` has it
    obj = scene.objects[0]
    source = cache.part_mesh(obj.mesh)
    fine_spec = add_subdivided(cache, obj.mesh, source.positions, source.faces, levels,
                               obj.crease_angle)
    fine_scene = replace(scene, objects=tuple(replace(obj, mesh=fine_spec)
                                              for obj in scene.objects))
    return MeshCase(path.name, prepare_scene(scene, cache), prepare_scene(fine_scene, cache),
                    levels)


def mesh_files(plan, meshes_dir: Path | None) -> list[Path]:
    """The plan's shared meshes that are present (a fresh clone may have no ../shared)."""
    if meshes_dir is None or not meshes_dir.is_dir():
        return []
    return [meshes_dir / name for name in plan.meshes if (meshes_dir / name).is_file()]
