"""The timed path: what it draws into, what it compiles, and the interleaved schedule."""

from __future__ import annotations

import moderngl
import pytest

from app.bench.cases import SPHERE
from app.bench.timing import MEASURES, Config, Timer
from app.prepared import prepare_scene
from app.shading import CLASSIC
from app.uniforms import frame_uniforms

SIZE = (64, 64)


@pytest.fixture
def fresh_engine(egl_ctx):
    """A GLEngine with its own, empty program cache: whatever it holds afterwards was
    compiled by the code under test."""
    from app.gpu.engine import GLEngine

    engine = GLEngine(egl_ctx)
    yield engine
    engine.release()


def _configs(general=False):
    configs = []
    for value in (1, 2):
        prepared = prepare_scene(SPHERE.scene(value, SIZE))
        uniforms = frame_uniforms(prepared)
        configs += [Config((value, mode), prepared, uniforms, mode) for mode in CLASSIC]
    if general:
        configs.append(Config("general", configs[0].prepared, configs[0].uniforms,
                              CLASSIC[-1], general=True))
    return configs


def test_timed_draws_use_the_lean_target_and_no_face_id_program(fresh_engine):
    timer = Timer(fresh_engine, warmup=1, repeats=2)
    try:
        samples = timer.schedule(_configs(general=True), passes=2, seed=3, samples={})
    finally:
        timer.release()
    compiled = fresh_engine.renderer.programs.keys()
    assert compiled, "nothing was compiled: the timer did not draw"
    assert all(dict(key.defines)["FACE_IDS"] == 0 for key in compiled), compiled
    assert timer.framebuffers_used, "no framebuffer recorded"
    for fbo in timer.framebuffers_used:
        (color,) = fbo.color_attachments  # one attachment: no face ids, no float colour
        assert color.dtype == "f1" and color.components == 4
        assert isinstance(fbo.depth_attachment, moderngl.Renderbuffer)  # not a depth texture
    lean = fresh_engine.target(SIZE, 0, analysis=False)
    assert timer.framebuffers_used == {lean.fbo}
    for s in samples.values():
        summary = s.summary(timer.source)
        assert set(MEASURES) <= set(summary)
        for measure in MEASURES:
            m = summary[measure]
            assert m["visits"] == 2 and m["samples"] == 4
            assert 0 < m["min"] <= m["ci_low"] <= m["median"] <= m["ci_high"] <= m["max"]


def test_each_pass_visits_every_config_in_a_new_seeded_order(fresh_engine):
    timer = Timer(fresh_engine, warmup=0, repeats=1)
    configs = _configs()

    def orders(seed):
        seen = []
        timer.schedule(configs, passes=3, seed=seed, samples={},
                       on_visit=lambda c: seen.append(c.key))
        n = len(configs)
        return [seen[i * n:(i + 1) * n] for i in range(3)]

    try:
        first, again = orders(7), orders(7)
    finally:
        timer.release()
    assert first == again  # reproducible
    assert all(sorted(p, key=str) == sorted((c.key for c in configs), key=str) for p in first)
    assert len({tuple(p) for p in first}) > 1  # the order changes between passes


def test_schedules_are_kept_apart(fresh_engine):
    timer = Timer(fresh_engine, warmup=0, repeats=1)
    samples: dict = {}
    configs = _configs()[:2]
    try:
        for schedule in range(2):
            timer.schedule(configs, passes=2, seed=schedule, samples=samples,
                           schedule_index=schedule)
    finally:
        timer.release()
    summary = samples[configs[0].key].summary(timer.source)
    assert len(summary["schedules"]) == 2 and summary["draw"]["visits"] == 4
