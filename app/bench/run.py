"""Runs a bench plan: truth per scene and size, every method at every tessellation, timing.

Returns the results (plain JSON data) and the frames the plots need (heat-maps, Mach bands).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from app.bench.cases import Plan, Surface
from app.bench.metrics import error_stats
from app.bench.stand_in import MeshCase
from app.bench.timing import Draw, general_uniforms, geometry_cost, time_blocks
from app.bench.truth import TruthImage, cast, file_positions, surface_for
from app.frame import Frame, assert_finite
from app.prepared import MeshCache, prepare_scene
from app.shading import CLASSIC
from app.uniforms import frame_uniforms


@dataclass
class Artifacts:
    """Frames kept for the figures (not written to results.json)."""

    heatmaps: dict = field(default_factory=dict)  # surface -> (truth, {mode: Frame}, value)
    mach: tuple | None = None  # (truth, {mode: Frame}, faces)


def _size_key(size) -> str:
    return "{}x{}".format(*size)


def normal_error_degrees(obj, surface) -> float:
    """Largest angle between the mesh's vertex normals and the true normals at its vertices."""
    true_normals = surface.normal(file_positions(obj))
    cosines = np.clip(np.einsum("ij,ij->i", obj.mesh.normals, true_normals), -1.0, 1.0)
    return float(np.degrees(np.arccos(cosines.min())))


