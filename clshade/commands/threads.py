"""The frame loop's helpers for running a call elsewhere: a finished Future of a call made
here, and one daemon thread that runs calls in order (commands/animate.py)."""

from __future__ import annotations

import queue
import threading
from concurrent.futures import Future


def done_now(fn, *args) -> Future:
    """fn(*args) called here, as a finished Future (its exception kept, as a pool's would be)."""
    f = Future()
    try:
        f.set_result(fn(*args))
    except Exception as e:                         # noqa: BLE001  (KeyboardInterrupt passes on)
        f.set_exception(e)
    return f


class Background:
    """One daemon thread that runs the calls submitted to it in order, each a Future. A daemon,
    unlike a pool's thread, does not hold up the process's exit: a load stuck in one long call
    into USD when a signal ends clshade is left behind, not waited for."""

    def __init__(self):
        self.queue = queue.Queue()
        self.thread = threading.Thread(target=self._serve, daemon=True, name="clshade-loader")
        self.thread.start()

    def submit(self, fn, *args) -> Future:
        f = Future()
        self.queue.put((f, fn, args))
        return f

    def shutdown(self, wait_s: float = 10.0) -> None:
        """Cancel what has not started, and wait up to ``wait_s`` for the call the thread is in (a
        load takes well under a second; one stuck in USD is left behind)."""
        while True:
            try:
                item = self.queue.get_nowait()
            except queue.Empty:
                break
            if item is not None:
                item[0].cancel()
        self.queue.put(None)
        self.thread.join(wait_s)

    def _serve(self):
        while (item := self.queue.get()) is not None:
            f, fn, args = item
            if not f.set_running_or_notify_cancel():
                continue
            try:
                f.set_result(fn(*args))
            except BaseException as e:             # noqa: BLE001  handed to the waiting thread
                f.set_exception(e)
