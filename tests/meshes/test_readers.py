"""shadelab's own OBJ, MTL, OFF, PLY and STL readers, on files each test writes: the valid
files that were refused, parts and materials, vertex colours, corrupt bytes, and agreement
with trimesh where trimesh is right."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from app.errors import ShadelabError
from app.meshes import load_mesh
from app.meshes.files import read_mesh_file
from app.meshes.normals import face_geometry
from tests.cli_util import loaded_from, modules_loaded_by, run_cli

# PLY and STL files are read as bytes or, when big, through a mapping (tests/meshes/conftest.py)
EITHER_WAY = pytest.mark.usefixtures("read_either_way")


def write(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(path)


def area(mesh) -> float:
    return float(face_geometry(mesh.positions, mesh.faces)[1].sum()) / 2


CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_QUADS = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (3, 0, 4, 7)]


# --- the refusal classes: valid files that were refused ---------------------------------------

def test_obj_with_tabs_after_every_keyword_crlf_and_relative_indices(tmp_path):
    """McGuire's Cornell boxes: `v<TAB>`, CRLF, relative indices after each object's vertices,
    a group and a material per object."""
    lines = ["mtllib\tbox.mtl"]
    for n, (name, z) in enumerate([("floor", 0.0), ("ceiling", 2.0)]):
        lines += [f"v\t0  0\t{z}", f"v \t 3 0 {z}", f"v\t3\t2 {z}", f"v\t\t0 2 {z}",
                  "vn\t0 0 1", "vt\t0 0", f"o\t{name}obj", f"g\t {name}", f"usemtl\t{name}",
                  f"s\t{n + 1}", "f\t-4//-1  -3//-1\t-2//-1 -1//-1"]
    write(tmp_path, "box.mtl", "newmtl\tfloor\r\nKd\t1 0 0\r\nnewmtl  ceiling\r\nKd 0 1 0\r\n")
    mesh = load_mesh(write(tmp_path, "box.obj", "\r\n".join(lines) + "\r\n"))
    assert mesh.file_faces == 4
    assert area(mesh) == pytest.approx(12.0)
    assert [(p.name, p.faces, p.material.name) for p in mesh.parts] == [
        ("floorobj/floor", 2, "floor"), ("ceilingobj/ceiling", 2, "ceiling")]
    assert mesh.parts[1].material.kd == (0.0, 1.0, 0.0)


def test_off_face_records_spanning_lines_and_a_glued_header(tmp_path):
    cube = "\n".join(" ".join(map(str, v)) for v in CUBE_V)
    spanning = "\n".join(f"4 {a} {b}\n  {c}\n{d}" for a, b, c, d in CUBE_QUADS)
    mesh = load_mesh(write(tmp_path, "span.off", f"OFF\n8 6 12\n{cube}\n{spanning}\n"))
    assert mesh.file_faces == 12 and area(mesh) == pytest.approx(6.0)
    # "OFF8 6 12": the vertex count glued to the keyword, which trimesh accepts
    glued = "\n".join(f"4 {a} {b} {c} {d} 1.0 0.0 0.0 0.75" for a, b, c, d in CUBE_QUADS)
    mesh = load_mesh(write(tmp_path, "glued.off", f"\t  OFF8 6 12 # comment\n{cube}\n{glued}\n"))
    assert mesh.file_faces == 12 and area(mesh) == pytest.approx(6.0)
    # records back to back on one line, no colours: a plain stream of numbers
    stream = " ".join(f"4 {a} {b} {c} {d}" for a, b, c, d in CUBE_QUADS)
    mesh = load_mesh(write(tmp_path, "stream.off", f"OFF 8 6 0 {cube} {stream}"))
    assert mesh.file_faces == 12 and area(mesh) == pytest.approx(6.0)


@pytest.mark.parametrize("header", ["COFF", "NOFF", "CNOFF", "off", "STOFF"])
def test_off_header_variants(tmp_path, header):
    rows = []
    for i, v in enumerate(CUBE_V):
        row = list(v)
        if "N" in header:
            row += [0, 0, 1]
        if "C" in header:
            row += [255, 128, 0, 255] if i % 2 else [1.0 * (i == 0), 0.5, 0, 1]
        if "ST" in header:
            row += [0.5, 0.5]
        rows.append(" ".join(map(str, row)))
    faces = "\n".join("4 " + " ".join(map(str, q)) for q in CUBE_QUADS)
    raw = read_mesh_file(write(tmp_path, "v.off", f"{header}\n8 6 0\n" + "\n".join(rows)
                               + "\n" + faces + "\n"))
    (part,) = raw.parts
    assert len(part.faces) == 12
    if "C" in header:  # integers 0..255 on odd rows; reals 0..1 on even ones
        np.testing.assert_allclose(part.colors[1], [1, 128 / 255, 0])
    assert (part.normals is not None) == ("N" in header)


# --- OBJ ---------------------------------------------------------------------------------------

def test_obj_index_zero_is_refused_naming_its_line(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\nf 0/0/0 1/1/0 3/3/0\n"
    path = write(tmp_path, "zero.obj", text)
    with pytest.raises(ShadelabError, match="line 6: face index 0 is not valid OBJ"):
        load_mesh(path)


def test_obj_l_and_p_elements_are_skipped_and_counted(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3 1\np 1\nf 1 2 3\ncurv 0 1 1 2\n"
    mesh = load_mesh(write(tmp_path, "lines.obj", text))
    assert mesh.file_faces == 1
    assert "skipped 2 line (l) and 1 point (p) elements: shadelab draws faces" in mesh.warnings
    assert any("1 free-form geometry" in w for w in mesh.warnings)


def test_obj_line_continuation_comments_and_blank_variety(tmp_path):
    text = ("# a comment\nv 0 0 0 # trailing\nv 2 0 0\nv 2 2 \\\n 0\nv 0 2 0\n"
            "f 1 2 \\\r\n 3 4#no space\n\n   \t\n")
    mesh = load_mesh(write(tmp_path, "joined.obj", text))
    assert mesh.file_faces == 2 and area(mesh) == pytest.approx(4.0)


def test_obj_errors_name_the_physical_line(tmp_path):
    text = "v 0 0 0\nv 1 \\\n 0 0\nv 0 1 0\nf 1 2 3\nv 1 x 0\n"
    with pytest.raises(ShadelabError, match=r"line 6: 'x' in a vertex line is not a number"):
        load_mesh(write(tmp_path, "bad.obj", text))
    with pytest.raises(ShadelabError, match="line 2: a vertex line does not hold 3 numbers"):
        load_mesh(write(tmp_path, "short.obj", "v 0 0 0\nv 1 0\nf 1 2 1\n"))
    with pytest.raises(ShadelabError, match="line 4: face corner '1/2/3/4'"):
        load_mesh(write(tmp_path, "corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2/3/4 2 3\n"))
    with pytest.raises(ShadelabError, match="line 2: a relative face index counts back past"):
        load_mesh(write(tmp_path, "back.obj", "v 0 0 0\nf -1 -2 -3\nv 1 0 0\nv 0 1 0\n"))


def test_obj_part_naming_rules(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
            "f 1 2 3\n"                      # no o, g, usemtl: unnamed
            "g lonely\nf 1 2 4\n"            # a group alone
            "o Chair\nf 1 3 4\n"             # `o` starts an object without the old group
            "g leg\nusemtl wood\nf 2 3 4\n"  # object/group
            "usemtl metal\nf 1 2 3\n"        # same object and group, other material
            "o Same\ng Same\nf 1 2 4\n")     # equal names collapse
    names = [p.name for p in load_mesh(write(tmp_path, "parts.obj", text)).parts]
    assert names == ["", "lonely", "Chair", "Chair/leg [wood]", "Chair/leg [metal]", "Same"]


def test_obj_vertex_normals_split_where_a_vertex_has_two(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nvn 0 0 -1\n"
            "f 1//1 2//1 3//1\nf 2//2 4//2 3//2\n")
    (part,) = read_mesh_file(write(tmp_path, "split.obj", text)).parts
    assert len(part.positions) == 6  # vertices 2 and 3 appear with both normals
    np.testing.assert_array_equal(part.normals[part.faces[0]], [[0, 0, 1]] * 3)
    np.testing.assert_array_equal(part.normals[part.faces[1]], [[0, 0, -1]] * 3)


@pytest.mark.parametrize("rows, expected, warning", [
    (["0 0 1", "1 0.5 0", "0.25 0.25 0.25"], [[0, 0, 1], [1, 0.5, 0], [0.25] * 3], None),
    (["0 0 255", "255 51 0", "0 0 0"], [[0, 0, 1], [1, 0.2, 0], [0, 0, 0]], "read as 0..255"),
    (["0 0 1", None, "nan 0 0"], [[0, 0, 1], [0.7] * 3, [0.7] * 3], "diffuse colour"),
])
def test_obj_vertex_colors(tmp_path, rows, expected, warning):
    corners = ["0 0 0", "1 0 0", "0 1 0"]
    lines = [f"v {c} {r}" if r else f"v {c}" for c, r in zip(corners, rows, strict=True)]
    raw = read_mesh_file(write(tmp_path, "c.obj", "\n".join(lines) + "\nf 1 2 3\n"))
    np.testing.assert_allclose(raw.parts[0].colors, expected)
    if warning:
        assert any(warning in w for w in raw.warnings), raw.warnings
    else:
        assert raw.warnings == []


def test_obj_in_utf16_with_a_byte_order_mark(tmp_path):
    text = "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\ng Gruppe\u00e4\r\nf 1 2 3\r\n"
    for encoding in ("utf-16", "utf-16-be", "utf-8-sig"):
        data = text.encode(encoding)
        if encoding == "utf-16-be":
            data = b"\xfe\xff" + data
        raw = read_mesh_file(write(tmp_path, f"{encoding}.obj", data))
        assert [(p.name, len(p.faces)) for p in raw.parts] == [("Gruppe\u00e4", 1)]


# --- MTL ---------------------------------------------------------------------------------------

def obj_with_materials(tmp_path, mtl_text, names=("a",)):
    lines = ["mtllib lib.mtl", "v 0 0 0", "v 1 0 0", "v 0 1 0"]
    for name in names:
        lines += [f"usemtl {name}", "f 1 2 3"]
    if mtl_text is not None:
        write(tmp_path, "lib.mtl", mtl_text)
    return read_mesh_file(write(tmp_path, "m.obj", "\n".join(lines) + "\n"))


def test_mtl_coefficients_map_to_the_phong_model(tmp_path):
    raw = obj_with_materials(tmp_path, (
        "newmtl a\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 12.5\nillum 2\n"
        "newmtl b\nKd 0.5\nillum 0\nnewmtl c\nillum 1\nKe 1 1 1\nd 0.5\nTr 0.5\n"
        "map_Kd x.png\nnewmtl d\nillum 7\n"), names="abcd")
    a, b, c, d = (part.material for part in raw.parts)
    assert (a.ka, a.kd, a.ks, a.shininess, a.lighting, a.origin) == (
        (0.1, 0.2, 0.3), (0.4, 0.5, 0.6), (0.7, 0.8, 0.9), 12.5, "full", "mtl")
    assert b.kd == (0.5, 0.5, 0.5) and b.lighting == "unlit"
    assert c.lighting == "ambient+diffuse" and d.lighting == "full"
    from app.scene import Material

    assert (b.ka, b.ks, b.shininess) == (Material.ka, Material.ks, Material.shininess)
    ignored = [w for w in raw.warnings if "ignored (outside the Phong model)" in w]
    assert ignored == ["lib.mtl: ignored (outside the Phong model): Ke, d, Tr, map_Kd"]


@pytest.mark.parametrize("line, message", [
    ("Kd 1 x 0", "'1 x 0' is not a number"),
    ("Kd nan 0 0", "is not finite"),
    ("Ks -1 0 0", "outside 0..1e+06"),
    ("Ns -5", "-5 is outside 0..1e+06"),
    ("Ns", "has no value"),
    ("Kd 1 0", "takes 1 or 3 numbers, not 2"),
    ("illum 12", "not an illumination model"),
    ("Kd spectral file.rfl", "spectral colours are not supported"),
])
def test_malformed_mtl_values_warn_with_file_and_line_and_use_defaults(tmp_path, line, message):
    raw = obj_with_materials(tmp_path, f"newmtl a\nKa 0.3 0.3 0.3\n{line}\n")
    (part,) = raw.parts
    assert any(w.startswith("lib.mtl line 3: ") and message in w for w in raw.warnings), \
        raw.warnings
    assert part.material.ka == (0.3, 0.3, 0.3)
    from app.scene import Material

    key = line.split()[0].lower()
    default = {"kd": Material.kd, "ks": Material.ks, "ns": Material.shininess,
               "illum": None}[key]
    value = {"kd": part.material.kd, "ks": part.material.ks, "ns": part.material.shininess,
             "illum": None}[key]
    assert value == default


def test_missing_mtl_and_unknown_material_are_warnings(tmp_path):
    raw = obj_with_materials(tmp_path, None)
    assert raw.parts[0].material is None
    assert any("material library 'lib.mtl' is not there" in w for w in raw.warnings)
    raw = obj_with_materials(tmp_path, "newmtl other\nKd 1 0 0\n")
    assert raw.parts[0].material is None
    assert any("materials not in any library" in w and "'a'" in w for w in raw.warnings)



def test_a_material_that_reflects_no_light_is_no_material(tmp_path):
    """Ka, Kd, Ks all 0 (tinyobjloader's transparency test files): the part takes the default
    material, with a warning; a zero the lighting kind does not draw with does not count, and
    a black unlit Kd does."""
    raw = obj_with_materials(tmp_path, (
        "newmtl black\nKa 0 0 0\nKd 0 0 0\nKs 0 0 0\nd 0.75\n"
        "newmtl no_ks\nKa 0 0 0\nKd 0 0 0\nKs 0.5 0.5 0.5\nillum 1\n"
        "newmtl dark_unlit\nKa 1 1 1\nKd 0 0 0\nillum 0\n"
        "newmtl glossy_black\nKa 0 0 0\nKd 0 0 0\nKs 1 1 1\n"), names=["black", "no_ks",
                                                                       "dark_unlit",
                                                                       "glossy_black"])
    black, no_ks, dark_unlit, glossy_black = (part.material for part in raw.parts)
    assert black is None and no_ks is None and dark_unlit is None
    assert glossy_black is not None and glossy_black.ks == (1.0, 1.0, 1.0)
    said = [w for w in raw.warnings if "reflects no light" in w]
    assert said == [
        "lib.mtl line 1: material 'black' reflects no light (Ka, Kd, Ks all 0): its parts "
        "use the default material",
        "lib.mtl line 6: material 'no_ks' reflects no light (Ka, Kd all 0): its parts use "
        "the default material",
        "lib.mtl line 11: material 'dark_unlit' reflects no light (Kd all 0): its parts use "
        "the default material"]
    assert not any("not in any library" in w for w in raw.warnings)

def test_several_libraries_on_one_mtllib_line(tmp_path):
    write(tmp_path, "one.mtl", "newmtl a\nKd 1 0 0\n")
    write(tmp_path, "two.mtl", "newmtl b\nKd 0 1 0\n")
    text = "mtllib one.mtl two.mtl gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n" \
           "usemtl b\nf 1 3 2\n"
    raw = read_mesh_file(write(tmp_path, "m.obj", text))
    assert [part.material.kd for part in raw.parts] == [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
    assert any("'gone.mtl' is not there" in w for w in raw.warnings)


def test_mtl_that_is_not_a_regular_file_is_a_warning(tmp_path):
    (tmp_path / "lib.mtl").mkdir()
    raw = obj_with_materials(tmp_path, None)
    assert raw.parts[0].material is None and raw.warnings


def test_vertex_colours_of_missing_vertices_take_the_part_diffuse(tmp_path):
    write(tmp_path, "lib.mtl", "newmtl a\nKd 0.2 0.4 0.6\n")
    text = "mtllib lib.mtl\nv 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 1 0\nusemtl a\nf 1 2 3\n"
    (part,) = read_mesh_file(write(tmp_path, "c.obj", text)).parts
    np.testing.assert_allclose(part.colors, [[1, 0, 0], [0.2, 0.4, 0.6], [0, 1, 0]])


# --- PLY ---------------------------------------------------------------------------------------

def ply_bytes(fmt, vertex_props, vertices, face_props, faces, extra_elements=""):
    """A PLY file: vertex rows and face rows as tuples of values (lists for list props)."""
    order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
    codes = {"char": "b", "uchar": "B", "short": "h", "ushort": "H", "int": "i", "uint": "I",
             "float": "f", "double": "d"}
    header = ["ply", f"format {fmt} 1.0", f"element vertex {len(vertices)}"]
    header += [f"property {t} {n}" for t, n in vertex_props]
    header += [f"element face {len(faces)}"] + [f"property {p}" for p in face_props]
    header += [extra_elements] if extra_elements else []
    body = b""
    for props, rows in ((vertex_props, vertices), ([p.split() for p in face_props], faces)):
        for row in rows:
            if order is None:
                body += (" ".join(" ".join(map(str, [len(v), *v])) if isinstance(v, list)
                                  else str(v) for v in row) + "\n").encode()
                continue
            for prop, value in zip(props, row, strict=True):
                if prop[0] == "list":
                    body += struct.pack(order + codes[prop[1]], len(value))
                    body += struct.pack(order + codes[prop[2]] * len(value), *value)
                else:
                    body += struct.pack(order + codes[prop[0]], value)
    return ("\n".join(header + ["end_header"]) + "\n").encode() + body


CUBE_PROPS = [("double", "x"), ("float", "y"), ("float", "z"), ("uchar", "red"),
              ("uchar", "green"), ("uchar", "blue"), ("uchar", "alpha"), ("float", "nx"),
              ("float", "ny"), ("float", "nz")]


def cube_rows():
    return [(*v, 255, 51 * i % 256, 0, 255, 0.0, 0.0, 1.0) for i, v in enumerate(CUBE_V)]


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@EITHER_WAY
def test_ply_any_layout_and_byte_order_gives_the_same_mesh(tmp_path, fmt):
    halves = [([q[0], q[1], q[2]], 1) for q in CUBE_QUADS[3:]] \
        + [([q[0], q[2], q[3]], 1) for q in CUBE_QUADS[3:]]
    faces = [([*q], 7) for q in CUBE_QUADS[:3]] + halves
    data = ply_bytes(fmt, CUBE_PROPS, cube_rows(), ["list uchar int vertex_indices",
                                                    "uchar flags"], faces)
    raw = read_mesh_file(write(tmp_path, f"{fmt}.ply", data))
    (part,) = raw.parts
    assert len(part.faces) == 12
    mesh = load_mesh(str(tmp_path / f"{fmt}.ply"))
    assert area(mesh) == pytest.approx(6.0)
    np.testing.assert_allclose(part.colors[:, 1], [51 * i % 256 / 255 for i in range(8)])
    np.testing.assert_array_equal(part.normals, [[0, 0, 1]] * 8)


@pytest.mark.parametrize("fmt", ["binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("props", [
    [("float", "x"), ("float", "y"), ("float", "z")],  # side by side: one (N, 3) copy
    [("float", "x"), ("float", "y"), ("float", "z"), ("float", "nx"), ("float", "ny"),
     ("float", "nz"), ("uchar", "red")],  # normals side by side too, a byte after them
    [("double", "x"), ("double", "y"), ("double", "z")],
    [("float", "z"), ("float", "y"), ("float", "x")],  # in another order: column by column
    [("float", "x"), ("uchar", "flag"), ("float", "y"), ("float", "z")],  # not adjacent
    [("float", "x"), ("double", "y"), ("float", "z")]],  # not of one type
    ids=["xyz", "xyz+normals", "doubles", "zyx", "gap", "mixed types"])
@EITHER_WAY
def test_ply_positions_and_normals_whatever_the_record_layout(tmp_path, fmt, props):
    """The vertex columns come out the same whether the reader copies x, y, z as one block
    of records or column by column."""
    rng = np.random.default_rng(len(props))
    names = [name for _, name in props]
    vertices = [tuple(float(np.float32(v)) if kind != "uchar" else 7 for (kind, _), v in
                      zip(props, rng.uniform(-2, 2, len(props)), strict=True))
                for _ in range(40)]
    faces = [([i, i + 1, i + 2],) for i in range(0, 38)]
    data = ply_bytes(fmt, props, vertices, ["list uchar int vertex_indices"], faces)
    (part,) = read_mesh_file(write(tmp_path, f"{fmt}.ply", data)).parts
    column = {name: [row[names.index(name)] for row in vertices] for name in names}
    np.testing.assert_array_equal(part.positions, np.array([column[a] for a in "xyz"]).T)
    if "nx" in names:
        np.testing.assert_array_equal(part.normals,
                                      np.array([column[a] for a in ("nx", "ny", "nz")]).T)


@EITHER_WAY
def test_ply_uniform_triangles_and_mixed_list_lengths(tmp_path):
    rows = [(*v,) for v in CUBE_V]
    props = [("float", "x"), ("float", "y"), ("float", "z")]
    quads = [[*q] for q in CUBE_QUADS]
    triangles = [[q[0], q[1], q[2]] for q in CUBE_QUADS] + [[q[0], q[2], q[3]] for q in CUBE_QUADS]
    mixed = [([*q],) if i % 2 else ([q[0], q[1], q[2]],) for i, q in enumerate(CUBE_QUADS * 40)]
    for name, faces, count in [("quads", [(q,) for q in quads], 12),
                               ("tris", [(t,) for t in triangles], 12), ("mixed", mixed, 360)]:
        for fmt in ("ascii", "binary_little_endian"):
            data = ply_bytes(fmt, props, rows, ["list uchar uint vertex_indices"], faces)
            raw = read_mesh_file(write(tmp_path, f"{name}-{fmt}.ply", data))
            assert len(raw.parts[0].faces) == count, (name, fmt)


@pytest.mark.parametrize("row, claimed", [(0, 2 ** 31 - 1), (3, 2 ** 31 - 1), (5, 40)])
@EITHER_WAY
def test_ply_list_length_that_the_file_cannot_hold_is_refused(tmp_path, row, claimed):
    props = [("float", "x"), ("float", "y"), ("float", "z")]
    faces = [([q[0], q[1], q[2]],) for q in CUBE_QUADS]
    data = bytearray(ply_bytes("binary_little_endian", props, [(*v,) for v in CUBE_V],
                               ["list int int vertex_indices"], faces))
    body = data.index(b"end_header\n") + len(b"end_header\n") + 8 * 12
    struct.pack_into("<i", data, body + row * 16, claimed)  # 4 + 3 * 4 bytes per face
    path = write(tmp_path, "corrupt.ply", bytes(data))
    with pytest.raises(ShadelabError, match=rf"face {row}: its vertex_indices list claims "
                                            rf"{claimed} entries"):
        load_mesh(path)


@EITHER_WAY
def test_ply_integer_colour_types_are_scaled_by_their_maximum(tmp_path):
    props = [("float", "x"), ("float", "y"), ("float", "z"), ("ushort", "red"),
             ("ushort", "green"), ("ushort", "blue")]
    rows = [(0, 0, 0, 65535, 0, 0), (1, 0, 0, 0, 65535, 0), (0, 1, 0, 0, 0, 13107)]
    data = ply_bytes("binary_big_endian", props, rows, ["list uchar int vertex_indices"],
                     [([0, 1, 2],)])
    (part,) = read_mesh_file(write(tmp_path, "c.ply", data)).parts
    np.testing.assert_allclose(part.colors, [[1, 0, 0], [0, 1, 0], [0, 0, 0.2]])


@EITHER_WAY
def test_ply_trailing_bytes_and_unknown_header_lines_are_warnings(tmp_path):
    props = [("float", "x"), ("float", "y"), ("float", "z")]
    data = ply_bytes("binary_little_endian", props, [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
                     ["list uchar int vertex_indices"], [([0, 1, 2],)])
    data = data.replace(b"format", b"Made by a tool\nformat", 1) + b"\0" * 7
    raw = read_mesh_file(write(tmp_path, "t.ply", data))
    assert len(raw.parts[0].faces) == 1
    assert "7 bytes after the last element are ignored" in raw.warnings
    assert any("unknown header lines" in w for w in raw.warnings)


# --- STL ---------------------------------------------------------------------------------------

@EITHER_WAY
def test_stl_binary_and_ascii_with_solids_and_upper_case_keywords(tmp_path):
    triangles = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1], [2, 0, 1], [0, 2, 1]]],
                         dtype=np.float32)
    facets = np.zeros(2, dtype=[("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")])
    facets["v"] = triangles.reshape(2, 9)
    binary = b"solid header that lies".ljust(80) + struct.pack("<I", 2) + facets.tobytes()
    ascii_text = "".join(
        f"SOLID part{i}\nFACET NORMAL 0 0 1\nOUTER LOOP\n"
        + "".join(f"VERTEX {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in t)
        + f"ENDLOOP\nENDFACET\nENDSOLID part{i}\n" for i, t in enumerate(triangles))
    from_binary = read_mesh_file(write(tmp_path, "b.stl", binary))
    from_ascii = read_mesh_file(write(tmp_path, "a.stl", ascii_text))
    assert [p.name for p in from_ascii.parts] == ["part0", "part1"]
    np.testing.assert_array_equal(from_binary.positions, from_ascii.positions)
    np.testing.assert_array_equal(from_binary.faces, from_ascii.faces)


@EITHER_WAY
def test_stl_facet_without_three_vertices_is_refused(tmp_path):
    text = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n" \
           "endfacet\nendsolid x\n"
    with pytest.raises(ShadelabError, match="1 facets hold 2 vertices, not 3 each"):
        load_mesh(write(tmp_path, "two.stl", text))


# --- the same as trimesh where trimesh is right -----------------------------------------------

@pytest.mark.parametrize("kind", ["ply-binary", "ply-ascii", "obj", "stl-binary", "stl-ascii",
                                  "off"])
@EITHER_WAY
def test_same_arrays_as_trimesh_on_files_trimesh_writes(tmp_path, kind):
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=3)
    mesh.vertices *= [1.5, 1.0, 0.5]
    fmt, _, variant = kind.partition("-")
    if fmt == "ply":
        data = trimesh.exchange.ply.export_ply(mesh, encoding=variant or "binary")
    elif fmt == "stl":
        data = (trimesh.exchange.stl.export_stl_ascii(mesh).encode() if variant == "ascii"
                else trimesh.exchange.stl.export_stl(mesh))
    elif fmt == "obj":
        data = trimesh.exchange.obj.export_obj(mesh, include_normals=True).encode()
    else:
        data = trimesh.exchange.off.export_off(mesh).encode()
    path = write(tmp_path, f"m.{fmt}", data)
    ours = read_mesh_file(path)
    theirs = trimesh.load(path, process=False, force="mesh")
    # bit for bit: both read the same decimal strings correctly rounded, or the same floats
    np.testing.assert_array_equal(ours.positions[ours.faces], theirs.vertices[theirs.faces])


def test_decimal_parsing_is_bit_identical_to_float():
    from app.meshes.readers.numbers import parse_floats, parse_ints

    rng = np.random.default_rng(7)
    values = np.concatenate([rng.uniform(-10, 10, 3000), rng.normal(0, 1e-7, 1000),
                             rng.normal(0, 1e12, 1000), [0.0, -0.0, 5e-324, 1.7e308]])
    tokens = [f"{v:.6f}".encode() for v in values[:1000]] \
        + [repr(float(v)).encode() for v in values] \
        + [f"{v:e}".encode() for v in values[:1000]] + [f"{v:.9g}".encode() for v in values]
    tokens += [b"nan", b"-inf", b"1e400", b"+.5", b"5.", b"1E+05", b"007", b"-0"]
    bad = [b"1.2.3", b"1e", b"e5", b".", b"-", b"1_0", b"0x1p3", b"1e5e", b"--1", b"1-", b""]
    tokens += bad
    data = b" ".join(tokens)
    buf = np.frombuffer(data, np.uint8)
    lengths = np.array([len(t) for t in tokens])
    starts = np.concatenate([[0], np.cumsum(lengths + 1)[:-1]])
    parsed, ok = parse_floats(buf, starts, starts + lengths)
    for token, value, good in zip(tokens, parsed, ok, strict=True):
        if token in bad:
            assert not good, token
        else:
            assert good and struct.pack("<d", value) == struct.pack("<d", float(token)) or (
                np.isnan(value) and token == b"nan"), token
    ints = [b"1", b"-12", b"+7", b"123456789012345", b"1.0", b"-", b"1234567890123456"]
    buf = np.frombuffer(b" ".join(ints), np.uint8)
    lengths = np.array([len(t) for t in ints])
    starts = np.concatenate([[0], np.cumsum(lengths + 1)[:-1]])
    values, ok = parse_ints(buf, starts, starts + lengths)
    assert ok.tolist() == [True, True, True, True, False, False, False]
    assert values[:4].tolist() == [1, -12, 7, 123456789012345]


# --- info and imports --------------------------------------------------------------------------

def test_info_lists_parts_materials_and_warnings(tmp_path):
    write(tmp_path, "lib.mtl", "newmtl red\nKd 1 0 0\nKe 1 1 1\nnewmtl green\nKd 0 1 0\n"
                               "illum 1\n")
    text = ("mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\no left\nusemtl red\nf 1 2 3\n"
            "f 1 2 4\no right\nusemtl green\nf 1 3 4\n")
    path = write(tmp_path, "two.obj", text)
    result = run_cli("info", path)
    assert result.returncode == 0, result.stderr
    assert "parts               2" in result.stdout
    assert "left: 2 triangles, open, material 'red' (mtl, full: ka 0.1 0.1 0.1, kd 1 0 0" \
        in result.stdout
    assert "right: 1 triangles, open, material 'green' (mtl, ambient+diffuse" in result.stdout
    assert "lib.mtl: ignored (outside the Phong model): Ke" in result.stdout
    report = json.loads(run_cli("info", path, "--json").stdout)
    parts = report["objects"][0]["parts"]
    assert [(p["name"], p["faces"], p["material"]["name"], p["material"]["lighting"])
            for p in parts] == [("left", 2, "red", "full"), ("right", 1, "green",
                                                              "ambient+diffuse")]
    assert parts[0]["material"]["kd"] == [1.0, 0.0, 0.0]


@pytest.mark.parametrize("name", ["m.ply", "m.obj", "m.off", "m.stl"])
def test_reading_these_formats_does_not_import_trimesh(tmp_path, name):
    files = {"m.ply": ply_bytes("binary_little_endian", [("float", "x"), ("float", "y"),
                                                         ("float", "z")],
                                [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
                                ["list uchar int vertex_indices"], [([0, 1, 2],)]),
             "m.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
             "m.off": b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
             "m.stl": b"solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                      b"vertex 0 1 0\nendloop\nendfacet\nendsolid s\n"}
    path = write(tmp_path, name, files[name])
    modules = modules_loaded_by("import argparse\nfrom app.info import info_main\n"
                                f"info_main(argparse.Namespace(path={path!r}, json=True))")
    assert "app.meshes.readers.numbers" in modules  # the check sees real imports
    assert not loaded_from(modules, "trimesh", "scipy")
