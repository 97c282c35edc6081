"""The local Ray instance's processes never outlive the driver that started them.

``ray.init(address="local")`` starts about ten processes (GCS, raylet, agents, workers) as the
driver's descendants.  ``ray.shutdown`` stops them, but a driver killed with SIGKILL cannot,
and its dashboard and runtime-env agents stayed behind listening on loopback.  So:

* right after ``ray.init`` the driver lists its descendants (pid and start time, read from
  ``/proc``) and starts a small guardian, ``python -m pipeline.rayproc``, in its own session;
  the guardian waits for its stdin to close, which happens when the driver exits for any
  reason, SIGKILL included, and then terminates whichever of those processes still run;
* the same list is kept in the study's lock record (pipeline.lock), so the next ``run`` of the
  folder reaps them too if the guardian was killed with the driver.

A process is only ever signalled when its pid *and* its start time match the list, so a pid
the system has since reused is left alone.  Linux only (``/proc``); elsewhere a no-op.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

Record = list[int]  # [pid, start time in clock ticks since boot]


def _stat(pid: int) -> list[str] | None:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def descendants(pid: int) -> list[Record]:
    """Every living descendant of ``pid`` as [pid, start time]; a zombie (a process that
    exited and that its parent has not waited for yet) is not living: a stopped Ray instance's
    processes must not pass for the next one's."""
    if not Path("/proc").is_dir():
        return []
    children: dict[int, list[int]] = {}
    starts: dict[int, int] = {}
    for d in os.listdir("/proc"):
        if d.isdigit() and (st := _stat(int(d))) is not None and st[0] != "Z":
            children.setdefault(int(st[1]), []).append(int(d))
            starts[int(d)] = int(st[19])
    out, frontier = [], [pid]
    while frontier:
        for child in children.get(frontier.pop(), []):
            out.append([child, starts[child]])
            frontier.append(child)
    return sorted(out)


def _same(record: Record) -> bool:
    st = _stat(record[0])
    return st is not None and int(st[19]) == record[1] and st[0] != "Z"


def running(record: Record) -> bool:
    """The listed process still runs (its pid and start time match, and it is no zombie)."""
    return _same(record)


def named(records: list[Record], names: tuple[str, ...]) -> list[tuple[str, Record]]:
    """The listed processes whose executable is one of ``names`` (``/proc/PID/comm``)."""
    out = []
    for r in records:
        try:
            comm = Path(f"/proc/{r[0]}/comm").read_text().strip()
        except OSError:
            continue
        if comm in names:
            out.append((comm, r))
    return out


def reap(records: list[Record], grace_s: float = 3.0) -> int:
    """Terminate the listed processes that still run (SIGTERM, then SIGKILL after
    ``grace_s``); returns how many were running."""
    alive = [r for r in records if isinstance(r, list) and len(r) == 2 and _same(r)]
    for pid, _ in alive:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass
    deadline = time.monotonic() + grace_s
    while time.monotonic() < deadline and any(_same(r) for r in alive):
        time.sleep(0.1)
    for r in alive:
        if _same(r):
            try:
                os.kill(r[0], signal.SIGKILL)
            except OSError:
                pass
    return len(alive)


class Guardian:
    """Reap ``records`` once this process exits, however it exits."""

    def __init__(self, records: list[Record]):
        self.proc = None
        if records:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "pipeline.rayproc", json.dumps(records)],
                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                start_new_session=True)  # terminal signals do not reach it

    def close(self) -> None:
        """The driver is done with Ray (ray.shutdown ran): let the guardian check and go."""
        if self.proc is not None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                pass
            self.proc = None


def _guard(records: list[Record]) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.stdin.buffer.read()  # returns at EOF: the driver closed it, or died
    reap(records)


if __name__ == "__main__":
    _guard(json.loads(sys.argv[1]))
