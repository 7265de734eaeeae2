"""The reference rasteriser against hand-computed cases (docs/llvmpipe.md).

Targets are 16x16 (or 64x64): power-of-two viewports with dyadic window coordinates and
power-of-two w make the clip -> window transform exact, so every tie below is a real tie.
All coordinates are GL window coordinates: y up, pixel (i, j) has its centre at (i+.5, j+.5).
"""

from __future__ import annotations

import numpy as np
import pytest

from app.depth import DEPTH_MAX, quantize_depth
from app.reference.clip import assemble
from app.reference.coverage import covered_pixels, triangle_setup
from app.reference.raster import RasterTarget
from app.tolerance import ATTRIBUTE_ABS
from tests.reference.raster_helpers import FLOAT_COLLINEAR, SIZE, clip_at


def coverage(window_xy, faces=((0, 1, 2),), size=SIZE, **draw_args):
    target = RasterTarget(size, size)
    frags = target.draw(clip_at(window_xy, size=size), np.array(faces), **draw_args)
    return target, frags


def pixels_list(frags):
    return list(zip(frags.x.tolist(), frags.y.tolist(), strict=True))


def pixels(frags):
    return set(pixels_list(frags))


def box(xs, ys):
    return {(x, y) for x in xs for y in ys}


SQUARE = [(2.5, 2.5), (8.5, 2.5), (8.5, 8.5), (2.5, 8.5)]


@pytest.mark.parametrize("faces", [((0, 1, 2), (0, 2, 3)), ((0, 2, 1), (0, 3, 2))],
                         ids=["ccw", "cw"])
def test_quad_with_corners_on_pixel_centres_covers_36_pixels(faces):
    # Left and bottom edges in, right and top out: x, y in 2..7.
    target, frags = coverage(SQUARE, faces)
    assert pixels(frags) == box(range(2, 8), range(2, 8))
    assert (target.face >= 0).sum() == 36


def test_horizontal_edge_through_centres_belongs_to_the_triangle_above():
    above = [(1.5, 4.5), (12.5, 4.5), (6.5, 12.5)]
    below = [(1.5, 4.5), (6.5, 0.5), (12.5, 4.5)]
    _, up = coverage(above)
    _, down = coverage(below)
    # Row 4 lies on the edge: a bottom edge for `above` (in), a top edge for `below` (out).
    # The corners are on the edge too: (1.5, 4.5) is also on a left edge (in), (12.5, 4.5)
    # on a right edge (out).
    assert {x for x, y in pixels(up) if y == 4} == set(range(1, 12))
    assert not any(y == 4 for _, y in pixels(down))
    assert pixels(up).isdisjoint(pixels(down))


def test_vertical_edge_through_centres_belongs_to_the_triangle_on_the_right():
    right = [(4.5, 1.5), (12.5, 8.5), (4.5, 13.5)]
    left = [(4.5, 1.5), (4.5, 13.5), (0.5, 8.5)]
    _, r = coverage(right)
    _, lt = coverage(left)
    # Column 4 is a left edge of `right`; its end rows 1 and 13 are corners that also lie
    # on a non-winning edge.
    assert {y for x, y in pixels(r) if x == 4} == set(range(2, 13))
    assert not any(x == 4 for x, _ in pixels(lt))
    assert pixels(r).isdisjoint(pixels(lt))


def test_diagonal_through_centres_belongs_to_the_triangle_it_is_a_left_edge_of():
    target, frags = coverage(SQUARE, ((0, 1, 2), (0, 2, 3)))
    diagonal = {(i, i) for i in range(2, 8)}
    lower_right = {p for p, f in zip(pixels_list(frags), frags.face, strict=True) if f == 0}
    assert diagonal <= lower_right
    assert len(lower_right) == 6 + 5 + 4 + 3 + 2 + 1  # row j: x = j..7
    assert (target.face == 1).sum() == 36 - 21


