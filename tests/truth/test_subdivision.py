"""Loop subdivision that keeps the mesh's creases (app/meshes/subdivision.py), the geometry of
the stand-in truth (app/truth/stand_in.py)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from PIL import Image

from app.cli import main as cli_main
from app.loading import load
from app.meshes import load_mesh
from app.meshes.normals import face_geometry
from app.meshes.subdivision import crease_edges, loop_subdivide_creased, subdivide_once
from app.meshes.topology import edge_pairs
from app.prepared import MeshCache, prepare_scene
from app.resources import default_scene_path
from app.scene import Camera, Scene, SceneObject
from app.truth.stand_in import subdivided_scene

# Coordinates are O(1); a level sums at most ~k + 1 terms of O(1) weights, in another order
# than trimesh's: each result differs by a few ulps of 1 (2.2e-16). Two levels: below 1e-13.
ROUNDING = 1e-13
DEFAULT_CREASE = SceneObject.crease_angle


def _corner_positions(vertices, faces):
    """(F, 3, 3) each face's corner positions: compares meshes whatever their vertex order."""
    return np.asarray(vertices)[np.asarray(faces)]


def _normal_angles(vertices, faces):
    """Degrees between the normals of the two faces across each edge shared by two faces,
    with each pair's first directed edge id."""
    normals = face_geometry(vertices, faces)[0]
    first, second, _ = edge_pairs(faces, len(vertices))
    cosine = np.clip((normals[first // 3] * normals[second // 3]).sum(axis=1), -1.0, 1.0)
    return np.degrees(np.arccos(cosine)), first


@pytest.mark.parametrize("spec", ["builtin:icosphere?subdivisions=2", "builtin:torus"])
@pytest.mark.parametrize("levels", [1, 2])
def test_a_mesh_without_creases_gives_trimeshs_loop_subdivision(spec, levels):
    mesh = load_mesh(spec)
    assert not crease_edges(mesh.positions, mesh.faces, DEFAULT_CREASE).any()
    vertices, faces = loop_subdivide_creased(mesh.positions, mesh.faces, levels, DEFAULT_CREASE)
    expected = trimesh.remesh.subdivide_loop(mesh.positions, mesh.faces, iterations=levels)
    assert faces.shape == expected[1].shape == (4 ** levels * len(mesh.faces), 3)
    assert len(vertices) == len(expected[0])
    np.testing.assert_allclose(_corner_positions(vertices, faces),
                               _corner_positions(*expected), rtol=0, atol=ROUNDING)


@pytest.mark.parametrize("levels", [1, 2])
def test_a_cube_keeps_its_faces_flat_and_its_corners_fixed(levels):
    cube = load_mesh("builtin:cube")  # the unit cube about the origin, split per face
    vertices, faces = loop_subdivide_creased(cube.positions, cube.faces, levels, DEFAULT_CREASE)
    assert len(faces) == 12 * 4 ** levels
    # every fine vertex on the cube's surface, exactly (the rules' weights are dyadic)
    assert (np.abs(vertices).max(axis=1) == 0.5).all()
    # every fine face inside one face of the cube (a shared coordinate at +-0.5)
    corners = _corner_positions(vertices, faces)
    on_one_side = (np.abs(corners) == 0.5).all(axis=1).any(axis=1)
    assert on_one_side.all()
    # the eight corners come first (welded, in order) and are not moved
    welded = np.unique(cube.positions, axis=0)
    assert len(welded) == 8
    assert np.array_equal(np.unique(vertices[:8], axis=0), welded)


def _default_cylinder():
    scene = load(default_scene_path(), MeshCache())
    (cylinder,) = [obj for obj in scene.objects if obj.mesh.startswith("builtin:cylinder")]
    return replace(scene, objects=(cylinder,)), cylinder


@pytest.mark.parametrize("levels", [1, 2])
def test_the_default_cylinders_rim_stays_sharp_and_in_its_plane(levels):
    scene, cylinder = _default_cylinder()
    fine = subdivided_scene(prepare_scene(scene), levels).objects[0]
    assert fine.spec.crease_angle == cylinder.crease_angle == 40.0
    positions = fine.mesh.positions + fine.mesh.center  # the file's coordinates
    normals = fine.mesh.normals
    half_height = 0.7  # height=1.4 about the origin, axis z
    side = np.abs(normals[:, 2]) < 0.5  # vertices of the side (normals near the xy plane)
    rim = side & (np.abs(positions[:, 2]) > half_height - 0.25 / 2 ** levels)
    # the rim polygon: 12 sections, each edge halved per level, on both rims
    assert rim.sum() == 2 * 12 * 2 ** levels
    assert np.array_equal(np.abs(positions[rim, 2]), np.full(rim.sum(), half_height))
    assert (np.abs(normals[rim, 2]) < 1e-12).all()  # the side's normals stay horizontal
    # ... and the caps' vertices at the same positions carry the cap's normal: the normals,
    # computed with the object's crease angle, still split along the rim
    cap = ~side
    assert np.allclose(np.abs(normals[cap, 2]), 1.0, rtol=0, atol=1e-12)
    cap_points = {tuple(p) for p in np.round(positions[cap], 12)}
    assert all(tuple(p) in cap_points for p in np.round(positions[rim], 12))


def _tube():
    tube = load_mesh("builtin:tube?sweep=180")
    welded = trimesh.Trimesh(tube.positions, tube.faces, process=True)
    return np.asarray(welded.vertices), np.asarray(welded.faces)


def _corner_edges(faces):
    """(3F, 2) each face's edge (corner c's vertex, the next corner's)."""
    return np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)


def _boundary_edges(faces):
    edges = np.sort(_corner_edges(faces), axis=1)
    unique, count = np.unique(edges, axis=0, return_counts=True)
    return unique[count == 1]


def test_an_open_surfaces_boundary_follows_the_crease_rule_and_keeps_its_corners():
    """A half tube (a half cylinder's side, 16 sections, one row): its boundary is two half
    circles (turning 11.25 degrees at each vertex) and two straight sides along the axis,
    meeting them at right angles in four corners."""
    positions, faces = _tube()
    boundary = _boundary_edges(faces)
    assert not (crease_edges(positions, faces, DEFAULT_CREASE)
                & ~np.isin(_corner_edges(faces), boundary).all(axis=1)).any()  # no dihedral
    vertices, fine_faces = loop_subdivide_creased(positions, faces, 1, DEFAULT_CREASE)
    ends = np.unique(boundary)
    assert np.array_equal(ends, np.arange(len(positions)))  # every vertex on the boundary
    neighbour_sum = np.zeros_like(positions)
    np.add.at(neighbour_sum, boundary[:, 0], positions[boundary[:, 1]])
    np.add.at(neighbour_sum, boundary[:, 1], positions[boundary[:, 0]])
    assert (np.bincount(boundary.ravel()) == 2).all()  # each on one boundary curve
    corners = (np.abs(positions[:, 0]) == 0.5) & (np.abs(positions[:, 2]) == 0.5)
    assert corners.sum() == 4
    expected = np.where(corners[:, None], positions, 0.75 * positions + neighbour_sum / 8)
    np.testing.assert_allclose(vertices[:len(positions)], expected, rtol=0, atol=ROUNDING)
    twice = loop_subdivide_creased(positions, faces, 2, DEFAULT_CREASE)[0]
    assert np.array_equal(twice[:len(positions)][corners], positions[corners])  # still
    # the fine boundary: each coarse boundary edge halved at its midpoint
    fine_boundary = _boundary_edges(fine_faces)
    assert len(fine_boundary) == 2 * len(boundary)
    midpoints = (positions[boundary[:, 0]] + positions[boundary[:, 1]]) / 2
    fine_points = vertices[np.unique(fine_boundary)]
    distance = np.linalg.norm(fine_points[:, None] - midpoints[None], axis=2).min(axis=0)
    assert (distance < ROUNDING).all()


def _skirted_disc(count=16, tilt=40.0):
    """A flat disc (a fan about the centre, radius 1) with a skirt going down from its rim
    at `tilt` degrees, then bending back 30 degrees: an open surface whose rim folds by
    a little more than `tilt` degrees between face normals (its faces are chords)."""
    angle = 2 * np.pi * np.arange(count) / count
    def ring(radius, z):
        return np.stack([radius * np.cos(angle), radius * np.sin(angle), np.full(count, z)],
                        axis=1)
    z1 = -0.5 * np.tan(np.radians(tilt))
    z2 = z1 - 0.5 * np.tan(np.radians(tilt - 30.0))
    positions = np.vstack([[[0.0, 0.0, 0.0]], ring(1.0, 0.0), ring(1.5, z1), ring(2.0, z2)])
    faces = []
    for i in range(count):
        j = (i + 1) % count
        faces.append([0, 1 + i, 1 + j])
        for k in range(2):
            a, b = 1 + k * count + i, 1 + k * count + j
            faces += [[a, a + count, b + count], [a, b + count, b]]
    return positions, np.array(faces)


def test_only_the_halves_of_crease_edges_are_creases_at_the_next_level():
    positions, faces = _skirted_disc()
    crease = crease_edges(positions, faces, 35.0)  # the rim (40.5 degrees) and the boundary
    assert crease.sum() == 16 + 16 + 16  # rim edges (two corner edges each), the boundary
    vertices, fine_faces, fine_crease = subdivide_once(positions, faces, crease)
    coarse = {tuple(sorted(edge)) for edge in _corner_edges(faces)[crease]}
    start, end = fine_faces.ravel(), np.roll(fine_faces, -1, axis=1).ravel()
    halves = 0
    for a, b, flagged in zip(start, end, fine_crease, strict=True):
        even, odd = min(a, b), max(a, b)
        is_half = bool(even < len(positions) <= odd and any(
            np.array_equal(vertices[odd], (positions[even] + positions[other]) / 2)
            for other in range(len(positions)) if tuple(sorted((even, other))) in coarse))
        assert flagged == is_half
        halves += is_half
    assert halves == 2 * crease.sum()


def test_an_open_mesh_creased_only_at_its_boundary_gives_trimeshs_subdivision():
    """With a crease angle of 43 degrees the rim (40.5 between face normals) is smooth and
    the outer boundary (turning 22.5 degrees at each vertex) is the only crease. No interior
    edge joins two boundary vertices here, so trimesh's boundary rule is the crease rule: two
    levels equal trimesh's."""
    positions, faces = _skirted_disc()
    assert crease_edges(positions, faces, 43.0).sum() == 16  # the outer boundary's edges
    twice = loop_subdivide_creased(positions, faces, 2, 43.0)
    expected = trimesh.remesh.subdivide_loop(positions, faces, iterations=2)
    np.testing.assert_allclose(_corner_positions(*twice), _corner_positions(*expected),
                               rtol=0, atol=ROUNDING)


def _fin_and_bow_tie():
    """Three triangles on edge 0-1 (non-manifold); a fourth meets them at vertex 1 only and
    a fifth meets it at vertex 5 only (bow ties)."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1],
                          [2, 1, 0], [2, -1, 0], [3, 1, 0.5], [3, -1, 0.5]], dtype=float)
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [1, 5, 6], [5, 7, 8]])
    return positions, faces


@pytest.mark.parametrize("levels", [1, 2])
def test_non_manifold_and_bow_tie_input_subdivides_with_creases_there(levels):
    positions, faces = _fin_and_bow_tie()
    crease = crease_edges(positions, faces, DEFAULT_CREASE)
    assert crease.all()  # every edge: shared by three faces, or a boundary
    vertices, fine_faces = loop_subdivide_creased(positions, faces, levels, DEFAULT_CREASE)
    assert np.isfinite(vertices).all()
    assert len(fine_faces) == len(faces) * 4 ** levels
    # vertices 0, 1 and 5 each end three crease edges or more: corners, fixed
    np.testing.assert_array_equal(vertices[[0, 1, 5]], positions[[0, 1, 5]])


def test_the_stand_in_of_a_non_manifold_mesh_is_prepared():
    positions, faces = _fin_and_bow_tie()
    cache = MeshCache()
    cache.put_arrays("fin", positions, faces)
    scene = Scene(camera=Camera(eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0)),
                  objects=(SceneObject(mesh="fin"),))
    fine = subdivided_scene(prepare_scene(scene, cache), 1)
    assert fine.face_count == 4 * len(faces)
    assert np.isfinite(fine.objects[0].mesh.positions).all()


def test_render_error_map_of_a_non_manifold_file_measures_against_its_stand_in(tmp_path):
    """Loop subdivision without creases refuses a connected mesh with an edge of three
    faces; this one makes that edge a crease and carries on."""
    positions, faces = _fin_and_bow_tie()
    mesh = tmp_path / "fin.obj"
    mesh.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in positions)
                    + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces))
    out = tmp_path / "fin.png"
    assert cli_main(["render", str(mesh), "-o", str(out), "--size", "128x96",
                     "--error-map"]) == 0
    with Image.open(out) as image:
        assert image.size == (128, 96)
        assert image.info["truth"] == ("truth: Phong on a 4× finer mesh (5 faces "
                                       "Loop-subdivided to 20; not exact)")
