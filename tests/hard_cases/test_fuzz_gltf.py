"""Fuzzed glTF documents: materials, COLOR_0 and the structure itself, through the glTF reader.

A valid two-part glTF (tests/meshes/gltf_builder.py) has random JSON put in place of its
material properties, of its COLOR_0 accessor's fields, or of any value anywhere in its
document (structural fuzz: wrong types, huge and negative integers, 1e300, nested arrays).
Each load ends in parts whose materials and colours are finite and in range, or in one
ShadelabError naming the file, on one line: never another exception, never a hang. Budget:
FUZZ_EXAMPLES examples per strategy (SHADELAB_FUZZ_SCALE); about 1 s per 100 here.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.errors import ShadelabError
from app.meshes.files import read_mesh_file
from tests.hard_cases.fuzz import FUZZ_EXAMPLES, hang_alarm, memory_guard
from tests.meshes.gltf_builder import GltfBuilder

SETTINGS = settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70),
                    st.sampled_from([0, 1, -1, 5123, 5126, 2 ** 31, 1e300, -1e300, 0.5, 1.5]),
                    st.floats(allow_nan=False, allow_infinity=False),
                    st.text(max_size=8))
JSON = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=5)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)
MATERIAL_KEYS = ["pbrMetallicRoughness", "baseColorFactor", "metallicFactor",
                 "roughnessFactor", "extensions", "KHR_materials_unlit",
                 "KHR_materials_pbrSpecularGlossiness", "diffuseFactor", "specularFactor",
                 "glossinessFactor", "emissiveFactor", "alphaMode", "name",
                 "baseColorTexture"]


def base_document() -> tuple[dict, bytes]:
    builder = GltfBuilder()
    square = [[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    red = builder.material(name="red", pbrMetallicRoughness={
        "baseColorFactor": [1, 0, 0, 1], "metallicFactor": 0.2, "roughnessFactor": 0.4})
    colors = builder.accessor(np.tile([200, 10, 10, 255], (4, 1)), "uint8", normalized=True)
    builder.node(builder.mesh(builder.primitive(square, [0, 1, 2, 0, 2, 3], material=red,
                                                COLOR_0=colors),
                              builder.primitive(square, [0, 1, 2], mode=5)))
    return builder.document("data.bin"), bytes(builder.blob)


DOCUMENT, BLOB = base_document()


def load(document) -> None:
    """Write and read; assert the property."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.gltf"
        (Path(folder) / "data.bin").write_bytes(BLOB)
        path.write_text(json.dumps(document))
        try:
            with memory_guard(), hang_alarm(20):
                raw = read_mesh_file(str(path))
        except ShadelabError as exc:
            assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc)
            return
    for part in raw.parts:  # (positions are validated after this, by load_mesh)
        material = part.material
        if material is not None:
            values = np.array([*material.ka, *material.kd, *material.ks])
            assert np.isfinite(values).all() and (values >= 0).all() and (values <= 1).all()
            assert 0 <= material.shininess <= 10_000
        if part.colors is not None:
            assert np.isfinite(part.colors).all()
            assert (part.colors >= 0).all() and (part.colors <= 1).all()
            assert part.colors.shape == part.positions.shape


@SETTINGS
@given(st.dictionaries(st.sampled_from(MATERIAL_KEYS), JSON, max_size=5),
       st.dictionaries(st.sampled_from(MATERIAL_KEYS), JSON, max_size=4))
def test_fuzzed_materials_end_in_finite_coefficients_or_a_warning(properties, nested):
    document = json.loads(json.dumps(DOCUMENT))
    material = document["materials"][0]
    material.update(properties)
    for key in ("pbrMetallicRoughness", "extensions"):
        if isinstance(material.get(key), dict):
            material[key].update(nested)
    load(document)


@SETTINGS
@given(st.sampled_from(["componentType", "type", "normalized", "count", "byteOffset",
                        "bufferView", "sparse", "min"]), JSON)
def test_fuzzed_color_0_accessors_end_in_valid_colours_or_one_error(key, value):
    document = json.loads(json.dumps(DOCUMENT))
    accessor = document["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"]
    document["accessors"][accessor][key] = value
    load(document)


def paths(value, prefix=()):
    """Every place in a JSON tree a value can be put."""
    yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from paths(item, (*prefix, index))


PLACES = [place for place in paths(DOCUMENT) if place]


@SETTINGS
@given(st.lists(st.tuples(st.sampled_from(PLACES), JSON), min_size=1, max_size=3))
def test_fuzzed_documents_end_in_parts_or_one_clean_error(replacements):
    document = json.loads(json.dumps(DOCUMENT))
    for place, value in replacements:
        target = document
        try:
            for step in place[:-1]:
                target = target[step]
            target[place[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue  # an earlier replacement removed this place
    load(document)