def test_fan_around_a_vertex_on_a_pixel_centre_covers_every_pixel_once():
    ring = [(2.5, 2.5), (8.5, 2.5), (14.5, 2.5), (14.5, 8.5),
            (14.5, 14.5), (8.5, 14.5), (2.5, 14.5), (2.5, 8.5)]
    points = [(8.5, 8.5)] + ring
    faces = [(0, 1 + k, 1 + (k + 1) % 8) for k in range(8)]
    counts = np.zeros((SIZE, SIZE), int)
    for face in faces:  # one draw each: the depth test must not hide double hits
        target, _ = coverage(points, [face])
        counts += target.face >= 0
    expected = np.zeros((SIZE, SIZE), bool)
    expected[2:14, 2:14] = True  # the ring's square, left/bottom in: x, y in 2..13
    assert counts.max() == 1
    assert np.array_equal(counts == 1, expected)


@pytest.mark.parametrize("delta, covered", [
    (0.0019, True),  # 1024.49 subpixels -> 1024: on the centre, a left edge: in
    (0.00196, False),  # 1024.50 -> 1025: right of the centre
    (0.5 / 256, True),  # exactly 1024.5 -> 1024 (half to even)
    (1.5 / 256, False),  # exactly 1025.5 -> 1026 (half to even)
])
def test_subpixel_snapping_ties(delta, covered):
    x = 4.5 + delta
    _, frags = coverage([(x, 1.5), (12.5, 8.5), (x, 13.5)])
    column4 = {y for x_, y in pixels(frags) if x_ == 4}
    assert column4 == (set(range(2, 13)) if covered else set())


def _float_area(points):
    (x0, y0), (x1, y1), (x2, y2) = points
    return (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)


def test_sliver_that_snaps_to_zero_area_has_no_fragments():
    sliver = [(2.5, 2.5), (12.5, 2.5), (7.5, 2.501)]  # apex 0.256 subpixel up -> 0
    assert _float_area(sliver) > 0
    _, frags = coverage(sliver)
    assert len(frags) == 0
    # One subpixel higher the snapped area is not zero: row 2 lies on its bottom edge.
    _, frags = coverage([(2.5, 2.5), (12.5, 2.5), (7.5, 2.5 + 1 / 256)])
    assert pixels(frags) == box(range(2, 12), [2])


def test_triangle_with_zero_float_area_draws_nothing_although_its_snapped_area_is_not():
    # Exactly collinear in float; snapped, the middle corner's y (0.5 subpixel) rounds to 0
    # and the last one's (1.0) to 1: area 256 subpixels^2, and pixel (2, 2) sits on a winning
    # corner. llvmpipe's plane setup divides by the float area: NaN depth, which fails the
    # depth test (tests/reference/test_raster_vs_gl.py checks this against llvmpipe).
    assert _float_area(FLOAT_COLLINEAR) == 0
    x_sub = np.rint((np.array(FLOAT_COLLINEAR) - 0.5) * 256)
    (x0, y0), (x1, y1), (x2, y2) = x_sub
    assert (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0) == 256
    assert len(coverage(FLOAT_COLLINEAR)[1]) == 0


def test_orientation_and_culling_come_from_the_snapped_area():
    # Counter-clockwise in float, clockwise once snapped: the apex (0.4 subpixel up) snaps
    # below the snapped line from (2.5, 2.5) to (10.5, 2.5 + 1/256).
    sliver = [(2.5, 2.5), (10.5, 2.5 + 0.6 / 256), (6.5, 2.5 + 0.4 / 256)]
    assert _float_area(sliver) > 0
    _, frags = coverage(sliver)
    assert pixels(frags) == box(range(2, 6), [2])
    assert not frags.front_facing.any()
    assert len(coverage(sliver, cull="back")[1]) == 0
    assert len(coverage(sliver, cull="front")[1]) == 4


@pytest.mark.parametrize("faces, front", [(((0, 1, 2),), True), (((0, 2, 1),), False)])
def test_culling_and_front_facing(faces, front):
    triangle = [(2.5, 2.5), (12.5, 3.5), (6.5, 12.5)]
    _, frags = coverage(triangle, faces)
    assert len(frags) > 0 and (frags.front_facing == front).all()
    kept = coverage(triangle, faces, cull="back")[1]
    dropped = coverage(triangle, faces, cull="front")[1]
    if not front:
        kept, dropped = dropped, kept
    assert len(kept) == len(frags) and len(dropped) == 0


