"""One background thread for the error view's CPU work (ray-cast truths, stand-in meshes,
error statistics and heat maps), so the frame loop never waits for it.

Jobs hold no GL: the context stays on the main thread, which renders what a job needs
before submitting it. Only the latest job of a slot is kept: a camera that moves on makes
the queued job for the old view obsolete before it starts. A running job cannot be
interrupted (NumPy holds no cancellation points); it finishes, and its result, for a view
that has gone, is simply not shown.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

CLOSE_SECONDS = 5.0  # how long close() waits for a running job


@dataclass(frozen=True)
class Result:
    slot: str
    key: object
    value: object  # what the job returned (None when it raised)
    error: BaseException | None
    seconds: float


class Worker:
    def __init__(self, name: str = "shadelab-truth"):
        self._name = name
        self._lock = threading.Condition()
        self._queued: dict[str, tuple[object, object]] = {}  # slot -> (key, job)
        self._running: tuple[str, object] | None = None
        self._done: list[Result] = []
        self._thread: threading.Thread | None = None
        self._closed = False

    def submit(self, slot: str, key, job) -> None:
        """Run job() in the background (replacing the slot's queued job, if any)."""
        with self._lock:
            if self._closed:
                raise RuntimeError("the worker is closed")
            self._queued[slot] = (key, job)
            if self._thread is None:
                self._thread = threading.Thread(target=self._loop, name=self._name,
                                                daemon=True)
                self._thread.start()
            self._lock.notify()

    def wanted(self, slot: str, key) -> bool:
        """Whether a job for (slot, key) is queued or running."""
        with self._lock:
            queued = self._queued.get(slot)
            return ((queued is not None and queued[0] == key)
                    or self._running == (slot, key))

    @property
    def busy(self) -> bool:
        with self._lock:
            return self._running is not None or bool(self._queued)

    def results(self) -> list[Result]:
        """The results finished since the last call, oldest first."""
        with self._lock:
            done, self._done = self._done, []
            return done

    def _loop(self) -> None:
        while True:
            with self._lock:
                while not self._queued and not self._closed:
                    self._lock.wait()
                if self._closed:
                    return
                slot = next(iter(self._queued))
                key, job = self._queued.pop(slot)
                self._running = (slot, key)
            start = time.perf_counter()
            try:
                value, error = job(), None
            except Exception as exc:  # noqa: BLE001 - reported to the HUD, never raised here
                value, error = None, exc
            result = Result(slot, key, value, error, time.perf_counter() - start)
            with self._lock:
                self._running = None
                self._done.append(result)

    def close(self) -> None:
        """Stop taking jobs; wait a bounded time for a running one (the thread is a daemon:
        a job still running then does not keep the process alive)."""
        with self._lock:
            self._closed = True
            self._queued.clear()
            self._lock.notify_all()
            thread = self._thread
        if thread is not None:
            thread.join(CLOSE_SECONDS)
