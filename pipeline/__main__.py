"""``python -m pipeline``: the command line (pipeline/cli.py).

SIGTERM stops every command as Ctrl-C does (one line, exit 128 + the signal).  A Ctrl-C or
SIGTERM while the modules import (numpy, numba, duckdb: a second or two) is held
until they are in place and then ends the command with one line, instead of a traceback from
inside an import (or numpy's misleading "bad install" message, or DuckDB's abort).
"""

import signal

_held: list[int] = []
for _s in (signal.SIGINT, signal.SIGTERM):
    signal.signal(_s, lambda signum, frame: _held.append(signum))
# DuckDB's native module aborts the process (SIGABRT, "Critical nanobind error") when an
# exception is raised inside its initialisation, so it is imported here, while signals are
# held, not later by the command that needs it (about 0.1 s)
import duckdb  # noqa: E402, F401

import pipeline.signals  # noqa: E402
from pipeline.cli import _interrupted, main  # noqa: E402  (after the handlers, on purpose)
from pipeline.signals import RECEIVED, Interrupted  # noqa: E402

pipeline.signals.HARD_EXIT = True  # the command line may end itself at a hard deadline


def _stop(signum, frame):
    RECEIVED.append(signum)
    raise Interrupted(signum)


# Both signals are recorded (RECEIVED) as well as raised: DuckDB, running a statement on the
# main thread, can take the KeyboardInterrupt in and carry on, and the sql command's wait then
# still sees the signal (pipeline.sqlguard); every command stops on SIGTERM as on Ctrl-C.
signal.signal(signal.SIGINT, _stop)
signal.signal(signal.SIGTERM, _stop)
if _held:
    raise SystemExit(_interrupted(Interrupted(_held[0])))
raise SystemExit(main())