NEAR_CROSSING = np.array([[-0.5, -0.5, 0, 1], [0.5, -0.5, 0, 1], [0, 1, -2, -1]], np.float32)


def test_triangle_crossing_the_near_plane_is_clipped_in_homogeneous_space():
    # Vertex 2 is behind the eye (z + w = -3 < 0). The cut points lie a quarter of the way
    # along edges 1->2 and 2->0: (+-0.375, -0.125, -0.5, 0.5), NDC (+-0.75, -0.25). The visible
    # part is the trapezoid (4,4) (12,4) (14,6) (2,6) in window coordinates: row 4 (y=4.5)
    # spans x in [3.5, 12.5), row 5 spans [2.5, 13.5).
    target = RasterTarget(SIZE, SIZE)
    attribute = np.eye(3, dtype=np.float32)  # one indicator per vertex
    flat = np.array([[10.0], [20.0], [30.0]], np.float32)
    frags = target.draw(NEAR_CROSSING, [[0, 1, 2]], smooth={"a": attribute}, flat={"f": flat})
    assert pixels(frags) == box(range(3, 12), [4]) | box(range(2, 13), [5])
    # Dividing by w without clipping puts vertex 2 at NDC (0, -1) and fills rows 0..3.
    naive = NEAR_CROSSING / NEAR_CROSSING[:, 3:]
    naive[:, 2] = 0
    naive_frags = RasterTarget(SIZE, SIZE).draw(naive, [[0, 1, 2]])
    assert pixels(naive_frags).isdisjoint(pixels(frags))
    # Attributes: linear in clip space, a = alpha*x + beta*y + gamma*w, so a/w is affine in NDC.
    coef = np.linalg.solve(NEAR_CROSSING[:, [0, 1, 3]].astype(np.float64), np.eye(3))
    ndc = np.c_[(frags.x + 0.5) / SIZE * 2 - 1, (frags.y + 0.5) / SIZE * 2 - 1, np.ones(len(frags))]
    a_over_w, inv_w = ndc @ coef, ndc @ coef.sum(axis=1)
    # Tolerance: the cut vertices' attributes are float32 lerps (a few 2^-24 of |a| <= 1)
    # and window positions are float32 (2^-20 px at 16 px) times |grad a| < 1/px: < 1e-6.
    assert np.abs(frags.smooth["a"] - a_over_w / inv_w[:, None]).max() < 1e-6
    assert np.abs(frags.inv_w - inv_w).max() < 1e-6
    # Flat values come from the original triangle's provoking vertex, although it is cut away.
    assert (frags.flat["f"] == 30.0).all()


def test_perspective_correct_interpolation_on_a_grazing_plane():
    # A floor seen at a grazing angle: w = 0.2 at the bottom edge, 5 at the top (ratio 25).
    size = 64
    bottom, top = 0.2, 5.0
    corners = np.array([[-0.9, -0.9, bottom], [0.9, -0.9, bottom], [0.9, 0.9, top],
                        [-0.9, 0.9, top]])
    clip = np.c_[corners[:, :2] * corners[:, 2:], np.zeros(4), corners[:, 2]].astype(np.float32)
    v = np.array([[0.0], [0.0], [1.0], [1.0]], np.float32)  # 0 at the near edge, 1 at the far
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    frags = RasterTarget(size, size).draw(clip, faces, smooth={"v": v})
    assert len(frags) > 2000

    # Analytic, float64 from the float32 inputs: v/w and 1/w are affine in NDC.
    coef = np.linalg.solve(clip[:3][:, [0, 1, 3]].astype(np.float64),
                           np.c_[v[:3], np.ones(3)].astype(np.float64))
    ndc = np.c_[(frags.x + 0.5) / size * 2 - 1, (frags.y + 0.5) / size * 2 - 1, np.ones(len(frags))]
    planes = ndc @ coef
    exact = planes[:, 0] / planes[:, 1]
    # Affine (window-space) barycentrics of the same fragments in their triangles.
    window = (clip[:, :2] / clip[:, 3:]).astype(np.float64) * size / 2 + size / 2
    corner_xy = window[faces[frags.face]]  # (M, 3, 2)
    e1, e2 = corner_xy[:, 1] - corner_xy[:, 0], corner_xy[:, 2] - corner_xy[:, 0]
    p = np.c_[frags.x + 0.5, frags.y + 0.5] - corner_xy[:, 0]
    area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    l1 = (p[:, 0] * e2[:, 1] - p[:, 1] * e2[:, 0]) / area
    l2 = (e1[:, 0] * p[:, 1] - e1[:, 1] * p[:, 0]) / area
    affine = (np.c_[1 - l1 - l2, l1, l2] * v[faces[frags.face], 0]).sum(axis=1)

    tolerance = ATTRIBUTE_ABS  # docs/llvmpipe.md#attribute-interpolation
    assert np.abs(frags.smooth["v"][:, 0] - exact).max() <= tolerance
    assert np.abs(affine - exact).max() > tolerance  # the check detects the affine bug
    assert np.abs(affine - exact).max() > 0.3


