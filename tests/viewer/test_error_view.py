"""The error view (E) on the headless context: equal pixel for pixel to `shadelab render
--error-map`, the bench's own p99 on the bench's sphere, the comparison panels' own numbers,
a frame loop that never waits for the truth, the stand-in's label, and failures shown, not
raised. Sizes are small: an analytic truth here costs well under a second."""

from __future__ import annotations

import json
import re
import threading
import time
from dataclasses import replace

import numpy as np
import pytest
from PIL import Image

from app import api
from app.cli import main as cli_main
from app.error_map import error_map
from app.prepared import MeshCache, prepare_scene
from app.shading import CLASSIC, MODE_NAMES, MODES
from app.truth.analytic import cast
from app.uniforms import frame_uniforms
from app.viewer import error_view as error_view_module
from app.viewer.core import Loaded, ViewerCore
from app.viewer.hud import hud_lines
from app.viewer.views import comparison_viewports, panel_camera
from tests.viewer.cores import opened_core

SPHERE = "builtin:uvsphere?segments=12&rings=8"
MIXED = "builtin:icosphere?subdivisions=1"  # with a cube added: no analytic truth
SIZE = (160, 120)  # large enough for the colour bar (the heat map's whole drawing)
WAIT_SECONDS = 60  # a truth here takes well under a second; a loaded CI machine is slow
LINE = r"error: p99 [\d.]+ LSB, highlight p99 [\d.]+ LSB, max [\d.]+ · draw [\d.]+ ms"


@pytest.fixture
def core(egl_ctx, tmp_path):
    with opened_core(egl_ctx, tmp_path, SPHERE, SIZE) as viewer:
        yield viewer


def settle(core, done=lambda core: all(p.status != "computing" for p in core.panels)):
    """Draw frames (as the window's loop does, about 60 a second) until `done`."""
    deadline = time.monotonic() + WAIT_SECONDS
    while time.monotonic() < deadline:
        assert core.frame(1 / 60)
        if core.panels and done(core):
            return
        time.sleep(1 / 60)
    pytest.fail(f"the error view never settled: {[p.text() for p in core.panels]}")


def screenshot(core) -> tuple[np.ndarray, dict]:
    core.act("screenshot")
    assert core.frame(0.0)
    with Image.open(core.screenshots[-1]) as image:
        return np.asarray(image.convert("RGB")), dict(image.text)


def render_error_map(tmp_path, path, mode, size=SIZE) -> tuple[np.ndarray, dict]:
    out = tmp_path / f"error-{mode}-{len(list(tmp_path.iterdir()))}.png"
    assert cli_main(["render", path, "-o", str(out), "--mode", mode, "--size",
                     "{}x{}".format(*size), "--error-map"]) == 0
    with Image.open(out) as image:
        return np.asarray(image.convert("RGB")), dict(image.text)


def test_the_error_view_equals_render_error_map_pixel_for_pixel(core, tmp_path):
    core.act("error_view")
    for mode in MODE_NAMES:
        core.act(f"mode:{mode}")
        settle(core)
        assert core.title().startswith(f"shadelab: {MODES[mode].label}, error view (ready)")
        shot, text = screenshot(core)
        rendered, render_text = render_error_map(tmp_path, SPHERE, mode)
        assert np.array_equal(shot, rendered), mode
        record = json.loads(text["error_view"])
        (panel,) = record["panels"]
        (expected,) = json.loads(render_text["error_map"])
        for key in ("p99_lsb", "highlight_p99_lsb", "max_lsb", "truth"):
            assert panel[key] == expected[key], key
        assert panel["truth"] == "truth: analytic"
        assert core.screenshots[-1].name.split("-")[-4] == "error"  # <scene>-<mode>-error-...
        lines = hud_lines(core)
        assert lines.count(panel["line"]) == 1 and "truth: analytic" in lines
        assert record["hud"][0] == panel["line"]
        assert re.fullmatch(LINE, panel["line"]), panel["line"]
    core.act("error_view")  # off again: the image, not the heat map
    core.frame(0.0)
    assert core.panels == [] and "error view" not in core.title()
    image, _ = screenshot(core)
    assert np.array_equal(image, api.render(core.prepared, core.state.mode, SIZE,
                                            analysis=False).color8)


