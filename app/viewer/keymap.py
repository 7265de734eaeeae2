"""The viewer's key table as data: triggers -> action name, with help text (the H overlay).

A trigger of one character is matched against typed text (so "+" and "[" work on any keyboard
layout, and letters ignore case); a longer trigger is a key name as moderngl-window's Keys
class spells it ("TAB", "F1"), matched against key presses. Mode keys come from the MODES
table, so a new mode gets its keys here without an edit.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.shading import MODES, SPECULAR_MODEL_TABLE


@dataclass(frozen=True)
class Binding:
    triggers: tuple[str, ...]
    action: str
    help: str

    @property
    def label(self) -> str:
        """How the overlay names the keys: '1 / F', 'Tab', '+ / -'."""
        names = (_KEY_LABELS.get(t, t.upper() if len(t) == 1 else t.title())
                 for t in self.triggers)
        return " / ".join(dict.fromkeys(names))  # "+" and "=" both read "+"


_KEY_LABELS = {"ESCAPE": "Esc", "SPACE": "Space", "TAB": "Tab", "F1": "F1", "F5": "F5",
               "=": "+", "_": "-"}

BINDINGS: tuple[Binding, ...] = (
    *(Binding(tuple(k.lower() for k in mode.keys), f"mode:{mode.name}",
              f"{mode.label}: {mode.summary}") for mode in MODES.values()),
    Binding(("TAB",), "mode:next", "next shading method"),
    Binding(("c",), "compare", "comparison view: the methods side by side, same camera"),
    Binding(("e",), "error_view", "error view: the method's signed error against the best "
            "truth, in 8-bit LSB"),
    Binding(("w",), "wireframe", "wireframe overlay"),
    Binding(("n",), "normals", "normals as colour (view space, 0.5·N + 0.5)"),
    Binding(("t",), "term_view", "term view: full, ambient, diffuse, specular only"),
    Binding(("b",), "two_sided", "two-sided lighting (back faces lit with -N)"),
    Binding(("m",), "specular_model", "specular model: "
            + " / ".join(m.label for m in SPECULAR_MODEL_TABLE.values())),
    Binding(("l",), "light_orbit", "orbit the lights about the scene"),
    Binding(("SPACE",), "pause", "pause or resume the animation"),
    Binding(("+", "="), "shininess_up", "shininess ×1.25"),
    Binding(("-", "_"), "shininess_down", "shininess ÷1.25"),
    Binding(("]",), "crease_up", "crease angle +5° (normals and layout redone)"),
    Binding(("[",), "crease_down", "crease angle -5° (normals and layout redone)"),
    Binding(("r",), "reset_camera", "reset the camera to the scene's"),
    Binding(("F5",), "reload", "reload the scene and meshes from disk"),
    Binding(("s",), "screenshot", "screenshot of the 3D view to the screenshot folder"),
    Binding(("h",), "help", "this help"),
    Binding(("F1",), "panel", "show or hide the parameter panel"),
    Binding(("ESCAPE",), "quit", "quit"),
)


def _table(kind_is_char: bool) -> dict[str, str]:
    table: dict[str, str] = {}
    for binding in BINDINGS:
        for trigger in binding.triggers:
            if (len(trigger) == 1) != kind_is_char:
                continue
            if trigger in table:
                raise ValueError(f"key {trigger!r} bound twice ({table[trigger]}, "
                                 f"{binding.action})")
            table[trigger] = binding.action
    return table


CHAR_ACTIONS = _table(kind_is_char=True)  # typed character -> action
KEY_ACTIONS = _table(kind_is_char=False)  # key name -> action
KEY_NAMES = tuple(KEY_ACTIONS)  # the Keys attributes the viewer needs to recognise


def action_for_char(char: str) -> str | None:
    """The action of a typed character (letters case-insensitive), or None."""
    return CHAR_ACTIONS.get(char.lower()) if len(char) == 1 else None


def action_for_key(key_name: str) -> str | None:
    return KEY_ACTIONS.get(key_name)


MOUSE_HELP = (
    ("drag", "orbit the camera"),
    ("right-drag / Shift-drag", "pan"),
    ("scroll", "zoom"),
    ("drop a file", "load that scene or mesh"),
)


def help_rows() -> list[tuple[str, str]]:
    """(keys, what they do) for the H overlay, in table order, then the mouse."""
    return [(binding.label, binding.help) for binding in BINDINGS] + list(MOUSE_HELP)
