"""app/shading.py: the Mode table and what a scene compiles into its programs."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest

from app.scene import Camera, Light, Material, Scene, SceneObject
from app.shading import (
    CLASSIC,
    MODE_NAMES,
    MODES,
    SPECULAR_FORM_IDS,
    SPECULAR_FORMS,
    SPECULAR_MODEL_TABLE,
    SPECULAR_MODELS,
    STAGES,
    TERM_VIEWS,
    Mode,
    Specialisation,
    for_mode,
    specialise,
)
from tests.paths import REPO

POINT = Light(kind="point", position=(1.0, 2.0, 3.0))
SUN = Light(kind="directional", direction=(0.0, 1.0, 0.0))


def scene(*lights, material=None, ambient=(0.2, 0.2, 0.2), **render) -> Scene:
    base = Scene(camera=Camera(eye=(0.0, 0.0, 3.0)),
                 objects=(SceneObject(mesh="builtin:cube", material=material or Material()),),
                 lights=lights, ambient=ambient)
    return replace(base, render=replace(base.render, **render))


@pytest.mark.parametrize("name", MODE_NAMES)
def test_every_mode_names_shaders_that_exist(name):
    mode = MODES[name]
    assert mode.name == name and mode.label and mode.summary
    for stage in ("vert", "frag"):
        assert (REPO / "shaders" / f"{mode.shader}.{stage}").is_file()


@pytest.mark.parametrize("name", MODE_NAMES)
def test_every_mode_has_a_stage_a_plot_colour_and_valid_defines(name):
    mode = MODES[name]
    assert mode.stage in STAGES and re.fullmatch(r"#[0-9a-f]{6}", mode.color)
    fields = Specialisation.__dataclass_fields__
    assert all(field in fields for field, _ in mode.defines)


def test_the_classic_set_is_part_of_the_table():
    assert set(CLASSIC) <= set(MODE_NAMES) and len(CLASSIC) == len(set(CLASSIC))


def test_a_method_that_fixes_specialisation_fields_gets_them(monkeypatch):
    row = Mode("blinn_phong", "Blinn-Phong shading", ("9",), "phong", "fragment", "#9467bd",
               "Phong shading with the Blinn-Phong specular model",
               defines=(("specular_model", "blinn"),))
    monkeypatch.setitem(MODES, row.name, row)
    spec = specialise(scene(POINT))
    assert for_mode(spec, "phong") is spec
    assert for_mode(spec, "blinn_phong") == replace(spec, specular_model="blinn")
    assert for_mode(spec, "blinn_phong").defines()["SPECULAR_MODEL"] == \
        SPECULAR_MODEL_TABLE["blinn"].define


def test_the_specular_model_is_compiled_in():
    for name, model in SPECULAR_MODEL_TABLE.items():
        spec = specialise(scene(POINT, specular_model=name))
        assert spec.specular_model == name and spec.defines()["SPECULAR_MODEL"] == model.define
    assert SPECULAR_MODELS == tuple(SPECULAR_MODEL_TABLE)
    assert len({m.define for m in SPECULAR_MODEL_TABLE.values()}) == len(SPECULAR_MODELS)


def test_mode_names_and_keys_are_unique():
    assert MODE_NAMES == tuple(MODES)
    keys = [key.lower() for mode in MODES.values() for key in mode.keys]
    assert len(keys) == len(set(keys))


def test_light_counts_by_kind_two_sidedness_and_form_are_compiled_in():
    spec = specialise(scene(POINT, POINT, SUN, two_sided=True, specular="naive"))
    assert (spec.point_lights, spec.dir_lights, spec.two_sided) == (2, 1, True)
    defines = spec.defines()
    assert defines["NUM_POINT_LIGHTS"] == 2 and defines["NUM_DIR_LIGHTS"] == 1
    assert defines["TWO_SIDED"] == 1 and defines["SPECULAR_FORM"] == SPECULAR_FORM_IDS["naive"]


@pytest.mark.parametrize(("change", "term"), [
    ({"material": Material(ka=(0.0, 0.0, 0.0))}, "ambient"),
    ({"ambient": (0.0, 0.0, 0.0)}, "ambient"),
    ({"material": Material(kd=(0.0, 0.0, 0.0))}, "diffuse"),
    ({"material": Material(ks=(0.0, 0.0, 0.0))}, "specular"),
])
def test_a_term_zero_for_the_whole_scene_is_compiled_out(change, term):
    full = specialise(scene(POINT))
    assert full.ambient and full.diffuse and full.specular
    spec = specialise(scene(POINT, **change))
    assert getattr(spec, term) is False
    assert spec.defines()[f"TERM_{term.upper()}"] == 0


def test_a_light_without_specular_intensity_compiles_the_specular_term_out():
    assert not specialise(scene(replace(POINT, specular=(0.0, 0.0, 0.0)))).specular
    assert not specialise(scene()).diffuse  # no light at all: only ambient can be non-zero


@pytest.mark.parametrize("view", TERM_VIEWS)
def test_term_views_show_only_their_terms(view):
    spec = specialise(scene(POINT), term_view=view)
    assert (int(spec.ambient), int(spec.diffuse), int(spec.specular)) == TERM_VIEWS[view]


def test_normals_as_colour_is_a_define_and_specialisations_are_cache_keys():
    spec = specialise(scene(POINT), show_normals=True)
    assert spec.defines()["SHOW_NORMALS"] == 1
    assert specialise(scene(POINT), show_normals=True) == spec
    assert len({spec, specialise(scene(POINT))}) == 2  # hashable, and they differ


def test_each_specular_form_has_its_own_define_value():
    assert SPECULAR_FORMS == tuple(SPECULAR_FORM_IDS)
    values = [Specialisation(specular_form=form).defines()["SPECULAR_FORM"]
              for form in SPECULAR_FORMS]
    assert values == list(SPECULAR_FORM_IDS.values()) and len(set(values)) == len(values)


def prepared_like(material, vertex_colors=False, two_sided=False):
    """What specialise_object reads of a prepared object."""
    from types import SimpleNamespace

    return SimpleNamespace(spec=SceneObject(mesh="builtin:cube", material=material),
                           vertex_colors=vertex_colors, two_sided=two_sided)


@pytest.mark.parametrize(("lighting", "terms", "unlit"), [
    ("full", (True, True, True), False),
    ("ambient+diffuse", (True, True, False), False),
    ("unlit", (False, False, False), True),
])
def test_each_object_compiles_the_terms_its_lighting_kind_has(lighting, terms, unlit):
    from app.shading import specialise_object

    spec = specialise_object(scene(POINT), prepared_like(Material(lighting=lighting)))
    assert (spec.ambient, spec.diffuse, spec.specular, spec.unlit) == (*terms, unlit)
    assert spec.defines()["UNLIT"] == int(unlit)


def test_an_unlit_object_shows_in_the_full_term_view_only_and_normals_win():
    from app.shading import specialise_object

    obj = prepared_like(Material(lighting="unlit"), vertex_colors=True)
    assert specialise_object(scene(POINT), obj).vertex_colors
    for view in TERM_VIEWS:
        spec = specialise_object(scene(POINT), obj, term_view=view)
        assert spec.unlit == (view == "full") and not (spec.ambient or spec.diffuse)
    normals = specialise_object(scene(POINT), obj, show_normals=True)
    assert normals.show_normals and not normals.unlit and not normals.vertex_colors


def test_vertex_colours_and_two_sidedness_are_the_objects_own():
    from app.shading import specialise_object

    black = Material(kd=(0.0, 0.0, 0.0))
    coloured = specialise_object(scene(POINT), prepared_like(black, vertex_colors=True))
    assert coloured.vertex_colors and coloured.diffuse  # kd is the colours, not the material's
    plain = specialise_object(scene(POINT), prepared_like(black))
    assert not plain.vertex_colors and not plain.diffuse
    assert specialise_object(scene(POINT), prepared_like(Material(), two_sided=True)).two_sided
    assert specialise_object(scene(POINT, two_sided=True), prepared_like(Material())).two_sided
    assert not specialise_object(scene(POINT), prepared_like(Material())).two_sided
