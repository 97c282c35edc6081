"""The suite's two tiers (docs/testing.md): the folder a test lives in is its tier.

* ``tests/test_*.py``: the unit tier. In-process: no study, no report built over a study, no
  command line in a subprocess, no Ray, no signal; ``make test-fast`` runs it.
* ``tests/integration/``: marked ``integration``: runs a study, a report, a CLI subprocess or
  Ray.
* ``tests/system/``: marked ``system``: a multi-node cluster, killed processes and signals, a
  browser.

tests/conftest.py marks every item from its path (:func:`tier_of`), so a marker cannot drift
from where a test is, and arms :func:`audit` while a unit-tier test runs (fixtures included):
starting a process or sending a signal there raises :class:`SlowInUnitTier`, which names the
test and where it belongs. A study always starts one (its manifest records the git commit), and
Ray starts about ten, so a study or Ray in the fast tier fails the same way.
tests/test_tiers.py checks the rule itself.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

TESTS = Path(__file__).resolve().parent
MARKED = ("integration", "system")  # the folders under tests/ whose name is their marker
UNIT = "unit"

# Audit events (https://docs.python.org/3/library/audit_events.html) a unit test never raises.
PROCESS_EVENTS = frozenset({"subprocess.Popen", "os.fork", "os.forkpty", "os.posix_spawn",
                            "os.spawn", "os.exec", "os.system", "os.startfile"})
SIGNAL_EVENTS = frozenset({"os.kill", "os.killpg", "signal.pthread_kill"})
# matplotlib lists the system's fonts once (fc-list) when its font cache is first built: a
# side effect of importing a plotting module on a fresh machine, not a test's doing
ALLOWED_PROGRAMS = frozenset({"fc-list"})


class SlowInUnitTier(BaseException):
    """A unit-tier test started a process or sent a signal (a BaseException: no ``except
    Exception`` in the code under test swallows it)."""


_running: list[str] = []  # the unit-tier test whose protocol is under way, if any


def tier_of(path: Path) -> str:
    """``integration``, ``system`` or ``unit``: the first folder of ``path`` below tests/."""
    rel = Path(path).resolve().relative_to(TESTS)
    return rel.parts[0] if len(rel.parts) > 1 and rel.parts[0] in MARKED else UNIT


def _program(event: str, args: tuple) -> str:
    if event == "subprocess.Popen" and args:
        return Path(str(args[0])).name
    return ""


def audit(event: str, args: tuple) -> None:
    """The audit hook: refuse a process or a signal while a unit-tier test runs."""
    if not _running:
        return
    if event in SIGNAL_EVENTS and len(args) > 1 and args[1] == 0:
        return  # os.kill(pid, 0) only asks whether a process is alive
    if event in PROCESS_EVENTS and _program(event, args) in ALLOWED_PROGRAMS:
        return
    if event in PROCESS_EVENTS | SIGNAL_EVENTS:
        raise SlowInUnitTier(
            f"{_running[-1]}: {event} in the unit tier (it starts processes, studies, Ray or "
            f"signals); move it to tests/integration/ or tests/system/ (docs/testing.md)")


@contextmanager
def armed(nodeid: str) -> Iterator[None]:
    """While the body runs, :func:`audit` refuses processes and signals in ``nodeid``'s name."""
    _running.append(nodeid)
    try:
        yield
    finally:
        _running.pop()
