"""Runs a bench plan as a list of jobs (app/bench/work.py): meshes, truth, error frames, the
Mach-band and temporal measures, the timing schedules, then everything derived from them.

Results are plain JSON data (results.json); `Artifacts` keeps what the figures need.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from app.bench import work as costs
from app.bench.answer import answers, config_key, repeatability
from app.bench.cases import PRIMARY_PLACEMENT, PRIMARY_SHININESS, Plan, Surface
from app.bench.convergence import convergence, gouraud_regime, mean_edge_length
from app.bench.costmodel import fit_cost_model
from app.bench.mach import mach_band_stats
from app.bench.stand_in import MeshCase, mesh_case
from app.bench.temporal import highlight_peak, spin_angles, track_stats
from app.bench.timing import Config, Timer, general_uniforms, geometry_cost
from app.bench.work import Work
from app.frame import assert_finite
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.shading import CLASSIC
from app.truth.analytic import (
    cast,
    normal_error_degrees,
    shade_hits,
    surface_hits,
    with_exact_normals,
)
from app.truth.metrics import error_stats
from app.uniforms import frame_uniforms

NORMALS = ("computed", "exact")  # the mesh's own vertex normals; the analytic ones


@dataclass
class Artifacts:
    """What the figures need beyond results.json."""

    truths: dict = field(default_factory=dict)  # surface -> TruthImage at the largest size
    mach: tuple | None = None  # (truth, {mode: Frame}) of the coarse sphere, largest size
    temporal: dict = field(default_factory=dict)  # (surface, mode) -> (peaks, positions)


def same_geometry(prepared: PreparedScene, scene) -> PreparedScene:
    """`prepared` with another scene's lights and materials (the same meshes and placement)."""
    objects = []
    for obj, spec in zip(prepared.objects, scene.objects, strict=True):
        if (spec.mesh, spec.translate, spec.rotate, spec.scale) != (
                obj.spec.mesh, obj.spec.translate, obj.spec.rotate, obj.spec.scale):
            raise ValueError("same_geometry needs the same meshes and transforms")
        objects.append(replace(obj, spec=spec))
    return replace(prepared, scene=scene, objects=tuple(objects))


def highlight_geometry(truth) -> dict:
    """Where the true highlight is: the peak's angle from the view direction, its distance to
    the nearest pixel off the surface, and the half-maximum region's width in normal angle."""
    peak = truth.specular_peak
    row, col = np.unravel_index(np.argmax(truth.specular), truth.specular.shape)
    normal, point = truth.normal_view[row, col], truth.position_view[row, col]
    to_eye = -point / np.linalg.norm(point)
    off_rows, off_cols = np.nonzero(~truth.covered)
    half = truth.covered & (truth.specular >= 0.5 * peak)
    cosines = np.clip(truth.normal_view[half] @ normal, -1.0, 1.0)
    return {"peak_view_angle_deg": float(np.degrees(np.arccos(np.clip(normal @ to_eye, -1, 1)))),
            "peak_to_silhouette_px": float(np.min(np.hypot(off_rows - row, off_cols - col)))
            if len(off_rows) else 0.0,
            "half_max_width": float(2 * np.arccos(cosines.min())) if half.any() else 0.0,
            "highlight_pixels": int(half.sum())}


