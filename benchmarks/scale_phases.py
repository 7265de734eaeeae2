"""One `shadelab render` process, timed phase by phase (run by bench_scale.py).

    python benchmarks/scale_phases.py [render arguments...]

Runs app.cli.main(["render", ...]) exactly as the command does, with timing wrappers put on
the functions each phase is made of (by module and name: a name that no longer exists is
reported as missing, not guessed). Times are exclusive: a phase called inside another is
taken out of the outer one, and every import (wherever it happens) counts as "import". The
first frame is closed with ctx.finish(), so the GPU's work is not billed to the readback.
Prints one line: PHASES {json}.
"""

from __future__ import annotations

import time

_START = time.perf_counter()

import builtins  # noqa: E402
import functools  # noqa: E402
import importlib  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402

# phase, module, attribute path. Order is the order of the table bench_scale prints.
PHASES = (
    ("read", "app.meshes.files", "read_mesh_file"),
    ("renumber", "app.meshes.vertex_order", "in_first_use_order"),
    ("validate", "app.meshes.mesh_file", "validated"),
    ("weld", "app.meshes.with_normals", "weld_rows"),
    # closed or open, and the signed volume: edge pairs (handed on to crease grouping) and a
    # pass of cross products
    ("orientation", "app.meshes.with_normals", "orientation"),
    ("orientation", "app.meshes.orientation", "VolumeSum.__init__"),  # the volume's centre
    ("normals", "app.meshes.with_normals", "vertex_sums"),
    ("normals", "app.meshes.with_normals", "group_normals"),
    ("normals", "app.meshes.with_normals", "unit_rows"),
    ("creases", "app.meshes.with_normals", "crease_groups"),
    # what with_normals does between its passes: mostly the recentring (bounding box,
    # positions - centre)
    ("recentre", "app.meshes.with_normals", "_with_normals"),
    # what preparing the scene does around its meshes: each object's bounding sphere
    ("bounds", "app.prepared", "prepare_scene"),
    ("layout", "app.layout.per_mode", "build_layout"),
    ("layout", "app.layout.per_mode", "build_shared_layout"),
    ("layout", "app.layout.per_mode", "normals_never_vanish"),
    ("context", "app.gpu.offscreen", "create_context"),
    ("compile", "app.gpu.shaders", "ProgramCache._compile"),
    ("upload", "app.gpu.renderer", "Renderer._buffers_for"),
    ("first frame", "app.gpu.renderer", "Renderer.draw"),
    ("readback", "app.gpu.offscreen", "OffscreenTarget.read"),
    ("png", "app.outputs", "write_png"),
)
PHASE_NAMES = ("import", *dict.fromkeys(name for name, _, _ in PHASES), "other")

totals = dict.fromkeys(PHASE_NAMES, 0.0)
_stack: list[list[float]] = []  # per open phase: [time spent in nested phases]


def _timed(phase: str, function, finish=None, after=None):
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        _stack.append([0.0])
        start = time.perf_counter()
        try:
            result = function(*args, **kwargs)
            if finish is not None:
                finish(args[0])
            return result
        finally:
            elapsed = time.perf_counter() - start
            nested = _stack.pop()[0]
            totals[phase] += elapsed - nested
            if _stack:
                _stack[-1][0] += elapsed
            if after is not None:
                after()
    return wrapper


_pending = list(PHASES)  # wrapped as soon as their module has been imported (not before:
missing: list[str] = []  # importing a module early would change what the command imports)


def _imported(module_name: str) -> bool:
    """In sys.modules and done executing (a module is listed while it still runs)."""
    module = sys.modules.get(module_name)
    return module is not None and not getattr(module.__spec__, "_initializing", False)


def _install_ready() -> None:
    for entry in [e for e in _pending if _imported(e[1])]:
        _pending.remove(entry)
        phase, module_name, attribute = entry
        owner = sys.modules[module_name]
        *path, name = attribute.split(".")
        try:
            for part in path:
                owner = getattr(owner, part)
            function = getattr(owner, name)
        except AttributeError:
            missing.append(f"{module_name}.{attribute}")
            continue
        finish = (lambda renderer: renderer.ctx.finish()) if phase == "first frame" else None
        setattr(owner, name, _timed(phase, function, finish))


builtins.__import__ = _timed("import", builtins.__import__, after=_install_ready)
importlib.import_module = _timed("import", importlib.import_module, after=_install_ready)


def main() -> int:
    from app.cli import main as cli_main

    status = cli_main(["render", *sys.argv[1:]])
    total = time.perf_counter() - _START
    totals["other"] = total - sum(totals.values())
    print("PHASES " + json.dumps({"status": status, "total": total, "phases": totals,
                                  "missing": missing,
                                  "unused": [f"{m}.{a}" for _, m, a in _pending]}), flush=True)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
