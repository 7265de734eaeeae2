"""The fitted scene shows every mesh lit, whichever way it winds (app/fitted_scene.py,
docs/model.md#the-fitted-scene): no covered pixel gets ambient light alone where a light
faces the side of the surface the camera sees.

Per covered pixel (GL float32 frame), its triangle's geometric normal turned towards the eye
is the side seen; a light faces it when L·N > FACING. Where one does, the diffuse term adds at
least kd·i_d·FACING = 0.75·0.22·0.2 = 0.033 (the dimmer fill light) to the ambient ka·i_a: a
pixel at or below ka·i_a + UNLIT_MARGIN is unlit. FACING keeps away from grazing light, where
a vertex normal (Gouraud, Phong) may lean the other way from the face's; EDGE_ON leaves out the
triangles the camera sees within ~3° of edge-on: on a silhouette the back triangle of a closed
mesh may win a pixel the front one just misses, and which side it shows is not defined there.
"""

from __future__ import annotations

import numpy as np
import pytest

from app import api
from app.fitted_scene import AMBIENT, NEUTRAL, fitted_scene
from app.meshes.builtins import builtin_arrays
from app.prepared import prepare_scene
from app.scene_parts import resolve_parts
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms

pytestmark = pytest.mark.gl

SIZE = (96, 72)
FACING = 0.2
EDGE_ON = 0.05  # |cos| between the view direction and the triangle's normal
UNLIT_MARGIN = 0.01
AMBIENT_ONLY = max(NEUTRAL.ka) * max(AMBIENT)


def write_off(path, positions, faces):
    lines = ["OFF", f"{len(positions)} {len(faces)} 0"]
    lines += [" ".join(repr(float(c)) for c in p) for p in positions]
    lines += ["3 " + " ".join(str(int(i)) for i in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def back_facing_triangle(tmp_path):
    """One triangle whose front faces -z: the fitted camera (in front, +z) sees its back."""
    return write_off(tmp_path / "triangle.off", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 2, 1]])


def open_terrain(tmp_path):
    """A bumpy open surface wound to face away from the camera (down its -z)."""
    n = 12
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))
    z = 0.25 * np.sin(2.5 * x) * np.cos(2.0 * y)
    positions = np.c_[x.ravel(), y.ravel(), z.ravel()]
    faces = []
    for row in range(n - 1):
        for col in range(n - 1):
            a, b = row * n + col, row * n + col + 1
            c, d = a + n, b + n
            faces += [[a, c, b], [b, c, d]]  # clockwise seen from +z
    return write_off(tmp_path / "terrain.off", positions, faces)


def inward_sphere(tmp_path):
    """A closed icosphere wound inwards (every face reversed)."""
    positions, faces = builtin_arrays("builtin:icosphere?subdivisions=2")
    return write_off(tmp_path / "inward.off", positions, faces[:, ::-1])


CASES = {"back-facing triangle": back_facing_triangle, "open terrain": open_terrain,
         "inward-wound sphere": inward_sphere}


def face_geometry_world(prepared):
    """Per prepared face id: world centroid and unit geometric normal."""
    centroids, normals = [], []
    for obj in prepared.objects:
        corners = obj.mesh.positions[obj.mesh.faces]  # recentred model coordinates
        world = corners @ obj.model[:3, :3].T + obj.model[:3, 3]
        cross = np.cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0])
        normals.append(cross / np.linalg.norm(cross, axis=1, keepdims=True))
        centroids.append(world.mean(axis=1))
    return np.concatenate(centroids), np.concatenate(normals)


