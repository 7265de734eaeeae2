"""``shadelab view``: a moderngl-window shell over ViewerCore (events -> state -> renderer).

The window turns key, mouse, resize and drop events into ViewerCore calls, copies the
core's 3D image to its framebuffer and draws the HUD and panel (imgui) on top. Key events
go through app/viewer/keymap.py: printable keys as typed characters (layout-independent: "+" and
"[" work everywhere), the others by key name. Keys typed into a panel widget never reach the
shortcuts.
"""

from __future__ import annotations

import os
import sys
import time

import moderngl_window as mglw
from moderngl_window.timers.clock import Timer

from app.display import NO_DISPLAY, display_available
from app.driver_output import held_stderr
from app.errors import ShadelabError
from app.viewer.core import ViewerCore, load_for_view
from app.viewer.keymap import KEY_NAMES, action_for_char, action_for_key

DEFAULT_WINDOW = "pyglet"
MAX_FPS = 60.0  # a frame cap: without vsync (Xvfb, software GL) the loop would spin
HIDDEN_FPS = 10.0  # minimised or zero-sized: poll events slowly, draw nothing


def view_main(args) -> int:
    return run_viewer(path=args.path, window=args.window, size=args.size, samples=args.samples,
                      screenshot_dir=args.screenshot_dir, mode=args.mode,
                      specular_model=args.specular_model)


def run_viewer(path=None, window=None, size=None, samples=0, screenshot_dir="screenshots",
               mode=None, frames: int | None = None, specular_model=None) -> int:
    """Open the viewer on PATH (None: the bundled scene) and run until the window closes.
    `frames` stops after that many frames (tests, benchmarks); `specular_model` overrides the
    scene's. Returns the exit status."""
    name = window or DEFAULT_WINDOW
    choices = mglw.find_window_classes()
    if name not in choices:
        raise ShadelabError(f"unknown window backend {name!r}; choose from "
                            f"{', '.join(sorted(choices))}")
    if name != "headless" and sys.platform.startswith("linux") and not display_available():
        raise ShadelabError(NO_DISPLAY)
    loaded = load_for_view(path)  # before the window: a bad PATH never flashes one open
    size = tuple(size or loaded.prepared.scene.render.size)
    wnd = _open_window(name, size)
    app = ViewerApp(ctx=wnd.ctx, wnd=wnd, timer=Timer(),
                    core=ViewerCore(wnd.ctx, samples=samples, screenshot_dir=screenshot_dir))
    app.core.show(loaded, mode)
    if specular_model is not None:
        app.core.handle(app.core.state.set_specular_model(specular_model))
    _run(app, frames)
    return 0


def _open_window(name: str, size):
    # what Mesa, GLX or GLFW print while the window opens is held back: on failure the
    # one error line comes first (its first line is quoted in it), on success it follows
    with held_stderr() as held:
        try:
            window_cls = mglw.get_local_window_cls(name)
            wnd = window_cls(title="shadelab", size=size, resizable=True, visible=True,
                             gl_version=(3, 3), aspect_ratio=None, vsync=True, samples=0,
                             cursor=True, backend="egl" if name == "headless" else None)
        except Exception as exc:  # each backend raises its own types (no X server, ...)
            failure = exc
        else:
            failure = None
    if failure is not None:
        raise ShadelabError(f"cannot open a {name} window{_on_display(name)} "
                            f"({_reason(failure, held.first())}); use shadelab render "
                            "[PATH] -o image.png to render without a window") from None
    held.release()
    mglw.activate_context(window=wnd)
    wnd.exit_key = None  # Esc goes through the key map like every other key
    return wnd


def _on_display(name: str) -> str:
    """' on display ":59"' for the window systems that use DISPLAY."""
    display = os.environ.get("DISPLAY")
    if name == "headless" or not display or not sys.platform.startswith("linux"):
        return ""
    return f" on display {display!r}"


def _reason(exc: Exception, driver_said: str) -> str:
    """Why the window did not open, without the backends' confusing wording (pyglet says
    'Cannot connect to "None"' whatever DISPLAY is)."""
    if type(exc).__name__ == "NoSuchDisplayException":
        return "no X server answers there"
    text = f"{type(exc).__name__}: {exc}"
    return f"{text}; {driver_said}" if driver_said else text


def _run(app: ViewerApp, frames: int | None) -> None:
    """The main loop (moderngl-window's, plus a frame cap, a slow poll while minimised, a
    frame limit, and cleanup however it ends)."""
    wnd = app.wnd
    app.timer.start()
    count = 0
    try:
        while not wnd.is_closing:
            started = time.perf_counter()
            now, frame_time = app.timer.next_frame()
            wnd.use()
            wnd.render(now, frame_time)
            if not wnd.is_closing:
                wnd.swap_buffers()  # also dispatches the window's events
            count += 1
            if frames is not None and count >= frames:
                wnd.close()
            budget = 1.0 / (MAX_FPS if app.core.drawable and wnd.visible else HIDDEN_FPS)
            time.sleep(max(0.0, budget - (time.perf_counter() - started)))
    finally:
        app.shutdown()
        wnd.destroy()


