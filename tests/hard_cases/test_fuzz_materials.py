"""Fuzzed MTL libraries and vertex colours: an OBJ with them loads with sane materials and
warnings, or fails with one clean error; a malformed library never fails the mesh.

Strategies: MTL text built from real and unknown keywords with values that are fine, out of
range, NaN, infinite, not numbers, missing or too many; byte-level corruption of a valid
library; OBJ vertex colours of every range. Each example loads the OBJ (the reader and the
validation every load ends in); a sample renders through `shadelab render` in process.
Budget: FUZZ_EXAMPLES hypothesis examples per strategy (SHADELAB_FUZZ_SCALE).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from app.errors import ShadelabError
from app.limits import MAX_INTENSITY, MAX_SHININESS
from app.meshes import load_mesh
from app.meshes.files import read_mesh_file
from app.meshes.parts import LIGHTING_KINDS
from tests.hard_cases.fuzz import (
    check,
    hypothesis_settings,
    memory_guard,
    prepare_output,
    render_args,
    run_in_process,
)

pytestmark = pytest.mark.gl

SETTINGS = hypothesis_settings()
KEYS = ["newmtl", "Ka", "Kd", "Ks", "Ns", "illum", "Ke", "d", "Tr", "Ni", "map_Kd", "bsdf",
        "kd", "NS", "#", ""]
VALUES = ["0", "1", "0.5", "-1", "255", "1e6", "1e7", "nan", "-inf", "1e400", "x", "1,5",
          "spectral", "xyz", "0x10", "1_0", "", "a b", "\t", "3.", "-0", "2", "10", "11"]
OBJ = ("mtllib lib.mtl\nv 0 0 0{c0}\nv 1 0 0{c1}\nv 0 1 0{c2}\nv 0 0 1{c3}\n"
       "usemtl {m0}\nf 1 2 3\nusemtl {m1}\nf 1 2 4\nf 1 3 4\n")
NAMES = ["a", "b", "c", "missing", ""]


@st.composite
def libraries(draw):
    lines = []
    for _ in range(draw(st.integers(0, 14))):
        key = draw(st.sampled_from(KEYS))
        values = draw(st.lists(st.sampled_from(VALUES), max_size=5))
        if key == "newmtl":
            values = [draw(st.sampled_from(NAMES))]
        lines.append(" ".join([key, *values]))
    text = draw(st.sampled_from(["\n", "\r\n"])).join(lines)
    data = text.encode()
    if data and draw(st.booleans()):  # byte-level damage too
        damaged = bytearray(data)
        for _ in range(draw(st.integers(1, 4))):
            damaged[draw(st.integers(0, len(damaged) - 1))] = draw(st.integers(0, 255))
        data = bytes(damaged)
    return data


COLOURS = ["", " 1 0 0", " 0.5 0.5 0.5", " 255 128 0", " nan 0 0", " -1 0 0", " 300 0 0",
           " 1 0", " 0 0 0 1", " inf 1 1"]


@st.composite
def objs(draw):
    colours = {f"c{i}": draw(st.sampled_from(COLOURS)) for i in range(4)}
    names = {f"m{i}": draw(st.sampled_from(NAMES[:4])) for i in range(2)}
    return OBJ.format(**colours, **names).encode()


def assert_sane(raw) -> None:
    for part in raw.parts:
        material = part.material
        if material is not None:
            for rgb in (material.ka, material.kd, material.ks):
                assert len(rgb) == 3 and all(0.0 <= v <= MAX_INTENSITY for v in rgb), material
            assert 0.0 <= material.shininess <= MAX_SHININESS and \
                math.isfinite(material.shininess)
            assert material.lighting in LIGHTING_KINDS
        if part.colors is not None:
            assert part.colors.shape == (len(part.positions), 3)
            assert np.isfinite(part.colors).all()
            assert (part.colors >= 0).all() and (part.colors <= 1).all()
    assert all("\n" not in w for w in raw.warnings)


@SETTINGS
@given(libraries(), objs())
def test_fuzzed_materials_and_colours_load_sanely_or_fail_cleanly(library, obj):
    with tempfile.TemporaryDirectory() as folder, memory_guard():
        (Path(folder) / "lib.mtl").write_bytes(library)
        path = Path(folder) / "m.obj"
        path.write_bytes(obj)
        try:
            raw = read_mesh_file(str(path))
        except ShadelabError as exc:
            # only the OBJ's own vertex lines can be malformed here ("v 0 0 0 1 0" is 5
            # numbers: fine; the library never fails the mesh)
            assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc)
            assert "lib.mtl" not in str(exc), exc
            event("refused")
            return
        assert_sane(raw)
        load_mesh(str(path))
        event("loaded")


@pytest.mark.parametrize("seed", range(3))
def test_a_sample_renders_through_the_cli(tmp_path, seed):
    rng = np.random.default_rng(seed)
    library = "\n".join(f"{rng.choice(KEYS)} {' '.join(rng.choice(VALUES, 3))}"
                        for _ in range(12))
    (tmp_path / "lib.mtl").write_text("newmtl a\n" + library + "\n")
    path = tmp_path / "m.obj"
    path.write_text(OBJ.format(c0=" 1 0 0", c1=" 255 0 0", c2=" nan 0 0", c3="", m0="a",
                               m1="missing"))
    with memory_guard():
        out = prepare_output(tmp_path / "out")
        assert check(run_in_process(render_args(path, out)), out, library)
