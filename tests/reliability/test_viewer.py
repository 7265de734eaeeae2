"""The viewer under hostile input: bad reloads and drops keep the last good scene, every size
from 0x0 draws or draws nothing, Tab never reaches a panel field, one screenshot per S.

The core cases run on the headless context under a hang alarm and an address-space cap; one
real window under Xvfb, driven by xdotool, repeats them as a user meets them (F5 on edited
scene files, a 1x1 window in the comparison view, Tab with the panel, rapid S).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from PIL import Image

from app.errors import ShadelabError
from app.gpu.limits import DriverLimits
from app.viewer.core import ViewerCore
from tests.reliability.bounded import assert_clean_error, bounded, run_cli
from tests.viewer.xsession import START_SECONDS, STEP_SECONDS, Session, start_xvfb, stop

pytestmark = pytest.mark.gl

GOOD = """[camera]
eye = [0.0, 0.6, 3.4]
fov_y = 40.0
[render]
size = [120, 90]
[[light]]
kind = "point"
position = [-2.0, 2.5, 3.0]
[[object]]
mesh = "builtin:icosphere?subdivisions=1"
[object.material]
kd = [0.2, 0.45, 0.75]
shininess = 25.0
"""
HUGE = "1" + "0" * 400


def bad_edits(folder: Path) -> dict[str, str]:
    """Scene texts a user's editor might leave behind (item 3's inputs and more)."""
    os.mkfifo(folder / "pipe.obj")
    (folder / "loop.obj").symlink_to("loop.obj")
    mesh = 'mesh = "builtin:icosphere?subdivisions=1"'
    return {
        "huge fov": GOOD.replace("fov_y = 40.0", f"fov_y = {HUGE}"),
        "huge kd": GOOD.replace("kd = [0.2,", f"kd = [{HUGE},"),
        "deep nesting": GOOD + "[render.extra]\nx = " + "[" * 5000 + "]" * 5000 + "\n",
        "4301 digits": GOOD.replace("fov_y = 40.0", "fov_y = 1" + "0" * 4300),
        "no such user": GOOD.replace(mesh, 'mesh = "~nosuchuser/x.obj"'),
        "long name": GOOD.replace(mesh, f'mesh = "{"m" * 300}.obj"'),
        "pipe mesh": GOOD.replace(mesh, 'mesh = "pipe.obj"'),
        "link loop": GOOD.replace(mesh, 'mesh = "loop.obj"'),
        "syntax": GOOD.replace("[camera]", "[camera"),
        "not UTF-8": "\udcff",
    }


def write(path: Path, text: str) -> None:
    path.write_bytes(text.encode("utf-8", "surrogateescape"))


@pytest.fixture
def core(egl_ctx, tmp_path):
    viewer = ViewerCore(egl_ctx, screenshot_dir=tmp_path / "shots")
    yield viewer
    viewer.release()


def test_a_bad_reload_keeps_the_last_good_scene(core, tmp_path):
    scene = tmp_path / "scene.toml"
    write(scene, GOOD)
    core.open(str(scene))
    core.resize((48, 32))
    good = core.prepared.scene
    for what, text in bad_edits(tmp_path).items():
        write(scene, text)
        with bounded(20):
            core.act("reload")
            assert core.frame(0.0), what  # still drawing
        assert core.message.error and core.message.text.startswith("reload failed: "), what
        assert str(scene) in core.message.text, (what, core.message.text)
        assert core.prepared.scene == good, what
    scene.unlink()
    os.mkfifo(scene)  # the scene file itself replaced by a named pipe
    with bounded(20):
        core.act("reload")
    assert "named pipe" in core.message.text and core.prepared.scene == good
    scene.unlink()
    write(scene, GOOD.replace("shininess = 25.0", "shininess = 40.0"))
    core.act("reload")
    assert core.message.text == "reloaded from disk"
    assert core.prepared.scene.objects[0].material.shininess == 40.0


def test_a_reload_that_raises_anything_keeps_the_scene(core, monkeypatch):
    core.open("builtin:cube")
    core.resize((16, 16))

    def broken(path):
        raise ZeroDivisionError("a bug in a loader")

    monkeypatch.setattr("app.viewer.core.load_for_view", broken)
    core.act("reload")
    assert core.message.error and "ZeroDivisionError" in core.message.text
    assert core.frame(0.0)
    assert not core.drop("/dev/zero") and "ZeroDivisionError" in core.message.text


def test_a_dropped_pipe_or_device_is_refused_at_once(core, tmp_path):
    core.open("builtin:cube")
    core.resize((16, 16))
    os.mkfifo(tmp_path / "drop.obj")
    for path in (tmp_path / "drop.obj", "/dev/zero"):
        with bounded(20):
            assert not core.drop(str(path))
        assert "not a regular file" in core.message.text
    assert core.prepared.scene.objects[0].mesh == "builtin:cube"


def test_every_size_from_0x0_draws_or_draws_nothing(core):
    core.open("builtin:cube")
    sizes = [(w, h) for w in range(6) for h in range(6)] + [(1, 400), (400, 1), (2, 1), (7, 3)]
    with bounded():
        for compare in (True, False):
            core.state.compare = compare
            for size in sizes:
                core.resize(size)
                assert core.frame(0.016) == (0 not in size), size
                if 0 not in size:
                    covered = sum(v.viewport[2] for v in core.last_views)
                    assert covered == size[0], (size, core.last_views)  # tiles exactly
        core.state.compare = True
        core.resize((1, 1))
        core.act("screenshot")
        assert core.frame(0.0) and len(core.screenshots) == 1


def test_twenty_screenshot_presses_before_a_frame_make_twenty_files(core):
    core.open("builtin:cube")
    core.resize((24, 16))
    for _ in range(20):
        core.act("screenshot")
    core.frame(0.0)
    for _ in range(5):  # and presses between frames, one each
        core.act("screenshot")
        core.frame(0.0)
    assert len(core.screenshots) == 25 == len(set(core.screenshots))
    assert all(path.is_file() for path in core.screenshots)


def test_samples_beyond_the_driver_are_refused_naming_the_maximum(egl_ctx, tmp_path):
    maximum = DriverLimits.of(egl_ctx).max_samples
    if maximum >= 16:
        pytest.skip("this driver offers every sample count shadelab accepts")
    with pytest.raises(ShadelabError, match=f"at most {maximum}"):
        ViewerCore(egl_ctx, samples=2 * maximum)
    # a real process: the headless window makes its own context current
    result = run_cli("view", "builtin:cube", "--window", "headless", "--samples",
                     str(2 * maximum))
    assert_clean_error(result, f"at most {maximum}", "GL_MAX_SAMPLES")


def test_a_window_beyond_the_drivers_targets_says_so_and_recovers(core, monkeypatch):
    core.open("builtin:cube")
    small = DriverLimits(max_samples=4, max_integer_samples=4, max_size=64, llvmpipe=False)
    monkeypatch.setattr(DriverLimits, "of", classmethod(lambda cls, ctx: small))
    core.resize((100, 40))
    assert not core.frame(0.0)
    assert core.message.error and "cannot draw at 100x40" in core.message.text
    core.resize((60, 40))
    assert core.frame(0.0)


# ------------------------------------------------------------------------- a real window

needs_x = pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("xdotool")),
                             reason="needs Xvfb and xdotool (apt-get install xvfb xdotool)")


@needs_x
@pytest.mark.xvfb
def test_the_window_survives_what_a_user_throws_at_it(tmp_path):
    scene = tmp_path / "scene.toml"
    write(scene, GOOD)
    server, display = start_xvfb()
    session = None
    try:
        session = Session(display, tmp_path, scene, (240, 160))
        session.wait(lambda: "Phong" in session.title(), START_SECONDS, "the first frame")

        # rapid S: twenty presses 2 ms apart, twenty files
        session.xdotool("key", "--window", session.window, "--delay", "2", *["s"] * 20)
        session.wait(lambda: len(session.pngs()) == 20, STEP_SECONDS * 3, "20 screenshots")

        # F5 after each bad edit: the error is shown, the viewer keeps running
        for k, (what, text) in enumerate(bad_edits(tmp_path).items(), start=1):
            write(scene, text)
            session.key("F5")
            session.wait(lambda k=k: session.said("reload failed") >= k, STEP_SECONDS,
                         f"the reload error for {what}")
        write(scene, GOOD)
        session.key("F5")
        session.wait(lambda: session.said("reloaded from disk"), STEP_SECONDS, "a good reload")

        # the comparison view at 1 x 1, then back
        session.select("c", "Comparison")
        tiny = session.resized_screenshot((1, 1))  # drawn at 1 x 1: the middle panel's pixel
        with Image.open(tiny) as image:
            assert image.size == (1, 1) and image.text["mode"] == "gouraud"
            assert json.loads(image.text["viewer"])["viewports"] == [[0, 0, 1, 1]]
        shot = session.resized_screenshot((240, 160))
        assert Image.open(shot).size == (240, 160)

        # Tab with the panel shown: shortcuts stay shortcuts, no field is edited
        session.select("3", "Phong")
        session.select("Tab", "Flat")
        session.select("Tab", "Gouraud")
        session.select("1", "Flat")  # typed into a field, it would not switch the method
        for key in ("plus", "minus", "bracketright"):  # would edit a focused field
            session.key(key)
        session.select("3", "Phong")
        session.key("minus")  # undo the + (x1.25 then /1.25): shininess back to 25
        session.key("bracketleft")
        material = json.loads(Image.open(session.screenshot()).text["material"])[0]
        assert material["kd"] == [0.2, 0.45, 0.75] and abs(material["shininess"] - 20) < 1e-9
        session.quit()  # the first Esc quits: no field holds the keyboard
    finally:
        if session is not None:
            session.close()
        stop(server)