class ViewerApp(mglw.WindowConfig):
    """Events -> ViewerCore; draws the core's image, then the HUD and panel."""

    aspect_ratio = None  # never letterbox: the 3D image is the window's size, pixel for pixel
    clear_color = None

    def __init__(self, core: ViewerCore, **kwargs):
        super().__init__(**kwargs)
        self.core = core
        keys = self.wnd.keys
        # Headless Keys are all "undefined": leave those out, they would all collide.
        self.key_names = {getattr(keys, n): n for n in KEY_NAMES
                          if getattr(keys, n, "undefined") != "undefined"}
        self.imgui = _imgui_renderer(self.wnd)
        self.panel = None
        if self.imgui is not None:
            from app.viewer.panel import Panel
            self.panel = Panel()
        self._drag: str | None = None
        self._title = ""
        core.resize(self.wnd.buffer_size)

    # ------------------------------------------------------------------ frame
    def on_render(self, now: float, frame_time: float) -> None:
        core = self.core
        if core.quit_requested:
            self.wnd.close()
            return
        if not self.wnd.visible:  # minimised: nothing to see, nothing drawn
            return
        core.resize(self.wnd.buffer_size)  # cheap when unchanged; 0 x 0 when minimised
        drawn = core.frame(frame_time)
        self.wnd.use()
        if not drawn:
            return
        core.present(self.wnd.fbo)
        title = core.title()
        if title != self._title:
            self.wnd.title = self._title = title
        if self.imgui is not None:
            self._overlays(frame_time)

    def _overlays(self, frame_time: float) -> None:
        from imgui_bundle import imgui

        from app.viewer.overlay import draw_overlays

        io = imgui.get_io()
        io.delta_time = max(frame_time, 1e-4)
        io.display_size = self.wnd.size
        imgui.new_frame()
        scale = self.wnd.buffer_size[0] / max(1, self.wnd.size[0])
        draw_overlays(self.core, self.core.last_views, scale)
        if self.core.state.show_panel:
            self.panel.draw(self.core)
        imgui.render()
        self.imgui.render(imgui.get_draw_data())

    # ------------------------------------------------------------------ keys
    def _captured(self, what: str) -> bool:
        if self.imgui is None:
            return False
        from imgui_bundle import imgui

        return bool(getattr(imgui.get_io(), f"want_capture_{what}"))

    def on_key_event(self, key, action, modifiers) -> None:
        name = self.key_names.get(key)
        if self.imgui is not None and name != "TAB":
            # Tab never reaches imgui: there it moves keyboard focus into a panel field the
            # user did not click, and later shortcuts would be typed into it
            self.imgui.key_event(key, action, modifiers)
        if action != self.wnd.keys.ACTION_PRESS:
            return
        if name != "TAB" and self._captured("keyboard"):  # a field the user clicked is active
            if name == "ESCAPE":  # imgui leaves the field (and restores its value)
                self.core.say("left the panel field (Esc again quits)")
            return
        action_name = action_for_key(name) if name else None
        if action_name:
            self.core.act(action_name)

    def on_unicode_char_entered(self, char: str) -> None:
        if self.imgui is not None:
            self.imgui.unicode_char_entered(char)
        if self._captured("keyboard"):
            return
        action_name = action_for_char(char)
        if action_name:
            self.core.act(action_name)

    # ------------------------------------------------------------------ mouse
    def on_mouse_position_event(self, x, y, dx, dy) -> None:
        if self.imgui is not None:
            self.imgui.mouse_position_event(x, y, dx, dy)

    def on_mouse_press_event(self, x, y, button) -> None:
        if self.imgui is not None:
            self.imgui.mouse_press_event(x, y, button)
        if self._captured("mouse"):
            self._drag = None  # this drag belongs to the panel
        elif button == self.wnd.mouse.right or self.wnd.modifiers.shift:
            self._drag = "pan"
        else:
            self._drag = "orbit"

    def on_mouse_release_event(self, x, y, button) -> None:
        if self.imgui is not None:
            self.imgui.mouse_release_event(x, y, button)
        self._drag = None

    def on_mouse_drag_event(self, x, y, dx, dy) -> None:
        if self.imgui is not None:
            self.imgui.mouse_drag_event(x, y, dx, dy)
        if self._drag == "orbit":
            self.core.orbit.orbit(dx, dy)
        elif self._drag == "pan":
            self.core.orbit.pan(dx, dy, self.wnd.height)

    def on_mouse_scroll_event(self, x_offset, y_offset) -> None:
        if self.imgui is not None:
            self.imgui.mouse_scroll_event(x_offset, y_offset)
        if not self._captured("mouse"):
            self.core.orbit.zoom(y_offset)

    # ------------------------------------------------------------------ window
    def on_resize(self, width: int, height: int) -> None:
        if self.imgui is not None:
            self.imgui.resize(width, height)
        self.core.resize(self.wnd.buffer_size)

    def on_files_dropped_event(self, x, y, paths) -> None:
        if paths:
            self.core.drop(str(paths[0]))

    def on_close(self) -> None:
        self.core.quit_requested = True

    def shutdown(self) -> None:
        if self.imgui is not None:
            self.imgui.shutdown()
            self.imgui = None
        self.core.release()


def _imgui_renderer(wnd):
    """imgui and moderngl-window's renderer for it, or None (the viewer runs without HUD and
    panel, and says so) when imgui-bundle cannot be imported."""
    try:
        from imgui_bundle import imgui
        from moderngl_window.integrations.imgui_bundle import ModernglWindowRenderer
    except ImportError as exc:
        print(f"shadelab: warning: imgui-bundle unavailable ({exc}): no HUD or panel",
              file=sys.stderr)
        return None
    imgui.create_context()
    imgui.get_io().set_ini_filename("")  # no imgui.ini left in the user's folder
    return ModernglWindowRenderer(wnd)
