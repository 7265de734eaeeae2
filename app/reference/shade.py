"""The illumination equation in NumPy float64, mirroring shaders/lighting.glsl line for line.

Same function and variable names as the GLSL, vectorised over points (arrays of shape
(M, 3)). Inputs are the float32 values the GPU receives, promoted to float64. One deliberate
difference: specular_power evaluates (R·V)^α exactly (log1p in float64) for both forms, so the
reference measures the error of the GPU's float32 series / pow rather than copying it.
"""

from __future__ import annotations

import numpy as np

from app.shading import Specialisation

UNDEFINED_LENGTH2 = 1e-30  # shaders/common.glsl
COINCIDENT_REL2 = 1e-10  # shaders/lighting.glsl: a point light this close (relative) is at P


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def normalize_or(v: np.ndarray, fallback) -> np.ndarray:
    """Unit vector, or `fallback` where v is undefined (zero length)."""
    l2 = dot(v, v)
    defined = l2 > UNDEFINED_LENGTH2
    safe = np.where(defined, l2, 1.0)
    return np.where(defined[..., None], v / np.sqrt(safe)[..., None],
                    np.broadcast_to(fallback, v.shape))


def specular_power(A: np.ndarray, B: np.ndarray, alpha: float, form: str) -> np.ndarray:
    """(A·B)^alpha where A·B > 0, else 0 (the inclusion rule), per the scene's form."""
    if form == "stable":
        w = A - B
        d = 0.5 * dot(w, w)  # = 1 - A·B for unit vectors
        included = d < 1.0
        ln_ab = np.log1p(-np.where(included, d, 0.0))
    else:
        ab = dot(A, B)
        included = ab > 0.0
        ln_ab = np.log(np.minimum(np.where(included, ab, 1.0), 1.0))
    return np.where(included, np.exp(alpha * ln_ab), 0.0)


