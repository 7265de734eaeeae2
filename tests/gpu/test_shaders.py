"""GLSL assembly (app/gpu/shaders.py): #define injection after #version, #include once,
#line numbers that map driver messages back to file lines, and the program cache."""

from __future__ import annotations

import pytest

from app.errors import ShaderError
from app.gpu.shaders import LINE_BASE, ProgramCache, ShaderSource, assemble
from app.shading import Specialisation
from tests.paths import REPO


def write(folder, name, text):
    (folder / name).write_text(text)


def test_defines_follow_version_sorted_and_includes_expand_once(tmp_path):
    write(tmp_path, "a.vert",
          '#version 330 core\n#include "b.glsl"\n#include "b.glsl"\nvoid main() {}\n')
    write(tmp_path, "b.glsl", '#include "c.glsl"\nfloat b;\n')
    write(tmp_path, "c.glsl", "float c;\n")
    source = assemble("a.vert", {"ZETA": 0, "ALPHA": 2}, tmp_path)
    lines = source.text.splitlines()
    assert lines[:3] == ["#version 330 core", "#define ALPHA 2", "#define ZETA 0"]
    assert source.files == ("a.vert", "b.glsl", "c.glsl")
    assert source.text.count("float b;") == 1 and source.text.count("float c;") == 1
    # each file's lines are numbered k·LINE_BASE + n: b.glsl (file 1) from its line 1, back in
    # a.vert at line 3 after the first include
    assert f"#line {1 * LINE_BASE + 1}" in lines and f"#line {0 * LINE_BASE + 3}" in lines
    assert lines[lines.index("float c;") - 1] == f"#line {2 * LINE_BASE + 1}"


def test_driver_locations_are_rewritten_as_file_and_line():
    source = ShaderSource("", ("phong.frag", "lighting.glsl", "common.glsl"))
    mesa = f"0:{LINE_BASE + 57}(12): error: no function with name 'dott'"
    nvidia = f"0({2 * LINE_BASE + 9}) : error C1008: undefined variable"
    assert source.locate(mesa) == "lighting.glsl:57:12: error: no function with name 'dott'"
    assert source.locate(nvidia) == "common.glsl:9 : error C1008: undefined variable"


def test_a_file_without_version_first_is_refused(tmp_path):
    write(tmp_path, "x.vert", "void main() {}\n")
    with pytest.raises(ShaderError, match="#version"):
        assemble("x.vert", {}, tmp_path)


def test_programs_are_cached_by_shader_pair_and_defines(egl_ctx):
    cache = ProgramCache(egl_ctx)
    defines = Specialisation(point_lights=1).defines()
    first = cache.get("phong.vert", "phong.frag", defines)
    assert cache.get("phong.vert", "phong.frag", dict(reversed(defines.items()))) is first
    assert cache.get("phong.vert", "phong.frag", {**defines, "TWO_SIDED": 1}) is not first
    assert len(cache) == 2
    cache.release()


def test_a_broken_shader_is_a_clean_error_naming_file_and_line(tmp_path, egl_ctx):
    for source in (REPO / "shaders").iterdir():
        (tmp_path / source.name).write_text(source.read_text())
    lighting = (tmp_path / "lighting.glsl").read_text().splitlines()
    line = next(i for i, text in enumerate(lighting) if "float ln = dot(L, N);" in text)
    lighting[line] = lighting[line].replace("dot(L, N)", "dot(L, N, oops)")
    (tmp_path / "lighting.glsl").write_text("\n".join(lighting) + "\n")
    with pytest.raises(ShaderError) as info:
        ProgramCache(egl_ctx, tmp_path).get("phong.vert", "phong.frag",
                                            Specialisation(point_lights=1).defines())
    assert f"lighting.glsl:{line + 1}" in str(info.value)
    egl_ctx.error  # noqa: B018 - a failed compile may leave a GL error; clear it
