"""glTF materials mapped to Phong coefficients, and COLOR_0 as per-vertex kd
(docs/materials.md#gltf-metallic-roughness): the mapping's numbers worked out by hand."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.meshes.files import read_mesh_file
from app.meshes.gltf.materials import displayed, shininess_from_roughness
from tests.meshes.gltf_builder import GltfBuilder

# sRGB (IEC 61966-2-1) reference points: linear 0.21404114 is displayed 0.5, 0.5 is 0.735357
HALF_SHOWN_LINEAR = 0.21404114
TRIANGLE = [[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]


def test_srgb_encoding_reference_points():
    np.testing.assert_allclose(displayed([0.0, HALF_SHOWN_LINEAR, 0.5, 1.0]),
                               [0.0, 0.5, 0.735357, 1.0], atol=2e-7)
    # the linear segment near black, and values outside 0..1 clamped
    np.testing.assert_allclose(displayed([0.001, -1.0, 3.0]), [0.01292, 0.0, 1.0])


@pytest.mark.parametrize("roughness, alpha", [
    (1.0, 1.0),  # (1 - 1) / 2 = 0, raised to the floor of 1
    (0.75, 1.0802469135802468),  # (1 - 0.3164) / 0.6328
    (0.8, 1.0),  # 0.72, raised to the floor
    (0.5, 7.5),  # (1 - 1/16) / (2/16)
    (0.25, 127.5),  # (1 - 1/256) / (2/256)
    (0.1, 4999.5),
    (0.05, 10_000.0),  # 79999.5, capped
    (0.0, 10_000.0),
])
def test_shininess_from_roughness(roughness, alpha):
    assert shininess_from_roughness(roughness) == pytest.approx(alpha, rel=1e-12)


def materials_file(tmp_path, *materials, colors=None, color_dtype="float32",
                   normalized=True, raw_text: str | None = None):
    """One triangle per material (the last one with COLOR_0 when `colors` is given)."""
    builder = GltfBuilder()
    primitives = []
    for properties in materials:
        number = None if properties is None else builder.material(**properties)
        primitives.append(builder.primitive(TRIANGLE, material=number))
    if colors is not None:
        primitives[-1]["attributes"]["COLOR_0"] = builder.accessor(colors, color_dtype,
                                                                   normalized=normalized)
    builder.node(builder.mesh(*primitives))
    path = builder.write_gltf(tmp_path / "materials.gltf")
    if raw_text is not None:  # JSON that json.dumps cannot write (1e999)
        path.write_text(path.read_text().replace('"PLACEHOLDER"', raw_text))
    return read_mesh_file(str(path))


def test_metallic_roughness_maps_to_kd_ks_alpha_ka(tmp_path):
    raw = materials_file(tmp_path, {"name": "mixed", "pbrMetallicRoughness": {
        "baseColorFactor": [HALF_SHOWN_LINEAR, 1.0, 0.0, 0.4], "metallicFactor": 0.25,
        "roughnessFactor": 0.5}})
    material = raw.parts[0].material
    # displayed base (0.5, 1, 0); kd = base * 0.75; ks = 0.04 * 0.75 + base * 0.25
    np.testing.assert_allclose(material.kd, [0.375, 0.75, 0.0], atol=1e-7)
    np.testing.assert_allclose(material.ks, [0.155, 0.28, 0.03], atol=1e-7)
    np.testing.assert_allclose(material.ka, [0.53, 1.0, 0.03], atol=1e-7)  # min(1, kd + ks)
    assert material.shininess == pytest.approx(7.5)
    assert (material.name, material.lighting, material.origin) == (
        "mixed", "full", "gltf-metallic-roughness")


def test_defaults_are_the_specification_s_white_rough_metal(tmp_path):
    material = materials_file(tmp_path, {}).parts[0].material
    assert material.name == "material#0"
    assert material.kd == (0.0, 0.0, 0.0) and material.ks == (1.0, 1.0, 1.0)
    assert material.ka == (1.0, 1.0, 1.0) and material.shininess == 1.0


def test_a_primitive_without_a_material_has_none(tmp_path):
    assert materials_file(tmp_path, None).parts[0].material is None


def test_unlit_is_the_base_colour_without_lighting(tmp_path):
    material = materials_file(tmp_path, {"extensions": {"KHR_materials_unlit": {}},
                                         "pbrMetallicRoughness": {"baseColorFactor": [
                                             HALF_SHOWN_LINEAR, 1.0, 0.0, 1.0]}}).parts[0].material
    assert material.lighting == "unlit" and material.origin == "gltf-unlit"
    np.testing.assert_allclose(material.kd, [0.5, 1.0, 0.0], atol=1e-7)
    assert material.ka == material.kd and material.ks == (0.0, 0.0, 0.0)


def test_specular_glossiness_maps_directly(tmp_path):
    material = materials_file(tmp_path, {"extensions": {"KHR_materials_pbrSpecularGlossiness": {
        "diffuseFactor": [HALF_SHOWN_LINEAR, 0, 0, 1], "specularFactor": [1, 1, 1],
        "glossinessFactor": 0.75}}}).parts[0].material
    np.testing.assert_allclose(material.kd, [0.5, 0.0, 0.0], atol=1e-7)
    assert material.ks == (1.0, 1.0, 1.0) and material.ka == (1.0, 1.0, 1.0)
    assert material.shininess == pytest.approx(127.5)  # roughness 1 - 0.75
    assert material.origin == "gltf-specular-glossiness"


def test_textures_and_other_ignored_properties_are_said_once(tmp_path):
    textured = {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
    raw = materials_file(tmp_path, textured, textured, {"emissiveFactor": [1, 0, 0],
                                                        "alphaMode": "BLEND", "extensions": {
                                                            "KHR_materials_transmission": {}}})
    assert [w for w in raw.warnings if "textures" in w] == [
        "textures are ignored (2 materials use them): each part takes its material's colour "
        "factors"]
    assert "material properties ignored: KHR_materials_transmission, alphaMode, " \
           "emissiveFactor" in raw.warnings


@pytest.mark.parametrize("properties, raw_text, warning", [
    ({"pbrMetallicRoughness": {"baseColorFactor": "red"}}, None,
     "material 0 ('material#0'): baseColorFactor 'red' is not 4 finite numbers: the default "
     "[1, 1, 1, 1] is used"),
    ({"pbrMetallicRoughness": {"metallicFactor": 2.5}}, None,
     "material 0 ('material#0'): metallicFactor 2.5 is outside 0..1: clamped"),
    ({"pbrMetallicRoughness": {"roughnessFactor": "PLACEHOLDER"}}, "1e999",
     "roughnessFactor inf is not 1 finite numbers"),
    ({"pbrMetallicRoughness": [1, 2]}, None,
     "material 0 ('material#0') pbrMetallicRoughness is not a JSON object (found an array): "
     "ignored"),
])
def test_malformed_factors_are_warnings_and_defaults(tmp_path, properties, raw_text, warning):
    raw = materials_file(tmp_path, properties, raw_text=raw_text)
    assert any(warning in w for w in raw.warnings), raw.warnings
    material = raw.parts[0].material
    assert all(np.isfinite([*material.ka, *material.kd, *material.ks, material.shininess]))


@pytest.mark.parametrize("colors, dtype, normalized, expected", [
    ([[HALF_SHOWN_LINEAR, 0, 1, 0.3]] * 3, "float32", False, [0.5, 0.0, 1.0]),  # alpha dropped
    ([[255, 0, 0]] * 3, "uint8", True, [1.0, 0.0, 0.0]),
    ([[0, 65535, 0, 65535]] * 3, "uint16", True, [0.0, 1.0, 0.0]),
    ([[255, 255, 0]] * 3, "uint8", False, [1.0, 1.0, 0.0]),  # integers are always normalized
    ([[2.0, -1.0, 0.5]] * 3, "float32", False, [1.0, 0.0, 0.735357]),  # clamped to 0..1
])
def test_color_0_without_a_material_is_the_displayed_colour(tmp_path, colors, dtype,
                                                            normalized, expected):
    raw = materials_file(tmp_path, None, colors=colors, color_dtype=dtype,
                         normalized=normalized)
    np.testing.assert_allclose(raw.parts[0].colors, [expected] * 3, atol=2e-6)


def test_color_0_times_the_base_colour_as_per_vertex_kd(tmp_path):
    raw = materials_file(tmp_path, {"pbrMetallicRoughness": {
        "baseColorFactor": [0.5, 1.0, HALF_SHOWN_LINEAR, 1.0], "metallicFactor": 0.5}},
        colors=[[HALF_SHOWN_LINEAR / 0.5, 0.5, 1.0]] * 3)
    # linear products (0.214, 0.5, 0.214), displayed (0.5, 0.735, 0.5), times 1 - metallic
    np.testing.assert_allclose(raw.parts[0].colors, [[0.25, 0.735357 / 2, 0.25]] * 3,
                               atol=2e-6)


def test_materials_survive_in_the_file_as_written(tmp_path):
    """The document really carries what the tests above think they wrote."""
    builder = GltfBuilder()
    builder.material(name="x", pbrMetallicRoughness={"metallicFactor": 0.0})
    builder.node(builder.mesh(builder.primitive(TRIANGLE, material=0)))
    document = json.loads(builder.write_gltf(tmp_path / "m.gltf").read_text())
    assert document["materials"] == [{"name": "x", "pbrMetallicRoughness":
                                      {"metallicFactor": 0.0}}]
    assert document["meshes"][0]["primitives"][0]["material"] == 0
