"""Scene files (app/scene_file.py): every key validated (type, range, unknown keys); bad ones
fail cleanly; a key left out takes its dataclass field's default."""

from __future__ import annotations

import dataclasses
import math

import pytest

from app import scene as scene_classes
from app.errors import ShadelabError
from app.resources import scenes_dir
from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject
from app.scene_file import load_scene, parse_scene
from app.shading import MODE_NAMES, SPECULAR_MODELS
from tests.cli_util import assert_clean_error, run_cli

GOOD = """
[camera]
eye = [0, 1, 4]
target = [0, 0, 0]
fov_y = 40

[render]
size = [64, 48]
mode = "gouraud"

[ambient]
intensity = [0.2, 0.2, 0.2]

[[light]]
kind = "point"
position = [2, 3, 4]

[[light]]
kind = "directional"
direction = [0, 2, 0]
diffuse = 0.5

[[object]]
mesh = "mesh.obj"
scale = 2
crease_angle = 45
[object.material]
ks = [0.1, 0.2, 0.3]
shininess = 12
"""


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_good_scene_loads_with_defaults_and_paths_relative_to_the_file(tmp_path):
    scene = load_scene(write(tmp_path, GOOD))
    assert scene.render.size == (64, 48) and scene.render.mode == "gouraud"
    assert scene.objects[0].mesh == str(tmp_path / "mesh.obj")
    assert scene.objects[0].scale == (2.0, 2.0, 2.0)
    assert scene.lights[1].direction == (0.0, 1.0, 0.0)  # normalised
    assert scene.lights[1].diffuse == (0.5, 0.5, 0.5)
    assert scene.objects[0].material.shininess == 12.0
    assert scene.objects[0].normals == "file" and scene.render.two_sided is False


@pytest.mark.parametrize("path", sorted(scenes_dir().rglob("*.toml")),
                         ids=lambda p: str(p.relative_to(scenes_dir())))
def test_bundled_scenes_load(path):
    scene = load_scene(path)
    assert scene.objects


BAD = [
    ("[camera\neye = [0, 0, 1]", "TOML syntax error"),
    (GOOD.replace("fov_y = 40", "fov_y = 40\nzoom = 2"), "unknown key 'zoom'"),
    (GOOD.replace("[ambient]", "[ambiant]"), "unknown table or key 'ambiant'"),
    (GOOD.replace('mode = "gouraud"', 'mode = "sepia"'), "[render] mode: must be one of"),
    (GOOD.replace('mode = "gouraud"', 'specular_model = "cook"'),
     "[render] specular_model: must be one of " + ", ".join(SPECULAR_MODELS)),
    (GOOD.replace("eye = [0, 1, 4]", 'eye = "here"'), "[camera] eye: expected a list of 3"),
    (GOOD.replace("eye = [0, 1, 4]", "eye = [0, 1]"), "[camera] eye: expected a list of 3"),
    (GOOD.replace("eye = [0, 1, 4]", "eye = [0, true, 4]"), "eye[1]: expected a number"),
    (GOOD.replace("fov_y = 40", "fov_y = 180"), "fov_y: must be in (0, 180)"),
    (GOOD.replace("fov_y = 40", "fov_y = 0"), "fov_y: must be in (0, 180)"),
    (GOOD.replace("fov_y = 40", "fov_y = nan"), "fov_y: must be a finite number"),
    (GOOD.replace("fov_y = 40", "fov_y = inf"), "fov_y: must be a finite number"),
    (GOOD.replace("size = [64, 48]", "size = [0, 48]"), "size[0]: must be between 1"),
    (GOOD.replace("size = [64, 48]", "size = [-5, 48]"), "size[0]: must be between 1"),
    (GOOD.replace("size = [64, 48]", "size = [64.5, 48]"), "size[0]: expected an integer"),
    (GOOD.replace("ks = [0.1, 0.2, 0.3]", "ks = [-0.1, 0.2, 0.3]"), "ks[0]: must be in [0,"),
    (GOOD.replace("shininess = 12", "shininess = -1"), "shininess: must be in [0,"),
    (GOOD.replace("shininess = 12", 'shininess = "high"'), "shininess: expected a number"),
    (GOOD.replace("eye = [0, 1, 4]", "eye = [0, 0, 0]"), "eye and target are the same point"),
    (GOOD.replace("eye = [0, 1, 4]", "eye = [0, 5, 0]"), "up is parallel to the view"),
    (GOOD.replace('kind = "point"', 'kind = "spot"'), "kind: must be one of point"),
    (GOOD.replace("position = [2, 3, 4]", ""), "[[light]] #1 position: missing required key"),
    (GOOD.replace("direction = [0, 2, 0]", "direction = [0, 0, 0]"), "must not be the zero"),
    (GOOD.replace('mesh = "mesh.obj"', "mesh = 3"), "mesh: expected a path"),
    (GOOD.replace("scale = 2", "scale = 0"), "scale: components must be non-zero"),
    (GOOD.replace("crease_angle = 45", "crease_angle = 200"), "crease_angle: must be in [0,"),
    (GOOD.replace('[[object]]\nmesh = "mesh.obj"', "[[object]]"), "mesh: missing required key"),
    (GOOD.replace("eye = [0, 1, 4]", "eye = [0, 1e300, 4]"), "eye[1]: must be in"),
    ("[render]\nsize = [4, 4]", "missing [camera] table"),
    (GOOD.split("[[object]]")[0], "a scene needs at least one object"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m for _, m in BAD])
