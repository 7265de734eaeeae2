"""``shadelab render A B C … --out-dir DIR``: one PNG per input, in N worker processes.

Each worker loads the libraries, creates its EGL context and compiles its programs once, then
renders input after input through the same code as a single ``render -o`` (render_modes,
write_frames), so every image is byte for byte the one a single render writes.

Output names (docs/batch.md#names): DIR/<name>.<mode>.png, where <name> is the file's stem
(a builtin's spec made file-safe) and <mode> the mode rendered ("all" for an image of
several panels: --mode all, --specular-model all).
Inputs whose names collide are told apart by adding what differs, in order: the file
extension, then parent folders (a/mesh.ply and b/mesh.ply -> a_mesh, b_mesh). An input given
twice (the same file) is rendered once.

A bad input is reported in one line and the batch goes on; the exit status is 1 when any
input failed, 0 when none did (bad arguments stop before any work, with status 2).
"""

from __future__ import annotations

import glob
import os
import re
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

from app.errors import ShadelabError
from app.machine import usable_cores

EXIT_SOME_FAILED = 1
_GLOB_MAGIC = re.compile(r"[*?[]")
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")
# Imported by this process before it forks its workers, so that every worker starts warm.
_WORKER_PRELOAD = ["numpy", "moderngl", "PIL.Image", "PIL.PngImagePlugin", "app.rendering",
                   "app.outputs", "app.gpu.engine"]


@dataclass(frozen=True)
class Job:
    source: str  # the input as the user gave it (or as a glob expanded it)
    name: str  # output file name before ".<mode>.png"
    cost: int  # file size in bytes: the largest inputs start first


@dataclass(frozen=True)
class Settings:
    out_dir: Path
    mode: str | None  # None: each scene's own; "all": the triptych
    size: tuple[int, int] | None
    engine: str
    samples: int
    specular_model: str | None  # None: each scene's own; "all": every model, side by side


def expand_inputs(arguments: list[str]) -> tuple[list[str], list[str]]:
    """(inputs, error lines). An argument that is not an existing path or a builtin and has
    glob characters is expanded here, sorted (for shells that do not expand it); a pattern
    that matches nothing is an error of its own."""
    inputs, errors = [], []
    for argument in arguments:
        if (argument.startswith("builtin:") or os.path.exists(argument)
                or not _GLOB_MAGIC.search(argument)):
            inputs.append(argument)
            continue
        matches = sorted(glob.glob(argument, recursive=True))
        if not matches:
            errors.append(f"{argument}: no file matches this pattern")
        inputs.extend(matches)
    return inputs, errors


def _name_parts(source: str) -> list[str]:
    """Ever longer candidate names for one input: stem, file name, parent_file name, ..."""
    if source.startswith("builtin:"):
        return [_UNSAFE.sub("-", source.removeprefix("builtin:")).strip("-") or "builtin"]
    path = Path(os.path.abspath(source))
    parts = [path.stem, path.name]
    for parent in path.parents:
        if parent.name:
            parts.append(f"{parent.name}_{parts[-1]}")
    return [_UNSAFE.sub("-", p).strip("-") or "mesh" for p in parts]


def output_names(inputs: list[str]) -> list[str]:
    """One distinct output name per input (inputs already unique): the shortest candidate
    name unless another input shares it, then longer ones until the group is told apart."""
    candidates = [_name_parts(source) for source in inputs]
    depth = [0] * len(inputs)
    while True:
        names = [c[min(d, len(c) - 1)] for c, d in zip(candidates, depth, strict=True)]
        groups: dict[str, list[int]] = {}
        for index, name in enumerate(names):
            groups.setdefault(name.lower(), []).append(index)  # case-insensitive file systems
        clashes = [group for group in groups.values() if len(group) > 1]
        grown = False
        for group in clashes:
            for index in group:
                if depth[index] < len(candidates[index]) - 1:
                    depth[index] += 1
                    grown = True
        if not clashes or not grown:
            break
    if clashes:  # only when two inputs differ in nothing a name can hold
        for group in clashes:
            for rank, index in enumerate(group[1:], start=2):
                names[index] = f"{names[index]}-{rank}"
    return names


def _same_input_key(source: str) -> str:
    return source if source.startswith("builtin:") else os.path.realpath(source)


def plan(inputs: list[str]) -> list[Job]:
    """Jobs in argument order, one per distinct input."""
    unique = list({_same_input_key(s): s for s in reversed(inputs)}.values())[::-1]
    names = output_names(unique)
    return [Job(source, name, _size(source)) for source, name in zip(unique, names, strict=True)]


def _size(source: str) -> int:
    try:
        return os.path.getsize(source)
    except OSError:
        return 0


