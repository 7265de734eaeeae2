"""Mesh files with materials and vertex colours, written by the tests that need them.

- `three_materials_obj`: an OBJ of a floor (first: no material; `usemtl` lasts until the next
  one) and three icospheres (objects `red`, `green`, `blue`), with an MTL library: red every
  term (illum 2), green ambient and diffuse (illum 1), blue unlit (illum 0), and one key
  shadelab ignores (Ke).
- `painted_ply`: an icosphere whose vertex colours vary with position (binary PLY, uchar).
- `painted_obj`: the same as an OBJ with `v x y z r g b` lines and colour seams (the two
  halves of the sphere meet with different colours at shared positions).
"""

from __future__ import annotations

import numpy as np

from app.meshes.builtins import builtin_arrays

SPHERE = "builtin:icosphere?subdivisions=2"
MTL = """# three materials
newmtl red
Ka 0.3 0.05 0.05
Kd 0.8 0.1 0.1
Ks 0.6 0.6 0.6
Ns 40
illum 2
Ke 0.1 0 0
newmtl green
Ka 0.05 0.3 0.05
Kd 0.1 0.7 0.2
Ks 0.9 0.9 0.9
Ns 10
illum 1
newmtl blue
Ka 0 0 0
Kd 0.2 0.3 0.9
Ks 0 0 0
illum 0
"""
RED_KD, GREEN_KD, BLUE_KD = (0.8, 0.1, 0.1), (0.1, 0.7, 0.2), (0.2, 0.3, 0.9)


def _sphere(radius=0.45, offset=(0.0, 0.0, 0.0)):
    positions, faces = builtin_arrays(SPHERE)
    return positions * radius + np.asarray(offset), faces


def three_materials_obj(folder, name="three.obj"):
    (folder / "three.mtl").write_text(MTL)
    lines, base = ["mtllib three.mtl"], 1
    pieces = [("floor", None, (np.array([[-1.6, -0.5, -0.8], [1.6, -0.5, -0.8],
                                         [1.6, -0.5, 0.8], [-1.6, -0.5, 0.8]]),
                               np.array([[0, 2, 1], [0, 3, 2]]))),
              ("red", "red", _sphere(offset=(-1.0, 0.0, 0.0))),
              ("green", "green", _sphere(offset=(0.0, 0.0, 0.0))),
              ("blue", "blue", _sphere(offset=(1.0, 0.0, 0.0)))]
    for object_name, material, (positions, faces) in pieces:
        lines.append(f"o {object_name}")
        lines += ["v " + " ".join(repr(float(c)) for c in p) for p in positions]
        if material:
            lines.append(f"usemtl {material}")
        lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in faces]
        base += len(positions)
    path = folder / name
    path.write_text("\n".join(lines) + "\n")
    return path


def sphere_colors(positions) -> np.ndarray:
    """Colours in [0.05, 0.95] that vary smoothly over the sphere."""
    unit = positions / np.linalg.norm(positions, axis=1, keepdims=True)
    return 0.05 + 0.9 * (unit * 0.5 + 0.5)


def painted_ply(folder, name="painted.ply"):
    positions, faces = _sphere(radius=1.0)
    colors = np.round(sphere_colors(positions) * 255).astype(np.uint8)
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(positions)}\n"
              "property float x\nproperty float y\nproperty float z\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
              "end_header\n").encode()
    vertex = np.zeros(len(positions), dtype=[("p", "<f4", 3), ("c", "u1", 3)])
    vertex["p"], vertex["c"] = positions, colors
    face = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<i4", 3)])
    face["n"], face["i"] = 3, faces
    path = folder / name
    path.write_bytes(header + vertex.tobytes() + face.tobytes())
    return path, colors / 255.0


def painted_obj(folder, name="painted.obj"):
    """Vertex colours with a seam: the faces above y = 0 use their own copies of their
    vertices, coloured white; those below keep the sphere's colours; the two meet on the
    equator at equal positions with different colours."""
    positions, faces = _sphere(radius=1.0)
    colors = sphere_colors(positions)
    upper = positions[faces].mean(axis=1)[:, 1] > 0
    top = np.unique(faces[upper])
    copies = {int(v): len(positions) + i for i, v in enumerate(top)}
    positions = np.vstack([positions, positions[top]])
    colors = np.vstack([colors, np.ones((len(top), 3))])
    faces = faces.copy()
    faces[upper] = np.vectorize(copies.get)(faces[upper])
    lines = ["v " + " ".join(repr(float(c)) for c in (*p, *c))
             for p, c in zip(positions, colors, strict=True)]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path = folder / name
    path.write_text("\n".join(lines) + "\n")
    return path


def materials_gltf(folder, name="materials.gltf"):
    """A glTF of three primitives (spheres) with a metallic-roughness material, an unlit one
    and a white dielectric whose COLOR_0 (linear) paints it; through tests/meshes' builder."""
    from tests.meshes.gltf_builder import GltfBuilder

    builder = GltfBuilder()
    positions, faces = builtin_arrays(SPHERE)
    primitives = []
    materials = [
        {"name": "gold", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.7, 0.3, 1.0],
                                                  "metallicFactor": 0.5,
                                                  "roughnessFactor": 0.4}},
        {"name": "flat", "extensions": {"KHR_materials_unlit": {}},
         "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.8, 1.0]}},
        {"name": "painted", "pbrMetallicRoughness": {"metallicFactor": 0.0,
                                                     "roughnessFactor": 0.6}},
    ]
    for i, properties in enumerate(materials):
        placed = positions * 0.45 + [i - 1.0, 0.0, 0.0]
        primitive = builder.primitive(placed.astype(np.float32),
                                      faces.astype(np.uint16).ravel(),
                                      material=builder.material(**properties))
        if properties["name"] == "painted":
            primitive["attributes"]["COLOR_0"] = builder.accessor(
                (sphere_colors(positions) ** 2.2).astype(np.float32))  # linear
        primitives.append(primitive)
    builder.json.setdefault("extensionsUsed", []).append("KHR_materials_unlit")
    builder.node(builder.mesh(*primitives))
    return builder.write_gltf(folder / name)