class Lighting:
    """The uniforms of lighting.glsl for one object, in float64, and the equation itself."""

    def __init__(self, frame_values: dict, object_values: dict, spec: Specialisation):
        f64 = lambda name, values: np.asarray(values[name], np.float64)  # noqa: E731
        self.spec = spec
        self.u_ambient = f64("u_ambient", frame_values)
        self.u_ka = f64("u_ka", object_values)
        self.u_kd = f64("u_kd", object_values)
        self.u_shininess = float(object_values["u_shininess"])
        # the material-by-light products, as uploaded (app/uniforms.py: coefficient_products)
        self.u_ka_ia = f64("u_ka_ia", object_values)
        empty = np.zeros((0, 3))
        get = lambda name, values=frame_values: (  # noqa: E731
            f64(name, values) if name in values else empty)
        self.u_point_position_view = get("u_point_position_view")[:spec.point_lights]
        self.u_point_diffuse = get("u_point_diffuse")[:spec.point_lights]
        self.u_point_kd_id = get("u_point_kd_id", object_values)[:spec.point_lights]
        self.u_point_ks_is = get("u_point_ks_is", object_values)[:spec.point_lights]
        self.u_dir_direction_view = get("u_dir_direction_view")[:spec.dir_lights]
        self.u_dir_diffuse = get("u_dir_diffuse")[:spec.dir_lights]
        self.u_dir_kd_id = get("u_dir_kd_id", object_values)[:spec.dir_lights]
        self.u_dir_ks_is = get("u_dir_ks_is", object_values)[:spec.dir_lights]

    def light_term(self, N, L, V, view_defined, kd_id, ks_is) -> np.ndarray:
        ln = dot(L, N)
        lit = ln > 0.0
        result = np.zeros_like(N)
        if self.spec.diffuse:
            result += kd_id * ln[:, None]
        if self.spec.specular:
            term = np.where(view_defined, self.specular_term(N, L, V), 0.0)
            result += ks_is * term[:, None]
        return np.where(lit[:, None], result, 0.0)

    def diffuse_product(self, kd, kd_id, i_d) -> np.ndarray:
        """kd·i_d of a light: the uploaded product, or formed from a vertex colour kd."""
        return kd * i_d if self.spec.vertex_colors else kd_id

    def specular_term(self, N, L, V) -> np.ndarray:
        """The specular term's factor where L·N > 0, by the scene's specular model: Phong,
        (R·V)^α with R = 2(L·N)N − L; Blinn-Phong, (N·H)^α with H = normalize(L + V), none
        where H is undefined (L = −V)."""
        form = self.spec.specular_form
        if self.spec.specular_model == "phong":
            R = 2.0 * dot(L, N)[:, None] * N - L
            return specular_power(R, V, self.u_shininess, form)
        if self.spec.specular_model == "blinn":
            h = L + V
            h2 = dot(h, h)
            defined = h2 > UNDEFINED_LENGTH2
            H = h / np.sqrt(np.where(defined, h2, 1.0))[:, None]
            return np.where(defined, specular_power(H, N, self.u_shininess, form), 0.0)
        raise ValueError(f"no specular model {self.spec.specular_model!r}")

    def ambient_term(self, kd) -> np.ndarray:
        """ka·i_a: uploaded, or tinted by the vertex colour (ka·kd)·i_a with VERTEX_COLORS."""
        return self.u_ka * kd * self.u_ambient if self.spec.vertex_colors else self.u_ka_ia

    def shade(self, P: np.ndarray, N: np.ndarray, kd=None) -> np.ndarray:
        """The equation at view-space points P (M, 3) with unit normals N (M, 3) and diffuse
        coefficient kd ((M, 3) vertex colours; None: the material's u_kd)."""
        kd = self.u_kd if kd is None else np.asarray(kd, np.float64)
        I = np.zeros_like(P)  # noqa: E741 - the equation's name
        if self.spec.ambient:
            I = I + self.ambient_term(kd)  # noqa: E741
        if not (self.spec.diffuse or self.spec.specular):
            return I
        p2 = dot(P, P)
        view_defined = p2 > UNDEFINED_LENGTH2
        V = np.where(view_defined[:, None], -P / np.sqrt(np.where(view_defined, p2, 1.0))[:, None],
                     0.0)
        for m in range(len(self.u_point_position_view)):
            to_light = self.u_point_position_view[m] - P
            t2 = dot(to_light, to_light)
            # A light at the point contributes nothing; "at" is relative, as in the GLSL.
            at2 = COINCIDENT_REL2 * (dot(P, P) + dot(self.u_point_position_view[m],
                                                     self.u_point_position_view[m]))
            present = (t2 > UNDEFINED_LENGTH2) & (t2 > at2)
            L = to_light / np.sqrt(np.where(present, t2, 1.0))[:, None]
            term = self.light_term(
                N, L, V, view_defined,
                self.diffuse_product(kd, self.u_point_kd_id[m], self.u_point_diffuse[m]),
                self.u_point_ks_is[m])
            I += np.where(present[:, None], term, 0.0)
        for m in range(len(self.u_dir_direction_view)):
            L = np.broadcast_to(self.u_dir_direction_view[m], P.shape)
            I += self.light_term(
                N, L, V, view_defined,
                self.diffuse_product(kd, self.u_dir_kd_id[m], self.u_dir_diffuse[m]),
                self.u_dir_ks_is[m])
        return I

    def shaded_output(self, P: np.ndarray, N: np.ndarray, kd=None) -> np.ndarray:
        """The lit intensity; the normal as colour; an unlit surface's colour kd."""
        if self.spec.show_normals:
            return 0.5 * N + 0.5
        if self.spec.unlit:
            kd = self.u_kd if kd is None else np.asarray(kd, np.float64)
            return np.broadcast_to(kd, P.shape).astype(np.float64)
        return self.shade(P, N, kd)
