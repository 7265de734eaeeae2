"""The viewer's core on the headless context: what a window would show, without one.

Screenshots against `shadelab render`, the comparison view, MSAA, unique names, failures
shown in the HUD, 0 x 0 sizes, bad dropped meshes, the wireframe's depth offset, live crease
re-preparation, and no growth of GL objects or host memory over many switches and reloads.
"""

from __future__ import annotations

import gc
import json
import tracemalloc

import numpy as np
import pytest
from PIL import Image

from app import api
from app.cli import main as cli_main
from app.gpu import renderer as renderer_module
from app.gpu.offscreen import OffscreenTarget
from app.shading import CLASSIC, MODE_NAMES
from app.uniforms import frame_uniforms
from app.viewer.core import ViewerCore, load_for_view
from app.viewer.hud import hud_lines
from app.viewer.views import comparison_viewports, panel_camera
from tests.viewer.cores import opened_core

SPHERE = "builtin:icosphere?subdivisions=2"
CUBE = "builtin:cube"
SIZE = (96, 64)


@pytest.fixture
def core(egl_ctx, tmp_path):
    with opened_core(egl_ctx, tmp_path, SPHERE, SIZE) as viewer:
        yield viewer


def png(path) -> tuple[np.ndarray, dict]:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")), dict(image.text)


def shadelab_render(tmp_path, mode, size=SIZE, *extra) -> tuple[np.ndarray, dict]:
    out = tmp_path / f"render-{mode}-{len(list(tmp_path.iterdir()))}.png"
    assert cli_main(["render", SPHERE, "-o", str(out), "--mode", mode,
                     "--size", "{}x{}".format(*size), *extra]) == 0
    return png(out)


def screenshot(core) -> tuple[np.ndarray, dict]:
    count = len(core.screenshots)
    core.act("screenshot")
    assert core.frame(0.0)
    assert len(core.screenshots) == count + 1, core.message
    return png(core.screenshots[-1])


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_screenshot_equals_shadelab_render(core, tmp_path, mode):
    # The same GL commands on the same driver and context: equal bit for bit (the issue
    # allows 1 LSB, which a window on another driver path may need; here none is needed).
    core.act(f"mode:{mode}")
    shot, shot_text = screenshot(core)
    rendered, render_text = shadelab_render(tmp_path, mode)
    assert shot.shape == (SIZE[1], SIZE[0], 3)
    assert np.array_equal(shot, rendered)
    assert set(render_text) <= set(shot_text)  # the same chunks, plus the viewer's own
    for key in ("mode", "scene", "size", "camera", "material", "lights", "ambient", "options",
                "engine", "renderer"):
        assert shot_text[key] == render_text[key], key
    assert json.loads(shot_text["viewer"])["wireframe"] is False


def test_modes_differ(core):
    images = []
    for mode in MODE_NAMES:
        core.act(f"mode:{mode}")
        images.append(screenshot(core)[0])
    for i in range(len(images)):
        for j in range(i):
            assert np.count_nonzero(images[i] != images[j]) > 0, (MODE_NAMES[i], MODE_NAMES[j])


def test_comparison_view_is_the_classic_renders_side_by_side(core):
    core.resize((len(CLASSIC) * 40, 60))
    core.act("compare")
    shot, text = screenshot(core)
    assert text["mode"] == ",".join(CLASSIC)
    viewports = comparison_viewports(core.size, len(CLASSIC))
    assert [v[2] for v in viewports] == [40] * len(CLASSIC)
    camera = panel_camera(core.prepared.scene.camera, core.size, (40, 60))
    assert camera.fov_y > core.prepared.scene.camera.fov_y  # narrow panels see more
    for mode, (x, _, width, height) in zip(CLASSIC, viewports, strict=True):
        panel = api.render(core.prepared, mode, (width, height), camera=camera,
                           analysis=False).color8
        assert np.array_equal(shot[:, x:x + width], panel), mode


def test_comparison_viewports_tile_exactly():
    for width in (1, 2, 3, 100, 1280, 1281):
        viewports = comparison_viewports((width, 7), 3)
        assert viewports[0][0] == 0
        assert sum(v[2] for v in viewports) == width
        assert all(a[0] + a[2] == b[0] for a, b in zip(viewports, viewports[1:], strict=False))


def test_msaa_screenshot_equals_render_with_samples(egl_ctx, tmp_path):
    viewer = ViewerCore(egl_ctx, samples=4, screenshot_dir=tmp_path / "shots")
    try:
        viewer.open(SPHERE)
        viewer.resize(SIZE)
        shot, _ = screenshot(viewer)
        rendered, _ = shadelab_render(tmp_path, "phong", SIZE, "--samples", "4")
        assert np.array_equal(shot, rendered)
        single, _ = shadelab_render(tmp_path, "phong", SIZE)
        assert np.count_nonzero(shot != single) > 0  # the edges really are antialiased
    finally:
        viewer.release()