def lit_where_a_light_faces(prepared, frame) -> tuple[int, int]:
    """(covered pixels a light faces, those of them that got ambient light only)."""
    scene = prepared.scene
    centroid, normal = face_geometry_world(prepared)
    to_eye = np.asarray(scene.camera.eye, np.float64) - centroid
    cos_view = np.einsum("ij,ij->i", to_eye, normal) / np.linalg.norm(to_eye, axis=1)
    seen = np.where((cos_view >= 0)[:, None], normal, -normal)  # the side the camera sees
    facing = np.zeros(len(seen), bool)
    for light in scene.lights:
        if light.kind == "point":
            to_light = np.asarray(light.position) - centroid
            to_light /= np.linalg.norm(to_light, axis=1, keepdims=True)
        else:
            to_light = np.broadcast_to(light.direction, seen.shape)
        facing |= np.einsum("ij,ij->i", to_light, seen) > FACING
    facing &= np.abs(cos_view) > EDGE_ON
    covered = frame.face >= 0
    faced = covered & facing[np.where(covered, frame.face, 0)]
    unlit = faced & (frame.color.max(axis=-1) <= AMBIENT_ONLY + UNLIT_MARGIN)
    return int(faced.sum()), int(unlit.sum())


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("mode", MODE_NAMES)
def test_no_pixel_a_light_faces_is_left_unlit(tmp_path, case, mode):
    path = CASES[case](tmp_path)
    prepared = api.prepare(api.load(path))
    frame = api.render(prepared, mode, size=SIZE)
    assert np.isfinite(frame.color).all()
    faced, unlit = lit_where_a_light_faces(prepared, frame)
    assert faced > 200, f"{case}: the test needs pixels a light faces ({faced})"
    assert unlit == 0, f"{case} ({mode}): {unlit} of {faced} pixels a light faces are unlit"


@pytest.mark.parametrize("case", CASES)
def test_lit_one_sided_as_wound_they_would_be_unlit(tmp_path, case):
    """The negative control: the same scenes lit one-sided with the file's winding leave
    most of what the camera sees unlit, so the check above can fail."""
    from dataclasses import replace

    scene = api.load(CASES[case](tmp_path))
    as_wound = replace(scene, objects=tuple(replace(obj, two_sided=False, winding="file")
                                            for obj in scene.objects))
    prepared = prepare_scene(as_wound)
    frame = api.render(prepared, "phong", size=SIZE)
    faced, unlit = lit_where_a_light_faces(prepared, frame)
    assert unlit > 0.5 * faced, (case, unlit, faced)


def test_the_fitted_scene_decides_two_sidedness_and_winding_per_part(tmp_path):
    """Open parts two-sided, closed ones one-sided (their programs say so); an inward-wound
    closed mesh reversed, and info and the warnings say it."""
    from app.info import info_report

    scene = api.load(inward_sphere(tmp_path))
    prepared = api.prepare(scene)
    (obj,) = prepared.objects
    assert obj.mesh.closed and obj.mesh.winding_reversed and obj.mesh.signed_volume < 0
    assert not obj.two_sided
    assert not frame_uniforms(prepared).objects[0].specialisation.two_sided
    assert any("drawn with its winding reversed" in w for w in obj.mesh.warnings)
    stats = info_report(str(tmp_path / "inward.off"))["objects"][0]
    assert stats["winding_reversed"] and stats["closed"] and stats["signed_volume"] < 0
    terrain = api.prepare(api.load(open_terrain(tmp_path)))
    assert not terrain.objects[0].mesh.closed and terrain.objects[0].two_sided
    assert frame_uniforms(terrain).objects[0].specialisation.two_sided
    outward = resolve_parts(api.load("builtin:icosphere?subdivisions=1"), api._MESHES)
    prepared_outward = prepare_scene(outward)
    assert not prepared_outward.objects[0].mesh.winding_reversed
    assert not prepared_outward.objects[0].two_sided



