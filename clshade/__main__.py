"""The command line's entry (the `clshade` script and `python -m clshade`): what must happen
before the heavy imports. SIGTERM and SIGHUP end the process with one line from the very start
(commands/cli.py main() takes over once it runs), and an address space too small for clshade's
libraries (``ulimit -v``) is one line, not a crash: measured on a 2-core EPYC, under 1 GB the
imports of USD and PoCL crash (SIGSEGV), under 1.5 GB PoCL's platform does not start, 2 GB
renders the demos."""
import signal
import sys

MIN_ADDRESS_SPACE = 2 << 30


def _early_exit(signum, frame):
    print(f"clshade: {'terminated' if signum == signal.SIGTERM else 'hung up'} (nothing was written)", file=sys.stderr)
    sys.exit(128 + signum)


def _address_space_too_small() -> str:
    try:
        import resource
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError, AttributeError):
        return ""
    if soft == resource.RLIM_INFINITY or soft >= MIN_ADDRESS_SPACE:
        return ""
    return (f"clshade: the address space is limited to {soft >> 20} MB (ulimit -v); clshade needs at least "
            f"{MIN_ADDRESS_SPACE >> 20} MB (USD's and PoCL's libraries, PoCL's threads and compiler)")


def run() -> None:
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is not None:
            signal.signal(sig, _early_exit)
    too_small = _address_space_too_small()
    if too_small:
        print(too_small, file=sys.stderr)
        sys.exit(2)
    from .commands import signals
    from .commands.cli import main
    try:
        code = main()
    except (KeyboardInterrupt, signals.Terminated) as e:     # one that came as the command returned
        code = signals.ended(e)
    finally:
        # the command is over (its files whole): a signal from here on is let pass, so that no
        # exit handler is cut short
        signals.after_command()
    if code == 0 and signals.raised():          # its exception dropped after the last frame began
        code = signals.ended_by(signals.raised())
    if code in (128 + signal.SIGINT, 128 + signal.SIGTERM, 128 + getattr(signal, "SIGHUP", 1)):
        # ended by a signal: the exit handlers run (frames being written are finished, temporary
        # folders removed), then the process ends without C++'s static destructors, which abort
        # ("terminate called without an active exception") where a thread is still inside USD
        import atexit
        import os
        atexit._run_exitfuncs()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    run()
