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
    _RAISED.append(signum)
    raise_again()


_RAISED: list = []


def raise_again() -> None:
    """The signal that ended the command, raised (again) if one came: a library that caught and
    dropped its exception (one run in the middle of its code can) does not keep the command
    going. The frame loop calls it between frames (commands/animate.py)."""
    import signal
    if not _RAISED:
        return
    if _RAISED[0] == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(_RAISED[0])


def command_starts() -> None:
    """A command begins (commands/cli.py main): no signal has come to it yet."""
    _RAISED.clear()


def raised() -> int:
    """The signal that was to end the command, or 0."""
    return _RAISED[0] if _RAISED else 0


_on_signal.clshade_command = True      # usd/reader.py: a long call into USD may end the process


def _ignore_now(signum, frame):
    """After the command: its files are whole and the exit handlers finish what they write."""


def after_command() -> None:
    """The command has returned (the process's entry, __main__.py): a SIGINT, SIGTERM or SIGHUP
    from here on is let pass, so that no exception is raised inside an exit handler (which
    would print a traceback and leave what it writes, the PoCL manifest, unfinished)."""
    import signal
    for name in SIGNAL_LINES:
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _ignore_now)


def line(signum: int) -> str:
    """The one line a command ends with on a signal."""
    import signal
    return (f"clshade: {SIGNAL_LINES[signal.Signals(signum).name]} (the files finished so far are kept whole; "
            "nothing partial is left)")


def ended(e: BaseException) -> int:
    """A command ended by a signal's exception (KeyboardInterrupt or Terminated): its one line
    said, and its exit status."""
    import signal
    return ended_by(e.signum if isinstance(e, Terminated) else signal.SIGINT)


def ended_by(signum: int) -> int:
    """A command ended by signal ``signum``: its one line said, and its exit status (128 + the
    signal's number)."""
    print(line(signum), file=sys.stderr)
    return 128 + signum
