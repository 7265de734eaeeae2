"""Parts as objects with their materials (app/scene_parts.py): the fitted scene's objects, the
scene-file syntax (parts, material = "file", per-key overrides), the precedence rules, and
which terms each part's program compiles in or out (docs/materials.md#from-the-file-to-the-screen).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app import api
from app.errors import ShadelabError
from app.fitted_scene import NEUTRAL
from app.loading import load
from app.meshes.builtins import builtin_arrays
from app.prepared import MeshCache, prepare_scene
from app.scene import Material
from app.scene_file import load_scene
from app.scene_parts import MAX_PART_OBJECTS, resolve_parts
from app.uniforms import frame_uniforms
from tests.material_files import (
    BLUE_KD,
    GREEN_KD,
    RED_KD,
    SPHERE,
    materials_gltf,
    painted_ply,
    sphere_colors,
    three_materials_obj,
)


def scene_file(folder, objects: str):
    path = folder / "scene.toml"
    path.write_text('[camera]\neye = [0, 1, 5]\n[[light]]\nkind = "point"\n'
                    f'position = [2, 3, 4]\n{objects}')
    return path


def specialisations(prepared):
    return [obj.specialisation for obj in frame_uniforms(prepared).objects]


def test_each_part_of_a_mesh_given_alone_is_an_object_with_its_file_material(tmp_path):
    scene = load(three_materials_obj(tmp_path), MeshCache())
    assert [obj.parts for obj in scene.objects] == [(1,), (2,), (3,), (4,)]
    floor, red, green, blue = (obj.material for obj in scene.objects)
    # the fitted scene's ka is the part's kd, whatever the file's Ka (0.3 0.05 0.05 here)
    assert (red.kd, red.ka, red.ks, red.shininess, red.lighting) == (
        RED_KD, RED_KD, (0.6, 0.6, 0.6), 40.0, "full")
    assert (green.kd, green.lighting) == (GREEN_KD, "ambient+diffuse")
    assert (blue.kd, blue.lighting) == (BLUE_KD, "unlit")
    assert floor == NEUTRAL  # no material in the file: the fitted scene's neutral grey
    assert all(obj.two_sided == "auto" for obj in scene.objects)
    prepared = api.prepare(scene)
    floor_spec, red_spec, green_spec, blue_spec = specialisations(prepared)
    # terms compiled in or out per part: red every term, green no specular (illum 1),
    # blue unlit (no term at all), the floor every term (the neutral ks 0.4)
    assert (red_spec.ambient, red_spec.diffuse, red_spec.specular, red_spec.unlit) == (
        True, True, True, False)
    assert (green_spec.diffuse, green_spec.specular, green_spec.unlit) == (True, False, False)
    assert (blue_spec.ambient, blue_spec.diffuse, blue_spec.specular, blue_spec.unlit) == (
        False, False, False, True)
    assert floor_spec.specular and not floor_spec.unlit
    # the spheres are closed (lit one-sided), the floor is open (two-sided)
    assert [spec.two_sided for spec in (red_spec, green_spec, blue_spec, floor_spec)] == [
        False, False, False, True]
    assert len({red_spec, green_spec, blue_spec, floor_spec}) == 4  # four programs


def test_a_part_whose_coefficients_are_zero_compiles_the_term_out(tmp_path):
    scene = load(three_materials_obj(tmp_path), MeshCache())
    red = scene.objects[1]
    no_ks = replace(scene, objects=(replace(red, material=replace(red.material,
                                                                   ks=(0.0, 0.0, 0.0))),))
    assert not specialisations(api.prepare(no_ks))[0].specular
    no_ka = replace(scene, objects=(replace(red, material=replace(red.material,
                                                                   ka=(0.0, 0.0, 0.0))),))
    assert not specialisations(api.prepare(no_ka))[0].ambient


def test_a_scene_file_object_takes_every_part_by_default(tmp_path):
    mesh = three_materials_obj(tmp_path)
    scene = load(scene_file(tmp_path, f'[[object]]\nmesh = "{mesh.name}"\ntranslate = [0, 1, 0]\n'),
                 MeshCache())
    assert len(scene.objects) == 4
    assert all(obj.translate == (0.0, 1.0, 0.0) for obj in scene.objects)
    assert [obj.material.kd for obj in scene.objects] == [Material().kd, RED_KD, GREEN_KD,
                                                          BLUE_KD]
    assert scene.objects[0].material == Material()  # shadelab's default where none is given
    # a scene file uses the file's Ka as written (the fitted scene uses kd instead)
    assert [obj.material.ka for obj in scene.objects[1:]] == [(0.3, 0.05, 0.05),
                                                             (0.05, 0.3, 0.05), (0.0, 0.0, 0.0)]


def test_a_table_overrides_the_keys_it_gives_for_every_part(tmp_path):
    mesh = three_materials_obj(tmp_path)
    scene = load(scene_file(tmp_path, f'[[object]]\nmesh = "{mesh.name}"\n'
                                      '[object.material]\nks = 0.25\nlighting = "full"\n'),
                 MeshCache())
    floor, red, green, blue = (obj.material for obj in scene.objects)
    assert {m.ks for m in (red, green, blue, floor)} == {(0.25, 0.25, 0.25)}
    assert {m.lighting for m in (red, green, blue, floor)} == {"full"}
    assert (red.kd, green.kd, blue.kd) == (RED_KD, GREEN_KD, BLUE_KD)  # not overridden
    assert (red.shininess, floor.shininess) == (40.0, Material().shininess)
    specs = specialisations(api.prepare(scene))
    assert all(spec.specular and not spec.unlit for spec in specs)  # lighting overridden
    explicit = load(scene_file(tmp_path, f'[[object]]\nmesh = "{mesh.name}"\n'
                                         'material = "file"\n'), MeshCache())
    default = load(scene_file(tmp_path, f'[[object]]\nmesh = "{mesh.name}"\n'), MeshCache())
    assert explicit.objects == default.objects


@pytest.mark.parametrize("parts, expected", [
    ('["green", 4]', [(3,), (4,)]),
    ('[3]', [(3,)]),
    ('"merged"', [(1, 2, 3, 4)]),
])
def test_a_scene_file_picks_parts_by_name_or_number(tmp_path, parts, expected):
    mesh = three_materials_obj(tmp_path)
    scene = load(scene_file(tmp_path, f'[[object]]\nmesh = "{mesh.name}"\nparts = {parts}\n'),
                 MeshCache())
    assert [obj.parts for obj in scene.objects] == expected
    prepared = api.prepare(scene)
    assert [len(obj.mesh.faces) for obj in prepared.objects] == [
        {1: 2, 2: 320, 3: 320, 4: 320}[p[0]] if len(p) == 1 else 962 for p in expected]


def test_merged_parts_of_different_materials_take_the_objects_own(tmp_path):
    mesh = three_materials_obj(tmp_path)
    scene = load(scene_file(tmp_path, f'[[object]]\nmesh = "{mesh.name}"\nparts = "merged"\n'
                                      '[object.material]\nkd = [0.5, 0.4, 0.3]\n'), MeshCache())
    (obj,) = scene.objects
    assert obj.material == replace(Material(), kd=(0.5, 0.4, 0.3))


@pytest.mark.parametrize("parts, message", [
    ('["ceiling"]', "has no part named 'ceiling' (its parts: 'floor', 'red', 'green', 'blue')"),
    ('[9]', "has no part 9 (it has 4 parts)"),
])
def test_an_unknown_part_is_an_error_naming_the_scene_and_the_file(tmp_path, parts, message):
    mesh = three_materials_obj(tmp_path)
    path = scene_file(tmp_path, f'[[object]]\nmesh = "{mesh.name}"\nparts = {parts}\n')
    with pytest.raises(ShadelabError) as caught:
        load(path, MeshCache())
    text = str(caught.value)
    assert text.startswith(f"{path}: [[object]] #1 mesh: {mesh}: ") and text.endswith(message)


def test_a_builtin_is_one_part(tmp_path):
    path = scene_file(tmp_path, '[[object]]\nmesh = "builtin:cube"\nparts = [1]\n')
    assert [obj.parts for obj in load(path, MeshCache()).objects] == [(1,)]
    with pytest.raises(ShadelabError, match="has no part named 'lid'"):
        load(scene_file(tmp_path, '[[object]]\nmesh = "builtin:cube"\nparts = ["lid"]\n'),
             MeshCache())


@pytest.mark.parametrize("value, message", [
    ("[]", "expected \"all\", \"merged\" or a non-empty list"),
    ('"some"', "expected \"all\", \"merged\" or a non-empty list"),
    ("[0]", "must be between 1 and"),
    ('[""]', "a part name must not be empty"),
    ("[1.5]", "expected an integer"),
])
def test_bad_parts_keys_are_errors(tmp_path, value, message):
    path = scene_file(tmp_path, f'[[object]]\nmesh = "builtin:cube"\nparts = {value}\n')
    with pytest.raises(ShadelabError, match="parts") as caught:
        load_scene(path)
    assert message in str(caught.value)


@pytest.mark.parametrize("key, value, message", [
    ("material", '"files"', 'expected a table or "file"'),
    ("two_sided", '"sometimes"', 'expected true, false or "auto"'),
    ("winding", '"inward"', "must be one of outward, file"),
])
def test_bad_object_keys_are_errors(tmp_path, key, value, message):
    path = scene_file(tmp_path, f'[[object]]\nmesh = "builtin:cube"\n{key} = {value}\n')
    with pytest.raises(ShadelabError, match="object") as caught:
        load_scene(path)
    assert message in str(caught.value)


def test_a_bad_lighting_kind_is_an_error(tmp_path):
    path = scene_file(tmp_path, '[[object]]\nmesh = "builtin:cube"\n'
                                '[object.material]\nlighting = "glowing"\n')
    with pytest.raises(ShadelabError, match="lighting: must be one of full, ambient"):
        load_scene(path)


def test_vertex_colours_are_kd_unless_the_scene_gives_kd(tmp_path):
    path, colors = painted_ply(tmp_path)
    fitted = api.prepare(load(path, MeshCache()))
    (obj,) = fitted.objects
    assert obj.vertex_colors and obj.spec.vertex_colors
    assert specialisations(fitted)[0].vertex_colors
    np.testing.assert_allclose(np.sort(obj.mesh.colors, axis=0), np.sort(colors, axis=0))
    given = load(scene_file(tmp_path, f'[[object]]\nmesh = "{path.name}"\n'
                                      '[object.material]\nkd = 0.5\n'), MeshCache())
    assert not given.objects[0].vertex_colors
    assert not specialisations(api.prepare(given))[0].vertex_colors
    other_keys = load(scene_file(tmp_path, f'[[object]]\nmesh = "{path.name}"\n'
                                           '[object.material]\nks = 0.0\n'), MeshCache())
    assert specialisations(api.prepare(other_keys))[0].vertex_colors


def test_resolving_is_idempotent_and_keeps_edits(tmp_path):
    cache = MeshCache()
    scene = load(three_materials_obj(tmp_path), cache)
    assert resolve_parts(scene, cache) is scene
    edited = replace(scene, objects=(replace(scene.objects[1], material=Material()),
                                     *scene.objects[2:]))
    assert prepare_scene(edited, cache).scene.objects[0].material == Material()


def test_more_parts_than_objects_are_drawn_one_object_per_material(tmp_path):
    (tmp_path / "two.mtl").write_text("newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 0 1\n")
    lines, count = ["mtllib two.mtl"], MAX_PART_OBJECTS + 4
    for i in range(count):
        lines += [f"o piece{i}", f"v {i} 0 0", f"v {i + 0.5} 0 0", f"v {i} 1 0",
                  f"usemtl {'ab'[i % 2]}", f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}"]
    path = tmp_path / "many.obj"
    path.write_text("\n".join(lines) + "\n")
    scene = load(path, MeshCache())
    assert [obj.material.kd for obj in scene.objects] == [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
    assert [len(obj.parts) for obj in scene.objects] == [count // 2, count // 2]
    prepared = api.prepare(scene)
    assert any(f"{count} parts: drawn as 2 objects, one per material" in w
               for w in prepared.objects[0].warnings)


def test_a_part_that_cannot_be_drawn_is_left_out_and_said(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\no good\nf 1 2 3\no flat\nf 1 2 4\n")
    path = tmp_path / "one_bad.obj"
    path.write_text(text)
    prepared = api.prepare(load(path, MeshCache()))
    assert [obj.spec.parts for obj in prepared.objects] == [(1,)]
    assert any("1 of 2 parts not drawn (part 2: all 1 triangles have zero area" in w
               for w in prepared.objects[0].warnings)


def test_gltf_materials_end_to_end(tmp_path):
    """Each primitive an object with its mapped material (docs/materials.md: metallic-
    roughness, KHR_materials_unlit, COLOR_0 as kd), and the terms its program compiles."""
    from app.meshes.gltf.materials import displayed, shininess_from_roughness

    scene = load(materials_gltf(tmp_path), MeshCache())
    gold, unlit, painted = scene.objects
    base = displayed([1.0, 0.7, 0.3])
    np.testing.assert_allclose(gold.material.kd, base * 0.5, atol=1e-12)
    np.testing.assert_allclose(gold.material.ks, 0.04 * 0.5 + base * 0.5, atol=1e-12)
    assert gold.material.shininess == pytest.approx(shininess_from_roughness(0.4))
    # glTF has no Ka: the reader's ka = kd + ks (at most 1), kept by the fitted scene too
    mapped_ka = np.minimum(1, base * 0.5 + 0.02 + base * 0.5)
    np.testing.assert_allclose(gold.material.ka, mapped_ka, atol=1e-12)
    in_a_scene = load(scene_file(tmp_path, '[[object]]\nmesh = "materials.gltf"\n'),
                      MeshCache()).objects[0]
    np.testing.assert_allclose(in_a_scene.material.ka, mapped_ka, atol=1e-12)
    assert unlit.material.lighting == "unlit"
    np.testing.assert_allclose(unlit.material.kd, displayed([0.2, 0.4, 0.8]), atol=1e-12)
    assert painted.vertex_colors and not gold.vertex_colors
    prepared = api.prepare(scene)
    gold_spec, unlit_spec, painted_spec = specialisations(prepared)
    assert gold_spec.specular and not gold_spec.unlit and not gold_spec.vertex_colors
    assert unlit_spec.unlit and not (unlit_spec.ambient or unlit_spec.diffuse
                                     or unlit_spec.specular)
    assert painted_spec.vertex_colors and painted_spec.specular
    # COLOR_0 is linear: the part's kd is its sRGB-encoded (displayed) value, times (1 - m)
    positions, _ = builtin_arrays(SPHERE)
    expected = displayed((sphere_colors(positions) ** 2.2).astype(np.float32))
    np.testing.assert_allclose(np.sort(prepared.objects[2].mesh.colors, axis=0),
                               np.sort(expected, axis=0), atol=1e-6)
