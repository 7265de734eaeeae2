"""app/uniforms.py: frame_uniforms composes in float64 and hands out what the GPU receives;
camera_planes fits near/far to the scene and refuses planes that would render nothing."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app.errors import ShadelabError
from app.prepared import prepare_scene
from app.scene import Camera, Light, Material, Scene, SceneObject
from app.transforms import look_at, normal_matrix
from app.uniforms import camera_planes, frame_uniforms

CAMERA = Camera(eye=(0.5, 1.0, 4.0), target=(0.0, 0.2, 0.0), fov_y=40.0)
LIGHTS = (Light(kind="point", position=(2.0, 3.0, 1.0), diffuse=(0.5, 0.6, 0.7)),
          Light(kind="directional", direction=(0.0, 0.0, 1.0), specular=(0.0, 0.5, 1.0)))


def prepared(**object_args):
    obj = SceneObject(mesh="builtin:cube", translate=(0.3, -0.2, 0.1), rotate=(10.0, 20.0, 30.0),
                      scale=(1.0, 2.0, 0.5), material=Material(ks=(0.1, 0.2, 0.3)),
                      **object_args)
    return prepare_scene(Scene(camera=CAMERA, objects=(obj,), lights=LIGHTS, ambient=(0.1,) * 3))


def test_matrices_are_the_float64_products_rounded_to_float32():
    scene = prepared()
    uniforms = frame_uniforms(scene, size=(64, 48))
    view = look_at(CAMERA.eye, CAMERA.target, CAMERA.up)
    np.testing.assert_array_equal(uniforms.view, view)
    obj = uniforms.objects[0]
    model_view = view @ scene.objects[0].model
    np.testing.assert_array_equal(obj.model_view, model_view)
    assert obj.values["u_model_view"].dtype == np.float32
    np.testing.assert_array_equal(obj.values["u_model_view"], model_view.astype(np.float32))
    np.testing.assert_array_equal(obj.values["u_normal_matrix"],
                                  normal_matrix(model_view).astype(np.float32))
    np.testing.assert_array_equal(uniforms.values["u_projection"],
                                  uniforms.projection.astype(np.float32))
    assert uniforms.projection[0, 0] == pytest.approx(uniforms.projection[1, 1] * 48 / 64)


def test_lights_are_in_view_space_and_directions_unit():
    uniforms = frame_uniforms(prepared())
    view = uniforms.view
    expected = (view @ np.array([2.0, 3.0, 1.0, 1.0]))[:3]
    np.testing.assert_allclose(uniforms.values["u_point_position_view"][0], expected, rtol=1e-6)
    direction = uniforms.values["u_dir_direction_view"][0]
    np.testing.assert_allclose(direction, view[:3, :3] @ [0.0, 0.0, 1.0], atol=1e-7)
    assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-7)
    assert int(uniforms.values["u_point_count"]) == 1 and int(uniforms.values["u_dir_count"]) == 1
    np.testing.assert_array_equal(uniforms.values["u_point_diffuse"], np.float32([[0.5, 0.6, 0.7]]))
    assert "u_dir_specular" not in uniforms.values  # reaches the GPU only as ks·i_s


def test_material_values_are_per_object():
    values = frame_uniforms(prepared()).objects[0].values
    np.testing.assert_array_equal(values["u_kd"], np.float32(Material().kd))
    assert values["u_shininess"] == np.float32(Material().shininess)
    assert values["u_face_offset"] == 0


def test_material_by_light_products_are_the_float32_products_the_gpu_would_form():
    # Each product is one correctly rounded float32 multiplication of the float32 values, as
    # the program's own was: the same bits.
    values = frame_uniforms(prepared()).objects[0].values
    f32 = np.float32
    ka, kd, ks = (f32(c) for c in (Material().ka, Material().kd, (0.1, 0.2, 0.3)))
    np.testing.assert_array_equal(values["u_ka_ia"], ka * f32([0.1] * 3))
    np.testing.assert_array_equal(values["u_point_kd_id"], [kd * f32([0.5, 0.6, 0.7])])
    np.testing.assert_array_equal(values["u_point_ks_is"], [ks * f32(LIGHTS[0].specular)])
    np.testing.assert_array_equal(values["u_dir_ks_is"], [ks * f32([0.0, 0.5, 1.0])])
    assert all(values[name].dtype == f32 for name in ("u_ka_ia", "u_point_kd_id", "u_dir_ks_is"))


def test_fitted_planes_enclose_the_scene_and_given_ones_are_used():
    scene = prepared()
    near, far = camera_planes(scene, CAMERA)
    distance = np.linalg.norm(np.asarray(CAMERA.eye) - scene.center)
    assert 0 < near <= distance - scene.radius and far >= distance + scene.radius
    assert camera_planes(scene, replace(CAMERA, near=0.5, far=50.0)) == (0.5, 50.0)


@pytest.mark.parametrize(("planes", "message"), [
    ({"near": 1e-9}, "too small"),
    ({"far": 0.5}, "in front of the whole scene"),
])
def test_planes_that_would_draw_nothing_are_refused(planes, message):
    with pytest.raises(ShadelabError, match=message):
        camera_planes(prepared(), replace(CAMERA, **planes))


def test_a_degenerate_api_camera_is_refused_here_too():
    with pytest.raises(ShadelabError, match="same point"):
        frame_uniforms(prepared(), replace(CAMERA, target=CAMERA.eye))