class Runner:
    def __init__(self, plan: Plan, engine, cache: MeshCache, mesh_files=()):
        self.plan, self.engine, self.cache = plan, engine, cache
        self.mesh_files = list(mesh_files)  # shared meshes with no analytic form
        self.work = Work()
        self.artifacts = Artifacts()
        self.timer = Timer(engine, warmup=plan.warmup, repeats=plan.repeats)
        self.base: dict = {}  # (surface, value, normals) -> PreparedScene (primary scene)
        self.hits: dict = {}  # (surface, size) -> SurfaceHits
        self.covered: dict = {}  # config key -> the GPU's covered pixels
        self.samples: dict = {}  # config key -> Samples (the primary sweeps' schedules)
        self._planned_hits: set = set()
        self._facts: dict = {}
        self.results = {"truth": [], "highlights": [], "sweeps": [], "mach_bands": [],
                        "temporal": [], "programs": [], "specular_forms": [], "meshes": []}

    @property
    def largest(self):
        return max(self.plan.sizes, key=lambda s: s[0] * s[1])

    # ------------------------------------------------------------------ building the jobs
    def build(self) -> Work:
        for surface in self.plan.surfaces:
            for value in surface.values:
                faces = self._faces_estimate(surface, value)
                self.work.add(costs.cost_prepare(faces) * 3,
                              f"{surface.name} {surface.parameter}={value}: mesh and normals",
                              lambda s=surface, v=value: self._prepare(s, v), "meshes")
            for size in self.plan.sizes:
                self._add_sweep(surface, size, PRIMARY_PLACEMENT, PRIMARY_SHININESS)
            for placement in self.plan.placements:
                for alpha in self.plan.shininess:
                    primary = (placement, alpha) == (PRIMARY_PLACEMENT, PRIMARY_SHININESS)
                    if not (primary and self.plan.breadth_size in self.plan.sizes):
                        self._add_sweep(surface, self.plan.breadth_size, placement, alpha)
        for surface in self.plan.surfaces:
            if surface.name in self.plan.temporal_values:
                self._add_temporal(surface, self.plan.temporal_values[surface.name])
        for schedule in range(self.plan.schedules):
            for surface in self.plan.surfaces:
                for size in self.plan.sizes:
                    for pass_index in range(self.plan.passes):
                        self._add_timing_pass(surface, size, schedule, pass_index)
        self.work.add(2.0, "specialised and general programs", self._programs, "programs")
        self.work.add(2.0, "stable and naive specular", self._specular_forms, "specular forms")
        for path in self.mesh_files:
            state = {}
            self.work.add(8.0, f"mesh {path.name}: Loop-subdivided stand-in truth",
                          lambda p=path, st=state: st.update(case=mesh_case(
                              p, self.plan.mesh_loop_levels, self.cache)), "stand-in meshes")
            self.work.add(3.0, f"mesh {path.name}: methods against the stand-in",
                          lambda st=state: self._mesh(st["case"]), "stand-in meshes")
        self.work.add(0.5, "answers, cost model, convergence", self._derive, "derived")
        return self.work

    @staticmethod
    def _faces_estimate(surface: Surface, value: int) -> int:
        if surface.name == "torus":
            from app.bench.cases import tube_sections
            return 2 * value * tube_sections(value)
        return 20 * 4 ** value

    # ------------------------------------------------------------------ meshes
    def _prepare(self, surface: Surface, value: int) -> None:
        computed = prepare_scene(surface.scene(value, self.largest), self.cache)
        self.base[surface.name, value, "computed"] = computed
        self.base[surface.name, value, "exact"] = with_exact_normals(computed)

    def _mesh_facts(self, surface, value, normals) -> dict:
        """Edge length and normal error of a tessellation (computed once: the finest mesh has
        a million edges)."""
        key = surface.name, value, normals
        if key not in self._facts:
            obj = self.base[key].objects[0]
            self._facts[key] = {"edge_length": mean_edge_length(obj),
                                "normal_error_deg": normal_error_degrees(obj)}
        return self._facts[key]

    def _scene(self, surface, value, normals, size, placement, alpha) -> PreparedScene:
        scene = surface.scene(value, size, placement=placement, shininess=alpha)
        return same_geometry(self.base[surface.name, value, normals], scene)

    # ------------------------------------------------------------------ error sweeps
    def _add_sweep(self, surface: Surface, size, placement: str, alpha: float) -> None:
        pixels = size[0] * size[1]
        if (surface.name, tuple(size)) not in self._planned_hits:
            self._planned_hits.add((surface.name, tuple(size)))
            self.work.add(costs.cost_truth(pixels, surface.name),
                          f"{surface.name} {size[0]}x{size[1]}: ground truth",
                          lambda: self._cast(surface, size), "truth")
        state = {}
        self.work.add(costs.cost_truth(pixels, "shade") / 3,
                      f"{surface.name} {placement} α={alpha:g}: shading the truth",
                      lambda: state.update(truth=self._shade(surface, size, placement, alpha)),
                      "truth")
        for value in surface.values:
            faces = self._faces_estimate(surface, value)
            for normals in NORMALS:
                self.work.add(3 * costs.cost_frame(pixels, faces),
                              f"{surface.name} {surface.parameter}={value} {size[0]}x{size[1]} "
                              f"{placement} α={alpha:g} {normals} normals",
                              lambda v=value, n=normals: self._evaluate(
                                  surface, v, n, size, placement, alpha, state["truth"]),
                              "error frames")
        keep = tuple(size) == tuple(self.largest) and (placement, alpha) == (
            PRIMARY_PLACEMENT, PRIMARY_SHININESS)

        def done():  # the heat maps need the largest primary truth; the others can go
            if keep:
                self.artifacts.truths[surface.name] = state["truth"]
            state.clear()

        self.work.add(0.01, "", done, "truth")

    def _cast(self, surface: Surface, size) -> None:
        start = time.perf_counter()
        prepared = self.base[surface.name, surface.values[0], "computed"]
        uniforms = frame_uniforms(prepared, size=size)
        hits = self.hits[surface.name, tuple(size)] = surface_hits(prepared, uniforms)
        self.results["truth"].append({"case": surface.name, "kind": "analytic",
                                      "size": list(size),
                                      "covered_pixels": int(hits.covered.sum()),
                                      "seconds": time.perf_counter() - start})

    def _shade(self, surface, size, placement, alpha):
        prepared = self._scene(surface, surface.values[0], "computed", size, placement, alpha)
        truth = shade_hits(self.hits[surface.name, tuple(size)], prepared,
                           frame_uniforms(prepared, size=size))
        self.results["highlights"].append({"surface": surface.name, "placement": placement,
                                           "shininess": alpha, "size": list(size),
                                           **highlight_geometry(truth)})
        return truth

    def _evaluate(self, surface, value, normals, size, placement, alpha, truth) -> None:
        prepared = self._scene(surface, value, normals, size, placement, alpha)
        uniforms = frame_uniforms(prepared, size=size)
        shared = {"surface": surface.name, "placement": placement, "shininess": alpha,
                  "normals": normals, "mesh": surface.spec(value),
                  "parameter": {surface.parameter: value},
                  **self._mesh_facts(surface, value, normals), "size": list(size)}
        frames = {}
        for mode in CLASSIC:
            frame = frames[mode] = self.engine.render(prepared, uniforms, mode)
            assert_finite(frame)
            record = {**shared, **geometry_cost(prepared, mode), "mode": mode,
                      "covered_pixels": int((frame.face >= 0).sum()),
                      "error": error_stats(frame, truth)}
            self.results["sweeps"].append(record)
            primary = (placement, alpha) == (PRIMARY_PLACEMENT, PRIMARY_SHININESS)
            if primary and normals == "computed":
                self.covered[config_key(record)] = record["covered_pixels"]
        if (surface.name == "sphere" and value == self.plan.mach_level and normals == "computed"
                and (placement, alpha) == (PRIMARY_PLACEMENT, PRIMARY_SHININESS)):
            self.results["mach_bands"].append({"faces": prepared.face_count,
                                               "size": list(size),
                                               **mach_band_stats(truth, frames)})
            if tuple(size) == tuple(self.largest):
                self.artifacts.mach = (truth, frames)

    # ------------------------------------------------------------------ temporal
    def _add_temporal(self, surface: Surface, value: int) -> None:
        size = self.plan.temporal_size
        faces = self._faces_estimate(surface, value)
        self.work.add(self.plan.temporal_steps * 3 * costs.cost_frame(size[0] * size[1], faces),
                      f"{surface.name} {surface.parameter}={value}: turning "
                      f"{self.plan.temporal_steps} steps",
                      lambda: self._temporal(surface, value), "temporal")

    def _temporal(self, surface: Surface, value: int) -> None:
        size = self.plan.temporal_size
        base = self.base[surface.name, value, "computed"]
        angles = spin_angles(self.plan.temporal_steps,
                             self._mesh_facts(surface, value, "computed")["edge_length"])
        tracks = {mode: ([], []) for mode in CLASSIC}
        # the true image is the same at every turn (a symmetry axis): its peak, once
        still = prepare_scene(surface.scene(value, size), self.cache)
        truth = cast(still, frame_uniforms(still, size=size))
        true_peak = np.unravel_index(np.argmax(truth.specular), truth.specular.shape)
        for angle in angles:
            prepared = prepare_scene(surface.scene(value, size, spin_deg=float(angle)),
                                     self.cache)
            uniforms = frame_uniforms(prepared, size=size, term_view="specular")
            for mode in CLASSIC:
                frame = self.engine.render(prepared, uniforms, mode)
                assert_finite(frame)
                peak, where = highlight_peak(frame.color, frame.face >= 0, near=true_peak)
                tracks[mode][0].append(peak)
                tracks[mode][1].append(where)
        for mode, (peaks, positions) in tracks.items():
            self.artifacts.temporal[surface.name, mode] = (peaks, positions, angles, true_peak)
            self.results["temporal"].append({
                "surface": surface.name, "mesh": surface.spec(value),
                "parameter": {surface.parameter: value}, "faces": base.face_count,
                "size": list(size), "mode": mode, "span_deg": float(angles[-1]),
                "true_peak_lsb": 255.0 * truth.specular_peak,
                **track_stats(peaks, positions, true_peak)})

    # ------------------------------------------------------------------ timing
    def _configs(self, surface: Surface, size) -> list[Config]:
        configs = []
        for value in surface.values:
            prepared = self.base[surface.name, value, "computed"]
            uniforms = frame_uniforms(prepared, size=size)
            configs += [Config((surface.name, tuple(size), value, mode), prepared, uniforms, mode)
                        for mode in CLASSIC]
        return configs

    def _add_timing_pass(self, surface, size, schedule, pass_index) -> None:
        pixels = size[0] * size[1]
        runs = self.plan.warmup + 2 * self.plan.repeats
        cost = sum(runs * 3 * costs.cost_draw(pixels, self._faces_estimate(surface, v))
                   for v in surface.values)
        seed = self.plan.seed * 100_003 + schedule * 1009 + pass_index * 31 + len(
            surface.name) * 7 + size[0]
        self.work.add(cost, f"timing schedule {schedule + 1}: {surface.name} {size[0]}x{size[1]} "
                      f"pass {pass_index + 1}/{self.plan.passes}",
                      lambda: self.timer.schedule(self._configs(surface, size), passes=1,
                                                  seed=seed, samples=self.samples,
                                                  schedule_index=schedule), "timing")

    def _time(self, configs: list[Config]) -> dict:
        samples: dict = {}
        for pass_index in range(self.plan.passes):
            self.timer.schedule(configs, passes=1, seed=self.plan.seed + pass_index,
                                samples=samples)
        return {key: s.summary(self.timer.source) for key, s in samples.items()}

    def _programs(self) -> None:
        sphere = self.plan.surfaces[0]
        prepared = prepare_scene(sphere.scene(self.plan.program_level, self.largest), self.cache)
        uniforms = frame_uniforms(prepared)
        variants = (("specialised", False), ("general", True))
        times = self._time([Config((mode, variant), prepared, uniforms, mode, general)
                            for mode in CLASSIC for variant, general in variants])
        for mode in CLASSIC:
            images = {}
            for variant, general in variants:
                drawn = general_uniforms(uniforms) if general else uniforms
                images[variant] = self.engine.draw(prepared, drawn, mode,
                                                   general=general).read()["color"]
            difference = float(np.abs(images["general"] - images["specialised"]).max())
            for variant, _ in variants:
                self.results["programs"].append({
                    "mode": mode, "variant": variant,
                    "mesh": sphere.spec(self.plan.program_level),
                    **geometry_cost(prepared, mode),
                    "size": list(uniforms.size), "time_ms": times[mode, variant],
                    "max_difference_from_specialised": difference})

    def _specular_forms(self) -> None:
        sphere = self.plan.surfaces[0]
        configs, records = [], []
        for alpha in self.plan.specular_shininess:
            truth, images = None, {}
            for form in ("stable", "naive"):
                scene = sphere.scene(self.plan.specular_level, self.largest, specular=form,
                                     shininess=alpha)
                prepared = prepare_scene(scene, self.cache)
                uniforms = frame_uniforms(prepared)
                if truth is None:  # exact float64: one truth serves both forms
                    truth = shade_hits(self._hits_for(sphere, prepared, uniforms), prepared,
                                       uniforms)
                frame = self.engine.render(prepared, uniforms, "phong")
                assert_finite(frame)
                images[form] = frame.color
                configs.append(Config((alpha, form), prepared, uniforms, "phong"))
                records.append({"shininess": alpha, "form": form, "mode": "phong",
                                "mesh": sphere.spec(self.plan.specular_level),
                                **geometry_cost(prepared, "phong"),
                                "size": list(uniforms.size),
                                "error": error_stats(frame, truth)})
            difference = float(np.abs(images["naive"] - images["stable"]).max())
            for record in records[-2:]:
                record["max_difference_between_forms"] = difference
        times = self._time(configs)
        for record in records:
            record["time_ms"] = times[record["shininess"], record["form"]]
        self.results["specular_forms"] = records

    def _hits_for(self, surface, prepared, uniforms):
        hits = self.hits.get((surface.name, tuple(uniforms.size)))
        return hits if hits is not None else surface_hits(prepared, uniforms)

    def _mesh(self, case: MeshCase) -> None:
        size = self.largest
        uniforms = frame_uniforms(case.coarse, size=size)
        start = time.perf_counter()
        truth = case.truth(self.engine, size)
        self.results["truth"].append({"case": case.name, "kind": case.truth_kind,
                                      "size": list(size),
                                      "covered_pixels": int(truth.covered.sum()),
                                      "seconds": time.perf_counter() - start})
        times = self._time([Config(mode, case.coarse, uniforms, mode) for mode in CLASSIC])
        for mode in CLASSIC:
            frame = self.engine.render(case.coarse, uniforms, mode)
            assert_finite(frame)
            self.results["meshes"].append({
                "mesh": case.name, "truth": case.truth_kind,
                "truth_faces": case.fine.face_count, **geometry_cost(case.coarse, mode),
                "size": list(size), "mode": mode, "time_ms": times[mode],
                "error": error_stats(frame, truth)})

    # ------------------------------------------------------------------ derived
    def timing_records(self) -> list[dict]:
        out = []
        for (surface, size, value, mode), samples in self.samples.items():
            prepared = self.base[surface, value, "computed"]
            parameter = next(s.parameter for s in self.plan.surfaces if s.name == surface)
            out.append({"surface": surface, "size": list(size), "parameter": {parameter: value},
                        "mode": mode, **geometry_cost(prepared, mode),
                        "covered_pixels": self.covered[surface, size, value, mode],
                        "time_ms": samples.summary(self.timer.source)})
        return out

    def _derive(self) -> None:
        r = self.results
        r["timings"] = self.timing_records()
        by_key = {(t["surface"], tuple(t["size"]), next(iter(t["parameter"].values())),
                   t["mode"]): t["time_ms"] for t in r["timings"]}
        r["answers"] = answers(r["sweeps"], by_key, self.plan.schedules)
        r["repeatability"] = repeatability(r["answers"])
        r["cost_model"] = fit_cost_model(r["timings"])
        r["convergence"] = convergence(r["sweeps"], size=self.largest,
                                       placement=PRIMARY_PLACEMENT,
                                       shininess=PRIMARY_SHININESS)
        r["gouraud_regime"] = gouraud_regime(r["sweeps"], r["highlights"], surface="sphere",
                                             size=self.plan.breadth_size,
                                             placement=PRIMARY_PLACEMENT)
        r["normal_share"] = normal_share(r["sweeps"], self.largest)
        self.timer.release()


