"""Hostile scene files: numbers beyond float range, nesting thousands deep, odd mesh paths, and
a structural fuzz of scene documents (nesting, huge integers, odd paths).

Every case runs under a hang alarm and an address-space cap. The fuzz runs
FUZZ_EXAMPLES // 4 examples (25 by default); SHADELAB_FUZZ_SCALE multiplies them, as for the
other fuzz tests (docs/numerics.md).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from app.limits import MAX_SCENE_BYTES
from tests.hard_cases.fuzz import FUZZ_EXAMPLES, check, prepare_output, render_args, run_in_process
from tests.hard_cases.scene_documents import BASE, toml_text, write_scene
from tests.reliability.bounded import assert_clean_error, bounded, in_process

pytestmark = pytest.mark.gl

HUGE = "1" + "0" * 400  # an integer far beyond float range (about 1e400)
SCENE_HEAD = '[camera]\neye = [0.0, 0.0, 3.0]\n[[object]]\nmesh = "builtin:cube"\n'


def scene_with(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def render(scene: Path, tmp_path: Path):
    return in_process("render", scene, "-o", tmp_path / "out.png", "--size", "16x16")


@pytest.mark.parametrize("table, key", [
    ("camera", "fov_y"), ("camera", "near"), ("render", "background"), ("ambient", "intensity"),
    ("object.material", "ka"), ("object.material", "shininess"), ("object", "scale"),
    ("object", "rotate"), ("object", "crease_angle"),
])
def test_integers_beyond_float_range_are_refused_naming_the_key(tmp_path, table, key):
    vector = key in ("background", "intensity", "ka", "rotate")
    value = f"[{HUGE}, 0, 0]" if vector else HUGE
    body = {"camera": "[camera]\neye = [0.0, 0.0, 3.0]\n",
            "object": '[[object]]\nmesh = "builtin:cube"\n'}
    text = body["camera"] + (f"{key} = {value}\n" if table == "camera" else "")
    if table in ("render", "ambient"):
        text += f"[{table}]\n{key} = {value}\n"
    text += body["object"]
    if table == "object":
        text += f"{key} = {value}\n"
    if table == "object.material":
        text += f"[object.material]\n{key} = {value}\n"
    line = assert_clean_error(render(scene_with(tmp_path, text), tmp_path), "scene.toml", key)
    assert "401 digits" in line or "must be" in line


def test_an_integer_of_thousands_of_digits_is_a_toml_value_error(tmp_path):
    text = SCENE_HEAD.replace("3.0]", "3.0]\nfov_y = 1" + "0" * 5000)
    assert_clean_error(render(scene_with(tmp_path, text), tmp_path), "scene.toml",
                       "4300 digits")


@pytest.mark.parametrize("depth", [5_000, 20_000])
@pytest.mark.parametrize("shape", ["array", "inline table"])
def test_nesting_thousands_deep_is_refused_quickly(tmp_path, depth, shape):
    if shape == "array":
        value = "[" * depth + "]" * depth
    else:
        value = "{a = " * depth + "1" + "}" * depth
    scene = scene_with(tmp_path, SCENE_HEAD + f"[render]\nextra = {value}\n")
    result = in_process("render", scene, "-o", tmp_path / "out.png", seconds=20)
    assert_clean_error(result, "scene.toml", "nested too deeply")
    assert result.seconds < 10


def test_a_scene_over_its_size_limit_is_refused_before_parsing(tmp_path):
    scene = scene_with(tmp_path, SCENE_HEAD + "#" * MAX_SCENE_BYTES + "\n")
    assert_clean_error(render(scene, tmp_path), "scene.toml", "over the input limit of 1.0 MB")


@pytest.mark.parametrize("mesh, message", [
    ("~nosuchuser/x.obj", "no user named 'nosuchuser'"),
    ("m" * 300 + ".obj", "too long for the file system"),
    ("pipe.obj", "named pipe (FIFO)"),
    ("loop.obj", "symbolic link loop"),
    ("/dev/zero", "character device"),
    ("folder", "is a directory"),
    ("tiny\\u0000.obj", "NUL character"),  # a TOML escape: the path holds a NUL
])
def test_odd_mesh_paths_in_a_scene_name_the_scene_and_the_object(tmp_path, mesh, message):
    os.mkfifo(tmp_path / "pipe.obj")
    (tmp_path / "loop.obj").symlink_to("loop.obj")
    (tmp_path / "folder").mkdir()
    text = SCENE_HEAD.replace('"builtin:cube"', f'"{mesh}"')
    line = assert_clean_error(render(scene_with(tmp_path, text), tmp_path), "scene.toml",
                              "[[object]] #1 mesh", message)
    assert line.count("scene.toml") == 1


# ----------------------------------------------------------------------------- the fuzz

def nested(draw_depth: int, kind: str) -> str:
    if kind == "array":
        return "[" * draw_depth + "1" + "]" * draw_depth
    return "{x = " * draw_depth + "1" + "}" * draw_depth


ODD_PATHS = ["~nosuchuser/x.obj", "~/nothere.obj", "m" * 300 + ".obj", "pipe.obj", "loop.obj",
             "/dev/zero", "/dev/null", "folder", "tiny.obj/inner.obj", "/proc/self/status",
             "dangling.obj", "tiny.obj\\u0000x", "tiny.obj", "../" * 200 + "x.obj"]
NUMBERS = [HUGE, "-" + HUGE, "1" + "0" * 308, "1e309", "-1e309", "9" * 4300, "0x" + "f" * 300,
           "1_000_000_000_000_000_000", "nan", "inf", "-0.0"]


@st.composite
def structural_documents(draw):
    """The base scene with one to three structural mutations of its TOML text."""
    lines = toml_text(BASE).splitlines()
    for _ in range(draw(st.integers(1, 3))):
        mutation = draw(st.sampled_from(["nest", "number", "path", "table", "repeat"]))
        if mutation == "nest":
            depth = draw(st.sampled_from([2, 3, 50, 400, 1_000, 5_000, 20_000]))
            key = draw(st.sampled_from(["camera", "render", "light", "object", "extra"]))
            lines.append(f'"{key}" = {nested(depth, draw(st.sampled_from(["array", "t"])))}')
        elif mutation == "number":
            at = draw(st.integers(0, len(lines) - 1))
            lines[at] = lines[at].replace("0.0", draw(st.sampled_from(NUMBERS)), 1)
        elif mutation == "path":
            mesh = draw(st.sampled_from(ODD_PATHS))  # TOML basic-string text (\u0000: NUL)
            lines = [line.replace("builtin:icosphere?subdivisions=2", mesh) for line in lines]
        elif mutation == "table":
            header = draw(st.sampled_from(["[camera]", "[[object]]", "[[light]]", "[render.x]",
                                           "[object.material]", "[[camera]]"]))
            lines.insert(draw(st.integers(0, len(lines))), header)
        else:
            lines = lines + lines[:draw(st.integers(1, len(lines)))]
    return "\n".join(lines).encode("utf-8", "surrogatepass")


def odd_files(folder: Path) -> None:
    os.mkfifo(folder / "pipe.obj")
    (folder / "loop.obj").symlink_to("loop.obj")
    (folder / "dangling.obj").symlink_to("gone.obj")
    (folder / "folder").mkdir()


@settings(max_examples=max(1, FUZZ_EXAMPLES // 4), deadline=None, derandomize=True,
          database=None, suppress_health_check=[HealthCheck.too_slow,
                                                HealthCheck.data_too_large])
@given(structural_documents())
def test_structurally_fuzzed_scenes_render_or_fail_cleanly(data):
    with tempfile.TemporaryDirectory() as folder, bounded():
        scene = write_scene(Path(folder), data)
        odd_files(Path(folder))
        out = prepare_output(Path(folder) / "out")
        rendered = check(run_in_process(render_args(scene, out)), out,
                         data.decode("utf-8", "replace")[:300])
        event("rendered" if rendered else "refused")  # --hypothesis-show-statistics