class Runner:
    def __init__(self, plan: Plan, engine, step, cache: MeshCache):
        self.plan = plan
        self.engine = engine
        self.step = step  # called with a short description after each unit of work
        self.cache = cache
        self.artifacts = Artifacts()
        self.truth_records: list[dict] = []

    @property
    def largest(self):
        return max(self.plan.sizes, key=lambda s: s[0] * s[1])

    def truth(self, prepared, uniforms, label: str, kind: str = "analytic") -> TruthImage:
        start = time.perf_counter()
        image = cast(prepared, uniforms)
        self.truth_records.append({"case": label, "kind": kind, "size": list(uniforms.size),
                                   "covered_pixels": int(image.covered.sum()),
                                   "seconds": time.perf_counter() - start})
        return image

    def evaluate(self, prepared, uniforms, mode, truth) -> tuple[dict, Frame]:
        """Render once (analysis targets) and compare with the truth."""
        frame = self.engine.render(prepared, uniforms, mode)
        assert_finite(frame)
        return error_stats(frame, truth), frame

    def time(self, *blocks: list[Draw]) -> dict:
        return time_blocks(self.engine, list(blocks), warmup=self.plan.warmup,
                           repeats=self.plan.repeats, passes=self.plan.passes,
                           on_block=lambda: self.step("timing"))

    # ------------------------------------------------------------------ sweeps
    def sweep(self, surface: Surface) -> list[dict]:
        records, blocks = [], []
        truths: dict[tuple, TruthImage] = {}
        for value in surface.values:
            prepared = prepare_scene(surface.scene(value, self.largest), self.cache)
            analytic = surface_for(prepared.objects[0])
            normal_error = normal_error_degrees(prepared.objects[0], analytic)
            for size in self.plan.sizes:
                uniforms = frame_uniforms(prepared, size=size)
                key = tuple(size)
                if key not in truths:  # the truth does not depend on the tessellation
                    truths[key] = self.truth(prepared, uniforms, surface.name)
                frames = {}
                for mode in CLASSIC:
                    error, frames[mode] = self.evaluate(prepared, uniforms, mode, truths[key])
                    records.append({"surface": surface.name, "mesh": surface.spec(value),
                                    "parameter": {surface.parameter: value},
                                    **geometry_cost(prepared, mode),
                                    "normal_source": prepared.objects[0].mesh.normal_source,
                                    "vertex_normal_error_deg": normal_error,
                                    "size": list(size), "mode": mode, "error": error})
                    self.step(f"{surface.name} {surface.parameter}={value} {_size_key(size)} "
                              f"{mode}")
                blocks.append([Draw((value, key, mode), prepared, uniforms, mode)
                               for mode in CLASSIC])
                self._keep(surface, value, size, truths[key], frames, prepared.face_count)
        times = self.time(*blocks)
        for record in records:
            (value,) = record["parameter"].values()
            record["time_ms"] = times[value, tuple(record["size"]), record["mode"]]
        return records

    def _keep(self, surface, value, size, truth, frames, faces) -> None:
        if tuple(size) != tuple(self.largest):
            return
        if self.plan.heatmap_values.get(surface.name) == value:
            self.artifacts.heatmaps[surface.name] = (truth, frames, value, faces)
        if surface.name == "sphere" and value == self.plan.mach_level:
            self.artifacts.mach = (truth, frames, faces)

    # ------------------------------------------------------------------ program variants
    def programs(self) -> list[dict]:
        sphere = self.plan.surfaces[0]
        prepared = prepare_scene(sphere.scene(self.plan.program_level, self.largest),
                                 self.cache)
        uniforms = frame_uniforms(prepared)
        variants = (("specialised", False), ("general", True))
        times = self.time([Draw((mode, variant), prepared, uniforms, mode, general)
                           for mode in CLASSIC for variant, general in variants])
        records = []
        for mode in CLASSIC:
            images = {}
            for variant, general in variants:
                drawn = general_uniforms(uniforms) if general else uniforms
                images[variant] = self.engine.draw(prepared, drawn, mode,
                                                   general=general).read()["color"]
                records.append({"mode": mode, "variant": variant, "mesh": sphere.spec(
                    self.plan.program_level), **geometry_cost(prepared, mode),
                    "size": list(uniforms.size), "time_ms": times[mode, variant]})
                self.step(f"program {variant} {mode}")
            difference = float(np.abs(images["general"] - images["specialised"]).max())
            for record in records[-2:]:
                record["max_difference_from_specialised"] = difference
        return records

    # ------------------------------------------------------------------ specular forms
    def specular_forms(self) -> list[dict]:
        sphere = self.plan.surfaces[0]
        records, draws = [], []
        for alpha in self.plan.shininess:
            truth = None
            images = {}
            for form in ("stable", "naive"):
                scene = sphere.scene(self.plan.specular_level, self.largest, specular=form,
                                     shininess=alpha)
                prepared = prepare_scene(scene, self.cache)
                uniforms = frame_uniforms(prepared)
                if truth is None:  # exact float64: one truth serves both forms
                    truth = self.truth(prepared, uniforms, f"sphere shininess={alpha:g}")
                error, frame = self.evaluate(prepared, uniforms, "phong", truth)
                images[form] = frame.color
                draws.append(Draw((alpha, form), prepared, uniforms, "phong"))
                records.append({"shininess": alpha, "form": form, "mode": "phong",
                                "mesh": sphere.spec(self.plan.specular_level),
                                **geometry_cost(prepared, "phong"),
                                "size": list(uniforms.size),
                                "error": error})
                self.step(f"specular {form} alpha={alpha:g}")
            difference = float(np.abs(images["naive"] - images["stable"]).max())
            for record in records[-2:]:
                record["max_difference_between_forms"] = difference
        times = self.time(draws)
        for record in records:
            record["time_ms"] = times[record["shininess"], record["form"]]
        return records

    # ------------------------------------------------------------------ meshes
    def meshes(self, cases: list[MeshCase]) -> list[dict]:
        records = []
        for case in cases:
            uniforms = frame_uniforms(case.coarse, size=self.largest)
            start = time.perf_counter()
            truth = case.truth(self.engine, self.largest)
            self.truth_records.append({"case": case.name, "kind": case.truth_kind,
                                       "size": list(self.largest),
                                       "covered_pixels": int(truth.covered.sum()),
                                       "seconds": time.perf_counter() - start})
            times = self.time([Draw(mode, case.coarse, uniforms, mode) for mode in CLASSIC])
            for mode in CLASSIC:
                error, _ = self.evaluate(case.coarse, uniforms, mode, truth)
                records.append({"mesh": case.name, "truth": case.truth_kind,
                                "truth_faces": case.fine.face_count,
                                **geometry_cost(case.coarse, mode), "size": list(self.largest),
                                "mode": mode, "time_ms": times[mode], "error": error})
                self.step(f"mesh {case.name} {mode}")
        return records


def task_count(plan: Plan, mesh_count: int) -> int:
    """Progress steps: one per evaluated frame and one per timed block and pass."""
    blocks = sum(len(s.values) for s in plan.surfaces) * len(plan.sizes)
    evaluated = (blocks * len(CLASSIC) + 2 * len(CLASSIC) + 2 * len(plan.shininess)
                 + mesh_count * len(CLASSIC))
    return evaluated + (blocks + 2 + mesh_count) * plan.passes


def run_plan(plan: Plan, engine, step, cases: list[MeshCase], cache: MeshCache
             ) -> tuple[dict, Artifacts]:
    runner = Runner(plan, engine, step, cache)
    results = {
        "sweeps": [record for surface in plan.surfaces for record in runner.sweep(surface)],
        "programs": runner.programs(),
        "specular_forms": runner.specular_forms(),
        "meshes": runner.meshes(cases),
    }
    results["truth"] = runner.truth_records
    return results, runner.artifacts
