"""The imgui parameter panel (F1): mode, the object or part edited, its material (lighting
kind, vertex colours), lights, normals, crease angle, specular model and form.

Every edit goes through the ViewerState's edit methods and the core's handle(), exactly like
a key press. Edits that redo a mesh's normals and layout (crease angle, normal weighting) are
applied when the widget is released, not on every frame of a drag.
"""

from __future__ import annotations

from imgui_bundle import imgui

from app.scene import LIGHTING_KINDS, NORMAL_SOURCES
from app.shading import (
    MODE_NAMES,
    MODES,
    SPECULAR_FORMS,
    SPECULAR_MODEL_TABLE,
    SPECULAR_MODELS,
    TERM_VIEWS,
)
from app.viewer.parts import object_label

PANEL_WIDTH = 340
SHININESS_RANGE = (0.0, 2000.0)
LIGHT_RANGE = 100.0  # drag limits for light positions, in scene-radius units


class Panel:
    """Keeps the crease slider's value between frames (applied on release)."""

    def __init__(self):
        self.crease_angle: float | None = None
        self.object_index = 0

    def draw(self, core) -> None:
        io = imgui.get_io()
        imgui.set_next_window_pos(imgui.ImVec2(io.display_size.x - PANEL_WIDTH - 8, 8),
                                  imgui.Cond_.first_use_ever)
        imgui.set_next_window_size(imgui.ImVec2(PANEL_WIDTH, 0), imgui.Cond_.first_use_ever)
        expanded, _ = imgui.begin("shadelab (F1 hides)", None,
                                  imgui.WindowFlags_.no_saved_settings)
        if expanded:
            self._display(core)
            index = self._object(core)
            self._material(core, index)
            self._mesh(core, index)
            self._lights(core)
            self._actions(core)
        imgui.end()

    @staticmethod
    def _toggle(core, label: str, action: str, value: bool) -> None:
        """A checkbox for one of the state's display toggles (key-map action `action`)."""
        changed, value = imgui.checkbox(label, value)
        if changed:
            core.handle(core.state.set_toggle(action, value))

    # ------------------------------------------------------------------ sections
    def _display(self, core) -> None:
        state = core.state
        labels = [MODES[m].label for m in MODE_NAMES]
        changed, index = imgui.combo("method", MODE_NAMES.index(state.mode), labels)
        if changed:
            core.act(f"mode:{MODE_NAMES[index]}")
        self._toggle(core, "comparison view (C)", "compare", state.compare)
        views = list(TERM_VIEWS)
        changed, index = imgui.combo("terms (T)", views.index(state.term_view), views)
        if changed:
            core.handle(state.set_term_view(views[index]))
        self._toggle(core, "normals as colour (N)", "normals", state.show_normals)
        self._toggle(core, "wireframe (W)", "wireframe", state.wireframe)
        render = state.scene.render
        changed, two_sided = imgui.checkbox("two-sided (B)", render.two_sided)
        if changed:
            core.handle(state.set_two_sided(two_sided))
        labels = [SPECULAR_MODEL_TABLE[m].label for m in SPECULAR_MODELS]
        changed, index = imgui.combo("specular model (M)",
                                     SPECULAR_MODELS.index(render.specular_model), labels)
        if changed:
            core.handle(state.set_specular_model(SPECULAR_MODELS[index]))
        changed, index = imgui.combo("specular form", SPECULAR_FORMS.index(render.specular),
                                     list(SPECULAR_FORMS))
        if changed:
            core.handle(state.set_specular_form(SPECULAR_FORMS[index]))

    def _material(self, core, index: int) -> None:
        state = core.state
        if not imgui.collapsing_header("material", imgui.TreeNodeFlags_.default_open):
            return
        material = state.scene.objects[index].material
        prepared = core.prepared.objects[index]
        colored = prepared.vertex_colors
        for key in ("ka", "kd", "ks"):
            if key == "kd" and colored:  # kd is the part's vertex colours
                imgui.text_unformatted("kd: the vertex colours")
                imgui.same_line()
                if imgui.small_button("one kd instead"):
                    core.handle(state.set_material(index, kd=material.kd))
                continue
            changed, value = imgui.color_edit3(key, list(getattr(material, key)),
                                               imgui.ColorEditFlags_.float)
            if changed:
                core.handle(state.set_material(index, **{key: value}))
        if not colored and prepared.mesh.colors is not None:
            if imgui.small_button("use the vertex colours as kd"):
                core.handle(state.set_vertex_colors(index, True))
        changed, alpha = imgui.slider_float("shininess", material.shininess,
                                            *SHININESS_RANGE, "%.1f",
                                            imgui.SliderFlags_.logarithmic)
        if changed:
            core.handle(state.set_material(index, shininess=alpha))
        changed, kind = imgui.combo("lighting", LIGHTING_KINDS.index(material.lighting),
                                    list(LIGHTING_KINDS))
        if changed:
            core.handle(state.set_material(index, lighting=LIGHTING_KINDS[kind]))

    def _object(self, core) -> int:
        """Which object (a file's part) the material and mesh sections edit (a choice only
        when there are several)."""
        objects = core.prepared.objects
        self.object_index = min(self.object_index, len(objects) - 1)
        if len(objects) > 1:
            names = [object_label(obj, i) for i, obj in enumerate(objects)]
            changed, self.object_index = imgui.combo("object / part", self.object_index,
                                                     names)
            if changed:
                self.crease_angle = None
        return self.object_index

    def _lights(self, core) -> None:
        state = core.state
        if not imgui.collapsing_header("lights"):
            return
        self._toggle(core, "orbit the lights (L)", "light_orbit", state.light_orbit)
        self._toggle(core, "paused (Space)", "pause", state.paused)
        reach = LIGHT_RANGE * max(core.prepared.radius, 1e-6)
        for i, light in enumerate(state.scene.lights):
            imgui.push_id(i)
            imgui.separator()
            imgui.text_unformatted(f"light {i + 1}: {light.kind}")
            for key in ("diffuse", "specular"):
                changed, value = imgui.color_edit3(key, list(getattr(light, key)),
                                                   imgui.ColorEditFlags_.float)
                if changed:
                    core.handle(state.set_light(i, **{key: value}))
            key = "position" if light.kind == "point" else "direction"
            speed = reach / 500 if key == "position" else 0.01
            limit = reach if key == "position" else 1.0
            changed, value = imgui.drag_float3(key, list(getattr(light, key)), speed, -limit,
                                               limit)
            if changed:
                core.handle(state.set_light(i, **{key: value}))
            imgui.pop_id()

    def _mesh(self, core, index: int) -> None:
        state = core.state
        if not imgui.collapsing_header("mesh", imgui.TreeNodeFlags_.default_open):
            return
        obj = state.scene.objects[index]
        changed, choice = imgui.combo("normals", NORMAL_SOURCES.index(obj.normals),
                                      list(NORMAL_SOURCES))
        if changed:
            core.handle(state.set_normals(NORMAL_SOURCES[choice], index))
        if self.crease_angle is None:
            self.crease_angle = obj.crease_angle
        _, self.crease_angle = imgui.slider_float("crease angle", self.crease_angle,
                                                  0.0, 180.0, "%.0f°")
        if imgui.is_item_deactivated_after_edit():  # redo the normals once, on release
            core.handle(state.set_crease_angle(self.crease_angle, index))
        if not imgui.is_item_active():
            self.crease_angle = None  # follows [, ] and the object choice
        imgui.text_unformatted(f"{core.prepared.face_count:,} triangles, "
                               f"{core.prepared.vertex_count(core.state.mode):,} vertices drawn")

    def _actions(self, core) -> None:
        imgui.separator()
        for label, action in (("screenshot (S)", "screenshot"), ("reset camera (R)",
                              "reset_camera"), ("reload (F5)", "reload")):
            if imgui.button(label):
                core.act(action)
            imgui.same_line()
        imgui.new_line()

