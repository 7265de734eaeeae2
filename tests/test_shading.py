"""app/shading.py: the Mode table and what a scene compiles into its programs."""

from __future__ import annotations

from dataclasses import replace

import pytest

from app.scene import Camera, Light, Material, Scene, SceneObject
from app.shading import (
    MODE_NAMES,
    MODES,
    SPECULAR_FORM_IDS,
    SPECULAR_FORMS,
    TERM_VIEWS,
    Specialisation,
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
