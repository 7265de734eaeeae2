"""The reference rasteriser against llvmpipe through a minimal moderngl program.

The program passes gl_Position and two vec4 varyings (smooth, flat) through and writes
gl_PrimitiveID + offset, gl_FrontFacing, the varyings and gl_FragCoord to float32 / int32
targets. Scenes are seeded random triangle sets, each drawn in two draw calls (the second
with a face offset) so that the depth test also works across draws.

The tolerances are app/tolerance.py's, derived from llvmpipe's arithmetic in
docs/llvmpipe.md#attribute-interpolation: varyings ATTRIBUTE_ABS + ATTRIBUTE_REL·|a|, 1/w
INV_W_REL, window depth DEPTH_ABS; depth-test decisions closer than DEPTH_TIE are ties
(counted, and kept few); slivers' varyings and depth have no useful bound, but their coverage,
face ids, facing and flat values are exact and are asserted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from app.reference.clip import project
from app.reference.coverage import snap
from app.reference.raster import RasterTarget
from app.reference.vertex import mat_vec_f32
from app.tolerance import (
    ATTRIBUTE_ABS,
    ATTRIBUTE_REL,
    CLIPPED_EDGE_MISMATCHES,
    DEPTH_ABS,
    DEPTH_TIE,
    INV_W_REL,
)
from app.transforms import look_at, perspective
from tests.reference.raster_helpers import (
    FLOAT_COLLINEAR,
    SIZE,
    clip_at,
    within_one_pixel_of_boundary,
)

pytestmark = pytest.mark.gl

SECOND_DRAW_OFFSET = 1 << 20  # above any face count here: ids of the two draws stay apart

VERTEX_SHADER = """
#version 330
in vec4 in_clip;                 // gl_Position, clip space
in vec4 in_smooth;
in vec4 in_flat;
out vec4 v_smooth;
flat out vec4 v_flat;
void main() {
    gl_Position = in_clip;
    v_smooth = in_smooth;
    v_flat = in_flat;
}
"""

FRAGMENT_SHADER = """
#version 330
in vec4 v_smooth;
flat in vec4 v_flat;
uniform int u_face_offset;
layout(location = 0) out vec4 f_smooth;
layout(location = 1) out vec4 f_flat;
layout(location = 2) out ivec4 f_ids;  // face id, front facing
layout(location = 3) out vec4 f_coord;  // gl_FragCoord
void main() {
    f_smooth = v_smooth;
    f_flat = v_flat;
    f_ids = ivec4(gl_PrimitiveID + u_face_offset, gl_FrontFacing ? 1 : 0, 0, 0);
    f_coord = gl_FragCoord;
}
"""


class GLRaster:
    """Float32 / int32 targets of one size and the pass-through program."""

    def __init__(self, ctx, width: int, height: int):
        import moderngl

        self.ctx, self.size, self._mgl = ctx, (width, height), moderngl
        self.program = ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=FRAGMENT_SHADER)
        self.smooth = ctx.texture(self.size, 4, dtype="f4")
        self.flat = ctx.texture(self.size, 4, dtype="f4")
        self.ids = ctx.texture(self.size, 4, dtype="i4")
        self.coord = ctx.texture(self.size, 4, dtype="f4")
        self.depth = ctx.depth_texture(self.size)
        self.fbo = ctx.framebuffer([self.smooth, self.flat, self.ids, self.coord], self.depth)
        self.clear()

    def clear(self):
        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        # glClear is undefined on integer attachments: write "no face" (-1) explicitly.
        self.ids.write(np.full((*self.size[::-1], 4), -1, np.int32).tobytes())

    def draw(self, clip, indices, smooth, flat, *, cull=None, face_offset=0):
        ctx, mgl = self.ctx, self._mgl
        ctx.enable(mgl.DEPTH_TEST)
        ctx.depth_func = "<"  # moderngl records '<=' but never tells GL: set it (notes fact 9)
        ctx.provoking_vertex = mgl.LAST_VERTEX_CONVENTION  # write-only property: set it
        if cull:
            ctx.enable(mgl.CULL_FACE)
            ctx.front_face, ctx.cull_face = "ccw", cull
        else:
            ctx.disable(mgl.CULL_FACE)
        vertices = np.hstack([clip, smooth, flat]).astype(np.float32)
        vbo = ctx.buffer(vertices.tobytes())
        ibo = ctx.buffer(np.asarray(indices, np.int32).tobytes())
        vao = ctx.vertex_array(self.program, [(vbo, "4f 4f 4f", "in_clip", "in_smooth",
                                               "in_flat")], ibo, index_element_size=4)
        self.program["u_face_offset"] = face_offset
        self.fbo.use()
        vao.render(mgl.TRIANGLES)
        ctx.finish()
        for obj in (vao, ibo, vbo):
            obj.release()
        ctx.disable(mgl.CULL_FACE | mgl.DEPTH_TEST)

    def read(self) -> dict[str, np.ndarray]:
        width, height = self.size

        def image(texture, dtype, components=4):
            return np.frombuffer(texture.read(), dtype).reshape(height, width, components)

        ids = image(self.ids, np.int32)
        return {"smooth": image(self.smooth, np.float32), "flat": image(self.flat, np.float32),
                "face": ids[..., 0], "front": ids[..., 1] == 1,
                "coord": image(self.coord, np.float32),
                "depth": image(self.depth, np.float32, 1)[..., 0]}

    def release(self):
        from app.gpu.offscreen import parking_framebuffer

        parking_framebuffer(self.ctx).use()  # never leave a deleted framebuffer bound
        for obj in (self.fbo, self.depth, self.coord, self.ids, self.flat, self.smooth,
                    self.program):
            obj.release()


@pytest.fixture
def llvmpipe(egl_ctx):
    renderer = egl_ctx.info["GL_RENDERER"]
    if "llvmpipe" not in renderer:
        pytest.skip(f"the reference reproduces llvmpipe's rules; this context is {renderer}")
    return egl_ctx


# ---------------------------------------------------------------------------- scenes

@dataclass(frozen=True)
class Scene:
    width: int
    height: int
    clip: np.ndarray  # (N, 4) float32
    clipped: bool  # some triangles cross the frustum
    sliver: bool = False


def _clip_from_window(xy, z_ndc, w, width, height):
    ndc = xy / [width, height] * 2 - 1
    return np.c_[ndc * w[:, None], z_ndc * w, w].astype(np.float32)


def grid_scene(rng, n):
    # Corners on pixel centres and half-pixel edges; power-of-two size and w: exact ties.
    # Half the triangles are right triangles with axis-aligned legs, so that horizontal and
    # vertical edges through pixel centres occur with both windings.
    size = 64
    xy = (rng.integers(0, 2 * size + 1, (n, 3, 2)) / 2.0)
    legs = np.arange(n) % 2 == 0
    xy[legs, 1, 1] = xy[legs, 0, 1]  # corner 1 level with corner 0
    xy[legs, 2, 0] = xy[legs, 0, 0]  # corner 2 above or below corner 0
    w = 2.0 ** rng.integers(-1, 3, 3 * n)
    z = rng.integers(-7, 8, 3 * n) / 8.0
    clip = _clip_from_window(xy.reshape(-1, 2), z, w, size, size)
    return Scene(size, size, clip, clipped=False)


def random_scene(rng, n, width=64, height=48):
    xy = rng.uniform(0, 1, (3 * n, 2)) * [width, height]
    w = rng.uniform(0.2, 5, 3 * n)
    z = rng.uniform(-0.99, 0.99, 3 * n)
    return Scene(width, height, _clip_from_window(xy, z, w, width, height), clipped=False)


def behind_eye_scene(rng, n, width=64, height=48):
    # View-space triangles with one corner behind the eye, through a projection with near 0.2
    # and far 5: after clipping every visible w lies in [0.2, 5], as the tolerances assume.
    depth = rng.uniform(0.2, 5, (n, 3))  # distance in front of the eye
    p_view = np.c_[rng.uniform(-1, 1, (n, 3, 2)).reshape(-1, 2) * depth.reshape(-1, 1),
                   -depth.reshape(-1, 1), np.ones((3 * n, 1))].reshape(n, 3, 4)
    behind = rng.integers(0, 3, n)
    p_view[np.arange(n), behind, :3] = np.c_[rng.uniform(-2, 2, (n, 2)), rng.uniform(0.1, 3, n)]
    projection = perspective(90.0, width / height, 0.2, 5.0).astype(np.float32)
    clip = mat_vec_f32(projection, p_view.reshape(-1, 4).astype(np.float32))
    return Scene(width, height, clip, clipped=True)


def offscreen_scene(rng, n, width=64, height=48):
    # Corners up to 3 viewports away and beyond the near and far planes (|z_ndc| up to 1.5).
    xy = rng.uniform(-3, 4, (3 * n, 2)) * [width, height]
    w = rng.uniform(0.2, 5, 3 * n)
    z = rng.uniform(-1.5, 1.5, 3 * n)
    return Scene(width, height, _clip_from_window(xy, z, w, width, height), clipped=True)


def sliver_scene(rng, n, width=64, height=48):
    a = rng.uniform(0, 1, (n, 2)) * [width, height]
    b = rng.uniform(0, 1, (n, 2)) * [width, height]
    c = a + rng.uniform(0, 1, (n, 1)) * (b - a) + rng.normal(0, 0.01, (n, 2))
    xy = np.stack([a, b, c], axis=1).reshape(-1, 2)
    w = rng.uniform(0.2, 5, 3 * n)
    z = rng.uniform(-0.99, 0.99, 3 * n)
    return Scene(width, height, _clip_from_window(xy, z, w, width, height), clipped=False,
                 sliver=True)


SCENES = {
    "grid": (grid_scene, 60),
    "random": (random_scene, 60),
    "behind_eye": (behind_eye_scene, 40),
    "offscreen": (offscreen_scene, 30),
    "slivers": (sliver_scene, 200),
}


# ---------------------------------------------------------------------------- comparison

def _render_both(ctx, scene, faces, smooth, flat, cull):
    """Both rasterisers, the faces in two draws (the second offset); GL readback, reference."""
    half = len(faces) // 2
    draws = [(faces[:half], 0), (faces[half:], SECOND_DRAW_OFFSET)]
    gl = GLRaster(ctx, scene.width, scene.height)
    target = RasterTarget(scene.width, scene.height)
    shape = (scene.height, scene.width)
    ref = {"smooth": np.full((*shape, 4), np.nan), "flat": np.full((*shape, 4), np.nan),
           "z": np.full(shape, np.nan), "inv_w": np.full(shape, np.nan),
           "front": np.zeros(shape, bool)}
    try:
        for indices, offset in draws:
            gl.draw(scene.clip, indices, smooth, flat, cull=cull, face_offset=offset)
            frags = target.draw(scene.clip, indices, smooth={"s": smooth}, flat={"f": flat},
                                cull=cull, face_offset=offset)
            at = (frags.y, frags.x)
            ref["smooth"][at], ref["flat"][at] = frags.smooth["s"], frags.flat["f"]
            ref["z"][at], ref["inv_w"][at] = frags.z, frags.inv_w
            ref["front"][at] = frags.front_facing
        return gl.read(), target, ref
    finally:
        gl.release()


def _triangle_of(face_id, half):
    return face_id if face_id < SECOND_DRAW_OFFSET else half + face_id - SECOND_DRAW_OFFSET


def _explain_mismatches(scene, faces, cull, gl_face, ref_face):
    """Classify each pixel whose face ids differ: 'depth', 'clipped edge' or 'unexplained'.

    'depth': both triangles, each drawn alone by the reference, cover the pixel with window
    depths closer than DEPTH_TIE. 'clipped edge': one of them is clipped and the pixel
    lies within 1 px of the boundary of its own coverage.
    """
    half = len(faces) // 2
    clip = scene.clip.astype(np.float64)
    outside = ~(np.abs(clip[:, :3]) <= clip[:, 3:]).all(axis=1)
    solo = {}

    def alone(triangle):
        if triangle not in solo:
            frags = RasterTarget(scene.width, scene.height).draw(
                scene.clip, faces[triangle][None], cull=cull)
            z = np.full((scene.height, scene.width), np.nan)
            z[frags.y, frags.x] = frags.z
            solo[triangle] = z
        return solo[triangle]

    kinds = {"depth": 0, "clipped edge": 0, "unexplained": 0}
    for y, x in zip(*np.nonzero(gl_face != ref_face), strict=True):
        triangles = [_triangle_of(int(f), half) for f in (gl_face[y, x], ref_face[y, x])
                     if f >= 0]
        depths = [alone(t)[y, x] for t in triangles]
        if len(triangles) == 2 and abs(depths[0] - depths[1]) < DEPTH_TIE:
            kinds["depth"] += 1
        elif any(outside[faces[t]].any() and
                 within_one_pixel_of_boundary(np.isfinite(alone(t)), x, y) for t in triangles):
            kinds["clipped edge"] += 1
        else:
            kinds["unexplained"] += 1
    return kinds


def _compare(ctx, scene, cull=None, seed=0, faces=None, smooth=None):
    """GL against the reference on one scene; returns the number of agreeing pixels.

    Varyings default to random values in [-1, 1] per vertex (triangle sets: each triangle owns
    its corners).
    """
    faces = np.arange(len(scene.clip)).reshape(-1, 3) if faces is None else faces
    rng = np.random.default_rng(seed)
    if smooth is None:
        smooth = rng.uniform(-1, 1, (len(scene.clip), 4)).astype(np.float32)
    flat = rng.uniform(-1, 1, (len(scene.clip), 4)).astype(np.float32)
    gl, target, ref = _render_both(ctx, scene, faces, smooth, flat, cull)
    for name in ("smooth", "flat", "coord", "depth"):
        assert np.isfinite(gl[name]).all(), f"non-finite values in GL's {name} readback"

    covered = target.face >= 0
    kinds = _explain_mismatches(scene, faces, cull, gl["face"], target.face)
    assert kinds["unexplained"] == 0, kinds
    assert kinds["depth"] <= max(3, 0.01 * covered.sum()), kinds  # masked, but few
    assert kinds["clipped edge"] <= (CLIPPED_EDGE_MISMATCHES if scene.clipped else 0), kinds

    agree = covered & (gl["face"] == target.face)
    assert np.array_equal(gl["front"][agree], ref["front"][agree])
    assert np.array_equal(gl["flat"][agree], ref["flat"][agree].astype(np.float32))
    if not scene.sliver:
        smooth_err = np.abs(gl["smooth"][agree] - ref["smooth"][agree])
        assert (smooth_err <= ATTRIBUTE_ABS + ATTRIBUTE_REL * np.abs(ref["smooth"][agree])).all(), \
            f"varying error {smooth_err.max():.2e}"
        inv_w_err = np.abs(gl["coord"][..., 3][agree] / ref["inv_w"][agree] - 1)
        assert inv_w_err.max() <= INV_W_REL, f"1/w relative error {inv_w_err.max():.2e}"
        z_err = np.abs(gl["coord"][..., 2][agree] - ref["z"][agree])
        assert z_err.max() <= DEPTH_ABS, f"gl_FragCoord.z error {z_err.max():.2e}"
        buffer_err = np.abs(gl["depth"][agree] - target.depth[agree])
        assert buffer_err.max() <= DEPTH_ABS, f"depth buffer error {buffer_err.max():.2e}"
    return agree.sum()


@pytest.mark.parametrize("name", list(SCENES))
def test_random_triangle_sets_match_llvmpipe(llvmpipe, name):
    build, count = SCENES[name]
    scene = build(np.random.default_rng(sorted(SCENES).index(name) + 10), count)
    agreed = _compare(llvmpipe, scene, seed=1)
    assert agreed > (5 if name == "slivers" else 500)  # the comparison saw real coverage


@pytest.mark.parametrize("cull", ["back", "front"])
def test_culling_matches_llvmpipe(llvmpipe, cull):
    rng = np.random.default_rng(21)
    assert _compare(llvmpipe, random_scene(rng, 60), cull=cull, seed=2) > 500
    assert _compare(llvmpipe, behind_eye_scene(rng, 40), cull=cull, seed=3) > 500


def test_coplanar_redraw_loses_as_on_llvmpipe(llvmpipe):
    # GL_LESS, set explicitly: an identical second draw changes nothing
    # (docs/llvmpipe.md#depth).
    scene = random_scene(np.random.default_rng(31), 30)
    faces = np.arange(len(scene.clip)).reshape(-1, 3)
    zeros = np.zeros((len(scene.clip), 4), np.float32)
    gl = GLRaster(llvmpipe, scene.width, scene.height)
    target = RasterTarget(scene.width, scene.height)
    try:
        for offset in (0, SECOND_DRAW_OFFSET):
            gl.draw(scene.clip, faces, zeros, zeros, face_offset=offset)
            target.draw(scene.clip, faces, face_offset=offset)
        gl_face = gl.read()["face"]
    finally:
        gl.release()
    assert (target.face >= 0).sum() > 500
    assert np.array_equal(gl_face, target.face)
    assert target.face.max() < SECOND_DRAW_OFFSET


def test_zero_float_area_draws_nothing_as_on_llvmpipe(llvmpipe):
    clip = clip_at(FLOAT_COLLINEAR)
    zeros = np.zeros((3, 4), np.float32)
    gl = GLRaster(llvmpipe, SIZE, SIZE)
    try:
        gl.draw(clip, [[0, 1, 2]], zeros, zeros)
        assert (gl.read()["face"] == -1).all()
    finally:
        gl.release()
    assert len(RasterTarget(SIZE, SIZE).draw(clip, [[0, 1, 2]])) == 0


def _fitted_clip(local, size):
    """gl_Position of a unit-radius mesh in a perspective view, float32 as the GPU computes it."""
    eye = 2.8 * np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0])
    view = look_at(eye, np.zeros(3), [0.0, 1.0, 0.0]).astype(np.float32)
    projection = perspective(45.0, 1.0, 1.6, 4.0).astype(np.float32)
    homogeneous = np.c_[local, np.ones(len(local))].astype(np.float32)
    return mat_vec_f32(projection, mat_vec_f32(view, homogeneous))


@pytest.mark.parametrize("mesh", ["icosphere", "bunny"])
def test_meshes_match_llvmpipe(llvmpipe, request, mesh):
    # Shared edges everywhere, silhouettes, self-occlusion; the bunny also has duplicate
    # triangles (same corners, other order), whose exact depth ties GL breaks by rounding.
    import trimesh

    if mesh == "icosphere":
        shape = trimesh.creation.icosphere(subdivisions=5)
    else:
        shape = trimesh.load(request.getfixturevalue("shared_meshes") / "bunny.ply",
                             force="mesh")
    positions = np.asarray(shape.vertices, np.float64)
    center = (positions.max(axis=0) + positions.min(axis=0)) / 2
    local = (positions - center) / np.linalg.norm(positions - center, axis=1).max()
    size = 128
    scene = Scene(size, size, _fitted_clip(local, size), clipped=False)
    # Varyings as a shading pass has them: smooth over the surface, |a| <= 1.
    smooth = np.c_[local, np.asarray(shape.vertex_normals)[:, 2]].astype(np.float32)
    agreed = _compare(llvmpipe, scene, faces=np.asarray(shape.faces, np.int64), smooth=smooth)
    assert agreed > 3000


def test_viewport_multiply_add_is_fused_as_on_llvmpipe(llvmpipe):
    # On a CPU with FMA, LLVM fuses the viewport's lp_build_fmuladd: x_ndc*scale + translate
    # rounds once. Vertical edges whose window x lands next to a snapping boundary tell the
    # two roundings apart (a 100 px viewport: scale 50 is not a power of two): each probe
    # covers its column under one rounding and not under the other.
    if "fma" not in _cpu_flags():
        pytest.skip("this CPU has no FMA: llvmpipe rounds the viewport multiply-add twice")
    size = 100
    rng = np.random.default_rng(5)
    probes = []
    while len(probes) < 12:
        w = np.float32(rng.uniform(0.3, 3))
        column = int(rng.integers(5, 90))
        target_x = column + 0.5 + rng.choice([-1, 1]) / 512  # a half-subpixel boundary
        x = np.float32((target_x - size / 2) / (size / 2) * w)
        nearby = (x.view(np.int32) + np.arange(-3, 4, dtype=np.int32)).view(np.float32)
        clip = np.c_[nearby, np.zeros((7, 2)), np.full(7, w)].astype(np.float32)
        fused = snap(project(clip, size, size, True)[0][:, 0])
        twice = snap(project(clip, size, size, False)[0][:, 0])
        probes += [(nearby[i], w, column) for i in np.nonzero(fused != twice)[0]
                   if min(fused[i], twice[i]) <= 256 * column < max(fused[i], twice[i])]
    gl = GLRaster(llvmpipe, size, size)
    zeros = np.zeros((3, 4), np.float32)
    try:
        for x, w, column in probes:  # the right-hand triangle of a vertical edge at x
            clip = np.array([[x, -0.5 * w, 0, w], [x + 0.3 * w, -0.5 * w, 0, w],
                             [x, 0.5 * w, 0, w]], np.float32)
            gl.clear()
            gl.draw(clip, [[0, 1, 2]], zeros, zeros)
            target = RasterTarget(size, size)
            target.draw(clip, [[0, 1, 2]])
            assert (gl.read()["face"][:, column] == target.face[:, column]).all()
    finally:
        gl.release()


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()
