"""Polygon triangulation: convex polygons fanned, concave ones ear-clipped, bad ones refused."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.meshes.polygons import PolygonError, triangulate_faces, triangulate_polygons


def newell_area(corners: np.ndarray) -> float:
    """A planar polygon's area from its corners alone (no triangulation involved)."""
    return float(np.linalg.norm(np.cross(corners, np.roll(corners, -1, axis=0)).sum(axis=0))) / 2


def triangle_areas(corners: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    p = corners[triangles]
    return np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) / 2


def winding_numbers(outline: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Winding number of a closed 2D outline about each point (crossing rule)."""
    a, b = outline, np.roll(outline, -1, axis=0)
    px, py = points[:, None, 0], points[:, None, 1]
    left = (b[:, 0] - a[:, 0]) * (py - a[:, 1]) - (b[:, 1] - a[:, 1]) * (px - a[:, 0])
    up = (a[:, 1] <= py) & (b[:, 1] > py) & (left > 0)
    down = (a[:, 1] > py) & (b[:, 1] <= py) & (left < 0)
    return up.sum(axis=1) - down.sum(axis=1)


def coverage(outline: np.ndarray, triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """How many triangles cover each point."""
    t = outline[triangles]  # (T, 3, 2)
    inside = np.ones((len(points), len(t)), dtype=bool)
    for i in range(3):
        a, b = t[:, i], t[:, (i + 1) % 3]
        side = (b[:, 0] - a[:, 0]) * (points[:, None, 1] - a[:, 1]) \
            - (b[:, 1] - a[:, 1]) * (points[:, None, 0] - a[:, 0])
        inside &= side > 0
    return inside.sum(axis=1)


def assert_tiles(outline, triangles) -> None:
    """Independently of the triangulator: at sample points (an irrational grid, so none lies
    on an edge), the triangles cover exactly the points the outline winds around, once."""
    outline = np.asarray(outline, dtype=float)
    low, high = outline.min(axis=0), outline.max(axis=0)
    ticks = (np.arange(60) + np.sqrt(2) % 1) / 60
    grid = np.stack(np.meshgrid(ticks, ticks * 0.999 + 0.0007), axis=-1).reshape(-1, 2)
    points = low + grid * (high - low)
    expected = winding_numbers(outline, points)
    assert set(np.unique(expected)) <= {0, 1}, "the test polygon itself is not simple"
    np.testing.assert_array_equal(coverage(outline, triangles, points), expected)


def plane_embed(points_2d, normal=(0.3, -0.5, 0.8), offset=(5.0, -2.0, 1.0)):
    """Put 2D points on a tilted plane in 3D (counter-clockwise about `normal`)."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    u = np.cross(n, [1.0, 0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    pts = np.asarray(points_2d, float)
    return pts[:, :1] * u + pts[:, 1:2] * v + np.asarray(offset)


L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
COMB = [(0, 0), (5, 0), (5, 3), (4, 3), (4, 1), (3, 1), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3),
        (0, 3)]


def test_convex_polygons_are_fanned_like_trimesh():
    hexagon = plane_embed([(np.cos(a), np.sin(a)) for a in np.arange(6) * np.pi / 3])
    triangles, fanned = triangulate_polygons(hexagon[None])
    assert fanned.all()
    assert triangles[0].tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]


@pytest.mark.parametrize("outline", [L_SHAPE, COMB, L_SHAPE[2:] + L_SHAPE[:2]])
def test_concave_polygons_are_ear_clipped_to_their_true_area(outline):
    corners = plane_embed(outline)
    triangles, fanned = triangulate_polygons(corners[None])
    assert not fanned[0]
    assert triangles.shape == (1, len(outline) - 2, 3)
    assert_tiles(outline, triangles[0])
    assert triangle_areas(corners, triangles[0]).sum() == pytest.approx(newell_area(corners),
                                                                        rel=1e-9)
    fan = np.stack([np.zeros(len(outline) - 2, int), np.arange(1, len(outline) - 1),
                    np.arange(2, len(outline))], axis=1)
    if outline is COMB:  # the fan from corner 0 really is wrong here: the check can fail
        assert triangle_areas(corners, fan).sum() > newell_area(corners) * 1.01


