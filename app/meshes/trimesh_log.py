"""trimesh's log records and Python warnings during a load: kept off the terminal, collected,
and the useful ones turned into the warnings a user sees."""

from __future__ import annotations

import logging
import warnings
from contextlib import contextmanager

import numpy as np

# trimesh messages about appearance only: its readers here skip materials and textures
_IRRELEVANT = ("image", "texture", "material", "mtl", "visual", "color", "uv")


class _ListHandler(logging.Handler):
    def __init__(self):
        super().__init__(level=logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.messages.append(record.getMessage())
        except Exception:  # noqa: BLE001 - a malformed log call must not break loading
            self.messages.append(str(record.msg))


@contextmanager
def captured_log():
    """trimesh's log records and Python warnings, kept off the terminal and collected."""
    logger = logging.getLogger("trimesh")
    handler = _ListHandler()
    saved = logger.propagate, logger.level
    logger.addHandler(handler)
    logger.propagate = False
    logger.setLevel(logging.WARNING)
    try:
        with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
            warnings.simplefilter("always")
            yield handler.messages
            handler.messages.extend(str(w.message) for w in caught)
    finally:
        logger.removeHandler(handler)
        logger.propagate = saved[0]
        logger.setLevel(saved[1])


def useful(messages: list[str]) -> list[str]:
    """First lines, appearance-only ones dropped, repeats counted."""
    counts: dict[str, int] = {}
    for message in messages:
        line = first_line(message)
        if line and not any(word in line.lower() for word in _IRRELEVANT):
            counts[line] = counts.get(line, 0) + 1
    return [f"{line} (x{n})" if n > 1 else line for line, n in counts.items()]


def first_line(value) -> str:
    text = str(value).strip()
    return text.splitlines()[0][:300] if text else ""
