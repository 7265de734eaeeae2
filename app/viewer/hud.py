"""The HUD's text, as plain lines built from the viewer's state (no GL, no imgui)."""

from __future__ import annotations

from app.shading import MODES, SPECULAR_MODEL_TABLE
from app.viewer.error_text import error_lines
from app.viewer.parts import warning_line


def listed(values, unit: str = "") -> str:
    """Per-object values, once each: '30°' or '60°, 40°'."""
    return ", ".join(f"{v:g}{unit}" if isinstance(v, float) else f"{v}{unit}"
                     for v in dict.fromkeys(values))


def frame_time_line(median_ms: float | None, source: str, renderer: str) -> str:
    if median_ms is None:
        return f"frame time: measuring ({source})"
    fps = 1000.0 / median_ms if median_ms > 0 else float("inf")
    why = " (this driver's GPU timers read low)" if source == "wall clock" else ""
    return f"draw {median_ms:.1f} ms = {fps:.0f} fps, {source}{why}; {renderer}"


def hud_lines(core) -> list[str]:
    """Mode, what is shown, frame time (and how it was measured), triangles and vertices."""
    state, prepared = core.state, core.prepared
    mode_line = core.mode_label()
    if not state.compare:
        mode_line += f" ({MODES[state.mode].stage}): {MODES[state.mode].summary}"
    shown = [f"terms: {state.term_view}"]
    if state.show_normals:
        shown.append("normals as colour")
    if state.wireframe:
        shown.append("wireframe")
    render = prepared.scene.render
    shown.append(sides_text(prepared))
    shown.append(f"specular {SPECULAR_MODEL_TABLE[render.specular_model].label} "
                 f"({render.specular})")
    if core.culled:
        shown.append("back faces skipped (closed meshes)")
    if state.light_orbit:
        shown.append("lights orbiting" + (" (paused)" if state.paused else ""))
    alpha = listed(obj.spec.material.shininess for obj in prepared.objects)
    renderer = core.renderer_string.split(" (")[0]
    warning = warning_line(prepared)
    return [
        mode_line,
        " | ".join(shown),
        frame_time_line(core.timer.median_ms, core.timer.source, renderer),
        *error_lines(core),
        f"{prepared.face_count:,} triangles | "
        f"{prepared.vertex_count(state.mode):,} vertices drawn | "
        f"crease {listed(state.crease_angles, '°')} | normals {listed(state.normals)} | "
        f"shininess {alpha}",
        *([warning] if warning else []),
        "H: help   F1: panel   S: screenshot   Esc: quit",
    ]


def sides_text(prepared) -> str:
    """Which objects are lit two-sided: the scene's option, or each object's own."""
    count = sum(obj.two_sided for obj in prepared.objects)
    if prepared.scene.render.two_sided or count == len(prepared.objects):
        return "two-sided"
    return "one-sided" if count == 0 else f"two-sided: {count} of {len(prepared.objects)} objects"
