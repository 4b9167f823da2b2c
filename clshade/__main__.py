"""python -m clshade: the command line. SIGTERM and SIGHUP end the process with one line from
the very start (before the heavy imports); commands/cli.py main() takes over once it runs."""
import signal
import sys


def _early_exit(signum, frame):
    print(f"clshade: {'terminated' if signum == signal.SIGTERM else 'hung up'} (nothing was written)", file=sys.stderr)
    sys.exit(128 + signum)


for _sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
    if _sig is not None:
        signal.signal(_sig, _early_exit)

from .commands.cli import main  # noqa: E402

sys.exit(main())
