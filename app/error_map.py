"""A frame's error against its truth, as the numbers, the signed images and the heat map the
error view, `shadelab render --error-map` and app.show share (docs/error-view.md)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from app.frame import Frame
from app.heatmap import heat_map
from app.shading import MODES
from app.truth.analytic import TruthImage
from app.truth.metrics import ErrorReport, error_report


def lsb_text(value: float) -> str:
    """An LSB statistic as the HUD writes it: whole numbers bare, others to one decimal."""
    return f"{value:.0f}" if float(value).is_integer() else f"{value:.1f}"


@dataclass(frozen=True)
class ErrorMap:
    mode: str
    truth_label: str  # which truth, in words ("truth: analytic", the stand-in's numbers)
    report: ErrorReport

    @property
    def p99(self) -> float:
        """99th percentile of |error| over the union of the GPU's and the truth's coverage."""
        return self.report.stats["union_lsb"]["p99"]

    @property
    def highlight_p99(self) -> float:
        return self.report.stats["highlight_lsb"]["p99"]

    @property
    def max(self) -> float:
        return self.report.stats["union_lsb"]["max"]

    @property
    def caption(self) -> tuple[str, str]:
        """What the heat map shows, in its own corner: the method's error, which truth."""
        return f"{MODES[self.mode].label} − truth", self.truth_label

    @cached_property
    def image(self) -> np.ndarray:
        """(H, W, 3) uint8: the heat map with its colour bar and caption."""
        return heat_map(self.report.lsb, self.caption)

    def line(self, draw_ms: float | None) -> str:
        """`error: p99 X LSB, highlight p99 Y LSB, max Z · draw T ms`."""
        return (f"error: p99 {lsb_text(self.p99)} LSB, highlight p99 "
                f"{lsb_text(self.highlight_p99)} LSB, max {lsb_text(self.max)}"
                f" · draw {draw_text(draw_ms)}")

    def summary(self) -> dict:
        """The numbers, for PNG text chunks and JSON."""
        return {"mode": self.mode, "truth": self.truth_label, "p99_lsb": self.p99,
                "highlight_p99_lsb": self.highlight_p99, "max_lsb": self.max,
                "union_pixels": self.report.stats["union_pixels"],
                "highlight_pixels": self.report.stats["highlight_pixels"]}


def draw_text(draw_ms: float | None) -> str:
    return "measuring" if draw_ms is None else f"{draw_ms:.1f} ms"


def error_map(frame: Frame, truth: TruthImage, truth_label: str) -> ErrorMap:
    """The frame's error (statistics, images); the heat map is drawn when first asked for."""
    return ErrorMap(frame.mode, truth_label, error_report(frame, truth))
