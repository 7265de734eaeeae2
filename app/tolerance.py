"""Every tolerance the GPU is held to against the reference, each derived from the arithmetic.

The reference evaluates everything in float64 from the float32 inputs the GPU receives, so
its own error (~1e-12) is negligible and a tolerance bounds the GPU's float32 error alone.
Per pixel, with |I| the reference intensity (largest channel), α the object's shininess,
D = max_c Σ_m kd·i_md and S = max_c Σ_m ks·i_ms (the object's diffuse and specular scales):

* every mode, the equation in float32 (flat: once per triangle, exact through the `flat`
  output): ~40 roundings of values <= max(1, |I|) and inversesqrt's 2 ulp, bounded by
  EVAL_ABS·(1 + |I|) = 64·2^-24·(1 + |I|); plus the specular form's own relative error on
  the specular part (<= |I|): stable <= STABLE_REL up to α = 20000, naive ≈ NAIVE_REL_PER_ALPHA·α
  (docs/llvmpipe.md#specular-power: measured 9e-5 and 8e-7·α; the constants are those
  rounded up);
* Gouraud and Phong: the interpolation of float32 varyings, ATTRIBUTE_ABS·(1 + |I|), where
  ATTRIBUTE_ABS = 2e-4 bounds llvmpipe's plane-equation error for attributes of magnitude
  <= 1 (docs/llvmpipe.md#attribute-interpolation; it holds while gradient x distance from the
  framebuffer origin stays below ~100, i.e. for smooth shading inputs up to ~1000x1000;
  slivers have no bound); |I| stands in for the interpolated values' magnitude;
* Phong also: the equation sees directions formed from interpolated inputs. Each component
  of the normal errs by <= ATTRIBUTE_ABS; renormalising from a length >= 1/2 (vertex normals
  of a triangle within 120° of each other) gives a direction error δN <= 2A; V and L come
  from the interpolated position, relative error <= A, so δV, δL <= A (for point lights at
  least as far from the surface as the eye). Diffuse: |δ(L·N)| <= δN + δL = 3A, times D.
  Specular: the angle between R and V moves by <= 2δN + δL + δV = 6A, and
  d/dθ cos^α θ = α sin θ cos^(α-1) θ <= sqrt(α) (its maximum, at tan²θ = 1/(α-1), is
  sqrt(α)·(1-1/α)^((α-1)/2)): <= 6A·sqrt(α)·S. Blinn-Phong's angle between N and H moves by
  <= δN + δH with δH <= (δL + δV)/|L + V|, so within 2A + 2A < 6A while L and V are within
  120° of each other (|L + V| >= 1); beyond, δH grows like 1/|L + V| and the bound is not a
  proof (the highlight then lies at grazing light). For α < 1 the lobe has a cusp at R·V = 0 and
  sqrt(max(α, 1)) does not bound it there; the model's own cut-offs (L·N = 0, R·V = 0) are
  discontinuities that no tolerance covers, where GPU and reference may round apart.
* Phong, an object with vertex colours: kd is itself an interpolated varying, erring by
  <= ATTRIBUTE_ABS (colours are <= 1); it multiplies Σ_m i_md·(L·N) <= Σ_m i_md in the diffuse
  term and ka·i_a in the ambient one: <= ATTRIBUTE_ABS·K with K = max_c Σ_m i_md + max_c ka·i_a.
  (Flat reads its colour exactly through the face slot; Gouraud's interpolated result is the
  term above.)
"""

from __future__ import annotations

import numpy as np

from app.frame import to_unorm8
from app.shading import MODES

# compare's verdicts (app/compare.py; docs/reference.md#tolerances says why):
# face ids may differ on at most FACE_MISMATCH_SHARE of the covered pixels (and always on
# FACE_MISMATCH_MIN): llvmpipe's rules are reproduced exactly, but x/y/near clipping re-snaps
# new vertices, exactly equal depths (duplicate triangles) are broken by rounding, and another
# driver may snap and break ties its own way.
FACE_MISMATCH_SHARE = 1e-3
FACE_MISMATCH_MIN = 16
# 8-bit, over pixels whose face ids agree: no channel more than MAX_LSB apart; every unequal
# channel explained by a rounding boundary within the colour tolerance of the reference value;
# and at least EQUAL8_SHARE of the channels equal (a share: below 1 / (1 - EQUAL8_SHARE)
# channels it would allow none, so up to EQUAL8_MIN unequal channels always pass).
EQUAL8_SHARE = 0.9999
EQUAL8_MIN = 5
MAX_LSB = 1

