"""Formats read through trimesh's scene loaders: the packages they need (named when missing),
3MF build items in other parts, 3MF component graphs and CTM headers checked first, and parser
errors in shadelab's words. Files are written by the tests."""

from __future__ import annotations

import importlib.util
import io
import struct
import tomllib
import zipfile

import pytest
import trimesh

from app.errors import ShadelabError
from app.limits import MAX_COMPONENT_DEPTH
from app.meshes import formats as mesh_formats
from app.meshes import load_mesh
from tests.hard_cases.fuzz import hang_alarm
from tests.meshes.gltf_builder import triangle_area
from tests.paths import REPO

HAS_3MF = not mesh_formats.missing_packages("3mf")
HAS_DAE = not mesh_formats.missing_packages("dae")
needs_3mf = pytest.mark.skipif(not HAS_3MF, reason="networkx and lxml (shadelab[formats]) "
                                                    "are not installed")
CORE = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
PRODUCTION = "http://schemas.microsoft.com/3dmanufacturing/production/2015/06"
TRIANGLE_OBJECT = ('<object id="{id}" type="model"><mesh><vertices><vertex x="0" y="0" z="0"/>'
                   '<vertex x="1" y="0" z="0"/><vertex x="0" y="1" z="0"/></vertices>'
                   '<triangles><triangle v1="0" v2="1" v3="2"/></triangles></mesh></object>')


def model(resources: str, build: str) -> str:
    return (f'<?xml version="1.0" encoding="UTF-8"?><model unit="millimeter" xmlns="{CORE}" '
            f'xmlns:p="{PRODUCTION}"><resources>{resources}</resources>'
            f'<build>{build}</build></model>')


def write_3mf(path, parts: dict[str, str]):
    with zipfile.ZipFile(path, "w") as archive:
        for name, text in parts.items():
            archive.writestr(name, text)
    return str(path)


def test_every_optional_package_is_in_the_extra_its_message_names():
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    for kind, packages in mesh_formats.OPTIONAL_PACKAGES.items():
        extra = extras[mesh_formats.EXTRAS.get(kind, "formats")]
        for package, _ in packages:
            assert any(requirement.split(">")[0].split("=")[0] == package
                       for requirement in extra), (kind, package)
    # the test extra installs the formats extra, so the suite reads those formats
    assert set(extras["formats"]) <= set(extras["test"])


def test_a_missing_package_is_named_with_the_extra_that_installs_it(tmp_path, monkeypatch):
    path = tmp_path / "box.3mf"
    path.write_bytes(b"PK\x03\x04" + bytes(40))
    real = importlib.util.find_spec
    monkeypatch.setattr(mesh_formats.importlib.util, "find_spec",
                        lambda name, *a: None if name in ("networkx", "lxml") else real(name, *a))
    with pytest.raises(ShadelabError) as caught:
        load_mesh(str(path))
    assert str(caught.value) == (
        f"{path}: reading '.3mf' files needs the Python packages networkx and lxml, which "
        "trimesh reads them with: pip install 'shadelab[formats]' (or pip install networkx "
        "lxml)")


def test_step_names_its_own_extra(tmp_path, monkeypatch):
    path = tmp_path / "part.step"
    path.write_text("ISO-10303-21;\n")
    monkeypatch.setattr(mesh_formats.importlib.util, "find_spec", lambda name, *a: None)
    with pytest.raises(ShadelabError, match=r"needs the Python package cascadio, .* "
                                            r"pip install 'shadelab\[step\]'"):
        load_mesh(str(path))


@needs_3mf
def test_a_3mf_written_by_trimesh_loads(tmp_path):
    path = tmp_path / "box.3mf"
    path.write_bytes(trimesh.creation.box(extents=[1, 2, 3]).export(file_type="3mf"))
    mesh = load_mesh(str(path))
    assert mesh.file_faces == 12
    assert triangle_area(mesh.positions, mesh.faces) == pytest.approx(2 * (2 + 3 + 6))


@pytest.mark.skipif(not HAS_DAE, reason="pycollada (shadelab[formats]) is not installed")
def test_a_dae_written_by_trimesh_loads(tmp_path):
    path = tmp_path / "box.dae"
    path.write_bytes(trimesh.creation.box(extents=[1, 2, 3]).export(file_type="dae"))
    mesh = load_mesh(str(path))
    assert mesh.file_faces == 12
    assert triangle_area(mesh.positions, mesh.faces) == pytest.approx(22.0)


@needs_3mf
def test_3mf_build_items_in_other_model_parts_are_read(tmp_path):
    """The Production Extension's p:path on a build item (trimesh alone: an empty scene)."""
    path = write_3mf(tmp_path / "production.3mf", {
        "3D/3dmodel.model": model("", '<item objectid="1" p:path="/3D/Objects/a.model" '
                                      'transform="2 0 0 0 2 0 0 0 2 10 0 0"/>'
                                      '<item objectid="1" p:path="/3D/Objects/b.model"/>'),
        "3D/Objects/a.model": model(TRIANGLE_OBJECT.format(id=1), ""),
        "3D/Objects/b.model": model(TRIANGLE_OBJECT.format(id=1).replace('x="1"', 'x="3"'),
                                    ""),
    })
    mesh = load_mesh(path)
    assert mesh.file_faces == 2
    assert triangle_area(mesh.positions, mesh.faces) == pytest.approx(0.5 * 4 + 1.5)
    assert mesh.positions[:, 0].max() == pytest.approx(12.0)  # the item's scale and move


