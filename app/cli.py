"""The ``shadelab`` command line: argparse subcommands, each handled by a lazily imported module.

Only argparse and the error type are imported here, so ``shadelab info`` and
``shadelab render`` never load window or plotting code.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from app.errors import ShadelabError
from app.limits import MAX_IMAGE_SIDE
from app.shading import MODE_NAMES, SPECULAR_MODELS

EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line, like every other bad input."""

    def error(self, message: str):
        sys.stderr.write(f"shadelab: error: {message} (see shadelab {self._sub()}--help)\n")
        raise SystemExit(EXIT_BAD_INPUT)

    def _sub(self) -> str:
        parts = self.prog.split()
        return f"{parts[-1]} " if len(parts) > 1 else ""


class _Version(argparse.Action):
    """--version: the package metadata is read only when asked for."""

    def __call__(self, parser, namespace, values, option_string=None):
        from app.version import __version__

        print(f"shadelab {__version__}")
        parser.exit()


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if not (0 < w <= MAX_IMAGE_SIDE and 0 < h <= MAX_IMAGE_SIDE):
        raise argparse.ArgumentTypeError(f"size must be 1..{MAX_IMAGE_SIDE} on each side, got "
                                         f"{text!r}")
    return w, h


def parse_samples(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 0 or n > 16 or (n & (n - 1)):
        raise argparse.ArgumentTypeError(f"samples must be 0 or a power of two up to 16, got {n}")
    return n


def _path_arg(p):
    p.add_argument("path", nargs="?", default=None,
                   help="scene .toml, mesh file or builtin:NAME (default: the bundled scene)")


def _specular_model_arg(p, *extra):
    p.add_argument("--specular-model", choices=(*SPECULAR_MODELS, *extra), default=None,
                   help="the specular term's model (default: the scene's)"
                   + ("; all = one panel per model" if extra else ""))


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="shadelab", description=(
        "Show, measure and verify polygon shading: " + ", ".join(MODE_NAMES) + "."))
    parser.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser("demo", help="the viewer on the default scene (or a triptych if headless)")
    p.add_argument("-o", "--output", default="shadelab-demo.png",
                   help="where the headless triptych goes (default: %(default)s)")
    p.set_defaults(handler="app.viewer.demo:demo_main")

    p = sub.add_parser("view", help="interactive viewer")
    _path_arg(p)
    p.add_argument("--size", type=parse_size, default=None, help="window size WxH")
    p.add_argument("--samples", type=parse_samples, default=0, help="MSAA samples (default 0)")
    p.add_argument("--window", default=None,
                   help="moderngl-window backend (pyglet, glfw, sdl2, pyside2, pyqt5, tk, ...)")
    p.add_argument("--screenshot-dir", default="screenshots",
                   help="folder for S screenshots (default: %(default)s)")
    p.add_argument("--mode", choices=MODE_NAMES, default=None)
    _specular_model_arg(p)
    p.set_defaults(handler="app.viewer.window:view_main")

    p = sub.add_parser("render", help="render to .png, .npz or .npy without a window")
    _path_arg(p)
    p.add_argument("-o", "--output", required=True, help="output file: .png, .npz or .npy")
    p.add_argument("--mode", choices=(*MODE_NAMES, "all"), default=None,
                   help="shading method (default: the scene's); all = the classic methods "
                   "side by side")
    p.add_argument("--size", type=parse_size, default=None, help="image size WxH")
    p.add_argument("--engine", choices=("gl", "numpy"), default="gl",
                   help="gl (OpenGL through EGL) or numpy (the reference renderer)")
    p.add_argument("--samples", type=parse_samples, default=0, help="MSAA samples (default 0)")
    _specular_model_arg(p, "all")
    p.set_defaults(handler="app.capture:render_main")

    p = sub.add_parser("compare", help="GPU against the NumPy reference, per mode")
    _path_arg(p)
    p.add_argument("--mode", choices=(*MODE_NAMES, "all"), default="all",
                   help="shading method (default: all of them)")
    p.add_argument("--size", type=parse_size, default=None)
    p.add_argument("--out", default=None, help="folder for error heat-map PNGs")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    _specular_model_arg(p)
    p.set_defaults(handler="app.compare:compare_main")

    p = sub.add_parser("bench", help="speed against error report")
    p.add_argument("--quick", action="store_true", help="a small sweep (under a minute)")
    p.add_argument("--out", default="bench-out", help="report folder (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print results.json to stdout too")
    p.add_argument("--readme", metavar="README", help="also rewrite this README's answer "
                   "section and its docs/bench-headline.png from the run")
    p.set_defaults(handler="app.bench.main:bench_main")

    p = sub.add_parser("info", help="mesh statistics and layout efficiency")
    p.add_argument("path", help="mesh file, builtin:NAME or scene .toml")
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler="app.info:info_main")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    module_name, func_name = args.handler.split(":")
    try:
        handler = getattr(importlib.import_module(module_name), func_name)
        return int(handler(args) or 0)
    except ShadelabError as exc:
        print(f"shadelab: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("shadelab: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print("shadelab: error: out of memory", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # a bug, not bad input: say so in one line (tests look for it)
        if os.environ.get("SHADELAB_DEBUG"):
            raise
        print(f"shadelab: internal error: {type(exc).__name__}: {exc} "
              "(run with SHADELAB_DEBUG=1 for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
