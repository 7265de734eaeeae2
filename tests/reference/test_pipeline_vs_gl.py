"""The whole pipeline, GPU (GLEngine on llvmpipe) against the reference (ReferenceEngine).

Scenes: the bundled scenes, real meshes from ../shared/meshes in fitted scenes, seeded random
triangle sets built from arrays (corners on pixel centres and edges, corners behind the eye,
large off-screen triangles), and variants: two-sided, several lights, both specular forms,
high shininess, several objects (face offsets), mirrored objects. Every mode, every scene.

What is asserted, per scene and mode:

* every float readback (colour, depth) of both engines is finite;
* face ids equal on every pixel, except pixels this file can explain, counted and kept few:
  'depth': the two triangles, each rasterised alone by the reference, both cover the pixel
  with window depths within DEPTH_TIE (the bunny's duplicate triangles tie exactly;
  GL's float32 plane setup breaks the tie by rounding); 'clipped edge': one of the two
  triangles has a corner outside the frustum (so clipping made new, re-snapped vertices) and
  the pixel is within 1 px (8-neighbourhood) of the boundary of that triangle's own coverage.
  Scenes without clipped triangles allow no clipped-edge mismatch at all;
* colour, over pixels whose face ids agree, within app/tolerance.py's per-pixel bound. That
  bound is derived in its docstring: flat 64·2^-24·(1 + |I|) plus the specular form's relative
  error (float32 evaluation only: the value reaches the pixel exactly); Gouraud adds the
  interpolation bound 2e-4·(1 + |I|) (the raster suite's derivation); Phong adds the direction
  errors of the renormalised normal, V and L: 3·2e-4·D + 6·2e-4·sqrt(α)·S;
* 8-bit: GL's own 8-bit image is its float image converted as fact 11 says; no channel more
  than 1 LSB apart; every unequal channel has a rounding boundary within the colour tolerance
  of the reference value; and over the mesh and bundled-scene suite together at least 99.99 %
  of channels are equal (a share needs many channels: one image of a few thousand pixels
  could not show 0.01 %).

Negative controls show that these checks fail on a reference that is wrong in small ways.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app import api
from app.compare import agreement
from app.frame import assert_finite, to_unorm8
from app.reference.raster import RasterTarget
from app.reference.render import ReferenceEngine, clip_positions
from app.scene import Camera, Material
from app.shading import MODE_NAMES
from app.tolerance import CLIPPED_EDGE_MISMATCHES, DEPTH_TIE
from app.uniforms import frame_uniforms
from tests.helpers import array_scene, directional, mesh_with_normals, point
from tests.material_files import materials_gltf, painted_obj, painted_ply, three_materials_obj
from tests.paths import REPO, SHARED_MESHES
from tests.reference.raster_helpers import within_one_pixel_of_boundary

pytestmark = pytest.mark.gl

SCENES = REPO / "assets" / "scenes"
# Every bundled scene, the feature scenes (one per material and light parameter) included.
BUNDLED = sorted(SCENES.rglob("*.toml"))
MESHES = ("bunny.ply", "spot_triangulated.obj", "fandisk.obj", "suzanne.obj", "teapot.obj",
          "Duck.glb")
SCENE_WIDTH = 256  # bundled scenes keep their aspect ratio at this width (or their own)
MESH_SIZE = (256, 256)
RANDOM_SIZE = (192, 144)
EQUAL8_SUITE_SHARE = 0.9999


@pytest.fixture(scope="module")
def gl_engine(_session_ctx):
    from app.gpu.engine import GLEngine

    renderer = _session_ctx.info["GL_RENDERER"]
    if "llvmpipe" not in renderer:
        pytest.skip(f"the reference reproduces llvmpipe's rules; this context is {renderer}")
    engine = GLEngine(_session_ctx)
    yield engine
    engine.release()


# ---------------------------------------------------------------------------- checking

def _triangle(prepared, face_id: int):
    """(object index, triangle index within it) of a prepared face id."""
    offsets = [obj.face_offset for obj in prepared.objects]
    index = int(np.searchsorted(offsets, face_id, side="right") - 1)
    return index, face_id - offsets[index]


def classify_face_mismatches(prepared, uniforms, gl_face, ref_face) -> dict[str, int]:
    """Each pixel whose face ids differ: 'depth', 'clipped edge' or 'unexplained' (above)."""
    width, height = uniforms.size
    alone_cache: dict[int, np.ndarray] = {}
    clip_cache: dict[int, np.ndarray] = {}

    def clip_of(index):
        if index not in clip_cache:
            obj_uniforms = uniforms.objects[index]
            clip_cache[index] = clip_positions(prepared.objects[index].layout,
                                               obj_uniforms.values, uniforms.values)
        return clip_cache[index]

    def alone(face_id):
        """Window depth of one triangle rasterised by itself, row 0 at the top (NaN: not)."""
        if face_id not in alone_cache:
            index, triangle = _triangle(prepared, face_id)
            corners = prepared.objects[index].layout.indices[triangle][None].astype(np.int64)
            frags = RasterTarget(width, height).draw(clip_of(index), corners)
            z = np.full((height, width), np.nan)
            z[height - 1 - frags.y, frags.x] = frags.z
            alone_cache[face_id] = z
        return alone_cache[face_id]

    def clipped(face_id):
        index, triangle = _triangle(prepared, face_id)
        corners = clip_of(index)[prepared.objects[index].layout.indices[triangle]]
        corners = corners.astype(np.float64)
        return not (np.abs(corners[:, :3]) <= corners[:, 3:]).all()

    kinds = {"depth": 0, "clipped edge": 0, "unexplained": 0}
    for y, x in zip(*np.nonzero(gl_face != ref_face), strict=True):
        faces = [int(f) for f in (gl_face[y, x], ref_face[y, x]) if f >= 0]
        depths = [alone(f)[y, x] for f in faces]
        if len(faces) == 2 and abs(depths[0] - depths[1]) < DEPTH_TIE:
            kinds["depth"] += 1
        elif any(clipped(f) and within_one_pixel_of_boundary(np.isfinite(alone(f)), x, y)
                 for f in faces):
            kinds["clipped edge"] += 1
        else:
            kinds["unexplained"] += 1
    return kinds


def render_both(gl_engine, prepared, mode, size, reference=None):
    uniforms = frame_uniforms(prepared, size=size)
    gl = gl_engine.render(prepared, uniforms, mode)
    ref = (reference or ReferenceEngine()).render(prepared, uniforms, mode)
    return uniforms, gl, ref


def check_pipeline(gl_engine, prepared, mode, size, *, clipped=False, min_covered=1000,
                   reference=None):
    """Render with both engines and assert everything in the module docstring but the
    suite-wide 8-bit share; returns the Agreement statistics."""
    uniforms, gl, ref = render_both(gl_engine, prepared, mode, size, reference)
    assert_finite(gl)
    assert_finite(ref)
    covered = int((ref.face >= 0).sum())
    assert covered >= min_covered, f"the comparison saw too little: {covered} pixels"

    kinds = classify_face_mismatches(prepared, uniforms, gl.face, ref.face)
    assert kinds["unexplained"] == 0, kinds
    assert kinds["depth"] <= max(3, 0.01 * covered), kinds
    assert kinds["clipped edge"] <= (CLIPPED_EDGE_MISMATCHES if clipped else 0), kinds

    # GL's 8-bit output is its float output converted (fact 11): so every 8-bit difference
    # comes from float values on either side of a rounding boundary.
    assert np.array_equal(gl.color8, to_unorm8(gl.color))
    stats, _ = agreement(gl, ref, prepared)
    assert stats.over_tolerance == 0, (
        f"{stats.over_tolerance} px beyond the colour tolerance, worst {stats.worst_ratio:.2f}x "
        f"(max error {stats.max_error:.2e})")
    assert stats.max_lsb <= 1, f"{stats.max_lsb} LSB apart"
    assert stats.unexplained8 == 0, f"{stats.unexplained8} unexplained 8-bit differences"
    return stats


# ---------------------------------------------------------------------------- bundled scenes

def _scene_size(scene):
    width, height = scene.render.size
    scaled = min(SCENE_WIDTH, width)
    return scaled, round(scaled * height / width)


_SUITE: dict[tuple[str, str], object] = {}  # (case, mode) -> Agreement, for the 8-bit share


def _suite_case(gl_engine, case: str, mode: str):
    if (case, mode) not in _SUITE:
        if case.endswith(".toml"):
            scene = api.load(SCENES / case)
            size = _scene_size(scene)
        else:
            if not SHARED_MESHES.is_dir():
                pytest.skip(f"{SHARED_MESHES} is absent (a fresh clone has no ../shared/meshes)")
            scene, size = api.load(SHARED_MESHES / case), MESH_SIZE
        _SUITE[case, mode] = check_pipeline(gl_engine, api.prepare(scene), mode, size)
    return _SUITE[case, mode]


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("scene", [str(p.relative_to(SCENES)) for p in BUNDLED])
def test_bundled_scene_matches(egl_ctx, gl_engine, scene, mode):
    _suite_case(gl_engine, scene, mode)


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("mesh", MESHES)
def test_shared_mesh_matches(egl_ctx, gl_engine, shared_meshes, mesh, mode):
    if not (shared_meshes / mesh).is_file():
        pytest.skip(f"{mesh} is not in {shared_meshes}")
    _suite_case(gl_engine, mesh, mode)


def test_eight_bit_share_over_the_suite(egl_ctx, gl_engine):
    cases = [str(p.relative_to(SCENES)) for p in BUNDLED]
    if SHARED_MESHES.is_dir():
        cases += [m for m in MESHES if (SHARED_MESHES / m).is_file()]
    stats = [_suite_case(gl_engine, case, mode) for case in cases for mode in MODE_NAMES]
    channels = sum(3 * s.agreeing for s in stats)
    unequal = sum(s.unequal8 for s in stats)
    assert channels > 300_000
    assert 1 - unequal / channels >= EQUAL8_SUITE_SHARE, f"{unequal} of {channels} unequal"


# ---------------------------------------------------------------------------- random sets

FOV_Y = 50.0
SHINY = Material(ka=(0.12, 0.12, 0.12), kd=(0.6, 0.5, 0.4), ks=(0.5, 0.5, 0.5), shininess=20.0)
EYE_CAMERA = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0),
                    fov_y=FOV_Y, near=0.2, far=20.0)  # view space == world space
LIGHTS = (point((1.5, 2.0, 2.0)), directional((-0.5, 0.5, 1.0), diffuse=(0.3, 0.3, 0.4)))


def _on_pixel_rays(window_xy, depth, size):
    """World (= view) points at `depth` in front of the eye on the rays through window
    positions (x right, y up, in pixels)."""
    width, height = size
    t = np.tan(np.radians(FOV_Y) / 2)
    ndc = window_xy / np.array([width, height]) * 2 - 1
    return np.c_[ndc[:, 0] * t * width / height * depth, ndc[:, 1] * t * depth, -depth]


def _grid_set(rng, n, size):
    # Corners on pixel centres and half-pixel edges; half are right triangles with
    # axis-aligned legs (horizontal and vertical edges through centres, both windings).
    width, height = size
    corner = rng.integers(0, 2 * np.array([width, height]) + 1, (n, 2)) / 2.0
    legs = rng.integers(16, 96, (n, 2)) / 2.0 * rng.choice([-1, 1], (n, 2))
    xy = np.stack([corner, corner + np.c_[legs[:, 0], np.zeros(n)],
                   corner + np.c_[np.zeros(n), legs[:, 1]]], axis=1)
    skew = np.arange(n) % 2 == 1  # the other half: a general third corner on the grid
    xy[skew, 2] = corner[skew] + rng.integers(-96, 97, (skew.sum(), 2)) / 2.0
    depth = rng.uniform(1.0, 8.0, 3 * n)
    return _on_pixel_rays(xy.reshape(-1, 2), depth, size)


def _random_set(rng, n, size):
    xy = rng.uniform(0, 1, (3 * n, 2)) * size
    return _on_pixel_rays(xy, rng.uniform(1.0, 8.0, 3 * n), size)


def _behind_eye_set(rng, n, size):
    points = _random_set(rng, n, size).reshape(n, 3, 3)
    behind = rng.integers(0, 3, n)  # one corner of each triangle behind the eye
    points[np.arange(n), behind] = np.c_[rng.uniform(-2, 2, (n, 2)), rng.uniform(0.1, 3, n)]
    return points.reshape(-1, 3)


def _offscreen_set(rng, n, size):
    # Corners up to 3 viewports away, some before the near plane and beyond the far plane.
    xy = rng.uniform(-3, 4, (3 * n, 2)) * size
    return _on_pixel_rays(xy, rng.uniform(0.1, 30.0, 3 * n), size)


RANDOM_SETS = {  # name: (builder, triangles, clipped)
    "grid": (_grid_set, 60, False),
    "random": (_random_set, 40, False),
    "behind_eye": (_behind_eye_set, 30, True),
    "offscreen": (_offscreen_set, 20, True),
}


def random_soup(name, seed, size=RANDOM_SIZE, lights=LIGHTS, **scene_args):
    """A triangle soup (each triangle owns its corners) with unit normals facing the eye
    within ~60° (random windings: about half the triangles are back faces)."""
    build, count, clipped = RANDOM_SETS[name]
    rng = np.random.default_rng(seed)
    positions = build(rng, count, size)
    normals = rng.normal(size=positions.shape) * 0.5 + [0.0, 0.0, 1.0]
    mesh = mesh_with_normals(positions, np.arange(len(positions)).reshape(-1, 3), normals,
                         name=f"random {name}")
    prepared = array_scene([(mesh, SHINY)], lights=lights, camera=EYE_CAMERA, size=size,
                           ambient=(1.0, 1.0, 1.0), **scene_args)
    return prepared, clipped


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("name", list(RANDOM_SETS))
def test_random_triangle_sets_match(egl_ctx, gl_engine, name, mode):
    prepared, clipped = random_soup(name, seed=sorted(RANDOM_SETS).index(name) + 40)
    check_pipeline(gl_engine, prepared, mode, RANDOM_SIZE, clipped=clipped)


# ---------------------------------------------------------------------------- variants

def _bundled(name, **render):
    scene = api.load(REPO / "assets" / "scenes" / name)
    return replace(scene, render=replace(scene.render, **render))


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("name", ["random", "behind_eye"])
def test_two_sided_random_sets_match(egl_ctx, gl_engine, name, mode):
    prepared, clipped = random_soup(name, seed=50, two_sided=True)
    check_pipeline(gl_engine, prepared, mode, RANDOM_SIZE, clipped=clipped)


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("form", ["stable", "naive"])
def test_several_lights_and_both_specular_forms_match(egl_ctx, gl_engine, form, mode):
    lights = (point((1.5, 2.0, 2.0)), point((-2.0, -1.0, 1.0), diffuse=(0.2, 0.5, 0.3)),
              directional((-0.5, 0.5, 1.0), diffuse=(0.3, 0.3, 0.4)),
              directional((0.3, -0.2, 1.0), diffuse=(0.2, 0.1, 0.1), specular=(0.5, 0.2, 0.2)))
    prepared, _ = random_soup("random", seed=60, lights=lights, specular=form)
    assert prepared.scene.render.specular == form
    check_pipeline(gl_engine, prepared, mode, RANDOM_SIZE)


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("form", ["stable", "naive"])
def test_high_shininess_matches(egl_ctx, gl_engine, form, mode):
    # alpha = 500: narrow highlights on a finely tessellated sphere, where the naive form's
    # relative error (~1e-6·alpha) is at its largest in the suite.
    scene = _bundled("sphere.toml", specular=form)
    scene = replace(scene, objects=(replace(
        scene.objects[0], mesh="builtin:uvsphere?segments=48&rings=32",
        material=replace(scene.objects[0].material, shininess=500.0)),))
    check_pipeline(gl_engine, api.prepare(scene), mode, (256, 256))


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_two_sided_open_mesh_matches(egl_ctx, gl_engine, shared_meshes, mode):
    # Suzanne is open: from this side its inside shows through the eyes, lit with -N.
    scene = api.load(shared_meshes / "suzanne.obj")
    scene = replace(scene, render=replace(scene.render, two_sided=True))
    check_pipeline(gl_engine, api.prepare(scene), mode, MESH_SIZE)


def _mirrored_scene():
    """two_lights.toml, two-sided, with its floor and sphere mirrored (scale -1 along x):
    their front faces are clockwise on screen."""
    scene = _bundled("two_lights.toml", two_sided=True)
    return replace(scene, objects=tuple(
        replace(obj, scale=(-obj.scale[0], obj.scale[1], obj.scale[2]))
        for obj in scene.objects))


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_mirrored_two_sided_objects_match(egl_ctx, gl_engine, mode):
    prepared = api.prepare(_mirrored_scene())
    assert all(obj.mirrored for obj in prepared.objects)
    check_pipeline(gl_engine, prepared, mode, (256, 192))


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_several_objects_face_offsets_match(egl_ctx, gl_engine, mode):
    # Three objects, one of them mirrored: face ids carry each object's offset.
    scene = _bundled("default.toml", two_sided=True)
    third = replace(scene.objects[0], mesh="builtin:torus?sections=24&tube_sections=12",
                    translate=(0.0, 0.9, -0.8), scale=(-0.6, 0.6, 0.6))
    prepared = api.prepare(replace(scene, objects=(*scene.objects, third)))
    assert [obj.face_offset > 0 for obj in prepared.objects] == [False, True, True]
    stats = check_pipeline(gl_engine, prepared, mode, (256, 144))
    uniforms, gl, _ = render_both(gl_engine, prepared, mode, (256, 144))
    ids = np.unique(gl.face[gl.face >= 0])
    owners = {_triangle(prepared, int(i))[0] for i in ids}
    assert owners == {0, 1, 2} and stats.agreeing > 1000


# ---------------------------------------------------------------------------- materials

def _file_scene(tmp_path, make):
    """The fitted scene of a file a test writes (tests/material_files.py)."""
    path = make(tmp_path)
    return api.prepare(api.load(path[0] if isinstance(path, tuple) else path))


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("make", [three_materials_obj, materials_gltf], ids=["obj", "gltf"])
def test_parts_with_their_own_materials_match(egl_ctx, gl_engine, tmp_path, make, mode):
    """One program per part. The OBJ: every term (red), no specular (green, illum 1), unlit
    (blue, illum 0) and the neutral grey lit two-sided (the open floor); the glTF:
    metallic-roughness, KHR_materials_unlit, COLOR_0 with every term."""
    prepared = _file_scene(tmp_path, make)
    specs = [o.specialisation for o in frame_uniforms(prepared).objects]
    assert len(set(specs)) == len(specs) and any(s.unlit for s in specs)
    stats = check_pipeline(gl_engine, prepared, mode, (256, 160))
    _, gl, _ = render_both(gl_engine, prepared, mode, (256, 160))
    owners = {_triangle(prepared, int(i))[0] for i in np.unique(gl.face[gl.face >= 0])}
    assert owners == set(range(len(prepared.objects))) and stats.agreeing > 4000
    assert stats.face_mismatch == 0  # face ids equal on every pixel


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("make", [painted_ply, painted_obj], ids=["ply", "obj-with-seams"])
def test_vertex_coloured_meshes_match(egl_ctx, gl_engine, tmp_path, make, mode):
    prepared = _file_scene(tmp_path, make)
    (obj,) = prepared.objects
    assert obj.vertex_colors and frame_uniforms(prepared).objects[0].specialisation.vertex_colors
    if make is painted_obj:
        assert obj.mesh.colour_splits > 0  # the seam's vertices, one per colour
    stats = check_pipeline(gl_engine, prepared, mode, (192, 192))
    assert stats.face_mismatch == 0 and stats.agreeing > 10000


# ---------------------------------------------------------------------------- negative controls

class _MirrorBlindReference(ReferenceEngine):
    """A reference that forgets glFrontFace(GL_CW) for mirrored objects."""

    def render(self, prepared, uniforms, mode):
        objects = tuple(replace(o, mirrored=False) for o in uniforms.objects)
        return super().render(prepared, replace(uniforms, objects=objects), mode)


class _ShiftedLightReference(ReferenceEngine):
    """A reference whose point light sits 1e-3 (relative) off the GPU's."""

    def render(self, prepared, uniforms, mode):
        values = dict(uniforms.values)
        values["u_point_position_view"] = values["u_point_position_view"] * np.float32(1.001)
        return super().render(prepared, replace(uniforms, values=values), mode)