# The rasteriser's own arithmetic (docs/llvmpipe.md#attribute-interpolation derives them):
ATTRIBUTE_ABS = 2e-4  # an interpolated attribute |a| <= 1: ATTRIBUTE_ABS + ATTRIBUTE_REL·|a|
ATTRIBUTE_REL = 1e-5
INV_W_REL = 1e-4  # gl_FragCoord.w, relative
DEPTH_ABS = 2e-5  # window depth; depth decisions closer than DEPTH_TIE are ties
DEPTH_TIE = 2 * DEPTH_ABS
CLIPPED_EDGE_MISMATCHES = 5  # face ids per scene within 1 px of a clipped edge (re-snapped)

# The per-pixel colour tolerance (float32 targets), derived above.
EPS32 = 2.0 ** -24  # float32 unit roundoff
EVAL_ABS = 64 * EPS32
STABLE_REL = 1e-4
NAIVE_REL_PER_ALPHA = 1.2e-6
PHONG_DIFFUSE_DIRECTION = 3 * ATTRIBUTE_ABS  # δN + δL
PHONG_SPECULAR_ANGLE = 6 * ATTRIBUTE_ABS  # 2δN + δL + δV

# Where the equation is evaluated (MODES[m].stage) -> (colour interpolated, inputs
# interpolated): which of the error terms above apply.
_INTERPOLATED = {"centroid": (False, False), "vertex": (True, False), "fragment": (True, True)}


def colour_tolerance(reference_color: np.ndarray, mode: str, alpha: np.ndarray,
                     diffuse_scale: np.ndarray, specular_scale: np.ndarray,
                     colour_scale: np.ndarray, form: str) -> np.ndarray:
    """(H, W) absolute tolerance on the largest channel error; per-pixel α, D, S and K."""
    magnitude = np.abs(np.asarray(reference_color, np.float64)).max(axis=-1)
    form_rel = STABLE_REL if form == "stable" else NAIVE_REL_PER_ALPHA * alpha
    tolerance = EVAL_ABS * (1 + magnitude) + form_rel * magnitude
    colour_interpolated, inputs_interpolated = _INTERPOLATED[MODES[mode].stage]
    if colour_interpolated:
        tolerance = tolerance + ATTRIBUTE_ABS * (1 + magnitude)
    if inputs_interpolated:
        tolerance = tolerance + (PHONG_DIFFUSE_DIRECTION * diffuse_scale
                                 + PHONG_SPECULAR_ANGLE * np.sqrt(np.maximum(alpha, 1.0))
                                 * specular_scale + ATTRIBUTE_ABS * colour_scale)
    return tolerance


def object_index(prepared, face: np.ndarray) -> np.ndarray:
    """Index of the object each pixel's face id belongs to (-1 where no face)."""
    offsets = np.array([obj.face_offset for obj in prepared.objects])
    index = np.searchsorted(offsets, face, side="right") - 1
    return np.where(face >= 0, index, -1)


def material_images(prepared, face: np.ndarray):
    """Per pixel α, D = max_c Σ_m kd·i_md, S = max_c Σ_m ks·i_ms and K (vertex colours; 0
    without) of its object (0: none). With vertex colours kd is their largest value."""
    lights = prepared.scene.lights
    diffuse_light = np.array([light.diffuse for light in lights], np.float64).reshape(-1, 3)
    specular_light = np.array([light.specular for light in lights], np.float64).reshape(-1, 3)
    materials = [obj.spec.material for obj in prepared.objects]
    kd = np.array([obj.mesh.colors.max(axis=0) if obj.vertex_colors else m.kd
                   for obj, m in zip(prepared.objects, materials, strict=True)], np.float64)
    ks = np.array([m.ks for m in materials], np.float64)
    ambient_ka = np.array([m.ka for m in materials], np.float64) * np.asarray(
        prepared.scene.ambient, np.float64)
    colored = np.array([obj.vertex_colors for obj in prepared.objects], np.float64)
    per_object = np.stack([
        np.array([m.shininess for m in materials], np.float64),
        (kd * diffuse_light.sum(axis=0)).max(axis=1),
        (ks * specular_light.sum(axis=0)).max(axis=1),
        colored * (diffuse_light.sum(axis=0).max(initial=0.0) + ambient_ka.max(axis=1)),
    ], axis=1)  # (objects, 4)
    per_object = np.vstack([per_object, np.zeros(4)])  # row -1: no object
    images = per_object[object_index(prepared, face)]
    return images[..., 0], images[..., 1], images[..., 2], images[..., 3]


def rounding_explains(reference_color: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """(H, W, 3) whether an 8-bit rounding boundary lies within the tolerance of the
    reference value: only there may a GPU within tolerance round to another 8-bit value."""
    reference = np.asarray(reference_color, np.float64)
    spread = np.asarray(tolerance, np.float64)[..., None]
    return to_unorm8(reference - spread) != to_unorm8(reference + spread)