def chain(levels: int) -> str:
    objects = [TRIANGLE_OBJECT.format(id=1)]
    objects += [f'<object id="{i}" type="model"><components><component objectid="{i - 1}" '
                f'transform="1 0 0 0 1 0 0 0 1 0 0 1"/></components></object>'
                for i in range(2, levels + 2)]
    return "".join(objects)


@needs_3mf
@pytest.mark.parametrize("resources, build, message", [
    (TRIANGLE_OBJECT.format(id=1) + '<object id="2" type="model"><components><component '
     'objectid="2"/><component objectid="1"/></components></object>', '<item objectid="2"/>',
     r"its components form a cycle through object 2 \(3d/3dmodel.model\)"),
    (chain(MAX_COMPONENT_DEPTH + 1), f'<item objectid="{MAX_COMPONENT_DEPTH + 2}"/>',
     f"its components nest deeper than {MAX_COMPONENT_DEPTH} levels"),
    (TRIANGLE_OBJECT.format(id=1) + "".join(
        f'<object id="{i}" type="model"><components>'
        + f'<component objectid="{i - 1}"/>' * 4 + '</components></object>'
        for i in range(2, 30)), '<item objectid="29"/>',
     r"its build makes 72057594037927936 mesh instances; the limit is 100000"),
])
def test_3mf_component_graphs_that_would_hang_trimesh_are_refused(tmp_path, resources, build,
                                                                   message):
    path = write_3mf(tmp_path / "graph.3mf", {"3D/3dmodel.model": model(resources, build)})
    with hang_alarm(20), pytest.raises(ShadelabError, match=message):
        load_mesh(path)


@needs_3mf
def test_3mf_components_nested_to_the_limit_load(tmp_path):
    levels = MAX_COMPONENT_DEPTH
    path = write_3mf(tmp_path / "deep.3mf", {"3D/3dmodel.model": model(
        chain(levels), f'<item objectid="{levels + 1}"/>')})
    mesh = load_mesh(path)
    assert mesh.positions[:, 2].max() == pytest.approx(levels)  # every transform applied


def ctm(method=b"MG2\0", vertices=3, triangles=1, version=5, body=b"") -> bytes:
    return b"OCTM" + struct.pack("<i4siiiii", version, method, vertices, triangles, 0, 0,
                                 0) + struct.pack("<i", 0) + body


@pytest.mark.parametrize("data, message", [
    (ctm(vertices=10 ** 9, triangles=10 ** 9), "declares 1000000000 vertices and 1000000000 "
                                               "triangles .at least 1 and at most"),
    (ctm(method=b"RAW\0", vertices=1000, triangles=2000), "more than its 36 bytes can hold"),
    (ctm(vertices=10 ** 6, triangles=2 * 10 ** 6), "more than its 36 bytes can hold"),
    (ctm(method=b"ZIP\0"), r"unknown compression method b'ZIP\\x00'"),
    (ctm(version=4), "OpenCTM format version 4"),
    (b"OCTX" + ctm()[4:], "does not start with the OpenCTM magic"),
    (b"OCTM\5\0", "6 bytes are too short for an OpenCTM header"),
])
def test_ctm_headers_are_checked_before_the_c_library_reads_them(tmp_path, monkeypatch, data,
                                                                 message):
    monkeypatch.setattr(mesh_formats, "missing_packages", lambda kind: [])
    path = tmp_path / "model.ctm"
    path.write_bytes(data)
    with pytest.raises(ShadelabError, match=f"not a readable CTM file: .*{message}"):
        load_mesh(str(path))


@needs_3mf
@pytest.mark.parametrize("damage_text, damage_bytes, message", [
    (None, lambda data: data[:len(data) // 2], "it is not a ZIP archive .a .3mf file is a ZIP"),
    (None, lambda data: data.replace(b"<vertices>", b"<vertixes>", 1),
     "its ZIP archive is damaged: '3D/3dmodel.model' inside fails its checksum"),
    (lambda text: text.replace("<vertices>", "<vertices ", 1), None,
     "its XML is malformed at line 1, column"),
])
def test_parser_errors_are_described_in_shadelab_words(tmp_path, damage_text, damage_bytes,
                                                       message):
    text = model(TRIANGLE_OBJECT.format(id=1), '<item objectid="1"/>')
    stored = io.BytesIO()
    with zipfile.ZipFile(stored, "w", zipfile.ZIP_STORED) as archive:
        archive.writestr("3D/3dmodel.model", damage_text(text) if damage_text else text)
    path = tmp_path / "damaged.3mf"
    data = stored.getvalue()
    path.write_bytes(damage_bytes(data) if damage_bytes else data)
    with pytest.raises(ShadelabError, match=message) as caught:
        load_mesh(str(path))
    assert "Error" not in str(caught.value) and "\n" not in str(caught.value)
