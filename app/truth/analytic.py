"""Ground truth: the true sphere, ellipsoid and torus ray cast per pixel in float64, shaded
exactly.

Independent of any tessellation. Rays leave the eye through pixel centres (i + 0.5, j + 0.5)
of the same perspective (frame_uniforms' float64 view and projection); the first hit of the
analytic surface, with its true normal, is shaded by app/reference/shade.py's Lighting (the
mirror of lighting.glsl) fed with the same view-space uniforms the GPU receives, in float64
with the exact (log1p) specular power. The surface is intersected in the object's own file
coordinates, so any affine model transform is honoured: a builtin sphere under a non-uniform
scale is an ellipsoid, with the ellipsoid's true normals (the inverse transpose).

The steps are separate so a caller can reuse them: `surface_hits` (the geometry, once per
camera and size), `shade_hits` (any lights and materials on those hits), `cast` (both);
`with_exact_normals` gives a prepared scene the analytic vertex normals.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from urllib.parse import parse_qsl

import numpy as np

from app.errors import ShadelabError
from app.frame import to_unorm8
from app.layout.per_mode import MeshLayouts
from app.prepared import PreparedObject, PreparedScene
from app.reference.shade import Lighting, dot
from app.transforms import translation
from app.truth.perceptual import to_srgb8
from app.uniforms import FrameUniforms

ON_SURFACE = 1e-9  # |implicit distance| accepted as a hit after polishing (file units)
REAL_ROOT = 1e-4  # |imaginary part| below which a quartic eigenvalue is tried as a root
NEWTON_STEPS = 8  # quadratic convergence: 8 steps polish a 1e-4 start to rounding level
VERTEX_TOLERANCE = 1e-6  # builtin vertices must lie this close to the analytic surface


@dataclass(frozen=True)
class Sphere:
    """|p - center| = radius, in file coordinates."""

    center: np.ndarray
    radius: float

    def first_hit(self, origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Ray parameter of the first hit along unit `dirs` from `origin`; inf on a miss."""
        offset = origin - self.center
        b = dirs @ offset
        disc = b * b - (offset @ offset - self.radius ** 2)
        root = np.sqrt(np.maximum(disc, 0.0))
        t = -b - root
        t = np.where(t > 0, t, -b + root)  # the eye inside the sphere sees its far side
        return np.where((disc >= 0) & (t > 0), t, np.inf)

    def normal(self, points: np.ndarray) -> np.ndarray:
        return (points - self.center) / self.radius

    def distance(self, points: np.ndarray) -> np.ndarray:
        return np.linalg.norm(points - self.center, axis=-1) - self.radius


