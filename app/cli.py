"""The ``shadelab`` command line: argparse subcommands, each handled by a lazily imported module.

Only argparse, the error type and the small argument checks the API shares (app/inputs.py,
app/render_options.py) are imported here, so ``shadelab info`` and ``shadelab render`` never
load window or plotting code.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import os
import signal
import sys
import threading

from app.errors import ShadelabError
from app.inputs import MAX_INPUT_ENV, input_limit_override, parse_megabytes
from app.limits import DEFAULT_MAX_INPUT_MB
from app.render_options import check_samples, check_size
from app.shading import MODE_NAMES, SPECULAR_MODELS

EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE  # 141, what a shell reports for a tool SIGPIPE ended
EXIT_TERMINATED = 128 + signal.SIGTERM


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
    return _checked(check_size, (w, h))


def parse_samples(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    return _checked(check_samples, n)


def parse_jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 1 <= n <= 256:
        raise argparse.ArgumentTypeError(f"jobs must be 1..256, got {n}")
    return n


def _checked(check, value):
    """The API's own check, its message as argparse's (the same words in both places)."""
    try:
        return check(value)
    except ShadelabError as exc:
        raise argparse.ArgumentTypeError(exc.detail) from None


def parse_input_mb(text: str) -> float:
    return _checked(lambda value: parse_megabytes(value, None), text)


def _path_arg(p, required: bool = False):
    if required:
        p.add_argument("path", help="mesh file, builtin:NAME or scene .toml")
    else:
        p.add_argument("path", nargs="?", default=None,
                       help="scene .toml, mesh file or builtin:NAME (default: the bundled scene)")
    _max_input_arg(p)


def _max_input_arg(p):
    p.add_argument("--max-input-mb", type=parse_input_mb, default=None, metavar="MB",
                   help=f"refuse input files larger than this (default {DEFAULT_MAX_INPUT_MB}, "
                        f"or {MAX_INPUT_ENV})")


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

    p = sub.add_parser("render", help="render to .png, .npz or .npy without a window",
                       description="One input to one file (-o), or any number of inputs "
                       "to one PNG each in a folder (--out-dir), rendered by --jobs worker "
                       "processes.")
    p.add_argument("paths", nargs="*", metavar="PATH",
                   help="scene .toml, mesh file or builtin:NAME (default: the bundled scene); "
                   "with --out-dir any number, and glob patterns are expanded")
    _max_input_arg(p)
    p.add_argument("-o", "--output", default=None, help="output file: .png, .npz or .npy")
    p.add_argument("--out-dir", default=None, metavar="DIR",
                   help="write DIR/<name>.<mode>.png for every input (created if missing)")
    p.add_argument("--jobs", type=parse_jobs, default=None, metavar="N",
                   help="worker processes for --out-dir (default: the usable cores)")
    p.add_argument("--mode", choices=(*MODE_NAMES, "all"), default=None,
                   help="shading method (default: the scene's); all = the classic methods "
                   "side by side")
    p.add_argument("--size", type=parse_size, default=None, help="image size WxH")
    p.add_argument("--engine", choices=("gl", "numpy"), default="gl",
                   help="gl (OpenGL through EGL) or numpy (the reference renderer)")
    p.add_argument("--samples", type=parse_samples, default=0, help="MSAA samples (default 0)")
    _specular_model_arg(p, "all")
    p.add_argument("--error-map", action="store_true",
                   help="write each method's error against the best truth instead: the "
                   "signed heat map (.png) or the signed errors (.npz)")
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
    _path_arg(p, required=True)
    p.add_argument("--json", action="store_true")
    p.set_defaults(handler="app.info:info_main")
    return parser


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that cleanup (temporary files) runs as for Ctrl-C."""


@contextlib.contextmanager
def _sigterm_raises():
    """While a command runs, SIGTERM raises Terminated (the default action would kill the
    process on the spot and leave its temporary files behind)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminated(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _say(line: str) -> None:
    """One line on stderr; a closed stderr is no reason for a traceback."""
    try:
        print(line, file=sys.stderr)
    except (BrokenPipeError, OSError, ValueError):
        pass


def _quiet_stdout() -> None:
    """The reader of our stdout went away (`| head -1`): point stdout at /dev/null, so the
    interpreter's final flush does not report a BrokenPipeError either."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def run() -> None:
    """The `shadelab` command: main(), then the process ends without tearing the interpreter
    down (docs/scale.md#the-exit), where nothing else runs: the exit handlers are called and
    the standard streams flushed first, so nothing registered or written is lost. After a
    big capture the teardown (freeing every object, the GL context) took 0.2-0.3 s."""
    status = main()
    if threading.active_count() > 1:  # a thread still running is joined by the normal exit
        raise SystemExit(status)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nothing more can be said
            pass
    os._exit(status)


def main(argv: list[str] | None = None) -> int:
    with _sigterm_raises():
        try:
            args = build_parser().parse_args(argv)
            status = _run(args)
            sys.stdout.flush()  # here, where a closed pipe can still be handled
            return status
        except BrokenPipeError:
            # Like a C tool killed by SIGPIPE (a shell reports 141), silently: the reader
            # asked for no more (`shadelab info FILE | head -1`).
            _quiet_stdout()
            return EXIT_BROKEN_PIPE
        except Terminated:
            _say("shadelab: terminated")
            return EXIT_TERMINATED


def _run(args) -> int:
    module_name, func_name = args.handler.split(":")
    try:
        with input_limit_override(getattr(args, "max_input_mb", None)):
            handler = getattr(importlib.import_module(module_name), func_name)
            return int(handler(args) or 0)
    except ShadelabError as exc:
        _say(f"shadelab: error: {exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _say("shadelab: interrupted")
        return 130
    except MemoryError:  # the loaders name their file; this is the rest (a huge render...)
        path = getattr(args, "path", None)
        _say(f"shadelab: error: {path}: out of memory" if path else
             "shadelab: error: out of memory")
        return EXIT_BAD_INPUT
    except (BrokenPipeError, Terminated):
        raise
    except Exception as exc:  # a bug, not bad input: say so in one line (tests look for it)
        if os.environ.get("SHADELAB_DEBUG"):
            raise
        _say(f"shadelab: internal error: {type(exc).__name__}: {exc} "
             "(run with SHADELAB_DEBUG=1 for the traceback)")
        return EXIT_INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
