"""`shadelab info PATH [--json]`: what loading and preparing a mesh did, and the layout's cost.

PATH is a mesh file, a builtin or a scene .toml (each of its objects is reported, with the
object's own normals and crease angle). No GL, window or plotting module is imported.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from app.errors import ShadelabError
from app.inputs import out_of_memory_names
from app.layout import build_layout
from app.meshes import with_normals
from app.meshes.load import read_mesh_parts
from app.scene import SceneObject
from app.scene_file import load_scene


def info_main(args) -> int:
    """Print the report for args.path (as one JSON object with --json)."""
    report = info_report(args.path)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(format_report(report))
    return 0


def info_report(path: str) -> dict:
    """{"source", "kind": "mesh" | "scene", "objects": [one statistics dict per mesh]}."""
    if path.lower().endswith(".toml") and not path.startswith("builtin:"):
        scene = load_scene(path)
        objects = [mesh_statistics(obj.mesh, obj.normals, obj.crease_angle, obj.winding)
                   for obj in scene.objects]
        return {"source": path, "kind": "scene", "objects": objects}
    return {"source": path, "kind": "mesh", "objects": [mesh_statistics(path)]}


def mesh_statistics(spec: str, normals: str = SceneObject.normals,
                    crease_angle: float = SceneObject.crease_angle,
                    winding: str = SceneObject.winding) -> dict:
    """The whole file as one mesh, and each of its parts as the object it is drawn as
    (its own closedness and winding: docs/model.md#winding)."""
    with out_of_memory_names(spec):
        file = read_mesh_parts(spec)
        loaded = file.mesh(file.every_part)
        mesh = with_normals(loaded, normals=normals, crease_angle=crease_angle, winding=winding)
        layout = build_layout(mesh)
        parts = [_part(part) for part in loaded.parts]
        if len(parts) > 1:  # each part alone: how it is drawn as an object of its own
            for number, part in enumerate(parts, start=1):
                part.update(_part_winding(file, number, normals, crease_angle, winding))
        elif parts:
            parts[0].update(_winding(mesh))
    vertices, faces = len(mesh.positions), len(mesh.faces)
    positions = loaded.positions
    low, high = positions.min(axis=0), positions.max(axis=0)
    return {
        "mesh": spec,
        "file_faces": loaded.file_faces,
        "file_vertices": loaded.file_vertices,
        "dropped_faces": loaded.dropped_faces,
        "faces": faces,
        "normals_requested": normals,
        "normal_source": mesh.normal_source,
        "crease_angle": float(crease_angle),
        "welded_vertices": mesh.welded_vertices,
        "crease_splits": mesh.crease_splits,
        "vertices": vertices,
        "layout_vertices": layout.vertex_count,
        "layout_minimum": max(vertices, faces),
        "layout_soup": 3 * faces,
        "layout_ratio": layout.vertex_count / max(vertices, faces),
        "bounds_min": _floats(low),
        "bounds_max": _floats(high),
        "size": _floats(high - low),
        "center": _floats(mesh.center),
        "watertight": mesh.watertight,
        **_winding(mesh),
        "colour_splits": mesh.colour_splits,
        "parts": parts,
        "warnings": list(mesh.warnings),
    }


def _winding(mesh) -> dict:
    return {"closed": mesh.closed, "watertight": mesh.watertight,
            "signed_volume": mesh.signed_volume, "winding_reversed": mesh.winding_reversed}


def _part_winding(file, number: int, normals: str, crease_angle: float, winding: str) -> dict:
    try:
        mesh = with_normals(file.mesh((number,)), normals=normals, crease_angle=crease_angle,
                            winding=winding)
    except ShadelabError as exc:  # a part that cannot be drawn is skipped (app/scene_parts.py)
        return {"closed": None, "watertight": None, "signed_volume": None,
                "winding_reversed": None, "not_drawn": exc.detail}
    return _winding(mesh)


def _part(part) -> dict:
    material = part.material
    return {
        "name": part.name,
        "faces": part.faces,
        "vertices": part.vertices,
        "vertex_colors": part.vertex_colors,
        "material": None if material is None else {
            "name": material.name, "ka": list(material.ka), "kd": list(material.kd),
            "ks": list(material.ks), "shininess": material.shininess,
            "lighting": material.lighting, "origin": material.origin},
    }


def _part_line(part: dict) -> str:
    def rgb(values):
        return " ".join(f"{v:.3g}" for v in values)

    name = part["name"] or "(unnamed)"
    text = f"{name}: {part['faces']} triangles"
    if part.get("not_drawn"):
        text += f", not drawn ({part['not_drawn']})"
    elif part.get("winding_reversed"):
        text += ", closed, wound inwards: drawn reversed"
    elif part.get("closed") is not None:
        text += f", {_topology(part)}"
    if part["vertex_colors"]:
        text += ", vertex colours"
    material = part["material"]
    if material is None:
        return text + ", default material"
    return (text + f", material {material['name']!r} ({material['origin']}, "
            f"{material['lighting']}: ka {rgb(material['ka'])}, kd {rgb(material['kd'])}, "
            f"ks {rgb(material['ks'])}, shininess {material['shininess']:g})")


def _winding_line(s: dict) -> str:
    if s["winding_reversed"]:
        return (f"closed, wound inwards (signed volume {s['signed_volume']:.3g}): drawn with "
                "its winding reversed")
    if s["closed"]:
        return f"closed, wound outwards (signed volume {s['signed_volume']:.3g})"
    return f"{_topology(s)} (not closed): lit on both sides in the fitted scene"


def _topology(s: dict) -> str:
    """closed; watertight but wound both ways (no inside to tell: treated as open); open."""
    if s["closed"]:
        return "closed"
    return "watertight, inconsistently wound" if s["watertight"] else "open"


def _floats(values: np.ndarray) -> list[float]:
    return [float(v) for v in values]


def format_report(report: dict) -> str:
    blocks = []
    if report["kind"] == "scene":
        blocks.append(f"scene {report['source']}: {len(report['objects'])} objects")
    for stats in report["objects"]:
        blocks.append(_format_object(stats))
    return "\n\n".join(blocks)


def _format_object(s: dict) -> str:
    def vec(values):
        return "(" + ", ".join(f"{v:.6g}" for v in values) + ")"

    name = s["mesh"] if s["mesh"].startswith("builtin:") else Path(s["mesh"]).name
    lines = [
        f"{name}",
        f"  in the file         {s['file_faces']} triangles, {s['file_vertices']} vertices",
        f"  zero-area dropped   {s['dropped_faces']} triangles ({s['faces']} kept)",
        f"  normals             {s['normal_source']} (asked: {s['normals_requested']}, "
        f"crease angle {s['crease_angle']:g} deg)",
        f"  welded by position  {s['welded_vertices']} vertices",
        f"  crease splits       {s['crease_splits']} vertices added -> {s['vertices']} vertices",
        f"  layout              {s['layout_vertices']} vertices: "
        f"{s['layout_ratio']:.4f} x max(V, F) = {s['layout_minimum']}; "
        f"triangle soup 3F = {s['layout_soup']}",
        f"  bounding box        {vec(s['bounds_min'])} .. {vec(s['bounds_max'])}, "
        f"size {vec(s['size'])}",
        f"  watertight          {'yes' if s['watertight'] else 'no'}",
        f"  winding             {_winding_line(s)}",
    ]
    if s["colour_splits"]:
        lines.append(f"  colour seams        {s['colour_splits']} vertices added (one per colour)")
    if len(s["parts"]) > 1 or any(p["material"] or p["vertex_colors"] for p in s["parts"]):
        lines.append(f"  parts               {len(s['parts'])}")
        lines += [f"    {_part_line(part)}" for part in s["parts"]]
    lines += [f"  warning             {w}" for w in s["warnings"]] or ["  warnings            none"]
    return "\n".join(lines)