def light_budget(scene, points):
    """Per channel, the most ambient + diffuse light gives a white (ka = kd = 1) surface at
    any of `points`: the ambient intensity plus |Σ i_d L| (the normal facing the lights' sum
    gets the most; a normal facing only one light gets less)."""
    directions = []
    for light in scene.lights:
        to_light = (np.asarray(light.position) - points if light.kind == "point"
                    else np.broadcast_to(light.direction, points.shape))
        directions.append(to_light / np.linalg.norm(to_light, axis=1, keepdims=True))
    lit = list(zip(scene.lights, directions, strict=True))
    peak = [np.linalg.norm(sum(light.diffuse[c] * d for light, d in lit), axis=1)
            for c in range(3)]
    return np.asarray(scene.ambient) + np.max(peak, axis=1)


def test_ambient_and_both_lights_together_stay_within_one():
    """The light budget (app/fitted_scene.py): over the framed ball (radius 1: the mesh's
    bounding sphere) white cannot clip, and the budget is nearly all used."""
    scene = fitted_scene((), (0.0, 0.0, 0.0), 1.0)
    rng = np.random.default_rng(7)
    points = rng.normal(size=(20_000, 3))
    points *= rng.random((len(points), 1)) ** (1 / 3) / np.linalg.norm(points, axis=1,
                                                                        keepdims=True)
    budget = light_budget(scene, points)
    assert (budget <= 1.0).all(), budget
    assert (budget > 0.95).all(), budget


WHITE_AND_RED = {"white, Ka = Kd = 1": "Ka 1 1 1\nKd 1 1 1\nKs 0 0 0\n",
                 "red, Ka = Kd (McGuire's wall)": "Ka 1 0.065 0.05\nKd 1 0.065 0.05\nKs 0 0 0\n",
                 "Blender's Ka 1": "Ka 1 1 1\nKd 0.8 0.8 0.8\nKs 0 0 0\n"}


@pytest.mark.parametrize("material", WHITE_AND_RED)
@pytest.mark.parametrize("mode", MODE_NAMES)
def test_a_file_ka_equal_to_kd_or_one_is_shaded_not_clipped(tmp_path, material, mode):
    """A sphere whose MTL says Ka = Kd (or Ka 1): no covered pixel reaches 1 (ks = 0: no
    highlight), and the shading spans a range (lit side well above the ambient-only side)."""
    positions, faces = builtin_arrays("builtin:icosphere?subdivisions=3")
    (tmp_path / "m.mtl").write_text("newmtl m\n" + WHITE_AND_RED[material] + "illum 2\n")
    lines = ["mtllib m.mtl", "usemtl m"] + [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in positions]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    (tmp_path / "sphere.obj").write_text("\n".join(lines) + "\n")
    frame = api.render(api.prepare(api.load(tmp_path / "sphere.obj")), mode, size=SIZE)
    assert np.isfinite(frame.color).all()
    peak = frame.color[frame.face >= 0].max(axis=-1)
    assert peak.size > 1000
    assert peak.max() <= 1.0 + 1e-5, f"{material} ({mode}) clips: {peak.max()}"
    assert np.percentile(peak, 95) - np.percentile(peak, 5) > 0.3, material


