"""The command line's signals: SIGINT, SIGTERM and SIGHUP end a command where it is, with one
line (commands/cli.py main), after the files being written are removed whole and the probe's
children stopped."""

from __future__ import annotations

import sys


class Terminated(BaseException):
    """SIGTERM or SIGHUP, raised where the process is, so that files being written are removed
    whole (write_atomic) and the frames finished so far are kept."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


SIGNAL_LINES = {"SIGINT": "interrupted", "SIGTERM": "terminated", "SIGHUP": "hung up"}


def _in_finalizer(frame) -> bool:
    """Whether the main thread is inside an object's __del__ (pytools' caches have one, run
    whenever the collector frees them): an exception raised there is printed as 'Exception
    ignored in ...' with a traceback and dropped instead of ending the command."""
    while frame is not None:
        if frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _again(signum: int) -> None:
    """The same signal once more, shortly, from another thread (its handler runs on the main
    thread, out of the finalizer by then)."""
    import signal
    import threading
    threading.Timer(0.02, signal.raise_signal, (signum,)).start()


def _on_signal(signum, frame):
    """The first SIGINT, SIGTERM or SIGHUP: the probe's children are stopped (their answers are
    not kept), further signals are ignored while the clean-up runs (a second Ctrl-C would
    otherwise interrupt it with a traceback), and the exception unwinds the command. A signal
    that lands in a finalizer is raised again after it."""
    import signal
    if _in_finalizer(frame):
        _again(signum)
        return
    for name in SIGNAL_LINES:
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    probe, caches = sys.modules.get("clshade.opencl.probe"), sys.modules.get("clshade.opencl.caches")
    if probe is not None:
        probe.stop_children()
    if caches is not None:
        caches.interrupted()           # a build cut short is not recorded as good
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


_on_signal.clshade_command = True      # usd/reader.py: a long call into USD may end the process
