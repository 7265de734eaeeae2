"""The render core: draws a prepared scene into a framebuffer it is given. No window code.

The viewer passes its window's framebuffer, capture an offscreen one. Each mode draws the
buffers its Mode entry asks for (app/layout/per_mode.py): flat the provoking-vertex layout,
Gouraud the mesh's shared vertices, Phong the shared vertices unless its face-normal fallback
can be needed. Buffers are uploaded on a mode's first draw and kept while the scene uses the
mesh, so a later switch back is a program switch. GL state that moderngl records but does not
apply (the depth function) and state that is write-only (the provoking vertex) is set
explicitly on every draw.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

from app.gpu.shaders import ProgramCache
from app.layout import PROVOKING
from app.limits import MAX_LIGHTS
from app.prepared import PreparedScene
from app.shading import MODES, Specialisation, for_mode
from app.uniforms import FrameUniforms

WIRE_COLOR = (1.0, 0.72, 0.2)  # amber: readable over dark and lit surfaces alike
WIRE_POLYGON_OFFSET = (-1.0, -1.0)  # (factor, units) towards the eye, for the edge pass

PROVOKING_CONVENTION = {"last": moderngl.LAST_VERTEX_CONVENTION,
                        "first": moderngl.FIRST_VERTEX_CONVENTION}[PROVOKING]


@dataclass
class _MeshBuffers:
    vbo: moderngl.Buffer
    ibo: moderngl.Buffer
    face_count: int

    def release(self):
        self.vbo.release()
        self.ibo.release()


def upload_value(uniform, value: np.ndarray) -> None:
    """Write a float32/int32 value; matrices (math convention) go up column-major. A light
    array shorter than its uniform (the general program's MAX_LIGHTS) is zero-padded."""
    value = np.asarray(value)
    if uniform.array_length > 1 and len(value) < uniform.array_length:
        value = np.concatenate([value, np.zeros((uniform.array_length - len(value),
                                                 *value.shape[1:]), value.dtype)])
    elif value.ndim == 2 and value.shape[0] == value.shape[1]:
        value = value.T
    uniform.write(np.ascontiguousarray(value).tobytes())


def wire_values(color=WIRE_COLOR) -> dict[str, np.ndarray]:
    """The wireframe pass's own uniform (its transforms come from frame_uniforms)."""
    return {"u_wire_color": np.array(color, np.float32)}


def writes_face_ids(fbo: moderngl.Framebuffer) -> bool:
    """Whether `fbo` is an analysis target (colour, face id, 8-bit colour: shaders/outputs.glsl)."""
    return len(fbo.color_attachments or ()) >= 3


def active_uniforms(program: moderngl.Program) -> frozenset[str]:
    """The uniforms the driver kept: declared and used by the program."""
    return frozenset(name for name in program if isinstance(program[name], moderngl.Uniform))


class MissingUniform(RuntimeError):
    """A program uses a uniform nobody gives it: the GLSL and frame_uniforms disagree (a bug)."""


class Renderer:
    """Owns GPU buffers and programs for one context; draws into any framebuffer.

    Every active uniform of a program must be written on every draw: a uniform the GLSL uses
    but frame_uniforms does not produce would silently stay 0, so it raises MissingUniform.
    (A uniform produced but unused by a program is skipped: the programs are specialised per
    scene, and the parity test in tests/gpu/test_parity.py holds every produced uniform to
    being used by some program.)"""

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache | None = None):
        """`programs`: a cache shared with other renderers of the context (the bench keeps one
        Renderer per resident scene); this renderer then leaves releasing it to its owner."""
        self.ctx = ctx
        self._owns_programs = programs is None
        self.programs = ProgramCache(ctx) if programs is None else programs
        self._active: dict[int, frozenset[str]] = {}  # program glo -> its active uniforms
        self._buffers: dict[int, _MeshBuffers] = {}  # id(layout) -> buffers
        self._layouts: dict[int, object] = {}  # keeps ids stable while buffers live
        self._vaos: dict[tuple[int, int], moderngl.VertexArray] = {}
        self.prepared: PreparedScene | None = None

    # ---------------------------------------------------------------- resources
    def set_scene(self, prepared: PreparedScene) -> None:
        """Use this scene; buffers of layouts it no longer has are released. Buffers are
        uploaded when a mode first draws them."""
        live = {id(layout) for obj in prepared.objects for layout in obj.layouts.built()}
        for key in [k for k in self._buffers if k not in live]:
            self._release_mesh(key)
        self.prepared = prepared

    def upload(self, mode: str) -> None:
        """The buffers `mode` draws for every object of the current scene, uploaded now
        (built first where they were not): after this its draws read nothing from the host."""
        for obj in self.prepared.objects:
            self._buffers_for(obj.layout_for(mode))

    def _buffers_for(self, layout) -> int:
        key = id(layout)
        if key not in self._buffers:
            # np.ascontiguousarray gives the buffer protocol moderngl reads directly: no
            # tobytes() copy of a layout that can be hundreds of megabytes; the layout
            # hands its host copy over where it holds one (app/layout/shared.py)
            self._buffers[key] = _MeshBuffers(
                self.ctx.buffer(layout.take_interleaved()),
                self.ctx.buffer(np.ascontiguousarray(layout.indices, np.uint32)),
                layout.face_count)
            self._layouts[key] = layout
        return key

    def _release_mesh(self, key: int) -> None:
        for vao_key in [k for k in self._vaos if k[1] == key]:
            self._vaos.pop(vao_key).release()
        self._buffers.pop(key).release()
        self._layouts.pop(key)

    def release(self) -> None:
        for key in list(self._buffers):
            self._release_mesh(key)
        if self._owns_programs:
            self.programs.release()
        self._active.clear()
        self.prepared = None

    def _vao(self, program: moderngl.Program, layout) -> moderngl.VertexArray:
        layout_key = self._buffers_for(layout)
        key = (program.glo, layout_key)
        vao = self._vaos.get(key)
        if vao is None:
            buffers = self._buffers[layout_key]
            # Attributes a program does not use are skipped ('3x4' = 12 padding bytes).
            fmt = " ".join(f"{n}f" if name in program else f"{n}x4"
                           for name, n, _ in layout.attributes)
            used = [name for name, _, _ in layout.attributes if name in program]
            vao = self.ctx.vertex_array(program, [(buffers.vbo, fmt, *used)], buffers.ibo,
                                        index_element_size=4)
            self._vaos[key] = vao
        return vao

    # ---------------------------------------------------------------- drawing
    def program_for(self, mode: str, specialisation: Specialisation, general: bool = False,
                    face_ids: bool = False, face_slot: bool = True):
        """The program of `mode` for an object's specialisation (ObjectUniforms's); face_slot:
        whether the buffers drawn have the face slot (FACE_SLOT in phong.*)."""
        spec = for_mode(specialisation, mode)
        defines = {**spec.defines(), "FACE_IDS": int(face_ids), "FACE_SLOT": int(face_slot)}
        if general:  # the benchmark baseline: maximum-size arrays, counts at run time
            defines.update(GENERAL=1, NUM_POINT_LIGHTS=MAX_LIGHTS, NUM_DIR_LIGHTS=MAX_LIGHTS)
        shader = MODES[mode].shader
        return self.programs.get(f"{shader}.vert", f"{shader}.frag", defines)

    def draw(self, fbo: moderngl.Framebuffer, uniforms: FrameUniforms, mode: str, *,
             viewport: tuple[int, int, int, int] | None = None, clear: bool = True,
             background=None, general: bool = False, cull_back_faces: bool = False) -> None:
        """Draw every object of the current scene with `mode` into `fbo`.

        cull_back_faces skips back-facing triangles; only for callers that know no back face
        can be visible (the viewer, for closed meshes wholly beyond the near plane)."""
        if self.prepared is None:
            raise RuntimeError("Renderer.draw before set_scene")
        ctx = self.ctx
        fbo.use()
        fbo.viewport = viewport or (0, 0, *uniforms.size)
        if clear:
            self.clear(fbo, background, viewport)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        if cull_back_faces:  # front_face below follows mirroring, so "back" stays right
            ctx.cull_face = "back"
            ctx.enable(moderngl.CULL_FACE)
        ctx.depth_func = "<"  # moderngl records '<=' but never tells GL: set it ourselves
        ctx.provoking_vertex = PROVOKING_CONVENTION  # write-only in moderngl: always set
        face_ids, with_frame_values = writes_face_ids(fbo), set()
        for obj, obj_uniforms in zip(self.prepared.objects, uniforms.objects, strict=True):
            # each object its own program (its terms, lighting kind, colours, and the buffers
            # its mode draws); the frame's values written once per program and draw
            layout = obj.layout_for(mode)
            program = self.program_for(mode, obj_uniforms.specialisation, general, face_ids,
                                       layout.has_face_slot)
            if program.glo not in with_frame_values:
                self._write(program, uniforms.values)
                with_frame_values.add(program.glo)
            self._write(program, obj_uniforms.values)
            self._check_written(program, uniforms.values, obj_uniforms.values)
            ctx.front_face = "cw" if obj_uniforms.mirrored else "ccw"
            self._vao(program, layout).render(moderngl.TRIANGLES)
        ctx.front_face = "ccw"
        ctx.disable(moderngl.CULL_FACE)

    def draw_wireframe(self, fbo: moderngl.Framebuffer, uniforms: FrameUniforms, *,
                       viewport: tuple[int, int, int, int] | None = None,
                       color=WIRE_COLOR) -> None:
        """Every triangle's edges over what draw() left in `fbo` (the viewer's W key).

        Polygon mode LINE over the same buffers; polygon offset pulls the edges towards the
        eye so they win the depth test against their own, coplanar triangles (no z-fighting),
        while edges behind nearer surfaces stay hidden."""
        if self.prepared is None:
            raise RuntimeError("Renderer.draw_wireframe before set_scene")
        ctx = self.ctx
        fbo.use()
        fbo.viewport = viewport or (0, 0, *uniforms.size)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.depth_func = "<="
        program = self.programs.get("wireframe.vert", "wireframe.frag",
                                    {"FACE_IDS": int(writes_face_ids(fbo))})
        frame_values = {**uniforms.values, **wire_values(color)}
        self._write(program, frame_values)
        ctx.wireframe = True
        ctx.polygon_offset = WIRE_POLYGON_OFFSET
        try:
            for obj, obj_uniforms in zip(self.prepared.objects, uniforms.objects, strict=True):
                self._write(program, obj_uniforms.values)
                self._check_written(program, frame_values, obj_uniforms.values)
                # positions are all it reads: the shared layout (built if it was not yet)
                self._vao(program, obj.layouts.shared).render(moderngl.TRIANGLES)
        finally:
            ctx.wireframe = False
            ctx.polygon_offset = (0.0, 0.0)
            ctx.depth_func = "<"

    def clear(self, fbo: moderngl.Framebuffer, background=None, viewport=None) -> None:
        """Background colour and depth 1. (Integer attachments are not cleared here: glClear
        on them is undefined; OffscreenTarget resets its face-id texture itself.)"""
        bg = self.prepared.scene.render.background if background is None else background
        fbo.clear(*bg, 1.0, depth=1.0, viewport=viewport)

    @staticmethod
    def _write(program: moderngl.Program, values: dict[str, np.ndarray]) -> None:
        for name, value in values.items():
            if name in program:
                upload_value(program[name], value)

    def _check_written(self, program: moderngl.Program, *written: dict) -> None:
        active = self._active.get(program.glo)
        if active is None:
            active = self._active[program.glo] = active_uniforms(program)
        missing = active.difference(*written)
        if missing:
            raise MissingUniform(f"the program uses uniforms nothing wrote: "
                                 f"{', '.join(sorted(missing))}")
