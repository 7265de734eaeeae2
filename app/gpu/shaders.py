"""GLSL assembly: #include resolution, #define injection after #version, #line mapping, cache.

`#line` directives keep the driver's messages pointing at real file lines. The file is encoded
in the line number itself (file k's line n is reported as k·LINE_BASE + n) because Mesa
reports some errors in an included file under source-string 0. A compile or link error
becomes a ShaderError naming the file and line, with the driver's log.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from app.errors import ShaderError
from app.resources import shader_dir

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
# Mesa: "0:12(5): error: ...", NVIDIA: "0(12) : error C1008: ..."
_DRIVER_LOCATION = re.compile(r"\b\d+:(\d+)\((\d+)\)|\b\d+\((\d+)\)(?= :)")
LINE_BASE = 100_000


@dataclass(frozen=True)
class ShaderSource:
    text: str
    files: tuple[str, ...]  # GLSL source-string number -> file name

    def locate(self, log: str) -> str:
        """Rewrite driver locations ("N:LINE(COL)", "N(LINE)") as "file:LINE:COL"."""
        def repl(match):
            encoded = int(match.group(1) or match.group(3))
            index, line = divmod(encoded, LINE_BASE)
            name = self.files[index] if index < len(self.files) else f"source {index}"
            return f"{name}:{line}:{match.group(2)}" if match.group(2) else f"{name}:{line}"
        return _DRIVER_LOCATION.sub(repl, log)


def _read(directory: Path, name: str) -> list[str]:
    path = directory / name
    try:
        return path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ShaderError(f"cannot read shader: {exc.strerror}", path) from None


def assemble(name: str, defines: dict[str, int | str], directory: Path | None = None
             ) -> ShaderSource:
    """The source of shader file `name` with defines injected and includes expanded."""
    directory = directory or shader_dir()
    files: list[str] = [name]
    lines = _read(directory, name)
    if not lines or not lines[0].startswith("#version"):
        raise ShaderError("the first line must be #version", directory / name)
    out = [lines[0]]
    out += [f"#define {key} {value}" for key, value in sorted(defines.items())]
    included: set[str] = set()

    def expand(file_lines: list[str], index: int, first_line: int):
        out.append(f"#line {index * LINE_BASE + first_line}")
        for number, line in enumerate(file_lines[first_line - 1:], start=first_line):
            match = _INCLUDE.match(line)
            if not match:
                out.append(line)
                continue
            child = match.group(1)
            if child not in included:  # include once: nested includes share helpers
                included.add(child)
                files.append(child)
                expand(_read(directory, child), len(files) - 1, 1)
            out.append(f"#line {index * LINE_BASE + number + 1}")

    expand(lines, 0, 2)
    return ShaderSource("\n".join(out) + "\n", tuple(files))


@dataclass(frozen=True)
class ProgramKey:
    vertex: str
    fragment: str
    defines: tuple[tuple[str, int], ...]


class ProgramCache:
    """Programs compiled once per (shader pair, defines) for one context."""

    def __init__(self, ctx, directory: Path | None = None):
        self.ctx = ctx
        self.directory = directory
        self._programs: dict[ProgramKey, object] = {}

    def get(self, vertex: str, fragment: str, defines: dict[str, int]):
        key = ProgramKey(vertex, fragment, tuple(sorted(defines.items())))
        program = self._programs.get(key)
        if program is None:
            program = self._programs[key] = self._compile(key)
        return program

    def _compile(self, key: ProgramKey):
        import moderngl

        defines = dict(key.defines)
        vs = assemble(key.vertex, defines, self.directory)
        fs = assemble(key.fragment, defines, self.directory)
        try:
            return self.ctx.program(vertex_shader=vs.text, fragment_shader=fs.text)
        except moderngl.Error as exc:
            raise ShaderError(_describe_failure(str(exc), vs, fs, key)) from None

    def release(self):
        for program in self._programs.values():
            program.release()
        self._programs.clear()

    def __len__(self):
        return len(self._programs)

    def keys(self) -> list[ProgramKey]:
        """What has been compiled (the bench's tests check which variants a path needs)."""
        return list(self._programs)


def _describe_failure(message: str, vs: ShaderSource, fs: ShaderSource, key: ProgramKey) -> str:
    stage_source = fs if "fragment_shader" in message else vs
    log = " ".join(line.strip() for line in message.splitlines()
                   if line.strip() and not set(line.strip()) <= {"="})
    located = stage_source.locate(log)
    first = re.search(r"([\w.]+):(\d+)", located)
    where = f"{first.group(1)}:{first.group(2)}" if first else f"{key.vertex}/{key.fragment}"
    return f"shader error in {where}: {located}"