class _ColourBlindReference(ReferenceEngine):
    """A reference that draws every object with its material's kd, ignoring vertex colours."""

    def render(self, prepared, uniforms, mode):
        objects = tuple(replace(o, specialisation=replace(o.specialisation,
                                                          vertex_colors=False))
                        for o in uniforms.objects)
        return super().render(prepared, replace(uniforms, objects=objects), mode)


class _LitUnlitReference(ReferenceEngine):
    """A reference that lights the unlit parts."""

    def render(self, prepared, uniforms, mode):
        objects = tuple(replace(o, specialisation=replace(o.specialisation, unlit=False))
                        if o.specialisation.unlit else o for o in uniforms.objects)
        return super().render(prepared, replace(uniforms, objects=objects), mode)


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_a_reference_blind_to_colours_or_unlit_parts_fails(egl_ctx, gl_engine, tmp_path, mode):
    with pytest.raises(AssertionError, match="beyond the colour tolerance|8-bit"):
        check_pipeline(gl_engine, _file_scene(tmp_path, painted_ply), mode, (192, 192),
                       reference=_ColourBlindReference())
    with pytest.raises(AssertionError, match="beyond the colour tolerance|8-bit"):
        check_pipeline(gl_engine, _file_scene(tmp_path, three_materials_obj), mode,
                       (256, 160), reference=_LitUnlitReference())


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_a_mirror_blind_reference_fails(egl_ctx, gl_engine, mode):
    with pytest.raises(AssertionError, match="beyond the colour tolerance|8-bit"):
        check_pipeline(gl_engine, api.prepare(_mirrored_scene()), mode, (256, 192),
                       reference=_MirrorBlindReference())


@pytest.mark.parametrize("mode", ["flat", "gouraud"])
def test_a_light_off_by_a_thousandth_fails(egl_ctx, gl_engine, mode):
    # Flat and Gouraud colours carry no interpolated inputs: their bounds are tight enough
    # to see a light displaced by 0.1 %.
    prepared = api.prepare(api.load(REPO / "assets" / "scenes" / "sphere.toml"))
    with pytest.raises(AssertionError, match="beyond the colour tolerance"):
        check_pipeline(gl_engine, prepared, mode, (256, 256), reference=_ShiftedLightReference())
