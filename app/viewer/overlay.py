"""What imgui draws over the 3D image: the HUD, the H help overlay, the comparison labels.

Drawn on the window after the 3D image has been copied there, so screenshots (reads of the
3D target) never contain any of it.
"""

from __future__ import annotations

from imgui_bundle import imgui

from app.shading import MODES
from app.viewer.error_text import panel_line
from app.viewer.hud import hud_lines
from app.viewer.keymap import help_rows

_FIXED = (imgui.WindowFlags_.no_decoration | imgui.WindowFlags_.always_auto_resize
          | imgui.WindowFlags_.no_saved_settings | imgui.WindowFlags_.no_focus_on_appearing
          | imgui.WindowFlags_.no_nav | imgui.WindowFlags_.no_inputs)
MESSAGE_COLOUR = imgui.ImVec4(0.55, 0.9, 0.55, 1.0)
ERROR_COLOUR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
LABEL_COLOUR = (0.95, 0.95, 0.95, 1.0)
DIVIDER_COLOUR = (0.5, 0.5, 0.5, 0.8)


def draw_hud(core) -> None:
    imgui.set_next_window_pos(imgui.ImVec2(8, 8))
    imgui.set_next_window_bg_alpha(0.55)
    imgui.begin("##hud", None, _FIXED)
    for line in hud_lines(core):
        imgui.text_unformatted(line)
    message = core.current_message()
    if message is not None:
        imgui.text_colored(ERROR_COLOUR if message.error else MESSAGE_COLOUR, message.text)
    imgui.end()


def draw_help() -> None:
    io = imgui.get_io()
    imgui.set_next_window_pos(imgui.ImVec2(io.display_size.x / 2, io.display_size.y / 2),
                              imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
    imgui.set_next_window_bg_alpha(0.85)
    imgui.begin("##help", None, _FIXED)
    imgui.text_unformatted("Keys (H hides this)")
    imgui.separator()
    if imgui.begin_table("##keys", 2):
        for keys, what in help_rows():
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.text_unformatted(keys)
            imgui.table_next_column()
            imgui.text_unformatted(what)
        imgui.end_table()
    imgui.end()


def draw_comparison_labels(views, framebuffer_scale: float, core=None) -> None:
    """Each method's name at the bottom of its viewport (above it, with the error view on,
    the panel's own error and draw time, at the right: the heat map's colour bar is at the
    left), and a divider between viewports."""
    draw_list = imgui.get_foreground_draw_list()
    label = imgui.get_color_u32(imgui.ImVec4(*LABEL_COLOUR))
    divider = imgui.get_color_u32(imgui.ImVec4(*DIVIDER_COLOUR))
    height = imgui.get_io().display_size.y
    for i, view in enumerate(views):
        x, _, width, _ = (v / framebuffer_scale for v in view.viewport)
        text = MODES[view.mode].label
        size = imgui.calc_text_size(text)
        draw_list.add_text(imgui.ImVec2(x + (width - size.x) / 2, height - size.y - 10), label,
                           text)
        if core is not None and i < len(core.panels):
            parts = panel_line(core, view, core.panels[i]).replace(" · ", ", ").split(", ")
            for row, part in enumerate(reversed(parts)):  # narrow panels: one item a row
                line = imgui.calc_text_size(part)
                draw_list.add_text(imgui.ImVec2(x + max(2.0, width - line.x - 8),
                                                height - size.y - 14 - (row + 1) * line.y),
                                   label, part)
        if i:
            draw_list.add_line(imgui.ImVec2(x, 0), imgui.ImVec2(x, height), divider, 1.0)


def draw_overlays(core, views, framebuffer_scale: float) -> None:
    draw_hud(core)
    if core.state.compare:
        draw_comparison_labels(views, framebuffer_scale, core)
    if core.state.show_help:
        draw_help()
