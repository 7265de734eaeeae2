"""The two specular forms on the GPU (llvmpipe): the stable one within 1e-4 relative up to
alpha = 20000, the naive pow measurably worse at high alpha (docs/model.md#specular-forms,
docs/llvmpipe.md#specular-power).

The measurement is benchmarks/specular_forms.py's (it writes docs/specular-forms.md): the
lobe sampled from R = V out to 1e-4 of its peak over 64 random orientations, errors taken
where the exact lobe is >= 1e-3 of its peak.
"""

from __future__ import annotations

import pytest

from app.tolerance import STABLE_REL
from benchmarks.specular_forms import lobe_scene, measure_form
from tests.hard_cases.both import eight_bit_holds, render_both

pytestmark = pytest.mark.gl



@pytest.mark.parametrize("alpha", [1, 32, 512, 4096, 20000])
def test_stable_form_stays_within_1e_4_relative(probe, measure, alpha):
    errors = measure_form(probe, alpha, "stable")
    assert errors.size > 1000  # the lobe was really sampled
    measure("stable max relative error", errors.max())
    assert errors.max() <= STABLE_REL


@pytest.mark.parametrize("alpha", [4096, 20000])
def test_naive_pow_is_measurably_worse_at_high_alpha(probe, measure, alpha):
    # Its error grows like ~3e-7·alpha here (float32 R·V raised to the power alpha): at
    # 4096 already >1e-3, over 10x the stable form's on the same inputs.
    naive, stable = (measure_form(probe, alpha, form) for form in ("naive", "stable"))
    measure("naive max relative error", naive.max())
    assert naive.max() > 1e-3
    assert naive.max() > 10 * stable.max()


@pytest.mark.parametrize("form", ["stable", "naive"])
@pytest.mark.parametrize("alpha", [512, 20000])
def test_a_rendered_lobe_agrees_with_the_reference(engines, alpha, form):
    # Through the pipeline (a Phong render of a plane seen 30° off its normal, the lobe
    # filling the image): finite and within compare's tolerances on both engines. compare's
    # 8-bit share does not allow for the naive form's own error (both.eight_bit_holds).
    prepared = lobe_scene(alpha, form, 96)
    render_both(engines, prepared, "phong", eight_bit=eight_bit_holds(form, alpha))