def test_screenshots_get_new_names_and_never_overwrite(core, monkeypatch):
    monkeypatch.setattr("app.viewer.shot.time.strftime", lambda fmt: "20240101-000000")
    folder = core.screenshot_dir
    folder.mkdir(parents=True)
    taken = folder / "builtin-icosphere-subdivisions-2-phong-20240101-000000-001.png"
    taken.write_bytes(b"someone else's file")
    for _ in range(3):
        screenshot(core)
    paths = core.screenshots
    assert len(set(paths)) == 3
    assert taken.read_bytes() == b"someone else's file"
    assert paths[0].name == taken.stem + "-2.png"
    assert not [p for p in folder.iterdir() if "staging" in p.name]  # no temporaries left


def test_unwritable_screenshot_folder_is_reported_and_the_viewer_goes_on(egl_ctx, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    viewer = ViewerCore(egl_ctx, screenshot_dir=blocker / "shots")  # cannot be created
    try:
        viewer.open(SPHERE)
        viewer.resize(SIZE)
        viewer.act("screenshot")
        assert viewer.frame(0.0)
        assert viewer.screenshots == []
        assert viewer.message.error and "screenshot failed" in viewer.message.text
        assert viewer.frame(0.0)  # still drawing
        assert egl_ctx.error == "GL_NO_ERROR"
    finally:
        viewer.release()


def test_zero_size_draws_nothing_and_recovers(core):
    core.act("mode:gouraud")
    assert core.frame(0.0)
    before = core.image()
    for size in ((0, 0), (0, 50), (50, 0)):
        core.resize(size)
        assert not core.frame(0.0)
        core.present(None)  # nothing to copy: must not touch the (absent) target
    core.resize(SIZE)
    assert core.frame(0.0)
    assert np.array_equal(core.image(), before)


def test_a_bad_dropped_mesh_shows_its_error_and_keeps_the_scene(core, tmp_path):
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n")  # only a zero-area triangle
    prepared = core.prepared
    assert not core.drop(str(bad))
    assert core.message.error and "broken.obj" in core.message.text
    assert core.prepared is prepared
    assert core.frame(0.0)
    assert core.drop(CUBE)
    assert core.prepared.scene.objects[0].mesh == CUBE
    assert core.frame(0.0)


def test_crease_angle_re_prepares_live_and_reports_the_vertex_count(egl_ctx, tmp_path):
    viewer = ViewerCore(egl_ctx, screenshot_dir=tmp_path)
    try:
        viewer.open(CUBE)  # fitted scene: crease 30°, so every cube edge is a crease
        viewer.resize(SIZE)
        mode = viewer.state.mode
        assert viewer.frame(0.0)
        creased = viewer.prepared.vertex_count(mode)
        old_layout = viewer.prepared.objects[0].layout_for(mode)
        viewer.handle(viewer.state.set_crease_angle(180.0))  # never split: smooth "cube"
        assert viewer.prepared.vertex_count(mode) < creased
        assert f"{viewer.prepared.vertex_count(mode):,} vertices drawn" in viewer.message.text
        assert viewer.prepared.objects[0].layout_for(mode) is not old_layout
        assert viewer.frame(0.0)
        # the old mesh's buffers are gone; only the new mesh's drawn layouts are uploaded
        live = {id(layout) for layout in viewer.prepared.objects[0].layouts.built()}
        assert set(viewer.renderer._buffers) == live
        assert id(viewer.prepared.objects[0].layout_for(mode)) in live
    finally:
        viewer.release()


def test_wireframe_edges_win_against_their_own_triangles(egl_ctx, monkeypatch):
    # Every pixel the edges cover when drawn alone must show them over the filled plane.
    # Without the polygon offset a measured ~30 % of them are lost to z-fighting.
    prepared = api.prepare(api.load("builtin:plane"))
    renderer = renderer_module.Renderer(egl_ctx)
    target = OffscreenTarget(egl_ctx, (256, 256), 0, analysis=False)
    uniforms = frame_uniforms(prepared, None, (256, 256))
    try:
        renderer.set_scene(prepared)

        def image(fill: bool) -> np.ndarray:
            renderer.clear(target.fbo, (0, 0, 0))
            if fill:
                renderer.draw(target.fbo, uniforms, "flat", clear=False)
            renderer.draw_wireframe(target.fbo, uniforms)
            return target.read()["color8"]

        edges = image(fill=False)
        wire = np.rint(np.float32(renderer_module.WIRE_COLOR) * np.float32(255))
        on_edge = (edges == wire).all(axis=-1)
        assert on_edge.sum() > 200

        def lost() -> int:
            return int(np.count_nonzero(~(image(fill=True)[on_edge] == wire).all(axis=-1)))

        assert lost() == 0
        monkeypatch.setattr(renderer_module, "WIRE_POLYGON_OFFSET", (0.0, 0.0))
        assert lost() > 0  # the check can fail: without the offset edges z-fight
    finally:
        target.release()
        renderer.release()


def test_hud_says_mode_timing_source_triangles_and_vertices(core):
    core.act("mode:flat")
    for _ in range(3):
        core.frame(0.016)
    lines = "\n".join(hud_lines(core))
    assert "Flat" in lines
    assert f"{core.prepared.face_count:,} triangles" in lines
    assert f"{core.prepared.vertex_count('flat'):,} vertices drawn" in lines
    assert core.timer.source in lines
    assert core.timer.source == "wall clock"  # llvmpipe's GPU timers read ~27x low
    assert core.timer.median_ms > 0


def test_a_file_of_parts_shows_each_part_and_its_warnings(egl_ctx, tmp_path):
    """Each part an object (lit two-sided only where it is open), the mesh warnings on the
    HUD, and an edit of one part's material changes that part only."""
    from tests.material_files import three_materials_obj

    viewer = ViewerCore(egl_ctx, screenshot_dir=tmp_path / "shots")
    try:
        viewer.open(three_materials_obj(tmp_path))
        viewer.resize(SIZE)
        assert viewer.frame(0.0)
        lines = hud_lines(viewer)
        assert "two-sided: 1 of 4 objects" in lines[1]  # the floor is open
        assert "warning: three.mtl: ignored (outside the Phong model): Ke" in lines
        before = viewer.image()
        viewer.handle(viewer.state.set_material(3, lighting="full"))  # blue was unlit
        assert viewer.frame(0.0)
        assert viewer.prepared.objects[3].spec.material.lighting == "full"
        assert [obj.spec.material.lighting for obj in viewer.prepared.objects[:3]] == [
            "full", "full", "ambient+diffuse"]
        assert np.count_nonzero(viewer.image() != before) > 0
    finally:
        viewer.release()


def test_light_orbit_moves_the_highlight_and_pause_stops_it(core):
    core.act("mode:phong")
    core.frame(0.0)
    still = core.image()
    core.act("light_orbit")
    core.frame(1.0)
    moved = core.image()
    assert np.count_nonzero(moved != still) > 0
    core.act("pause")
    core.frame(1.0)
    assert np.array_equal(core.image(), moved)


def test_switches_and_reloads_grow_neither_gl_objects_nor_host_memory(core):
    core.resize((16, 16))
    old_buffers = []

    def cycle():
        old_buffers.extend(b.vbo for b in core.renderer._buffers.values())
        core.reload()
        for action in ("mode:next", "compare", "wireframe", "crease_up", "crease_down",
                       "compare", "wireframe", "normals", "term_view", "normals"):
            core.act(action)
            core.frame(0.01)

    for _ in range(10):  # warm up: every program variant compiled, caches filled
        cycle()
    programs = len(core.renderer.programs)
    gc.collect()
    tracemalloc.start()
    try:
        one_load = tracemalloc.get_traced_memory()[0]
        loaded = load_for_view(SPHERE)
        one_load = tracemalloc.get_traced_memory()[0] - one_load  # what a leaked reload keeps
        del loaded
        for _ in range(10):
            cycle()
        gc.collect()
        base = tracemalloc.get_traced_memory()[0]
        cycles = 40
        for _ in range(cycles):
            cycle()
        for _ in range(1000):  # thousands of mode switches, each drawn
            core.act("mode:next")
            core.frame(0.0)
        gc.collect()
        growth = tracemalloc.get_traced_memory()[0] - base
    finally:
        tracemalloc.stop()
    # A reload that leaked its mesh would add `one_load` bytes per cycle; allow a tenth of that.
    assert growth < cycles * one_load / 10, (growth, one_load)
    # at most two buffer sets per object (the provoking and the shared layout), only the
    # current meshes'
    live = {id(layout) for obj in core.prepared.objects for layout in obj.layouts.built()}
    assert set(core.renderer._buffers) == live
    assert len(live) <= 2 * len(core.prepared.objects)
    assert len(core.renderer._vaos) <= len(live) * programs
    assert len(core.renderer.programs) == programs  # a bounded set of variants
    assert all(type(b.mglo).__name__ == "InvalidObject" for b in old_buffers)  # released
