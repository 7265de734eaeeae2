"""The bench as a list of jobs with estimated costs, run under one progress bar.

Every step of a run (meshes, truth, error frames, timing visits, figures, files) is a job, so
the bar covers the whole run and its ETA comes from the estimated costs of what is left.
Costs are rough seconds on llvmpipe; only their proportions matter for the bar.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass
class Job:
    cost: float
    description: str
    run: Callable[[], object]
    phase: str  # what the seconds are reported under (truth, error frames, timing, ...)


@dataclass
class Work:
    jobs: list[Job] = field(default_factory=list)
    seconds: dict = field(default_factory=dict)  # phase -> {"wall", "cpu"} seconds, once run

    def add(self, cost: float, description: str, run: Callable[[], object],
            phase: str = "other") -> None:
        self.jobs.append(Job(max(float(cost), 1e-3), description, run, phase))

    @property
    def total(self) -> float:
        return sum(job.cost for job in self.jobs)

    def run(self, progress=None) -> None:
        """Run every job in order; `progress` is a rich Progress (or None)."""
        task = progress.add_task("", total=self.total) if progress is not None else None
        for job in self.jobs:
            if progress is not None:
                progress.update(task, description=job.description)
            start, cpu = time.perf_counter(), time.process_time()
            job.run()
            spent = self.seconds.setdefault(job.phase, {"wall": 0.0, "cpu": 0.0})
            spent["wall"] += time.perf_counter() - start
            spent["cpu"] += time.process_time() - cpu  # this process, llvmpipe's threads too
            if progress is not None:
                progress.advance(task, job.cost)


def progress_bar():
    """One bar for the whole run, with the elapsed time and the estimate of what is left."""
    from rich import progress
    from rich.console import Console

    return progress.Progress(
        progress.TextColumn("bench"), progress.BarColumn(), progress.TaskProgressColumn(),
        progress.TimeElapsedColumn(), progress.TextColumn("eta"),
        progress.TimeRemainingColumn(), progress.TextColumn("{task.description}"),
        console=Console(stderr=True), transient=False)


# Rough costs (seconds on 2 llvmpipe cores) of the units of work, for the bar's proportions.
def cost_truth(pixels: int, kind: str) -> float:
    return pixels / 1e6 * (12.0 if kind == "torus" else 3.0)


def cost_frame(pixels: int, faces: int) -> float:
    return 0.05 + pixels / 1e6 * 0.8 + faces / 1e6 * 0.5


def cost_draw(pixels: int, faces: int) -> float:
    return 0.002 + pixels / 1e6 * 0.03 + faces / 1e6 * 0.3


def cost_prepare(faces: int) -> float:
    return 0.01 + faces / 1e5 * 0.5
