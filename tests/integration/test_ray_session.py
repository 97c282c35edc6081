"""pipeline.ray_session against real local Ray instances: one started in the background while
the driver works, stopped by the runner's own quick stop (every process gone), and a second one
in the same process that watches its own processes, not the stopped one's (it was: the first
instance's unwaited GCS and raylet, zombies, were listed as the second's, which then looked
gone at once)."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

from pipeline import rayproc
from pipeline.ray_session import VITAL, RaySession
from pipeline.signals import Interruptible


def test_two_sessions_one_after_the_other_each_start_watch_and_stop_their_own():
    with Interruptible() as sig:
        for _ in range(2):
            session = RaySession(workers=1)
            session.start()  # in the background: the driver goes on meanwhile
            ray = session.ray(sig)
            pid = ray.remote(lambda: os.getpid())  # by value: workers cannot import the tests
            assert ray.get(pid.remote()) != os.getpid()
            procs = list(session.procs)
            assert sorted({name for name, _ in rayproc.named(procs, VITAL)}) == sorted(VITAL)
            assert session.lost() is None
            session.close()
            assert not [r for r in procs if rayproc.running(r)], "a Ray process outlived close"


def test_a_zombie_is_not_a_living_descendant():
    """A child that exited and was not waited for yet (what a stopped instance's GCS is until
    it is reaped) is no descendant the guardian or the watch should count."""
    child = subprocess.Popen(["true"])
    deadline = time.monotonic() + 30
    while Path(f"/proc/{child.pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
        assert time.monotonic() < deadline, "the child never exited"
        time.sleep(0.05)
    try:
        assert child.pid not in {pid for pid, _ in rayproc.descendants(os.getpid())}
    finally:
        child.wait()
