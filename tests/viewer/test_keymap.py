"""The key map as data: every key bound once, the mode keys from the MODES table."""

from __future__ import annotations

import pytest

from app.scene import Camera, Scene, SceneObject
from app.shading import MODES
from app.viewer.keymap import (
    BINDINGS,
    CHAR_ACTIONS,
    KEY_ACTIONS,
    KEY_NAMES,
    action_for_char,
    action_for_key,
    help_rows,
)
from app.viewer.state import ViewerState

# The README's key table, as (what is pressed, action): characters as typed, other keys by name.
README_KEYS = [
    ("1", "mode:flat"), ("f", "mode:flat"), ("2", "mode:gouraud"), ("g", "mode:gouraud"),
    ("3", "mode:phong"), ("p", "mode:phong"), ("TAB", "mode:next"), ("c", "compare"),
    ("w", "wireframe"), ("n", "normals"), ("t", "term_view"), ("b", "two_sided"),
    ("l", "light_orbit"), ("SPACE", "pause"), ("+", "shininess_up"), ("-", "shininess_down"),
    ("[", "crease_down"), ("]", "crease_up"), ("s", "screenshot"), ("ESCAPE", "quit"),
    ("h", "help"), ("F1", "panel"), ("r", "reset_camera"), ("m", "specular_model"),
]


@pytest.mark.parametrize(("pressed", "action"), README_KEYS)
def test_the_documented_keys_are_bound(pressed, action):
    found = action_for_char(pressed) if len(pressed) == 1 else action_for_key(pressed)
    assert found == action


def test_letters_ignore_case_and_plus_works_unshifted():
    assert action_for_char("F") == action_for_char("f") == "mode:flat"
    assert action_for_char("=") == action_for_char("+") == "shininess_up"
    assert action_for_char("_") == action_for_char("-") == "shininess_down"
    assert action_for_char("x") is None and action_for_char("") is None
    assert action_for_key("F12") is None


def test_mode_keys_come_from_the_modes_table():
    for mode in MODES.values():
        for key in mode.keys:
            assert action_for_char(key) == f"mode:{mode.name}"


def test_every_trigger_is_bound_exactly_once():
    triggers = [t for b in BINDINGS for t in b.triggers]
    assert len(triggers) == len(set(triggers))
    assert len(CHAR_ACTIONS) + len(KEY_ACTIONS) == len(triggers)


def test_key_names_exist_in_moderngl_window():
    # The viewer maps its window's key codes to these names through the Keys class.
    from moderngl_window.context.base.keys import BaseKeys

    for name in KEY_NAMES:
        assert hasattr(BaseKeys, name), name


def test_every_action_is_one_the_state_machine_accepts():
    scene = Scene(camera=Camera(eye=(0, 0, 3)), objects=(SceneObject(mesh="builtin:cube"),))
    for binding in BINDINGS:
        ViewerState.for_scene(scene).apply(binding.action)  # raises on an unknown action


def test_help_lists_every_binding_once_with_readable_labels():
    rows = dict(help_rows())
    for binding in BINDINGS:
        assert rows[binding.label] == binding.help
    assert "1 / F" in rows and "+" in rows and "Tab" in rows and "Esc" in rows
    assert "drag" in rows and "scroll" in rows  # the mouse, too