def plane_lit_from_behind(tmp_path, ka: str):
    """A square the fitted camera sees at ~80° from its normal, with both the key light and
    the directions away from the camera behind it (as in assimp's regr_3429812.obj): only a
    light at the camera reaches the side seen. Its MTL says `Ka {ka}`, Kd 1."""
    seen = np.array([0.39, -0.86, 0.33])
    seen /= np.linalg.norm(seen)
    u = np.cross(seen, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    w = np.cross(seen, u)
    corners = [(-u - w), (u - w), (u + w), (-u + w)]
    (tmp_path / "plane.mtl").write_text(f"newmtl m\nKa {ka}\nKd 1 1 1\nKs 0 0 0\n")
    lines = ["mtllib plane.mtl", "usemtl m"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in corners] + ["f 1 2 3 4"]
    (tmp_path / "plane.obj").write_text("\n".join(lines) + "\n")
    return tmp_path / "plane.obj"


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_a_surface_the_key_light_is_behind_is_lit_by_the_fill_at_the_camera(tmp_path, mode):
    """Its Ka 0 is not used (the fitted scene's ka is kd): the ambient level kd·i_a shows, and
    the fill at the camera adds to it; the key light gives nothing (the check of that: the
    key's N·L at the plane is negative)."""
    path = plane_lit_from_behind(tmp_path, "0 0 0")
    prepared = api.prepare(api.load(path))
    scene = prepared.scene
    key = np.asarray(scene.lights[0].position)
    _, normal = face_geometry_world(prepared)
    to_eye = np.asarray(scene.camera.eye) - prepared.objects[0].model[:3, 3]
    side = normal[0] if normal[0] @ to_eye > 0 else -normal[0]
    assert side @ (key - prepared.objects[0].model[:3, 3]) < 0  # the key is behind it
    assert prepared.objects[0].spec.material.ka == (1.0, 1.0, 1.0)
    frame = api.render(prepared, mode, size=SIZE)
    peak = frame.color[frame.face >= 0].max(axis=-1)
    assert peak.size > 300
    assert peak.min() > max(AMBIENT) + 0.02, peak.min()  # ambient kd·i_a, and the fill


def test_in_a_scene_file_the_same_plane_keeps_its_ka_0_and_is_black_without_light(tmp_path):
    """The negative control: a scene file with the fitted scene's lights minus the fill, the
    file's own Ka 0: the plane is black (what the fitted scene's choices prevent)."""
    from dataclasses import replace

    path = plane_lit_from_behind(tmp_path, "0 0 0")
    scene = api.load(path)
    key_only = replace(scene, lights=scene.lights[:1], objects=tuple(
        replace(obj, material=replace(obj.material, ka=(0.0, 0.0, 0.0)))
        for obj in scene.objects))
    frame = api.render(prepare_scene(key_only), "phong", size=SIZE)
    assert frame.color[frame.face >= 0].max() == 0.0


def metal_cube_gltf(tmp_path):
    """A cube whose glTF material gives only a base colour: metallicFactor defaults to 1 (the
    specification's default), so the mapping gives kd = 0 and ks = the base colour (as in
    trimesh's mode5.gltf, or a file whose metallic-roughness texture shadelab ignores)."""
    from tests.meshes.gltf_builder import GltfBuilder

    builder = GltfBuilder()
    positions, faces = builtin_arrays("builtin:cube")
    material = builder.material(name="metal", pbrMetallicRoughness={
        "baseColorFactor": [0.8, 0.3, 0.2, 1.0], "roughnessFactor": 0.5})
    builder.node(builder.mesh(builder.primitive(positions.astype(np.float32),
                                                faces.astype(np.uint16).ravel(),
                                                material=material)))
    return builder.write_gltf(tmp_path / "metal.gltf")


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_a_metal_keeps_the_ambient_its_format_maps_and_is_not_black(tmp_path, mode):
    """glTF has no ambient coefficient: its reader maps ka = kd + ks (at most 1), the light
    from everywhere returned by the diffuse and the specular reflection alike. The fitted
    scene keeps that ka (ka = kd is for files that write a Ka of their own): a metal, kd = 0,
    is its base colour dimmed by the ambient light, not black. With ka = kd = 0 every covered
    pixel away from the key light's highlight would be 0."""
    from app.meshes.gltf.materials import displayed

    prepared = api.prepare(api.load(metal_cube_gltf(tmp_path)))
    material = prepared.objects[0].spec.material
    base = displayed([0.8, 0.3, 0.2])
    np.testing.assert_allclose(material.kd, 0.0, atol=1e-12)
    np.testing.assert_allclose(material.ka, base, atol=1e-12)
    frame = api.render(prepared, mode, size=SIZE)
    assert np.isfinite(frame.color).all()
    red = frame.color[frame.face >= 0][:, 0]
    assert red.size > 1000
    # ambient alone gives the red channel ka·i_a = base·0.2; float32 rounding is far below 1e-4
    assert red.min() >= base[0] * AMBIENT[0] - 1e-4, red.min()
