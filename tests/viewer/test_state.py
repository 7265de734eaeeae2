"""The viewer's state machine driven by synthesised actions: no window, no GL."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.limits import MAX_SHININESS
from app.prepared import MeshCache, prepare_scene
from app.scene import Camera, Light, Material, Scene, SceneObject
from app.shading import MODE_NAMES, SPECULAR_MODELS, TERM_VIEWS
from app.viewer.state import LIGHT_ORBIT_DEGREES_PER_SECOND, Effect, ViewerState, prune, restage

CUBE = "builtin:cube"


def scene(shininess=(32.0,), crease=(30.0,)) -> Scene:
    return Scene(
        camera=Camera(eye=(0.0, 1.0, 4.0)),
        objects=tuple(SceneObject(mesh=CUBE, crease_angle=c, translate=(2.0 * i, 0.0, 0.0),
                                  material=Material(shininess=s))
                      for i, (s, c) in enumerate(zip(shininess, crease, strict=True))),
        lights=(Light(kind="point", position=(3.0, 2.0, 1.0)),
                Light(kind="directional", direction=(0.0, 0.6, 0.8))),
    )


def state(**kwargs) -> ViewerState:
    return ViewerState.for_scene(scene(**kwargs))


def test_starts_in_the_scene_mode_or_the_one_asked_for():
    assert state().mode == "phong"
    assert ViewerState.for_scene(scene(), "flat").mode == "flat"


def test_mode_keys_and_tab_cycle():
    s = state()
    assert s.apply("mode:flat") is Effect.NONE and s.mode == "flat"
    seen = [s.mode]
    for _ in MODE_NAMES:
        s.apply("mode:next")
        seen.append(s.mode)
    assert seen == [*MODE_NAMES, "flat"]  # every mode once, then round again
    with pytest.raises(ValueError):
        s.apply("mode:wireframe")


def test_choosing_a_mode_leaves_the_comparison_view():
    s = state()
    s.apply("compare")
    assert s.compare
    s.apply("mode:gouraud")
    assert not s.compare and s.mode == "gouraud"


@pytest.mark.parametrize(("action", "attribute"), [
    ("compare", "compare"), ("wireframe", "wireframe"), ("normals", "show_normals"),
    ("help", "show_help"), ("panel", "show_panel"), ("pause", "paused"),
    ("light_orbit", "light_orbit"), ("error_view", "error_view")])
def test_toggles_flip_and_need_no_rework(action, attribute):
    s = state()
    before = getattr(s, attribute)
    scene_before = s.scene
    assert s.apply(action) is Effect.NONE
    assert getattr(s, attribute) is (not before)
    s.apply(action)
    assert getattr(s, attribute) is before
    assert s.scene is scene_before


@pytest.mark.parametrize(("action", "attribute"), [
    ("compare", "compare"), ("wireframe", "wireframe"), ("normals", "show_normals"),
    ("light_orbit", "light_orbit"), ("pause", "paused"), ("error_view", "error_view")])
def test_the_panel_sets_toggles_and_term_views_through_methods(action, attribute):
    s = state()
    assert s.set_toggle(action, True) is Effect.NONE and getattr(s, attribute) is True
    assert s.set_toggle(action, False) is Effect.NONE and getattr(s, attribute) is False
    assert s.set_term_view("specular") is Effect.NONE and s.term_view == "specular"
    with pytest.raises(ValueError):
        s.set_toggle("two_sided", True)  # a scene edit, not a display toggle
    with pytest.raises(ValueError):
        s.set_term_view("sepia")


def test_the_specular_model_key_cycles_through_the_models_and_restages():
    s = state()
    seen = [s.scene.render.specular_model]
    for _ in SPECULAR_MODELS:
        assert s.apply("specular_model") is Effect.SCENE
        seen.append(s.scene.render.specular_model)
    assert seen == [*SPECULAR_MODELS, SPECULAR_MODELS[0]]
    with pytest.raises(ValueError):
        s.set_specular_model("cook")


def test_term_view_cycles_through_every_view():
    s = state()
    views = [s.term_view]
    for _ in TERM_VIEWS:
        s.apply("term_view")
        views.append(s.term_view)
    assert views == [*TERM_VIEWS, "full"]


def test_two_sided_edits_a_new_scene():
    s = state()
    original = s.scene
    assert s.apply("two_sided") is Effect.SCENE
    assert s.scene.render.two_sided and not original.render.two_sided  # frozen: a new Scene


def test_shininess_steps_multiply_and_clamp():
    s = state(shininess=(32.0, 0.0), crease=(30.0, 30.0))
    assert s.apply("shininess_up") is Effect.SCENE
    assert [o.material.shininess for o in s.scene.objects] == [40.0, 1.0]  # 0 steps up to 1
    s.apply("shininess_down")
    assert [o.material.shininess for o in s.scene.objects] == [32.0, 0.8]
    big = state(shininess=(MAX_SHININESS,))
    big.apply("shininess_up")
    assert big.scene.objects[0].material.shininess == MAX_SHININESS


def test_crease_keys_step_each_object_and_re_prepare():
    s = state(shininess=(1.0, 1.0), crease=(30.0, 178.0))
    effect = s.apply("crease_up")
    assert effect == Effect.SCENE | Effect.MESH
    assert s.crease_angles == (35.0, 180.0)  # each its own step, clamped at 180
    for _ in range(50):
        s.apply("crease_down")
    assert s.crease_angles == (0.0, 0.0)


def test_requests_are_passed_to_the_front_end():
    s = state()
    assert s.apply("screenshot") is Effect.SCREENSHOT
    assert s.apply("reset_camera") is Effect.RESET_CAMERA
    assert s.apply("reload") is Effect.RELOAD
    assert s.apply("quit") is Effect.QUIT
    with pytest.raises(ValueError):
        s.apply("explode")


def test_panel_edits_are_clamped_and_normalised():
    s = state()
    s.set_material(0, kd=(-1.0, 0.5, 2.0), shininess=-3.0)
    material = s.scene.objects[0].material
    assert material.kd == (0.0, 0.5, 2.0) and material.shininess == 0.0
    s.set_light(1, direction=(0.0, 0.0, 2.0), diffuse=(-1.0, 1.0, 1.0))
    assert s.scene.lights[1].direction == (0.0, 0.0, 1.0)
    assert s.scene.lights[1].diffuse == (0.0, 1.0, 1.0)
    s.set_light(1, direction=(0.0, 0.0, 0.0))  # a zero direction is ignored, not NaN
    assert s.scene.lights[1].direction == (0.0, 0.0, 1.0)
    assert s.set_normals("uniform", 0) == Effect.SCENE | Effect.MESH
    assert s.normals == ("uniform",)
    with pytest.raises(ValueError):
        s.set_normals("magic")
    with pytest.raises(ValueError):
        s.set_specular_form("fast")


def test_light_orbit_advances_only_when_on_and_not_paused():
    s = state()
    assert not s.advance(1.0) and s.light_angle == 0.0
    s.apply("light_orbit")
    assert s.advance(0.5)
    assert s.light_angle == pytest.approx(0.5 * LIGHT_ORBIT_DEGREES_PER_SECOND)
    s.apply("pause")
    assert not s.advance(1.0)
    assert s.light_angle == pytest.approx(0.5 * LIGHT_ORBIT_DEGREES_PER_SECOND)


def test_displayed_lights_turn_about_the_up_axis_through_the_centre():
    s = state()
    center = np.array([0.5, -0.2, 0.1])
    s.light_angle = 90.0
    turned = s.displayed_scene(center).lights
    before = np.subtract(s.scene.lights[0].position, center)
    after = np.subtract(turned[0].position, center)
    assert after[1] == pytest.approx(before[1], abs=1e-12)  # height along up kept
    # +90° about +y takes (x, z) to (z, -x)
    np.testing.assert_allclose([after[0], after[2]], [before[2], -before[0]], atol=1e-12)
    direction = np.array(turned[1].direction)
    assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-12)
    s.light_angle = 0.0
    assert s.displayed_scene(center) is s.scene


def test_restage_keeps_meshes_for_light_and_material_edits():
    cache = MeshCache()
    s = state()
    prepared = prepare_scene(s.scene, cache)
    s.apply("two_sided")
    s.apply("shininess_up")
    s.light_angle = 30.0
    again = restage(prepared, s.displayed_scene(prepared.center), cache)
    assert again.objects[0].layout is prepared.objects[0].layout  # nothing re-uploaded
    assert again.scene.render.two_sided
    assert again.objects[0].spec.material.shininess == 40.0  # what frame_uniforms reads
    assert again.scene.lights != prepared.scene.lights
    s.apply("crease_down")
    creased = restage(again, s.scene, cache)
    assert creased.objects[0].layout is not prepared.objects[0].layout


def test_prune_keeps_only_what_the_scene_uses():
    cache = MeshCache()
    s = state()
    for _ in range(4):  # sweep the crease angle: each angle is a new prepared mesh
        s.apply("crease_up")
        prepare_scene(s.scene, cache)
    assert len(cache.laid_out) == 4
    prune(cache, s.scene)
    assert list(cache.laid_out) == [(CUBE, (1,), "file", 50.0, "outward")]
    assert list(cache.meshes) == [(CUBE, (1,))]
    assert list(cache.loaded) == [CUBE]
    s.scene = Scene(camera=s.scene.camera, objects=(SceneObject(mesh="builtin:plane"),))
    prune(cache, s.scene)
    assert not cache.laid_out and not cache.loaded


def test_shininess_math_is_a_factor_of_1_25():
    s = state(shininess=(64.0,))
    for _ in range(3):
        s.apply("shininess_down")
    assert s.scene.objects[0].material.shininess == pytest.approx(64.0 / 1.25 ** 3)
    assert math.isfinite(s.scene.objects[0].material.shininess)


def test_panel_material_edits_take_a_lighting_kind_and_kd_replaces_vertex_colours():
    s = state()
    s.scene = Scene(camera=s.scene.camera, objects=tuple(
        SceneObject(mesh=CUBE, vertex_colors=True) for _ in range(2)))
    assert s.set_material(1, lighting="unlit") == Effect.SCENE
    assert [obj.material.lighting for obj in s.scene.objects] == ["full", "unlit"]
    with pytest.raises(ValueError, match="lighting"):
        s.set_material(0, lighting="glowing")
    s.set_material(0, ks=(0.1, 0.2, 0.3))
    assert s.scene.objects[0].vertex_colors  # other keys leave the colours
    s.set_material(0, kd=(0.5, 0.5, 0.5))
    assert [obj.vertex_colors for obj in s.scene.objects] == [False, True]
    assert s.set_vertex_colors(0, True) == Effect.SCENE
    assert s.scene.objects[0].vertex_colors