def check_out_dir(path: str) -> Path:
    """The output folder, created if missing; refused (bad argument) if it cannot be used."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ShadelabError("is not a folder (--out-dir names the folder the images go into)",
                            folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ShadelabError(f"cannot create the output folder: {exc.strerror}", folder) from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ShadelabError("output folder is not writable", folder)
    return folder


def render_job(job: Job, settings: Settings) -> str | None:
    """Render one input into settings.out_dir; None, or the error line's text."""
    from app.outputs import write_frames
    from app.rendering import render_modes, requested_panels

    try:
        modes, models = requested_panels(settings.mode, settings.specular_model)
        prepared, frames = render_modes(job.source, modes, settings.size, settings.engine,
                                        settings.samples, False, models, keep_meshes=False)
        label = frames[0].mode if len(frames) == 1 else "all"
        write_frames(settings.out_dir / f"{job.name}.{label}.png", prepared, frames,
                     settings.engine)
        return None
    except ShadelabError as exc:
        return f"error: {_naming(job.source, str(exc))}"
    except MemoryError:
        return f"error: {job.source}: out of memory"
    except Exception as exc:  # a bug, not bad input: one line, and the batch goes on
        return f"internal error: {job.source}: {type(exc).__name__}: {exc}"


def _naming(source: str, message: str) -> str:
    """The message, prefixed with the input unless it already names it."""
    return message if message.startswith(source) or source in message else f"{source}: {message}"


class _Progress:
    """A rich progress bar on stderr when it is a terminal; otherwise nothing."""

    def __init__(self, total: int):
        self.bar = None
        if sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import Progress

            self.bar = Progress(console=Console(stderr=True), transient=True)
            self.task = self.bar.add_task("rendering", total=total)
            self.bar.start()

    def advance(self) -> None:
        if self.bar is not None:
            self.bar.advance(self.task)

    def say(self, line: str) -> None:
        if self.bar is not None:
            self.bar.console.print(line, markup=False, highlight=False)
        else:
            print(line, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _run_serial(jobs, settings, report) -> None:
    for job in jobs:
        report(job, render_job(job, settings))


def _start_parallel(jobs, settings, workers: int) -> tuple[ProcessPoolExecutor, dict]:
    """The worker pool with every job submitted, largest first (so no big input is left to
    run alone at the end).

    The workers are forked from this process (docs/batch.md#workers): it has imported what
    they need and holds no GL context, and nothing of its own runs in other threads yet (the
    progress bar starts after this; the pool forks every worker at the first submit, before
    its own manager thread). A fork server would first import everything again in a process
    of its own, which costs a batch about half a second on 2 cores (docs/scale.md#results)."""
    import importlib
    import multiprocessing

    for module in _WORKER_PRELOAD:
        importlib.import_module(module)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork"),
                               initializer=_worker_signals)
    ordered = sorted(jobs, key=lambda job: -job.cost)
    return pool, {pool.submit(render_job, job, settings): job for job in ordered}


def _worker_signals() -> None:
    """A worker ends on SIGTERM at once, as a fresh process does: the command's own handler
    (inherited through the fork) would turn it into an exception the worker reports as that
    job's result and then go on to the next job."""
    import signal

    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _finish_parallel(pool: ProcessPoolExecutor, pending: dict, report) -> None:
    with pool:
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                job = pending.pop(future)
                try:
                    outcome = future.result()
                except BrokenProcessPool:
                    outcome = f"internal error: {job.source}: a worker process died"
                report(job, outcome)


def batch_main(args) -> int:
    """Render every input of args.paths into args.out_dir; see the module docstring."""
    settings = Settings(check_out_dir(args.out_dir), args.mode, args.size, args.engine,
                        args.samples, args.specular_model)
    if args.paths:
        inputs, pattern_errors = expand_inputs(list(args.paths))
    else:  # no input at all: the bundled default scene, as `render -o` does
        from app.resources import default_scene_path

        inputs, pattern_errors = [str(default_scene_path())], []
    jobs = plan(inputs)
    workers = max(1, min(args.jobs or usable_cores(), len(jobs) or 1))
    start = time.perf_counter()
    # workers first: they are forked, and the progress bar runs a thread of its own
    parallel = _start_parallel(jobs, settings, workers) if workers > 1 else None
    progress = _Progress(len(jobs))
    failed = len(pattern_errors)
    for line in pattern_errors:
        progress.say(f"shadelab: error: {line}")

    def report(job: Job, outcome: str | None) -> None:
        nonlocal failed
        if outcome is not None:
            failed += 1
            progress.say(f"shadelab: {outcome}")
        progress.advance()

    try:
        if parallel is None:
            _run_serial(jobs, settings, report)
        else:
            _finish_parallel(*parallel, report)
    finally:
        progress.close()
    total = len(jobs) + len(pattern_errors)
    written = len(jobs) - (failed - len(pattern_errors))
    print(f"shadelab: wrote {written} of {total} images into {settings.out_dir} "
          f"({failed} failed; {workers} worker{'s' if workers > 1 else ''}, "
          f"{time.perf_counter() - start:.1f} s)", file=sys.stderr)
    return EXIT_SOME_FAILED if failed else 0
