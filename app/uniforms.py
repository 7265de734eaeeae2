"""frame_uniforms: the one source of every uniform, for the GPU and the reference alike.

Matrices are composed in float64 (view·model on the CPU, so a 1-unit object at 1e6 keeps its
precision) and handed out as the float32 values the GPU receives; the reference renderer
starts from exactly these float32 values. Matrices are in math convention (``M @ v``); the
GPU upload transposes them to GLSL's column-major order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.camera_checks import check_camera
from app.errors import ShadelabError
from app.prepared import PreparedScene
from app.scene import Camera
from app.shading import Specialisation, specialise, specialise_object
from app.transforms import fit_near_far, look_at, normal_matrix, perspective

F32 = np.float32
NEAR_DEPTH_REACH = 2.0 ** 22  # beyond near·this, window depth is within 4 steps of 1


@dataclass(frozen=True)
class ObjectUniforms:
    values: dict[str, np.ndarray]  # GLSL name -> float32 / int32 value
    model_view: np.ndarray  # (4, 4) float64
    mirrored: bool  # negative determinant: front faces are clockwise in window space
    specialisation: Specialisation  # what this object's programs are compiled with


@dataclass(frozen=True)
class FrameUniforms:
    values: dict[str, np.ndarray]  # per-frame GLSL uniforms
    objects: tuple[ObjectUniforms, ...]
    specialisation: Specialisation  # the scene's as a whole; each object has its own
    size: tuple[int, int]
    camera: Camera
    view: np.ndarray  # (4, 4) float64
    projection: np.ndarray  # (4, 4) float64
    near: float
    far: float


def camera_planes(prepared: PreparedScene, camera: Camera) -> tuple[float, float]:
    """The camera's near/far, or fitted to the scene's bounding sphere where omitted.

    Refused, because they would render an empty image without an error: a far plane in front
    of the whole scene; a given near so small that the whole scene lies beyond
    near·NEAR_DEPTH_REACH (there 1 - z_window < 2^-22: float32 and the 24-bit buffer put every
    surface at, or within a few steps of, the far plane, where it fails the depth test against
    the cleared 1.0); planes whose projection is not finite (a subnormal far)."""
    near, far = fit_near_far(camera.eye, prepared.center, prepared.radius)
    nearest = float(np.linalg.norm(np.asarray(prepared.center, np.float64)
                                   - np.asarray(camera.eye, np.float64))) - prepared.radius
    source = prepared.scene.source
    if camera.near is not None and nearest > camera.near * NEAR_DEPTH_REACH:
        raise ShadelabError(
            f"[camera] near = {camera.near:g} is too small for a scene {nearest:.3g} away: "
            f"24-bit depth cannot tell it from the far plane (use near >= "
            f"{nearest / NEAR_DEPTH_REACH:.2g}, or leave near out to have it fitted)", source)
    if camera.far is not None and camera.far <= nearest:
        raise ShadelabError(f"[camera] far = {camera.far:g} is in front of the whole scene "
                            f"(its nearest point is {nearest:.3g} away): nothing would be "
                            "drawn", source)
    if camera.far is not None:
        far = camera.far
    if camera.near is not None:
        near = camera.near
    if not near < far:  # one given, the other fitted past it
        near, far = (near, near * 1e4) if camera.near is not None else (far * 1e-4, far)
    if not (near > 0 and np.isfinite(far) and np.isfinite(2 * far * near / (far - near))):
        raise ShadelabError(f"[camera] near/far = {near:g}/{far:g} give no finite projection",
                            source)
    return near, far


def _light_arrays(prepared: PreparedScene, view: np.ndarray) -> dict[str, np.ndarray]:
    """Every light uniform, (0, 3) arrays where a kind has no light (only the general
    program declares arrays then: the upload pads them with zeros)."""
    lights = prepared.scene.lights
    points = [light for light in lights if light.kind == "point"]
    dirs = [light for light in lights if light.kind == "directional"]
    rgb = lambda chosen, name: np.array([getattr(light, name) for light in chosen],  # noqa: E731
                                        F32).reshape(-1, 3)
    pos = np.array([(*light.position, 1.0) for light in points], np.float64).reshape(-1, 4)
    d = np.array([light.direction for light in dirs], np.float64).reshape(-1, 3) @ view[:3, :3].T
    return {
        "u_point_position_view": (pos @ view.T)[:, :3].astype(F32),
        "u_point_diffuse": rgb(points, "diffuse"),
        "u_point_specular": rgb(points, "specular"),
        "u_dir_direction_view": (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(F32),
        "u_dir_diffuse": rgb(dirs, "diffuse"),
        "u_dir_specular": rgb(dirs, "specular"),
        "u_point_count": np.int32(len(points)),  # the general program only
        "u_dir_count": np.int32(len(dirs)),
    }


# The lights' intensities that reach the GPU only as products with the material (below).
_INTENSITIES_ONLY_IN_PRODUCTS = ("u_point_specular", "u_dir_specular")


def coefficient_products(material: dict[str, np.ndarray], intensities: dict[str, np.ndarray]
                         ) -> dict[str, np.ndarray]:
    """The material-by-light products of the equation, multiplied here once instead of per
    fragment (docs/scale.md#phong-per-frame): u_ka_ia = ka·i_a and, per light of each kind,
    u_<kind>_kd_id = kd·i_d and u_<kind>_ks_is = ks·i_s.

    `material`: u_ka, u_kd, u_ks; `intensities`: u_ambient and the lights'
    u_<kind>_diffuse / u_<kind>_specular ((n, 3); absent: no light of the kind). A float32
    product of float32 values is correctly rounded, as the GPU's own: the uploaded product has
    the very bits the program computed when it multiplied the uniforms itself."""
    ka, kd, ks = (np.asarray(material[name], F32) for name in ("u_ka", "u_kd", "u_ks"))
    none = np.zeros((0, 3), F32)
    products = {"u_ka_ia": ka * np.asarray(intensities["u_ambient"], F32)}
    for kind in ("point", "dir"):
        i_d = np.asarray(intensities.get(f"u_{kind}_diffuse", none), F32).reshape(-1, 3)
        i_s = np.asarray(intensities.get(f"u_{kind}_specular", none), F32).reshape(-1, 3)
        products[f"u_{kind}_kd_id"] = kd * i_d
        products[f"u_{kind}_ks_is"] = ks * i_s
    return products


def frame_uniforms(prepared: PreparedScene, camera: Camera | None = None,
                   size: tuple[int, int] | None = None, *, term_view: str = "full",
                   show_normals: bool = False) -> FrameUniforms:
    scene = prepared.scene
    # look_at is NaN for eye == target or up parallel to the view: refuse such a camera here
    # too, not only in the scene loader (API and viewer cameras never pass through it).
    check_camera(camera or scene.camera, scene.source, "[camera]" if camera is None
                 else "camera")
    camera = camera or scene.camera
    size = size or scene.render.size
    width, height = size
    near, far = camera_planes(prepared, camera)
    view = look_at(camera.eye, camera.target, camera.up)
    projection = perspective(camera.fov_y, width / height, near, far)
    intensities = {"u_ambient": np.array(scene.ambient, F32), **_light_arrays(prepared, view)}
    values = {"u_projection": projection.astype(F32),
              **{name: value for name, value in intensities.items()
                 if name not in _INTENSITIES_ONLY_IN_PRODUCTS}}
    objects = []
    for obj in prepared.objects:
        model_view = view @ obj.model  # float64: camera-relative before rounding to float32
        material = obj.spec.material
        coefficients = {"u_ka": np.array(material.ka, F32), "u_kd": np.array(material.kd, F32),
                        "u_ks": np.array(material.ks, F32)}
        objects.append(ObjectUniforms(
            values={
                "u_model_view": model_view.astype(F32),
                "u_normal_matrix": normal_matrix(model_view).astype(F32),
                "u_ka": coefficients["u_ka"],  # with vertex colours: (ka·kd)·i_a per point
                "u_kd": coefficients["u_kd"],
                **coefficient_products(coefficients, intensities),
                "u_shininess": F32(material.shininess),
                "u_face_offset": np.int32(obj.face_offset),
            },
            model_view=model_view,
            mirrored=obj.mirrored,
            specialisation=specialise_object(scene, obj, term_view, show_normals),
        ))
    return FrameUniforms(
        values=values, objects=tuple(objects),
        specialisation=specialise(scene, term_view, show_normals),
        size=(width, height), camera=camera, view=view, projection=projection,
        near=near, far=far,
    )