def test_bad_scenes_raise_one_clear_error_naming_file_and_key(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ShadelabError) as info:
        load_scene(path)
    assert message in str(info.value)
    assert str(info.value).startswith(f"{path}: ")


@pytest.mark.parametrize("text,message", BAD[::4], ids=[m for _, m in BAD[::4]])
def test_bad_scenes_through_the_cli(tmp_path, text, message):
    path = write(tmp_path, text)
    result = run_cli("render", path, "-o", tmp_path / "out.png")
    assert_clean_error(result, str(path), message)
    assert not (tmp_path / "out.png").exists()


def test_missing_scene_file_and_not_utf8(tmp_path):
    assert_clean_error(run_cli("render", tmp_path / "nope.toml", "-o", tmp_path / "o.png"),
                       "nope.toml", "no such file")
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"[camera]\neye = [0, 0, 1] # caf\xe9\n")
    assert_clean_error(run_cli("render", bad, "-o", tmp_path / "o.png"), "not UTF-8")


def test_parse_scene_rejects_non_table_sections():
    with pytest.raises(ShadelabError, match=r"\[camera\]: expected a table"):
        parse_scene({"camera": 3, "object": [{"mesh": "builtin:cube"}]})
    with pytest.raises(ShadelabError, match="light: expected an array"):
        parse_scene({"camera": {"eye": [0, 0, 1]}, "light": 1, "object": [{"mesh": "x"}]})
    assert math.isclose(parse_scene({"camera": {"eye": [0, 0, 1]},
                                     "object": [{"mesh": "builtin:cube"}]}).camera.fov_y, 45)


def test_a_bad_mesh_in_a_scene_names_the_scene_file_and_the_object(tmp_path):
    text = GOOD.replace('mesh = "mesh.obj"', 'mesh = "builtin:icosphere?subdivisions=99"')
    path = write(tmp_path, text)
    line = assert_clean_error(run_cli("render", path, "-o", tmp_path / "o.png"), str(path),
                              "[[object]] #1 mesh", "subdivisions must be in 0..8")
    assert line.count("builtin:icosphere?subdivisions=99") == 1
    missing = write(tmp_path, GOOD, "missing.toml")  # mesh.obj does not exist beside it
    assert_clean_error(run_cli("render", missing, "-o", tmp_path / "o.png"), str(missing),
                       str(tmp_path / "mesh.obj"))


def test_the_mesh_cache_keeps_at_most_its_limit_most_recent_first():
    from app.prepared import MeshCache

    cache = MeshCache(limit=2)
    for sections in (3, 4, 5, 4):
        cache.mesh_and_layouts(f"builtin:cone?sections={sections}", "file", 30.0)
    assert [key[0] for key in cache.laid_out] == ["builtin:cone?sections=5",
                                                 "builtin:cone?sections=4"]
    assert sorted(cache.loaded) == ["builtin:cone?sections=4", "builtin:cone?sections=5"]


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("model", SPECULAR_MODELS)
def test_every_method_and_specular_model_of_the_tables_is_accepted(mode, model):
    scene = parse_scene({**MINIMAL, "render": {"mode": mode, "specular_model": model}})
    assert (scene.render.mode, scene.render.specular_model) == (mode, model)


MINIMAL = {"camera": {"eye": [0, 1, 4]}, "light": [{"kind": "point", "position": [1, 2, 3]}],
           "object": [{"mesh": "builtin:cube"}]}


def test_keys_left_out_take_the_dataclass_defaults():
    scene = parse_scene(MINIMAL)
    assert scene == Scene(camera=Camera(eye=(0.0, 1.0, 4.0)),
                          objects=(SceneObject(mesh="builtin:cube"),),
                          lights=(Light(kind="point", position=(1.0, 2.0, 3.0)),))
    assert scene.render == RenderSettings() and scene.objects[0].material == Material()


@pytest.mark.parametrize(("cls", "name", "value", "read"), [
    ("Camera", "fov_y", 33.0, lambda s: s.camera.fov_y),
    ("Material", "shininess", 77.0, lambda s: s.objects[0].material.shininess),
    ("SceneObject", "crease_angle", 12.0, lambda s: s.objects[0].crease_angle),
    ("Light", "diffuse", (0.25, 0.5, 0.75), lambda s: s.lights[0].diffuse),
    ("Scene", "ambient", (0.3, 0.3, 0.3), lambda s: s.ambient),
    ("RenderSettings", "size", (320, 200), lambda s: s.render.size),
])
def test_the_reader_repeats_no_default_of_its_own(monkeypatch, cls, name, value, read):
    """Changing a dataclass field's default changes what a file without the key reads."""
    field = getattr(scene_classes, cls).__dataclass_fields__[name]
    if field.default_factory is not dataclasses.MISSING:
        monkeypatch.setattr(field, "default_factory", lambda: value)
    else:
        monkeypatch.setattr(field, "default", value)
    assert read(parse_scene(MINIMAL)) == value