def test_on_the_bench_sphere_its_p99_is_the_bench_number(egl_ctx, tmp_path):
    """The bench's own code path (its Runner on a one-surface plan) against the viewer's
    error view on the same scene, method and size: the same numbers, exactly."""
    from app.bench.cases import PRIMARY_PLACEMENT, PRIMARY_SHININESS, QUICK
    from app.bench.cases import SPHERE as BENCH
    from app.bench.run import Runner
    from app.gpu.engine import GLEngine

    value, size = 2, (128, 128)
    surface = replace(BENCH, values=(value,))
    plan = replace(QUICK, surfaces=(surface,), sizes=(size,))
    engine = GLEngine(egl_ctx)
    try:
        runner = Runner(plan, engine, MeshCache())
        runner._prepare(surface, value)
        runner._cast(surface, size)
        truth = runner._shade(surface, size, PRIMARY_PLACEMENT, PRIMARY_SHININESS)
        runner._evaluate(surface, value, "computed", size, PRIMARY_PLACEMENT,
                         PRIMARY_SHININESS, truth)
    finally:
        engine.release()
    bench = {r["mode"]: r["error"] for r in runner.results["sweeps"]}
    assert set(bench) == set(CLASSIC)

    cache = MeshCache()
    viewer = ViewerCore(egl_ctx, screenshot_dir=tmp_path)
    try:
        viewer.show(Loaded(None, prepare_scene(surface.scene(value, size), cache), cache))
        viewer.resize(size)
        viewer.act("error_view")
        for mode in CLASSIC:
            viewer.act(f"mode:{mode}")
            settle(viewer)
            shown = viewer.panels[0].error_map
            assert shown.p99 == bench[mode]["union_lsb"]["p99"], mode
            assert shown.highlight_p99 == bench[mode]["highlight_lsb"]["p99"], mode
            assert shown.max == bench[mode]["union_lsb"]["max"], mode
    finally:
        viewer.release()


def test_comparison_panels_carry_their_own_error_and_draw_time(core):
    core.resize((3 * 140, 120))
    core.act("compare")
    core.act("error_view")
    settle(core)
    shot, text = screenshot(core)
    record = json.loads(text["error_view"])
    viewports = comparison_viewports(core.size, len(CLASSIC))
    camera = panel_camera(core.prepared.scene.camera, core.size, viewports[0][2:])
    truth = cast(core.prepared, frame_uniforms(core.prepared, camera, viewports[0][2:]))
    assert [p["mode"] for p in record["panels"]] == list(CLASSIC)
    for panel, (x, _, width, height) in zip(record["panels"], viewports, strict=True):
        frame = api.render(core.prepared, panel["mode"], (width, height), camera=camera)
        expected = error_map(frame, truth, "truth: analytic")
        assert panel["p99_lsb"] == expected.p99 and panel["max_lsb"] == expected.max
        assert np.array_equal(shot[:, x:x + width], expected.image), panel["mode"]
        assert panel["draw_ms"] is not None and panel["draw_ms"] > 0
        assert panel["line"] == expected.line(panel["draw_ms"])
    # the silhouette dominates the union's p99 alike; the highlight tells the methods apart
    assert len({p["highlight_p99_lsb"] for p in record["panels"]}) == len(CLASSIC)
    assert "error view: each panel's error and draw time below it" in hud_lines(core)


def test_a_moved_camera_shows_the_image_until_its_own_truth_is_ready(core):
    core.act("error_view")
    settle(core)
    ready = core.panels[0].error_map
    core.orbit.orbit(40, 0)
    core.frame(0.0)
    assert core.panels[0].status == "computing"  # the old heat map is not shown
    image, _ = screenshot(core)
    assert np.array_equal(image, api.render(core.prepared, core.state.mode, SIZE,
                                            camera=core.camera(), analysis=False).color8)
    settle(core)
    assert core.panels[0].error_map is not ready


def test_the_frame_loop_never_waits_for_the_truth(core, monkeypatch):
    """The ray cast is held on the worker until released: frames go on being drawn, and
    the cast runs on another thread than the frames (the GL context's)."""
    release, threads = threading.Event(), []
    real = error_view_module.surface_hits

    def held(prepared, uniforms):
        threads.append(threading.current_thread())
        assert release.wait(WAIT_SECONDS)
        return real(prepared, uniforms)

    monkeypatch.setattr(error_view_module, "surface_hits", held)
    core.act("error_view")
    drawn_while_held = 0
    deadline = time.monotonic() + WAIT_SECONDS
    while drawn_while_held < 20 and time.monotonic() < deadline:
        assert core.frame(1 / 60)
        drawn_while_held += bool(threads)
        time.sleep(0.005)
    assert drawn_while_held == 20 and core.panels[0].status == "computing"
    assert "error view (computing)" in core.title()
    assert any("computing..." in line for line in hud_lines(core))
    release.set()
    settle(core)
    assert threads[0] is not threading.main_thread()
    job = core.error_view.last_jobs["truth"]
    assert job["frames_meanwhile"] >= 20 and job["longest_frame_ms"] is not None


