"""What the viewer says about a scene's objects: their names (a file's parts by name) and
the warnings their meshes carry. Plain text from the prepared scene; no GL, no imgui."""

from __future__ import annotations

from pathlib import Path


def short_name(spec: str) -> str:
    """'builtin:icosphere?subdivisions=1' -> 'icosphere', '/a/b/bunny.ply' -> 'bunny.ply'."""
    if spec.startswith("builtin:"):
        return spec[len("builtin:"):].split("?")[0]
    return Path(spec).name


def object_label(obj, index: int) -> str:
    """'3: CornellBox.obj: leftWall' for a part, '1: bunny.ply' for a whole file."""
    label = f"{index + 1}: {short_name(obj.spec.mesh)}"
    summaries, numbers = obj.mesh.source.parts, obj.spec.parts
    if len(summaries) > 1 and isinstance(numbers, tuple):
        names = [summaries[n - 1].name or f"part {n}" for n in numbers if n <= len(summaries)]
        label += ": " + (", ".join(names[:2]) + (f" +{len(names) - 2}" if len(names) > 2
                                                  else ""))
    return label


def scene_warnings(prepared) -> list[str]:
    """Every warning of the scene's meshes, once each (a file's warnings are every part's)."""
    return list(dict.fromkeys(w for obj in prepared.objects for w in obj.warnings))


def warning_line(prepared) -> str | None:
    """The HUD's warning line: the first warning, and how many more `shadelab info` lists."""
    warnings = scene_warnings(prepared)
    if not warnings:
        return None
    more = f" (+{len(warnings) - 1} more: shadelab info)" if len(warnings) > 1 else ""
    return f"warning: {warnings[0]}{more}"
