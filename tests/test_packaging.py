"""A plain `pip install .` (a wheel, not an editable install) carries shaders/ and assets/."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile

import pytest

from tests.cli_util import REPO


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    result = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                             str(out), str(REPO)], capture_output=True, text=True, timeout=300)
    if result.returncode != 0:
        pytest.fail(f"pip wheel failed:\n{result.stderr[-2000:]}")
    (path,) = out.glob("shadelab-*.whl")
    return path


def test_the_wheel_carries_shaders_assets_and_the_console_script(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for shader in (REPO / "shaders").iterdir():
        assert f"app/shaders/{shader.name}" in names
    scenes = REPO / "assets" / "scenes"
    for scene in scenes.rglob("*.toml"):
        assert f"app/assets/scenes/{scene.relative_to(scenes)}" in names
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    assert "shadelab = app.cli:run" in zipfile.ZipFile(wheel).read(entry_points).decode()


def test_the_installed_package_finds_its_resources_outside_the_checkout(wheel, tmp_path):
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(site), str(wheel)], check=True, timeout=300)
    code = ("import app, app.resources as r\n"
            "print(app.__file__)\nprint(r.shader_dir())\nprint(r.default_scene_path())\n"
            "from app.scene_file import load_scene\nload_scene(r.default_scene_path())\n"
            "import sys\nprint(app.__version__, 'importlib.metadata' in sys.modules)\n")
    env = {**os.environ, "PYTHONPATH": str(site)}
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    module, shaders, scene, version, from_metadata = result.stdout.split()
    assert module.startswith(str(site)) and shaders.startswith(str(site))
    assert scene.startswith(str(site)) and scene.endswith("default.toml")
    # no pyproject.toml beside an installed package: its version is the package metadata
    declared = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    assert (version, from_metadata) == (declared, "True")


def test_a_checkout_s_version_is_its_pyproject_s_and_the_cli_says_it():
    import app
    from tests.cli_util import run_cli

    declared = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    assert app.__version__ == declared
    result = run_cli("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"shadelab {declared}"