def test_coplanar_second_draw_loses_and_nearer_one_wins():
    triangle = [(2.5, 2.5), (12.5, 3.5), (6.5, 12.5)]
    target = RasterTarget(SIZE, SIZE)
    first = target.draw(clip_at(triangle, z_ndc=0.25), [[0, 1, 2]])
    assert len(first) > 0
    again = target.draw(clip_at(triangle, z_ndc=0.25), [[0, 1, 2]], face_offset=100)
    assert len(again) == 0 and set(np.unique(target.face)) == {-1, 0}
    nearer = target.draw(clip_at(triangle, z_ndc=0.0), [[0, 1, 2]], face_offset=100)
    assert pixels(nearer) == pixels(first) and (nearer.face == 100).all()
    assert set(np.unique(target.face)) == {-1, 100}


def test_within_one_draw_the_first_of_equal_depths_wins():
    points = clip_at([(2.5, 2.5), (12.5, 3.5), (6.5, 12.5)], z_ndc=0.25)
    target = RasterTarget(SIZE, SIZE)
    frags = target.draw(points, [[0, 1, 2], [0, 1, 2]], face_offset=7)
    assert len(frags) > 0 and (frags.face == 7).all()
    nearer_later = np.vstack([points, clip_at([(2.5, 2.5), (12.5, 3.5), (6.5, 12.5)], -0.5)])
    frags = RasterTarget(SIZE, SIZE).draw(nearer_later, [[0, 1, 2], [3, 4, 5]])
    assert (frags.face == 1).all()


def test_depth_is_quantised_to_24_bits_before_the_test():
    # the value measured on llvmpipe (docs/llvmpipe.md#depth)
    assert abs(quantize_depth(0.00049999356) / DEPTH_MAX - 0.0004999638) < 1e-10
    # Window z in [0.25, 0.5) is a float32 multiple of 2^-25: half a 24-bit step. Around
    # 0.3, j*2^-25 rounds to round(j/2 - 0.3), so j = 2m+1 and j = 2m share the value m
    # while j = 2m-1 is one step nearer.
    m = round(0.3 * 2 ** 24)
    window_z = np.array([2 * m + 1, 2 * m, 2 * m - 1]) * 2.0 ** -25
    assert [round(z * DEPTH_MAX) for z in window_z] == [m, m, m - 1]
    triangle = [(2.5, 2.5), (12.5, 3.5), (6.5, 12.5)]
    target = RasterTarget(SIZE, SIZE)
    far = target.draw(clip_at(triangle, z_ndc=2 * window_z[0] - 1), [[0, 1, 2]])
    assert (far.z == window_z[0]).all()
    assert (target.depth[far.y, far.x] == m / DEPTH_MAX).all()
    half_step = target.draw(clip_at(triangle, z_ndc=2 * window_z[1] - 1), [[0, 1, 2]])
    assert len(half_step) == 0  # nearer in float, equal in 24 bits: fails `<`
    full_step = target.draw(clip_at(triangle, z_ndc=2 * window_z[2] - 1), [[0, 1, 2]])
    assert pixels(full_step) == pixels(far)
    assert (target.depth[far.y, far.x] == (m - 1) / DEPTH_MAX).all()