@dataclass(frozen=True)
class Torus:
    """Centred at the origin of file coordinates, rotationally symmetric about unit `axis`."""

    major: float
    minor: float
    axis: np.ndarray

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Exact signed distance to the torus surface."""
        h = points @ self.axis
        radial = np.sqrt(np.maximum(dot(points, points) - h * h, 0.0))
        return np.hypot(radial - self.major, h) - self.minor

    def normal(self, points: np.ndarray) -> np.ndarray:
        """Unit vector from the nearest point of the centre circle (the gradient of distance)."""
        h = points @ self.axis
        in_plane = points - h[:, None] * self.axis
        length = np.linalg.norm(in_plane, axis=1, keepdims=True)
        spoke = np.where(length > 0, in_plane / np.where(length > 0, length, 1.0), 0.0)
        tube = points - self.major * spoke
        return tube / np.linalg.norm(tube, axis=1, keepdims=True)

    def _quartic(self, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Monic coefficients (a3, a2, a1, a0) of f(t) = (|p|²+R²-r²)² - 4R²(|p|²-h²) along
        p = o + t·d (unit d, one origin per ray), h = p·axis."""
        R2 = self.major ** 2
        b = dot(dirs, origins)
        o2 = dot(origins, origins)
        c0 = o2 + R2 - self.minor ** 2
        h0 = origins @ self.axis
        h1 = dirs @ self.axis
        return np.stack([4 * b, 4 * b * b + 2 * c0 - 4 * R2 * (1 - h1 * h1),
                         4 * b * c0 - 8 * R2 * (b - h0 * h1),
                         c0 * c0 - 4 * R2 * (o2 - h0 * h0)], axis=-1)

    def first_hit(self, origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """All four roots from batched companion-matrix eigenvalues, Newton-polished, verified
        on the exact distance; the smallest positive verified root is the hit."""
        bound = Sphere(np.zeros(3), self.major + self.minor)
        t_enter = bound.first_hit(origin, dirs)
        t = np.full(len(dirs), np.inf)
        rays = np.flatnonzero(np.isfinite(t_enter))
        if not len(rays):
            return t
        # Restart each ray at the bounding sphere (or the eye, if inside): O(1) coefficients.
        inside = np.linalg.norm(origin) < bound.radius
        start = np.zeros(len(rays)) if inside else np.maximum(t_enter[rays] - 1e-3, 0.0)
        near_origins = origin + start[:, None] * dirs[rays]
        coef = self._quartic(near_origins, dirs[rays])
        companion = np.zeros((len(rays), 4, 4))
        companion[:, 0, :] = -coef
        companion[:, [1, 2, 3], [0, 1, 2]] = 1.0
        roots = np.linalg.eigvals(companion)
        candidate = np.where(np.abs(roots.imag) < REAL_ROOT, roots.real, np.nan)
        for _ in range(NEWTON_STEPS):
            candidate = candidate - _horner(coef, candidate) / _horner_derivative(coef, candidate)
        points = near_origins[:, None, :] + candidate[..., None] * dirs[rays][:, None, :]
        valid = (np.abs(self.distance(points)) < ON_SURFACE) & (candidate > 0)
        local = np.min(np.where(valid, candidate, np.inf), axis=1)
        t[rays] = start + local
        return t


def _horner(coef: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Monic quartic t⁴ + a3 t³ + a2 t² + a1 t + a0, coef (M, 4), t (M, K)."""
    value = np.ones_like(t)
    for k in range(4):
        value = value * t + coef[:, k, None]
    return value


def _horner_derivative(coef: np.ndarray, t: np.ndarray) -> np.ndarray:
    a3, a2, a1 = (coef[:, k, None] for k in range(3))
    return ((4 * t + 3 * a3) * t + 2 * a2) * t + a1


# ----------------------------------------------------------------------- which surface


def _builtin(spec: str) -> tuple[str, dict[str, float]]:
    name, _, query = spec.removeprefix("builtin:").partition("?")
    try:
        return name, {key: float(value) for key, value in parse_qsl(query)}
    except ValueError:
        raise ShadelabError("builtin parameters must be numbers", spec) from None


def file_positions(obj: PreparedObject) -> np.ndarray:
    """The prepared vertices back in the mesh file's coordinates (before recentring)."""
    return obj.mesh.positions + obj.mesh.center


def _symmetry_axis(points: np.ndarray) -> np.ndarray:
    """The torus axis: the direction of least spread of its vertices (a ring is flat)."""
    _, vectors = np.linalg.eigh(np.cov(points.T))
    return vectors[:, 0]


def surface_for(obj: PreparedObject) -> Sphere | Torus:
    """The analytic surface a builtin icosphere / uvsphere / torus tessellates. Its vertices
    are checked to lie on it, so a builtin that changes its conventions fails loudly."""
    spec = obj.spec.mesh
    if not spec.startswith("builtin:"):
        raise ShadelabError("no analytic form (only builtin spheres, scaled spheres and tori "
                            "have one)", spec)
    name, params = _builtin(spec)
    points = file_positions(obj)
    if name in ("icosphere", "uvsphere"):
        center = (points.min(axis=0) + points.max(axis=0)) / 2
        radii = np.linalg.norm(points - center, axis=1)
        surface = Sphere(center, float(np.max(radii)))
    elif name == "torus":
        if "major" not in params or "minor" not in params:
            raise ShadelabError("ground truth needs explicit major= and minor=", spec)
        surface = Torus(params["major"], params["minor"], _symmetry_axis(points))
    else:
        raise ShadelabError(f"no analytic form for builtin {name!r}", spec)
    off = float(np.max(np.abs(surface.distance(points))))
    if off > VERTEX_TOLERANCE * max(1.0, float(np.max(np.abs(points)))):
        raise ShadelabError(f"vertices lie up to {off:.3g} off the analytic {name}", spec)
    return surface


def analytic_kind(obj: PreparedObject) -> str:
    """"sphere", "ellipsoid" (a sphere under a non-uniform scale) or "torus"."""
    surface = surface_for(obj)
    if isinstance(surface, Torus):
        return "torus"
    stretch = np.linalg.svd(obj.model[:3, :3], compute_uv=False)
    return "sphere" if np.ptp(stretch) <= 1e-12 * stretch.max() else "ellipsoid"


# ----------------------------------------------------------------------- rays and shading


@dataclass(frozen=True)
class TruthImage:
    color: np.ndarray  # (H, W, 3) float64, unclamped; background where not covered
    covered: np.ndarray  # (H, W) bool: the ray hits the true surface
    specular: np.ndarray  # (H, W) float64: the specular term alone (max over channels)
    position_view: np.ndarray  # (H, W, 3) float64 hit points (nan where not covered)
    normal_view: np.ndarray  # (H, W, 3) float64 true unit normals (nan where not covered)

    # Derived images, computed once per truth (the bench compares one truth with many frames;
    # cached_property writes the instance __dict__, which a frozen dataclass allows).
    @cached_property
    def color8(self) -> np.ndarray:
        """The truth as GL would store it in an 8-bit target (clamp, round half to even)."""
        return to_unorm8(self.color)

    @cached_property
    def srgb8(self) -> np.ndarray:
        """The truth's linear values encoded with the sRGB OETF, 8-bit."""
        return to_srgb8(self.color)

    @cached_property
    def specular_peak(self) -> float:
        return float(self.specular[self.covered].max()) if self.covered.any() else 0.0


@dataclass(frozen=True)
class SurfaceHits:
    """Where each pixel's ray first meets the scene's analytic surfaces: the geometry of a
    truth image, independent of lights and materials (so one cast serves many shadings)."""

    covered: np.ndarray  # (H, W) bool
    object_index: np.ndarray  # (H, W) int: which scene object was hit, -1 where none
    position_view: np.ndarray  # (H, W, 3) float64, nan where not covered
    normal_view: np.ndarray  # (H, W, 3) float64 unit true normals, nan where not covered
    view: np.ndarray  # (4, 4) float64: the camera these hits were cast from
    projection: np.ndarray  # (4, 4) float64
    model_views: tuple  # one (4, 4) float64 per object


def pixel_rays_view(uniforms: FrameUniforms) -> np.ndarray:
    """(H, W, 3) unit view-space directions through pixel centres, row 0 at the top.

    Pixel (i, j) of the window has its centre at (i + 0.5, j + 0.5) (y up); its NDC point on
    the near plane is unprojected with the inverse of the float64 projection."""
    width, height = uniforms.size
    x_ndc = (np.arange(width) + 0.5) / width * 2 - 1
    y_ndc = ((np.arange(height) + 0.5) / height * 2 - 1)[::-1]  # row 0 = top = largest y
    X, Y = np.meshgrid(x_ndc, y_ndc)
    ndc = np.stack([X, Y, -np.ones_like(X), np.ones_like(X)], axis=-1)
    near = ndc @ np.linalg.inv(uniforms.projection).T
    dirs = near[..., :3] / near[..., 3:]
    return dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)


def _terms_only_specular(spec):
    return replace(spec, ambient=False, diffuse=False, specular=True, show_normals=False,
                   unlit=False)


def surface_hits(prepared: PreparedScene, uniforms: FrameUniforms) -> SurfaceHits:
    """The nearest hit over all objects of every pixel's ray, with the true normal there."""
    width, height = uniforms.size
    rays_view = pixel_rays_view(uniforms).reshape(-1, 3)
    count = len(rays_view)
    best_t = np.full(count, np.inf)
    which = np.full(count, -1)
    position = np.full((count, 3), np.nan)
    normal = np.full((count, 3), np.nan)
    for index, (obj, obj_uniforms) in enumerate(zip(prepared.objects, uniforms.objects,
                                                    strict=True)):
        surface = surface_for(obj)
        # view from file coordinates: model_view is view from recentred model coordinates
        view_from_file = obj_uniforms.model_view @ translation(-obj.mesh.center)
        file_from_view = np.linalg.inv(view_from_file)
        origin_file = file_from_view[:3, 3]  # the eye
        dirs_file = rays_view @ file_from_view[:3, :3].T
        scale = np.linalg.norm(dirs_file, axis=1)
        t_file = surface.first_hit(origin_file, dirs_file / scale[:, None])
        t_view = t_file / scale  # the same point, measured along the unit view ray
        nearer = t_view < best_t
        if not nearer.any():
            continue
        best_t[nearer] = t_view[nearer]
        which[nearer] = index
        hit_file = origin_file + t_file[nearer, None] * dirs_file[nearer] / scale[nearer, None]
        normal_file = surface.normal(hit_file)
        hit_view = hit_file @ view_from_file[:3, :3].T + view_from_file[:3, 3]
        normal_v = normal_file @ np.linalg.inv(view_from_file[:3, :3])  # inverse-transpose
        normal_v /= np.linalg.norm(normal_v, axis=1, keepdims=True)
        position[nearer], normal[nearer] = hit_view, normal_v
    shape = (height, width)
    return SurfaceHits(np.isfinite(best_t).reshape(shape), which.reshape(shape),
                       position.reshape(*shape, 3), normal.reshape(*shape, 3),
                       uniforms.view, uniforms.projection,
                       tuple(o.model_view for o in uniforms.objects))


def _same_camera(hits: SurfaceHits, uniforms: FrameUniforms) -> bool:
    return (hits.covered.shape == (uniforms.size[1], uniforms.size[0])
            and np.array_equal(hits.view, uniforms.view)
            and np.array_equal(hits.projection, uniforms.projection)
            and len(hits.model_views) == len(uniforms.objects)
            and all(np.array_equal(a, o.model_view)
                    for a, o in zip(hits.model_views, uniforms.objects, strict=True)))


def shade_hits(hits: SurfaceHits, prepared: PreparedScene, uniforms: FrameUniforms
               ) -> TruthImage:
    """The exact image: `hits` shaded with `uniforms`' lights and materials. The uniforms must
    be for the camera, size and object placement the hits were cast with."""
    if not _same_camera(hits, uniforms):
        raise ValueError("these hits were cast with another camera, size or object placement")
    height, width = hits.covered.shape
    count = height * width
    color = np.empty((count, 3))
    color[:] = prepared.scene.render.background
    specular = np.zeros(count)
    which = hits.object_index.ravel()
    positions = hits.position_view.reshape(-1, 3)
    normals = hits.normal_view.reshape(-1, 3)
    for index, obj_uniforms in enumerate(uniforms.objects):
        mine = which == index
        if not mine.any():
            continue
        spec = obj_uniforms.specialisation  # this object's terms, lighting kind
        lighting = Lighting(uniforms.values, obj_uniforms.values, spec)
        color[mine] = lighting.shaded_output(positions[mine], normals[mine])
        highlight = Lighting(uniforms.values, obj_uniforms.values, _terms_only_specular(spec))
        specular[mine] = highlight.shade(positions[mine], normals[mine]).max(axis=1)
    return TruthImage(color.reshape(height, width, 3), hits.covered,
                      specular.reshape(height, width), hits.position_view, hits.normal_view)


def cast(prepared: PreparedScene, uniforms: FrameUniforms) -> TruthImage:
    """The exact image of the scene's analytic surfaces (nearest hit over all objects)."""
    return shade_hits(surface_hits(prepared, uniforms), prepared, uniforms)


# ----------------------------------------------------------------------- exact normals


def with_exact_normals(prepared: PreparedScene) -> PreparedScene:
    """The same scene with every vertex normal replaced by the analytic surface's true normal
    at that vertex (in file coordinates; the model's normal matrix carries it to the world, so
    a non-uniformly scaled sphere gets the ellipsoid's exact normals). Separates the error of
    the shading method from the error of the normal estimate."""
    objects = []
    for obj in prepared.objects:
        exact = surface_for(obj).normal(file_positions(obj))
        mesh = replace(obj.mesh, normals=exact / np.linalg.norm(exact, axis=1, keepdims=True),
                       normal_source="exact")
        objects.append(replace(obj, mesh=mesh, layouts=MeshLayouts(mesh)))
    return replace(prepared, objects=tuple(objects))


def normal_error_degrees(obj: PreparedObject) -> dict[str, float]:
    """Largest and RMS angle between the mesh's vertex normals and the true normals at its
    vertices."""
    true_normals = surface_for(obj).normal(file_positions(obj))
    true_normals /= np.linalg.norm(true_normals, axis=1, keepdims=True)
    cosines = np.clip(np.einsum("ij,ij->i", obj.mesh.normals, true_normals), -1.0, 1.0)
    angles = np.degrees(np.arccos(cosines))
    return {"max": float(angles.max()), "rms": float(np.sqrt(np.mean(angles ** 2)))}
