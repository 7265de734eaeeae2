"""The `shadelab` command ends without tearing the interpreter down (app/cli.py run), yet
loses nothing: exit handlers run, buffered output is written, the status is main()'s, and a
thread still running is waited for by the normal exit."""

from __future__ import annotations

import subprocess
import sys

from tests.paths import REPO

CHILD = """
import atexit, sys, threading, time
import app.cli
atexit.register(lambda: print("exit handler ran"))
if sys.argv[1] == "thread":
    threading.Thread(target=lambda: (time.sleep(0.3), print("thread finished"))).start()
sys.stdout.write("buffered, not flushed")  # no newline: still in the buffer at the end
sys.argv = ["shadelab", *sys.argv[2:]]
app.cli.run()
"""


def _child(*args):
    return subprocess.run([sys.executable, "-c", CHILD, *args], cwd=REPO, capture_output=True,
                          text=True, timeout=120)


def test_handlers_run_output_is_written_and_the_status_kept():
    done = _child("none", "info", "builtin:cube")
    assert done.returncode == 0
    assert "buffered, not flushed" in done.stdout and "12 triangles" in done.stdout
    assert done.stdout.rstrip().endswith("exit handler ran")
    failed = _child("none", "info", "/no/such/mesh.obj")
    assert failed.returncode == 2
    assert "shadelab: error:" in failed.stderr and "exit handler ran" in failed.stdout


def test_a_running_thread_is_waited_for():
    done = _child("thread", "info", "builtin:cube")
    assert done.returncode == 0
    assert "thread finished" in done.stdout and "exit handler ran" in done.stdout
