"""Which truth a scene's error is measured against: the exact float64 ray caster when every
object is an analytic builtin (sphere, scaled sphere, torus), otherwise Phong on a
stand-in of the same meshes Loop-subdivided with their creases kept, which says it is not
exact (docs/error-view.md#truth)."""

from __future__ import annotations

from app.errors import ShadelabError
from app.prepared import PreparedScene
from app.shading import MODES
from app.truth.analytic import TruthImage, analytic_kind, cast
from app.truth.stand_in import STAND_IN_MODE, rendered_truth, subdivided_scene
from app.uniforms import frame_uniforms

STAND_IN_LEVELS = 1  # Loop subdivisions of the stand-in: each one has 4x the faces
ANALYTIC_LABEL = "truth: analytic"


def has_analytic_truth(prepared: PreparedScene) -> bool:
    """Every object is a builtin with an analytic form (its vertices checked on it)."""
    try:
        for obj in prepared.objects:
            analytic_kind(obj)
    except ShadelabError:
        return False
    return True


def stand_in_label(coarse: PreparedScene, fine: PreparedScene) -> str:
    """What the stand-in is, in numbers: how many times the faces, and that it is no truth."""
    ratio = fine.face_count / coarse.face_count
    times = f"{ratio:.0f}" if abs(ratio - round(ratio)) < 5e-3 else f"{ratio:.2f}"
    return (f"truth: {MODES[STAND_IN_MODE].label} on a {times}× finer mesh "
            f"({coarse.face_count:,} faces Loop-subdivided to {fine.face_count:,}; not exact)")


def best_truth(prepared: PreparedScene, render, camera=None, size=None, *,
               term_view: str = "full", show_normals: bool = False
               ) -> tuple[TruthImage, str]:
    """The best truth of `prepared` seen by `camera` at `size` (None: the scene's), and its
    label. `render(prepared, uniforms, mode)` renders the stand-in (an engine's render; for
    the GL engine, call this on the context's thread)."""
    if has_analytic_truth(prepared):
        uniforms = frame_uniforms(prepared, camera, size, term_view=term_view,
                                  show_normals=show_normals)
        return cast(prepared, uniforms), ANALYTIC_LABEL
    fine = subdivided_scene(prepared, STAND_IN_LEVELS)
    return (rendered_truth(render, fine, camera, size, term_view=term_view,
                           show_normals=show_normals), stand_in_label(prepared, fine))
