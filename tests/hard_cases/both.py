"""Render one prepared scene on both engines and hold them to the same contract.

Every float readback is asserted finite (llvmpipe's clamp(NaN) is 0, so NaN hides in 8-bit);
GPU and reference must agree within compare's tolerances (app/tolerance.py)
and their window depths within DEPTH_ABS where their face ids agree.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from app.compare import agreement
from app.frame import Frame, assert_finite
from app.tolerance import DEPTH_ABS
from app.uniforms import frame_uniforms


@dataclass
class Pair:
    gl: Frame
    ref: Frame

    @property
    def frames(self) -> tuple[Frame, Frame]:
        return self.gl, self.ref


def render_both(engines, prepared, mode: str, uniforms=None, *, agree: bool = True,
                eight_bit: bool = True) -> Pair:
    """GL and reference frames of `mode`; finite, and (agree=True) within the tolerances.

    eight_bit=False leaves out compare's 8-bit criteria (99.99 % equal, <= 1 LSB), which do
    not scale with a specular form's error: see eight_bit_holds."""
    gl_engine, ref_engine = engines
    uniforms = uniforms or frame_uniforms(prepared)
    pair = Pair(gl_engine.render(prepared, uniforms, mode),
                ref_engine.render(prepared, uniforms, mode))
    for frame in pair.frames:
        assert_finite(frame)
    if agree:
        assert_agree(pair, prepared, eight_bit)
    return pair


# test -> mode -> (worst error/bound, face-id mismatches), printed with SHADELAB_NUMERICS=1
AGREEMENT: dict[str, dict[str, tuple[float, int]]] = {}


def assert_agree(pair: Pair, prepared, eight_bit: bool = True) -> None:
    stats, _ = agreement(pair.gl, pair.ref, prepared)
    test = os.environ.get("PYTEST_CURRENT_TEST", "?").split(" ")[0].split("::")[-1]
    ratio, mismatch = AGREEMENT.setdefault(test, {}).get(pair.gl.mode, (0.0, 0))
    AGREEMENT[test][pair.gl.mode] = (max(ratio, stats.worst_ratio),
                                     max(mismatch, stats.face_mismatch))
    failures = [f for f in stats.failures() if eight_bit or not f.startswith("8-bit")]
    assert not failures, f"{pair.gl.mode}: {failures}"
    assert stats.depth_max_error <= DEPTH_ABS, f"depth error {stats.depth_max_error:.2e}"


def render_modes(engines, prepared, modes, uniforms=None, **kwargs) -> dict[str, Pair]:
    uniforms = uniforms or frame_uniforms(prepared)
    return {mode: render_both(engines, prepared, mode, uniforms, **kwargs) for mode in modes}


def eight_bit_holds(form: str, alpha: float) -> bool:
    """Whether compare's 8-bit share can hold for a specular scene of this form and alpha.

    A value off by δ LSB (|δ| < 1) rounds to another byte with probability ~|δ|. The naive
    form errs by ~1.2e-6·α relative, i.e. 255·1.2e-6·α·I LSB, so its unequal share is
    ~3e-4·α·mean(I): above compare's 1e-4 once α·mean(I) > 0.33, which any visible highlight
    with α > 1 reaches. The stable form's 1e-4 relative is at most 0.026 LSB.
    """
    return form == "stable" or alpha <= 1
