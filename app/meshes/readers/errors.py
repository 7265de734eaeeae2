"""The one error the readers raise for a malformed file: what is wrong, in shadelab's words."""

from __future__ import annotations


class FormatError(ValueError):
    """A malformed file; the message names the line (text formats) or the element (binary)."""

    def __init__(self, reason: str, line: int | None = None):
        self.line = line
        super().__init__(f"line {line}: {reason}" if line is not None else reason)
