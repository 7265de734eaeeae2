"""`shadelab info` through the CLI, as a user runs it: reports, JSON, bad input, imports."""

from __future__ import annotations

import json

import pytest

from tests.cli_util import assert_clean_error, loaded_from, modules_loaded_by, run_cli
from tests.paths import SHARED_MESHES


def test_info_on_a_builtin_reports_the_preparation():
    result = run_cli("info", "builtin:cube?size=2")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    text = result.stdout
    assert "12 triangles, 8 vertices" in text
    assert "16 vertices added -> 24 vertices" in text
    assert "layout              24 vertices: 1.0000 x max(V, F) = 24; triangle soup 3F = 36" \
        in text
    assert "(-1, -1, -1) .. (1, 1, 1)" in text
    assert "watertight          yes" in text


def test_info_json_is_one_object_with_every_statistic():
    result = run_cli("info", "builtin:icosphere?subdivisions=2", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["kind"] == "mesh" and len(report["objects"]) == 1
    stats = report["objects"][0]
    assert stats["file_faces"] == stats["faces"] == 320
    assert stats["file_vertices"] == stats["welded_vertices"] == stats["vertices"] == 162
    assert stats["normal_source"] == "angle" and stats["crease_splits"] == 0
    assert stats["layout_minimum"] == 320 and stats["layout_soup"] == 960
    assert 320 <= stats["layout_vertices"] <= 960
    assert stats["watertight"] is True and stats["warnings"] == []
    assert stats["bounds_max"] == pytest.approx([1, 1, 1], abs=1e-12)


def test_info_on_a_shared_file_reports_dropped_faces_and_warnings():
    if not SHARED_MESHES.is_dir():
        pytest.skip(f"{SHARED_MESHES} is absent")
    result = run_cli("info", SHARED_MESHES / "Spider_binary.stl", "--json")
    assert result.returncode == 0, result.stderr
    stats = json.loads(result.stdout)["objects"][0]
    assert (stats["file_faces"], stats["dropped_faces"], stats["faces"]) == (1368, 56, 1312)
    assert stats["welded_vertices"] == 722 and stats["watertight"] is False
    assert stats["warnings"] == ["dropped 56 zero-area triangles of 1368"]



def test_info_says_a_watertight_mesh_wound_both_ways_is_not_closed(tmp_path):
    """A cube with one triangle flipped: every edge has two faces (watertight), but no
    inside can be told, so it is lit two-sided like an open mesh, and info says why."""
    from app.meshes.builtins import builtin_arrays

    positions, faces = builtin_arrays("builtin:cube")
    faces = faces.copy()
    faces[0] = faces[0][::-1]
    lines = ["OFF", f"{len(positions)} {len(faces)} 0"]
    lines += [" ".join(f"{c:.9g}" for c in p) for p in positions]
    lines += ["3 " + " ".join(str(int(i)) for i in f) for f in faces]
    path = tmp_path / "flipped.off"
    path.write_text("\n".join(lines) + "\n")
    result = run_cli("info", path)
    assert result.returncode == 0, result.stderr
    assert ("winding             watertight, inconsistently wound (not closed): lit on both "
            "sides") in result.stdout
    stats = json.loads(run_cli("info", path, "--json").stdout)["objects"][0]
    assert stats["watertight"] is True and stats["closed"] is False

def test_info_on_a_scene_reports_each_object_with_its_own_settings(tmp_path):
    scene = tmp_path / "two.toml"
    scene.write_text('[camera]\neye = [0, 0, 5]\n'
                     '[[object]]\nmesh = "builtin:cube"\ncrease_angle = 180\n'
                     '[[object]]\nmesh = "builtin:cube"\nnormals = "uniform"\n')
    result = run_cli("info", scene, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["kind"] == "scene"
    first, second = report["objects"]
    assert (first["vertices"], first["crease_angle"]) == (8, 180.0)
    assert (second["vertices"], second["normal_source"]) == (24, "uniform")
    text = run_cli("info", scene).stdout
    assert text.startswith(f"scene {scene}: 2 objects")


def test_info_imports_no_gl_window_or_plotting_module():
    modules = modules_loaded_by("import argparse\nfrom app.info import info_main\n"
                                "info_main(argparse.Namespace(path='builtin:torus', json=True))")
    assert not loaded_from(modules, "moderngl", "moderngl_window", "pyglet", "matplotlib",
                           "imgui_bundle")
    assert "app.layout" in modules  # the check sees real imports


@pytest.mark.parametrize("make, fragment", [
    (lambda tmp: tmp / "missing.obj", "no such file"),
    (lambda tmp: tmp, "is a directory"),
    (lambda tmp: _written(tmp / "corrupt.stl", bytes(range(256)) * 3), "binary STL header"),
    (lambda tmp: _written(tmp / "corrupt.ply", b"ply\nformat ascii 1.0\n\x00\xff"),
     "not a PLY file"),
    (lambda tmp: "builtin:dodecahedron", "unknown builtin 'dodecahedron'"),
    (lambda tmp: "builtin:torus?minor=-2", "minor must be > 0"),
    (lambda tmp: "builtin:torus?knots=3", "torus has no parameter 'knots'"),
])
def test_bad_input_is_one_clear_line_naming_the_file(tmp_path, make, fragment):
    target = make(tmp_path)
    result = run_cli("info", target)
    assert_clean_error(result, str(target), fragment)
    assert result.stdout == ""


def _written(path, data: bytes):
    path.write_bytes(data)
    return path
