"""Per-frame cost of every shading method against the floor, in one process and one context.

    python benchmarks/scale_frames.py MESH --floor DIR [--frames 20] [--warmup 5]

MESH is one of the floor's meshes (ico5, ico7, ...). The floor's own renderer (floor_mgl.Floor,
imported from its folder, not copied) draws its .npy buffers; shadelab draws the same mesh read
from the floor's PLY, in the floor's scene (camera, one point light, material, 1024x1024),
through GLEngine.draw into the lean 8-bit target that PNG capture uses. Every frame turns the
model about y by the floor's frame_angle(i), and the variants take turns frame by frame (the
order rotates), so load drift hits all of them alike. One frame = draw, ctx.finish(), read the
image back. Prints one line: FRAMES {json} with every frame time per variant.

--colors adds each method on the same mesh with per-vertex colours (kd per vertex: the
colour attributes and the VERTEX_COLORS programs; docs/model.md#vertex-colours), taking turns
with the others: what colours cost per frame, and (against the plain rows) that a mesh without
them pays nothing.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scale_setup import floor_scene_values, mesh_dir, mesh_meta

from app import api
from app.gpu.engine import GLEngine
from app.gpu.offscreen import renderer_string, shared_context
from app.prepared import PreparedScene
from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms


def import_floor(floor: Path):
    sys.path.insert(0, str(floor))  # floor_mgl imports its common.py by name
    spec = importlib.util.spec_from_file_location("floor_mgl", floor / "floor_mgl.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def floor_scene(floor: Path, mesh_path: Path, radius: float) -> Scene:
    v = floor_scene_values(floor, radius)
    material = Material(ka=tuple(v["ka"]), kd=tuple(v["kd"]), ks=tuple(v["ks"]),
                        shininess=float(v["shininess"]))
    return Scene(
        camera=Camera(eye=tuple(map(float, v["eye"])), target=tuple(map(float, v["target"])),
                      up=tuple(map(float, v["up"])), fov_y=float(v["fov_y"]),
                      near=float(v["near"]), far=float(v["far"])),
        objects=(SceneObject(mesh=str(mesh_path), material=material),),
        lights=(Light(kind="point", position=tuple(map(float, v["light"]))),),
        ambient=(1.0, 1.0, 1.0),
        render=RenderSettings(size=tuple(v["size"]), background=tuple(v["background"])),
        source=str(mesh_path))


def turned(prepared: PreparedScene, rotation: np.ndarray) -> PreparedScene:
    """The scene with every object turned by `rotation` (4x4) about the world origin."""
    objects = tuple(replace(obj, model=rotation @ obj.model) for obj in prepared.objects)
    return replace(prepared, objects=objects)


def coloured(prepared: PreparedScene) -> PreparedScene:
    """The same scene with a colour per vertex (from the position) used as kd."""
    from app.layout.per_mode import MeshLayouts

    objects = []
    for obj in prepared.objects:
        unit = obj.mesh.positions / np.linalg.norm(obj.mesh.positions, axis=1, keepdims=True)
        mesh = replace(obj.mesh, colors=0.1 + 0.8 * (unit * 0.5 + 0.5))
        objects.append(replace(obj, mesh=mesh, layouts=MeshLayouts(mesh),
                               spec=replace(obj.spec, vertex_colors=True)))
    return replace(prepared, objects=tuple(objects))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh")
    parser.add_argument("--floor", required=True)
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--modes", nargs="+", default=list(MODE_NAMES))
    parser.add_argument("--colors", action="store_true",
                        help="also each method with per-vertex colours on the same mesh")
    args = parser.parse_args()
    floor_path = Path(args.floor)
    fm = import_floor(floor_path)
    common = fm.C
    meta = mesh_meta(args.mesh)

    ctx = shared_context()
    vn, idx = fm.load_mesh(args.mesh, "npy")
    floor = fm.Floor(ctx, vn, idx, meta["radius"])
    engine = GLEngine(ctx)
    prepared = api.prepare(floor_scene(floor_path, mesh_dir() / f"{args.mesh}.ply",
                                       meta["radius"]))

    def floor_frame(i):
        floor.set_model(common.rot_y(common.frame_angle(i)))
        return lambda: floor.draw(), lambda: floor.read(components=4)

    def shadelab_frame(mode, prepared=prepared):
        def setup(i):
            scene = turned(prepared, common.rot_y(common.frame_angle(i)))
            uniforms = frame_uniforms(scene)  # outside the clock, like the floor's set_model
            drawn = {}

            def draw():
                drawn["target"] = engine.draw(scene, uniforms, mode, analysis=False)
            return draw, lambda: drawn["target"].read()
        return setup

    variants = {"floor": floor_frame, **{m: shadelab_frame(m) for m in args.modes}}
    if args.colors:
        painted = coloured(prepared)
        variants.update({f"{m} (vertex colours)": shadelab_frame(m, painted)
                         for m in args.modes})
    names = list(variants)
    times = {name: {"frame": [], "draw": [], "read": []} for name in names}
    for i in range(args.warmup + args.frames):
        order = names[i % len(names):] + names[:i % len(names)]
        for name in order:
            draw, read = variants[name](i)
            start = time.perf_counter()
            draw()
            ctx.finish()
            drawn = time.perf_counter()
            read()
            done = time.perf_counter()
            if i >= args.warmup:
                times[name]["frame"].append(done - start)
                times[name]["draw"].append(drawn - start)
                times[name]["read"].append(done - drawn)
    error = ctx.error
    obj = prepared.objects[0]
    drawn = {mode: int((obj.layout_for(mode) if hasattr(obj, "layout_for") else obj.layout)
                       .vertex_count) for mode in args.modes}
    print("FRAMES " + json.dumps({
        "mesh": args.mesh, "faces": int(meta["faces"]), "floor_vertices": int(len(vn)),
        "shadelab_vertices": drawn, "renderer": renderer_string(ctx),
        "gl_error": error, "times": times}), flush=True)
    return 0 if error == "GL_NO_ERROR" else 1


if __name__ == "__main__":
    raise SystemExit(main())