def test_flat_values_come_from_the_last_vertex():
    points = [(2.5, 2.5), (12.5, 3.5), (6.5, 12.5), (2.5, 14.5)]
    flat = np.array([[1.0, 1], [2, 2], [3, 3], [4, 4]], np.float32)
    _, frags = coverage(points, [(0, 1, 2), (0, 2, 3)], flat={"f": flat})
    assert np.array_equal(frags.flat["f"][:, 0], np.where(frags.face == 0, 3.0, 4.0))


def test_chunked_candidates_give_the_same_coverage():
    # A screen-sized triangle and small ones, enumerated 7 candidates at a time.
    size = 40
    points = [(-30.0, -30.0), (90.0, -10.0), (10.0, 90.0), (3.2, 4.1), (9.7, 5.5), (6.0, 11.9)]
    clip = clip_at(points, size=size)
    prims = assemble(clip, np.array([[0, 1, 2], [3, 4, 5]]), np.zeros((6, 0), np.float32),
                     size, size)
    setup = triangle_setup(prims.window, prims.corners, size, size, None)

    def collect(chunk):
        parts = list(covered_pixels(setup, chunk))
        return sorted(zip(*(np.concatenate(p).tolist() for p in zip(*parts, strict=True)),
                          strict=True))

    small = collect(7)
    assert small == collect(1 << 20)
    assert len(small) > size * size  # the big one covers everything, the small ones on top


def test_empty_and_invalid_input():
    target = RasterTarget(SIZE, SIZE)
    frags = target.draw(np.zeros((0, 4), np.float32), np.zeros((0, 3), int))
    assert len(frags) == 0 and (target.face == -1).all()
    with pytest.raises(ValueError, match="indices"):
        target.draw(clip_at(SQUARE), [[0, 1, 4]])
    with pytest.raises(ValueError, match="clip"):
        target.draw(np.zeros((3, 3)), [[0, 1, 2]])
    with pytest.raises(ValueError, match="smooth"):
        target.draw(clip_at(SQUARE), [[0, 1, 2]], smooth={"a": np.zeros((3, 2))})
    with pytest.raises(ValueError, match="cull"):
        target.draw(clip_at(SQUARE), [[0, 1, 2]], cull="both")


def test_buffers_are_in_gl_orientation_and_clear():
    target, frags = coverage([(0.5, 0.5), (3.5, 0.5), (0.5, 3.5)])  # bottom-left corner
    assert target.face[0, 0] == 0 and target.face[-1, 0] == -1  # row 0 is the bottom
    target.clear()
    assert (target.face == -1).all() and (target.depth == 1.0).all()


def test_degenerate_positions_are_dropped_without_floating_point_errors():
    inside = [[0.5, 0, 0, 1], [0, 0.5, 0, 1]]
    cases = {
        "w = 0 at the origin (inside every plane, projects to NaN)": [[0, 0, 0, 0]] + inside,
        "NaN coordinate": [[np.nan, 0, 0, 1]] + inside,
        "infinite coordinate": [[np.inf, 0, 0, 1]] + inside,
        "all corners beyond one plane": [[5, 5, 0, 1], [6, 5, 0, 1], [5, 6, 0, 1]],
    }
    with np.errstate(all="raise"):  # the reference must not trip over its own inf/NaN
        for name, clip in cases.items():
            frags = RasterTarget(SIZE, SIZE).draw(np.array(clip, np.float32), [[0, 1, 2]])
            assert len(frags) == 0, name
        # A corner at w = 0 off the origin is outside some plane: clipped, and drawn.
        frags = RasterTarget(SIZE, SIZE).draw(
            np.array([[0.1, 0.1, 0.5, 0]] + inside, np.float32), [[0, 1, 2]])
        assert len(frags) > 0 and np.isfinite(frags.z).all() and np.isfinite(frags.inv_w).all()