def test_a_hole_joined_by_a_bridge_edge_is_triangulated():
    outer = [(0, 0), (4, 0), (4, 4), (0, 4)]
    hole = [(1, 1), (1, 3), (3, 3), (3, 1)]  # clockwise
    keyhole = outer + [outer[0], hole[0]] + hole[1:] + [hole[0]]
    corners = plane_embed(keyhole)
    triangles, _ = triangulate_polygons(corners[None])
    solid = triangle_areas(corners, triangles[0]) > 0
    assert triangle_areas(corners, triangles[0])[solid].sum() == pytest.approx(16 - 4, rel=1e-9)
    assert_tiles(keyhole, triangles[0])


@pytest.mark.parametrize("outline", [
    [(np.cos(a), np.sin(a)) for a in np.arange(5) * 4 * np.pi / 5],  # pentagram
    [(0, 0), (2, 2), (2, 0), (0, 2), (-1, 1)],  # a bow-tie with a tail
])
def test_self_intersecting_polygons_are_refused(outline):
    with pytest.raises(PolygonError, match="self-intersecting"):
        triangulate_polygons(plane_embed(outline)[None])


def test_degenerate_polygons_are_fanned_and_left_to_the_zero_area_filter():
    collinear = plane_embed([(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)])
    triangles, fanned = triangulate_polygons(collinear[None])
    assert fanned[0] and triangles.shape == (1, 3, 3)


def test_polygons_bent_far_out_of_their_plane_keep_the_fan():
    """Concavity is a question for flat polygons; a strongly folded one (polygonfaces.obj)
    keeps the conventional fan rather than an ear clipping of its squashed projection."""
    folded = np.array([[-5, 0, 5], [5, 0, 5], [5, 0, -5], [-5, 0, -5], [0, 5, -5]], float)
    triangles, fanned = triangulate_polygons(folded[None])
    assert fanned[0] and triangles[0].tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]]
    slightly = plane_embed(L_SHAPE) + np.array([0, 0, 1e-4]) * np.arange(6)[:, None]
    assert not triangulate_polygons(slightly[None])[1][0]  # still ear-clipped


def test_triangulate_faces_mixes_sizes_and_keeps_global_indices():
    positions = np.vstack([plane_embed(L_SHAPE), plane_embed([(5, 5), (6, 5), (6, 6)])])
    polygons = [np.arange(6), [6, 7, 8]]
    triangles = triangulate_faces(positions, polygons)
    assert len(triangles) == 4 + 1
    assert [6, 7, 8] in triangles.tolist()
    assert triangle_areas(positions, triangles).sum() == pytest.approx(3 + 0.5, rel=1e-9)


def test_triangulate_faces_refuses_bad_indices_and_tiny_faces_naming_the_face():
    positions = plane_embed(L_SHAPE)
    with pytest.raises(PolygonError) as caught:
        triangulate_faces(positions, [[0, 1, 2], [0, 1, 2, 9]])
    assert caught.value.index == 1
    with pytest.raises(PolygonError, match="2 corners"):
        triangulate_faces(positions, [[0, 1, 2], [0, 1]])


@st.composite
def star_shaped_polygons(draw):
    """Random simple polygons: corners at increasing angles around a centre, random radii
    (star-shaped, hence simple, and usually concave)."""
    k = draw(st.integers(4, 40))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=k, max_size=k)))
    angles = np.cumsum(gaps) / gaps.sum() * 2 * np.pi
    radii = np.array(draw(st.lists(st.floats(0.2, 3.0), min_size=k, max_size=k)))
    return [(r * np.cos(a), r * np.sin(a)) for r, a in zip(radii, angles, strict=True)]


@settings(max_examples=60, deadline=None)
@given(star_shaped_polygons())
def test_random_simple_polygons_tile_exactly(outline):
    triangles, _ = triangulate_polygons(plane_embed(outline)[None])
    assert_tiles(outline, triangles[0])
