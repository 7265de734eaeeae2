"""`shadelab render`: outputs, metadata, the triptych, atomic writes and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from app import api
from app.shading import CLASSIC, SPECULAR_MODELS
from tests.cli_util import REPO, assert_clean_error, loaded_from, modules_loaded_by, run_cli

SCENE = REPO / "assets" / "scenes" / "sphere.toml"
SIZE = "96x64"


def render_cli(tmp_path, name, *extra):
    out = tmp_path / name
    result = run_cli("render", SCENE, "-o", out, "--size", SIZE, *extra)
    assert result.returncode == 0, result.stderr
    return out


def test_png_is_gl_8bit_with_metadata_chunks(tmp_path):
    out = render_cli(tmp_path, "phong.png", "--mode", "phong")
    image = Image.open(out)
    assert image.size == (96, 64) and image.mode == "RGB"
    text = image.text
    assert text["mode"] == "phong" and text["scene"] == str(SCENE)
    assert text["renderer"] == api.engine("gl").renderer_string  # GL_RENDERER (GL_VERSION)
    assert text["engine"] == "gl"
    camera = json.loads(text["camera"])
    assert camera["eye"] == [0.0, 0.6, 3.4] and camera["near"] < camera["far"]
    material = json.loads(text["material"])
    assert material[0]["shininess"] == 25.0 and material[0]["mesh"].startswith("builtin:")
    assert material[0]["lighting"] == "full" and material[0]["parts"] == [1]
    assert material[0]["vertex_colors"] is False and material[0]["two_sided"] is False
    # the PNG holds exactly the 8-bit image GL produced
    frame = api.render(api.load(SCENE), "phong", (96, 64))
    np.testing.assert_array_equal(np.asarray(image), frame.color8)


def test_npz_holds_float_colour_depth_and_face_ids_row_0_at_the_top(tmp_path):
    out = render_cli(tmp_path, "gouraud.npz", "--mode", "gouraud")
    data = np.load(out)
    color, depth, face = data["color"], data["depth"], data["face"]
    assert color.shape == (64, 96, 3) and color.dtype == np.float32
    assert depth.shape == face.shape == (64, 96)
    assert depth.dtype == np.float32 and face.dtype == np.int32
    assert np.isfinite(color).all() and np.isfinite(depth).all()
    background = face < 0
    assert background.any() and (~background).any()
    assert (depth[background] == 1.0).all() and (depth[~background] < 1.0).all()
    # The light is above and the camera slightly above: the sphere's top rows are brighter
    # than its bottom rows only if row 0 is the top of the image.
    rows = np.flatnonzero((~background).any(axis=1))
    top, bottom = color[rows[:8]].sum(axis=2), color[rows[-8:]].sum(axis=2)
    assert top[face[rows[:8]] >= 0].mean() > bottom[face[rows[-8:]] >= 0].mean()
    assert json.loads(str(data["metadata"]))["mode"] == "gouraud"


def test_npy_is_the_colour_alone(tmp_path):
    out = render_cli(tmp_path, "flat.npy", "--mode", "flat")
    color = np.load(out)
    assert color.shape == (64, 96, 3) and color.dtype == np.float32


def test_mode_all_is_the_classic_methods_labelled_each_the_single_render(tmp_path):
    out = render_cli(tmp_path, "all.png", "--mode", "all")
    image = np.asarray(Image.open(out))
    width, height = 96, 64
    assert image.shape[1] == len(CLASSIC) * width
    bar = image.shape[0] - height
    assert bar > 0
    for i, mode in enumerate(CLASSIC):
        single = np.asarray(Image.open(render_cli(tmp_path, f"{mode}.png", "--mode", mode)))
        np.testing.assert_array_equal(image[bar:, i * width:(i + 1) * width], single)
        label = image[:bar, i * width:(i + 1) * width]
        assert (label > 200).any(), f"no label text over the {mode} panel"
    stacked = np.load(render_cli(tmp_path, "all.npz", "--mode", "all"))
    assert stacked["color"].shape == (len(CLASSIC), 64, 96, 3)
    assert list(stacked["modes"]) == list(CLASSIC)
    assert Image.open(out).text["mode"] == ",".join(CLASSIC)


def test_specular_model_all_is_one_labelled_panel_per_model(tmp_path):
    out = render_cli(tmp_path, "models.npz", "--mode", "phong", "--specular-model", "all")
    with np.load(out) as data:
        assert list(data["specular_models"]) == list(SPECULAR_MODELS)
        assert list(data["modes"]) == ["phong"] * len(SPECULAR_MODELS)
        colors = data["color"]
    assert colors.shape[0] == len(SPECULAR_MODELS)
    assert np.abs(colors[0] - colors[1]).max() > 0.05  # the highlights differ
    png = render_cli(tmp_path, "models.png", "--mode", "phong", "--specular-model", "all")
    image = Image.open(png)
    assert image.width == len(SPECULAR_MODELS) * 96
    assert image.text["specular_model"] == ",".join(SPECULAR_MODELS)
    single = render_cli(tmp_path, "blinn.png", "--mode", "phong", "--specular-model", "blinn")
    assert json.loads(Image.open(single).text["options"])["specular_model"] == "blinn"


def test_no_path_renders_the_bundled_default_scene(tmp_path):
    out = tmp_path / "default.png"
    result = run_cli("render", "-o", out, "--size", "64x36")
    assert result.returncode == 0, result.stderr
    assert Image.open(out).text["scene"].endswith("default.toml")


def test_mesh_files_and_builtins_get_a_fitted_scene(tmp_path, shared_meshes):
    for path in (shared_meshes / "suzanne.obj", "builtin:torus?sections=12&tube_sections=8"):
        out = tmp_path / "fitted.npz"
        result = run_cli("render", path, "-o", out, "--size", "64x64")
        assert result.returncode == 0, result.stderr
        face = np.load(out)["face"]
        covered = (face >= 0).mean()
        assert 0.1 < covered < 0.9, "the fitted camera should frame the whole mesh"
        assert (face[0] < 0).all() and (face[-1] < 0).all()  # nothing cut at the borders


def test_msaa_samples_antialias_edges(tmp_path):
    plain = np.asarray(Image.open(render_cli(tmp_path, "a.png", "--mode", "flat")), np.int16)
    msaa = np.asarray(Image.open(render_cli(tmp_path, "b.png", "--mode", "flat",
                                            "--samples", "4")), np.int16)
    differs = np.abs(plain - msaa).max(axis=2) > 0
    assert 0 < differs.mean() < 0.2  # only along edges


@pytest.mark.parametrize("args, fragments", [
    (["render", "missing.toml", "-o", "{tmp}/a.png"], ["missing.toml", "no such file"]),
    (["render", "missing.ply", "-o", "{tmp}/a.png"], ["missing.ply"]),
    (["render", "-o", "{tmp}/a.gif"], ["a.gif", "unknown output type"]),
    (["render", "-o", "{tmp}/nowhere/a.png"], ["nowhere", "output folder does not exist"]),
    (["render", "-o", "{tmp}"], ["is a directory"]),
    (["render", "-o", "{tmp}/a.png", "--size", "0x5"], ["size must be 1..8192"]),
    (["render", "-o", "{tmp}/a.png", "--size", "big"], ["expected WIDTHxHEIGHT"]),
    (["render", "-o", "{tmp}/a.png", "--mode", "sepia"], ["invalid choice"]),
    (["render", "-o", "{tmp}/a.png", "--specular-model", "cook"], ["invalid choice"]),
    (["render", "-o", "{tmp}/a.png", "--samples", "3"], ["power of two"]),
    (["render", "-o", "{tmp}/a.png", "--engine", "numpy", "--samples", "4"], ["--samples"]),
    (["render", "builtin:knot", "-o", "{tmp}/a.png"], ["builtin:knot", "unknown builtin"]),
])
def test_bad_render_input_is_one_clean_line(tmp_path, args, fragments):
    result = run_cli(*[a.format(tmp=tmp_path) for a in args])
    assert_clean_error(result, *fragments)
    assert not any(p.suffix in (".png", ".tmp") for p in tmp_path.rglob("*")), \
        "a failed run must leave no file"


def test_a_failed_run_never_clobbers_an_existing_file(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    assert_clean_error(run_cli("render", tmp_path / "bad.toml", "-o", out), "bad.toml")
    assert out.read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.png"]


def test_atomic_write_leaves_nothing_when_the_writer_fails(tmp_path):
    from app.io import atomic_write

    out = tmp_path / "x.npz"
    out.write_bytes(b"old")

    def explode(f):
        f.write(b"partial")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_write(out, explode)
    assert out.read_bytes() == b"old" and sorted(tmp_path.iterdir()) == [out]


def test_render_path_imports_no_window_plotting_or_trimesh_for_builtins(tmp_path):
    modules = modules_loaded_by(
        "from app.cli import main\n"
        f"assert main(['render', 'builtin:cube', '-o', r'{tmp_path / 'c.png'}', "
        "'--size', '8x8']) == 0\n", cwd=tmp_path)
    assert not loaded_from(modules, "moderngl_window", "pyglet", "glfw", "imgui_bundle",
                           "matplotlib", "trimesh", "scipy", "app.viewer")
    assert "moderngl" in modules  # the check sees real imports


# What rendering one PLY file to a PNG must not import: other formats' readers, the builtin
# shapes, trimesh, and the standard library's heavier corners (importlib.metadata pulls in
# email, zipfile and csv). Each was once imported on this path.
NOT_FOR_A_PLY_RENDER = ("trimesh", "scipy", "matplotlib", "rich", "moderngl_window", "pyglet",
                        "imgui_bundle", "app.viewer", "app.meshes.gltf", "app.meshes.readers.obj",
                        "app.meshes.readers.off", "app.meshes.readers.stl",
                        "app.meshes.builtins", "app.meshes.bezier_patches",
                        "app.meshes.parser_errors", "importlib.metadata", "email", "zipfile",
                        "secrets")


def test_rendering_a_ply_file_imports_only_the_ply_reader(tmp_path):
    ply = tmp_path / "t.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                   "property float y\nproperty float z\nelement face 1\n"
                   "property list uchar int vertex_indices\nend_header\n"
                   "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    modules = modules_loaded_by(
        "from app.cli import main\n"
        f"assert main(['render', r'{ply}', '-o', r'{tmp_path / 't.png'}', '--size', '8x8']) == 0\n",
        cwd=tmp_path)
    assert "app.meshes.readers.ply" in modules and "PIL.PngImagePlugin" in modules
    assert not loaded_from(modules, *NOT_FOR_A_PLY_RENDER)
