"""The reference renderer: the GPU pipeline stage by stage in NumPy, reading nothing from GL.

Vertex stage: gl_Position in float32 exactly as llvmpipe evaluates it (it decides coverage);
lighting in float64 from the float32 inputs the GPU receives (layout arrays, uniforms), through
app/reference/shade.py, which mirrors shaders/lighting.glsl. Varyings are float32, as on the GPU.
Rasterisation, clipping and depth: app/reference/raster.py.
"""

from __future__ import annotations

import time

import numpy as np

from app.frame import Frame, to_unorm8
from app.prepared import PreparedScene
from app.reference.raster import RasterTarget
from app.reference.shade import Lighting, normalize_or
from app.reference.vertex import mat_vec_f32
from app.shading import MODES, for_mode
from app.uniforms import FrameUniforms

F64 = np.float64
Z_AXIS = np.array([0.0, 0.0, 1.0])


def _affine(matrix64: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(M @ [p, 1]).xyz in float64."""
    return points.astype(F64) @ matrix64[:3, :3].T + matrix64[:3, 3]


def clip_positions(layout, object_values, frame_values) -> np.ndarray:
    """gl_Position per vertex, (N, 4) float32, as transform.glsl computes it on llvmpipe."""
    model_view = object_values["u_model_view"]
    position = np.c_[layout.position, np.ones(len(layout.position), np.float32)]
    p_view = mat_vec_f32(model_view, position)  # GLSL: u_model_view * vec4(in_position, 1)
    clip = mat_vec_f32(frame_values["u_projection"], p_view)  # u_projection * p_view
    return clip


def _vertex_kd(lighting, colors):
    """kd at each vertex: its colour with VERTEX_COLORS (float32, as the attribute), else
    None (the material's u_kd)."""
    return colors.astype(F64) if lighting.spec.vertex_colors else None


def _flat_varyings(layout, mv, nm, lighting, two_sided):
    """flat.vert at each triangle's provoking vertex (others are never read)."""
    centroid_view = _affine(mv, layout.face_centroid)
    face_normal_view = normalize_or(layout.face_normal.astype(F64) @ nm.T, Z_AXIS)
    kd = _vertex_kd(lighting, layout.face_color)  # the colour at the centroid
    flat = {"v_color": lighting.shaded_output(centroid_view, face_normal_view, kd)}
    if two_sided:
        flat["v_color_back"] = lighting.shaded_output(centroid_view, -face_normal_view, kd)
    return {}, flat


def _gouraud_varyings(layout, mv, nm, lighting, two_sided):
    position_view = _affine(mv, layout.position)
    normal_view = normalize_or(layout.normal.astype(F64) @ nm.T, Z_AXIS)
    kd = _vertex_kd(lighting, layout.color)
    smooth = {"v_color": lighting.shaded_output(position_view, normal_view, kd)}
    if two_sided:
        smooth["v_color_back"] = lighting.shaded_output(position_view, -normal_view, kd)
    return smooth, {}


def _phong_varyings(layout, mv, nm, lighting, two_sided):
    zero = np.zeros(3)
    smooth = {"v_position_view": _affine(mv, layout.position),
              "v_normal_view": normalize_or(layout.normal.astype(F64) @ nm.T, zero)}
    if lighting.spec.vertex_colors:
        smooth["v_kd"] = layout.color.astype(F64)  # interpolated: kd per fragment
    if not layout.has_face_slot:  # phong.vert with FACE_SLOT 0: no flat output
        return smooth, {}
    return smooth, {"v_face_normal_view": normalize_or(layout.face_normal.astype(F64) @ nm.T,
                                                       zero)}


def _colour_from_vertex(frags, front, lighting, two_sided):
    """flat.frag / gouraud.frag: pick the front or back colour."""
    varyings = {**frags.smooth, **frags.flat}
    color = varyings["v_color"].astype(F64)
    if two_sided:
        color = np.where(front[:, None], color, varyings["v_color_back"])
    return color


def _colour_per_fragment(frags, front, lighting, two_sided):
    """phong.frag: renormalise, fall back to the (unit) face normal (+z without the face slot),
    flip for back faces."""
    normal = normalize_or(frags.smooth["v_normal_view"],
                          frags.flat.get("v_face_normal_view", Z_AXIS))
    if two_sided:
        normal = np.where(front[:, None], normal, -normal)
    return lighting.shaded_output(frags.smooth["v_position_view"], normal,
                                  frags.smooth.get("v_kd"))


# Mode.stage -> (the vertex stage's varyings, the fragment stage's colour)
STAGE_FUNCTIONS = {
    "centroid": (_flat_varyings, _colour_from_vertex),
    "vertex": (_gouraud_varyings, _colour_from_vertex),
    "fragment": (_phong_varyings, _colour_per_fragment),
}


class ReferenceEngine:
    """Renders the same Frame as GLEngine, in NumPy."""

    name = "numpy"
    renderer_string = "shadelab NumPy reference"

    def render(self, prepared: PreparedScene, uniforms: FrameUniforms, mode: str) -> Frame:
        """The frame; info["timings"] has seconds per stage: vertex (gl_Position and the
        vertex stage's varyings, flat and Gouraud lighting included), raster (clip, cover,
        depth, interpolate) and fragment (the fragment stage: Phong lighting)."""
        width, height = uniforms.size
        varyings_for, colour_for = STAGE_FUNCTIONS[MODES[mode].stage]
        target = RasterTarget(width, height)
        color = np.empty((height, width, 3), F64)
        color[:] = prepared.scene.render.background
        timings = dict.fromkeys(("vertex", "raster", "fragment"), 0.0)
        clock = time.perf_counter()

        def lap(stage):
            nonlocal clock
            now = time.perf_counter()
            timings[stage] += now - clock
            clock = now

        for obj, obj_uniforms in zip(prepared.objects, uniforms.objects, strict=True):
            values = obj_uniforms.values
            spec = for_mode(obj_uniforms.specialisation, mode)  # this object's program
            two_sided = spec.two_sided
            lighting = Lighting(uniforms.values, values, spec)
            mv = values["u_model_view"].astype(F64)
            nm = values["u_normal_matrix"].astype(F64)
            layout = obj.layout_for(mode)  # the buffers the GPU draws for this mode
            smooth, flat = varyings_for(layout, mv, nm, lighting, two_sided)
            clip = clip_positions(layout, values, uniforms.values)
            lap("vertex")
            frags = target.draw(clip, layout.indices, smooth=smooth, flat=flat,
                                face_offset=int(values["u_face_offset"]))
            lap("raster")
            front = frags.front_facing ^ obj_uniforms.mirrored  # glFrontFace(GL_CW) if mirrored
            color[frags.y, frags.x] = colour_for(frags, front, lighting, two_sided)
            lap("fragment")
        color32 = np.flipud(color).astype(np.float32)  # row 0 at the top, as GL is flipped
        return Frame(color=color32,
                     depth=np.flipud(target.depth).astype(np.float32),
                     face=np.flipud(target.face).copy(),
                     color8=to_unorm8(color32), mode=mode, engine=self.name,
                     info={"renderer": self.renderer_string, "timings": timings})

    def release(self) -> None:
        pass
