"""What C libraries print while a GL context or window is made, held back for the one-line error.

Mesa ("MESA-LOADER: failed to open ...", "libEGL warning: ..."), GLX and GLFW write to the
process's stderr (file descriptor 2) or raise Python warnings while a context is created. When
creation, or a check right after it (samples the driver lacks), then fails, that text would
come before shadelab's one error line. `held_stderr` collects it: on failure the caller quotes
its first line in the error message; on success `release` prints it only with SHADELAB_DEBUG
set (the chatter of a context that works is noise, and a later error must still be the first
line).
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import warnings
from dataclasses import dataclass, field


@dataclass
class Held:
    lines: list[str] = field(default_factory=list)

    def first(self) -> str:
        """The first non-empty line, for an error message ('' when there is none)."""
        return next((line.strip() for line in self.lines if line.strip()), "")

    def release(self) -> None:
        """After a success: print what was held with SHADELAB_DEBUG set, else drop it."""
        if self.lines and os.environ.get("SHADELAB_DEBUG"):
            try:
                sys.stderr.write("".join(line + "\n" for line in self.lines))
                sys.stderr.flush()
            except (OSError, ValueError):
                pass


@contextlib.contextmanager
def held_stderr():
    """Collect file-descriptor-2 output and Python warnings of the block into a Held."""
    held = Held()
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no stderr to redirect: nothing to hold
        yield held
        return
    with tempfile.TemporaryFile() as buffer:
        os.dup2(buffer.fileno(), 2)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                yield held
        finally:
            with contextlib.suppress(OSError, ValueError):
                sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            buffer.seek(0)
            text = buffer.read().decode("utf-8", "replace")
            held.lines = text.splitlines() + [f"{w.category.__name__}: {w.message}"
                                              for w in caught]