def normal_share(sweeps: list[dict], size) -> list[dict]:
    """Per surface, method and tessellation (primary scene, largest size): the share of the
    highlight and whole-surface RMS error that exact vertex normals remove."""
    pairs: dict = {}
    for r in sweeps:
        if (tuple(r["size"]) == tuple(size) and r["placement"] == PRIMARY_PLACEMENT
                and r["shininess"] == PRIMARY_SHININESS):
            pairs.setdefault((r["surface"], next(iter(r["parameter"].items())), r["mode"]),
                             {})[r["normals"]] = r
    out = []
    for (surface, (name, value), mode), both in pairs.items():
        if set(both) != set(NORMALS):
            continue
        entry = {"surface": surface, "parameter": {name: value}, "mode": mode,
                 "faces": both["computed"]["faces"],
                 "normal_error_deg": both["computed"]["normal_error_deg"]["max"]}
        for metric, (group, key) in (("highlight_rms", ("highlight_float", "rms")),
                                     ("surface_rms", ("float", "rms"))):
            computed = both["computed"]["error"][group][key]
            exact = both["exact"]["error"][group][key]
            entry[metric] = {"computed": computed, "exact": exact,
                             "share": (computed - exact) / computed if computed > 0 else 0.0}
        out.append(entry)
    return out


def run_plan(plan: Plan, engine, cache: MeshCache, mesh_files=(), progress=None
             ) -> tuple[dict, Artifacts]:
    runner = Runner(plan, engine, cache, mesh_files)
    runner.build().run(progress)
    return runner.results, runner.artifacts
