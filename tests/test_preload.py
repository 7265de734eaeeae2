"""app/preload.py: modules imported on a thread during a block, joined at its end."""

from __future__ import annotations

import sys
import threading

import pytest

from app.preload import CAPTURE_MODULES, preloaded


@pytest.fixture
def module_dir(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for name in [m for m in sys.modules if m.startswith("preload_probe")]:
        del sys.modules[name]


def _write(folder, name, body):
    (folder / f"{name}.py").write_text(body)


def test_modules_are_imported_on_another_thread_and_joined(module_dir):
    _write(module_dir, "preload_probe_a",
           "import threading\nTHREAD = threading.current_thread().name\n")
    with preloaded(("preload_probe_a",)):
        pass
    # joined at the end of the block: imported, by the preload thread, which is gone
    assert sys.modules["preload_probe_a"].THREAD == "shadelab-preload"
    assert not [t for t in threading.enumerate() if t.name == "shadelab-preload"]


def test_a_failing_import_is_left_to_the_main_thread(module_dir):
    _write(module_dir, "preload_probe_bad", "raise ValueError('broken on purpose')\n")
    _write(module_dir, "preload_probe_after", "X = 1\n")
    with preloaded(("preload_probe_bad", "preload_probe_after")):
        pass  # nothing raised here
    assert "preload_probe_bad" not in sys.modules
    assert "preload_probe_after" not in sys.modules  # the thread stops at the first failure
    with pytest.raises(ValueError, match="broken on purpose"):
        __import__("preload_probe_bad")


def test_no_modules_start_no_thread(monkeypatch):
    started = []
    monkeypatch.setattr(threading.Thread, "start", lambda self: started.append(self))
    with preloaded(()):
        pass
    assert started == []


def test_the_capture_modules_exist():
    # a misspelt name would make the thread stop early and the overlap silently vanish
    import importlib.util

    for name in CAPTURE_MODULES:
        assert importlib.util.find_spec(name) is not None, name