def test_the_truths_gl_renders_are_spread_one_a_frame(egl_ctx, tmp_path):
    """Three panels and a stand-in truth: three analysis frames and the finer mesh's two
    renders, each in a frame of its own (all in one would stall that frame)."""
    with opened_core(egl_ctx, tmp_path, "builtin:cube", (3 * 140, 120)) as viewer:
        viewer.act("compare")
        viewer.act("error_view")
        per_frame, calls = [], []
        errors = viewer.error_view

        def counted(render):
            def wrapped(*args, **kwargs):
                calls.append(1)
                return render(*args, **kwargs)
            return wrapped

        errors.analysis.render = counted(errors.analysis.render)
        stand_in = errors._stand_in()
        stand_in.render = counted(stand_in.render)
        deadline = time.monotonic() + WAIT_SECONDS
        while not (viewer.panels and all(p.status == "ready" for p in viewer.panels)):
            assert time.monotonic() < deadline, [p.text() for p in viewer.panels]
            calls.clear()
            assert viewer.frame(1 / 60)
            per_frame.append(len(calls))
            time.sleep(1 / 60)
        assert sum(per_frame) == len(CLASSIC) + 2 and max(per_frame) == 1, per_frame


def test_without_an_analytic_truth_the_stand_in_says_how_much_finer(egl_ctx, tmp_path):
    scene = tmp_path / "mixed.toml"
    scene.write_text(f"""
[camera]
eye = [0.0, 1.0, 5.0]
[render]
size = [{SIZE[0]}, {SIZE[1]}]
[[light]]
kind = "point"
position = [2.0, 3.0, 4.0]
[[object]]
mesh = "{MIXED}"
translate = [-1.0, 0.0, 0.0]
[[object]]
mesh = "builtin:cube"
translate = [1.2, 0.0, 0.0]
rotate = [20.0, 30.0, 0.0]
""")
    with opened_core(egl_ctx, tmp_path, scene, SIZE) as viewer:
        viewer.act("error_view")
        settle(viewer)
        faces = viewer.prepared.face_count
        label = (f"truth: Phong on a 4× finer mesh ({faces:,} faces Loop-subdivided to "
                 f"{4 * faces:,}; not exact)")
        assert viewer.panels[0].truth_label == label
        assert label in hud_lines(viewer)
        shot, text = screenshot(viewer)
        rendered, render_text = render_error_map(tmp_path, str(scene), viewer.state.mode)
        assert np.array_equal(shot, rendered)
        assert render_text["truth"] == label


def test_a_truth_that_cannot_be_had_is_said_not_raised(egl_ctx, tmp_path, monkeypatch):
    monkeypatch.setattr("app.truth.stand_in.MAX_STAND_IN_FACES", 10)
    with opened_core(egl_ctx, tmp_path, "builtin:cube", SIZE) as viewer:
        viewer.act("error_view")
        settle(viewer)
        assert viewer.panels[0].status == "unavailable"
        assert "error view (unavailable)" in viewer.title()
        assert any("no truth: a 4x finer stand-in of 12 faces would have 48" in line
                   for line in hud_lines(viewer))
        image, _ = screenshot(viewer)  # the shaded image, as without the error view
        assert np.array_equal(image, api.render(viewer.prepared, viewer.state.mode, SIZE,
                                                analysis=False).color8)


def test_the_stand_in_subdivides_each_part_of_a_file_on_its_own(tmp_path):
    """A file's parts are objects of their own: each gets the finer copy of its own mesh
    (not the first part's), with its own material."""
    from app.truth.stand_in import restaged, subdivided_scene
    from tests.material_files import three_materials_obj

    prepared = api.prepare(api.load(three_materials_obj(tmp_path)))
    fine = subdivided_scene(prepared, 1)
    assert len(fine.objects) == len(prepared.objects) == 4
    for coarse, finer in zip(prepared.objects, fine.objects, strict=True):
        assert len(finer.mesh.faces) == 4 * len(coarse.mesh.faces)
        assert finer.spec.material == coarse.spec.material
    assert len({finer.spec.mesh for finer in fine.objects}) == 4
    assert [o.spec.parts for o in restaged(fine, prepared).objects] == [(1,)] * 4
