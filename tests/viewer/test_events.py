"""The window shell's event handlers with synthesised events.

moderngl-window's headless window delivers no events and its Keys constants are all equal,
so the handlers are called directly, with our own key values. It runs in a subprocess: the
headless window makes its own GL context current, which must not happen in the test process
(every other test draws through the one shared EGL context).
"""

from __future__ import annotations

import json
import subprocess
import sys

from tests.cli_util import REPO

SCRIPT = r'''
import json
from moderngl_window.timers.clock import Timer
from app.viewer.window import ViewerApp, _open_window
from app.viewer.core import ViewerCore

wnd = _open_window("headless", (64, 48))
app = ViewerApp(ctx=wnd.ctx, wnd=wnd, timer=Timer(),
                core=ViewerCore(wnd.ctx, screenshot_dir="shots"))
core = app.core
core.open("builtin:cube")
press, release, mods = wnd.keys.ACTION_PRESS, wnd.keys.ACTION_RELEASE, wnd.modifiers
log = {"headless key names": len(app.key_names)}
app.on_render(0.0, 0.016)

app.on_unicode_char_entered("2")
log["typed 2"] = core.state.mode
app.key_names = {"my-tab": "TAB", "my-f1": "F1", "my-esc": "ESCAPE"}  # our own key values
app.on_key_event("my-tab", press, mods)
log["Tab"] = core.state.mode
app.on_key_event("my-tab", release, mods)
log["Tab released"] = core.state.mode
app.on_key_event("my-f1", press, mods)
log["F1 panel"] = core.state.show_panel

app._captured = lambda what: True  # imgui owns keyboard and mouse (a panel field is active)
app.on_unicode_char_entered("1")
log["captured keys"] = core.state.mode
app.on_key_event("my-tab", press, mods)  # Tab never goes to imgui: it stays a shortcut
log["Tab with a field active"] = core.state.mode
app.on_key_event("my-esc", press, mods)
log["Esc with a field active"] = [wnd.is_closing, core.message.text]
app.on_mouse_press_event(10, 10, wnd.mouse.left)
app.on_mouse_drag_event(12, 10, 25, 0)
app.on_mouse_scroll_event(0, 3)
log["captured mouse at home"] = core.orbit.at_home
app.on_mouse_release_event(12, 10, wnd.mouse.left)

app._captured = lambda what: False
app.on_mouse_press_event(10, 10, wnd.mouse.left)
app.on_mouse_drag_event(12, 10, 25, 0)
log["orbit yaw"] = core.orbit.pose.yaw
app.on_mouse_release_event(12, 10, wnd.mouse.left)
target = core.orbit.pose.target
app.on_mouse_press_event(10, 10, wnd.mouse.right)
app.on_mouse_drag_event(12, 10, 5, 5)
log["right-drag pans"] = core.orbit.pose.target != target
app.on_mouse_release_event(12, 10, wnd.mouse.right)
distance = core.orbit.pose.distance
app.on_mouse_scroll_event(0, 1)
log["scroll zooms in"] = core.orbit.pose.distance < distance

app.on_files_dropped_event(0, 0, ["no-such-mesh.obj"])
log["bad drop is an error message"] = core.message.error
app.on_render(0.1, 0.016)
log["drawing after the bad drop"] = core.drawable
app.on_files_dropped_event(0, 0, ["builtin:icosphere?subdivisions=1"])
log["good drop"] = core.prepared.scene.objects[0].mesh

app.on_key_event("my-esc", press, mods)
app.on_render(0.2, 0.016)
log["Esc closes"] = wnd.is_closing
app.shutdown()
wnd.destroy()
print(json.dumps(log))
'''


def test_window_events_reach_the_state_unless_imgui_has_them(tmp_path):
    result = subprocess.run([sys.executable, "-c", SCRIPT], cwd=tmp_path, capture_output=True,
                            text=True, timeout=180, env={"PYTHONPATH": str(REPO),
                                                         "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stderr
    log = json.loads(result.stdout.strip().splitlines()[-1])
    assert log == {
        "headless key names": 0,  # all "undefined": left out rather than colliding
        "typed 2": "gouraud",
        "Tab": "phong",
        "Tab released": "phong",  # only presses act
        "F1 panel": False,
        "captured keys": "phong",  # typed into the panel: no shortcut fired
        "Tab with a field active": "flat",
        "Esc with a field active": [False, "left the panel field (Esc again quits)"],
        "captured mouse at home": True,
        "orbit yaw": 350.0,  # 25 px right x 0.4°/px, turning the object right
        "right-drag pans": True,
        "scroll zooms in": True,
        "bad drop is an error message": True,
        "drawing after the bad drop": True,
        "good drop": "builtin:icosphere?subdivisions=1",
        "Esc closes": True,
    }
