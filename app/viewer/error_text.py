"""The error view's words: its HUD lines, each comparison panel's line, the title's status and
what a screenshot records (no GL, no imgui)."""

from __future__ import annotations

from app.error_map import draw_text
from app.shading import MODES


def panel_line(core, view, panel) -> str:
    """`error: p99 X LSB, highlight p99 Y LSB, max Z · draw T ms`, or what it waits for."""
    draw_ms = core.draw_ms(view)
    if panel.error_map is not None:
        return panel.error_map.line(draw_ms)
    return f"error: {panel.text()} · draw {draw_text(draw_ms)}"


def error_lines(core) -> list[str]:
    """The HUD's error lines: the single view's numbers and its truth, or in the comparison
    view which truth (each panel carries its own numbers)."""
    if not core.panels:
        return []
    labels = list(dict.fromkeys(p.truth_label for p in core.panels if p.truth_label))
    if core.state.compare:
        states = {p.status for p in core.panels}
        head = ("error view: each panel's error and draw time below it"
                if states == {"ready"} else
                "error view: " + ", ".join(sorted(states)) + " (the camera must rest)")
        return [head, *labels] if labels else [head, core.panels[0].text()]
    view, panel = core.last_views[0], core.panels[0]
    return [panel_line(core, view, panel), panel.text() if panel.status != "ready"
            else panel.truth_label]


def status(core) -> str | None:
    """"ready", "computing" or "unavailable" for the title (None: the error view is off)."""
    if not core.panels:
        return None
    states = [p.status for p in core.panels]
    for state in ("unavailable", "computing"):
        if state in states:
            return state
    return "ready"


def screenshot_record(core) -> dict:
    """What a screenshot of the error view records: per view its numbers, draw time and
    truth, the HUD's lines, and the last truth's timing (frames drawn meanwhile)."""
    panels = []
    for view, panel in zip(core.last_views, core.panels, strict=True):
        entry = {"mode": view.mode, "label": MODES[view.mode].label,
                 "viewport": list(view.viewport), "status": panel.status,
                 "truth": panel.truth_label, "draw_ms": core.draw_ms(view),
                 "line": panel_line(core, view, panel)}
        if panel.error_map is not None:
            entry.update(panel.error_map.summary())
        if panel.reason:
            entry["reason"] = panel.reason
        panels.append(entry)
    return {"panels": panels, "hud": error_lines(core),
            "jobs": core.error_view.last_jobs}
