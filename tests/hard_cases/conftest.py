"""Fixtures for the hard-case suite: one GL engine and one reference engine per session, the
lighting probe, and `measure`, which records the errors the cases observe.

`SHADELAB_NUMERICS=1 pytest tests/hard_cases` prints every recorded value at the end (the
numbers in docs/numerics.md come from that run); they are also in --junitxml properties.
"""

from __future__ import annotations

import os

import pytest

_MEASURED: dict[str, float] = {}


@pytest.fixture(scope="session")
def _session_engines(_session_ctx):
    from app.gpu.engine import GLEngine
    from app.reference.render import ReferenceEngine

    gl = GLEngine(_session_ctx)
    yield gl, ReferenceEngine()
    gl.release()


@pytest.fixture
def engines(egl_ctx, _session_engines):
    """(GLEngine, ReferenceEngine); the egl_ctx fixture checks for GL errors around the test."""
    return _session_engines


@pytest.fixture
def probe(egl_ctx):
    from tests.hard_cases.glsl_probe import LightingProbe

    lighting_probe = LightingProbe(egl_ctx)
    yield lighting_probe
    lighting_probe.release()


@pytest.fixture
def measure(request):
    """measure(name, value): keep a measured number under the test's name."""
    def record(name: str, value) -> None:
        _MEASURED[f"{request.node.name}: {name}"] = float(value)
        request.node.user_properties.append((name, float(value)))
    return record


def pytest_terminal_summary(terminalreporter):
    if not os.environ.get("SHADELAB_NUMERICS"):
        return
    from tests.hard_cases.both import AGREEMENT

    if _MEASURED:
        terminalreporter.section("hard-case measurements")
        for key, value in _MEASURED.items():
            terminalreporter.line(f"{value:11.4g}  {key}")
    if AGREEMENT:
        terminalreporter.section("GPU vs reference: worst error / bound, face-id mismatches")
        for test, modes in AGREEMENT.items():
            cells = ", ".join(f"{mode} {ratio:.3g} / {ids}" for mode, (ratio, ids) in modes.items())
            terminalreporter.line(f"{test}: {cells}")
