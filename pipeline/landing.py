"""Where finished missions land: the study's bookkeeping while it runs (pipeline.runner).

:class:`Study` turns a mission to run into the order a worker gets (its fingerprint, its
inputs, a plan to fly when one is shared) and books what comes back: the tables a worker could
not write, the failure records under ``DIR/failed/``, the digests the manifest lists.
:class:`PlanShare` holds the plans that studies of one run have in common, :class:`Progress`
prints missions done / total on one line.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from pipeline import fingerprint, store, worker
from pipeline.tasks import MissionSpec, plan_key
from pipeline.worker import Landed, Order
from planner.mission import MissionPlan


class Progress:
    """Missions done / total, rate and time left, on one line of stderr."""

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.done, self.stream = total, 0, stream
        self.t0 = time.perf_counter()
        self.t_last = self.t0
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.last_print = -1.0

    def start(self) -> None:
        """The executor is up: rates count from here."""
        self.t0 = self.t_last = time.perf_counter()

    def step(self, label: str = "") -> None:
        self.done += 1
        now = self.t_last = time.perf_counter()
        if not self.tty and self.done != self.total and now - self.last_print < 5.0:
            return
        self.last_print = now
        elapsed = now - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else 0.0
        width = 24
        fill = int(width * self.done / max(self.total, 1))
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} missions  "
                f"{rate:.2f}/s  {int(left) // 60}:{int(left) % 60:02d} left  {label}")
        if self.tty:
            print(f"\r{line:<100}", end="", file=self.stream, flush=True)
            if self.done == self.total:
                print(file=self.stream)
        else:
            print(line, file=self.stream, flush=True)


def failure_path(root: Path, spec: MissionSpec) -> Path:
    s, a, r = spec.key
    return root / "failed" / f"{s}__{a}__run={r:03d}.json"


class PlanShare:
    """The plans that missions of several studies of one run have in common (tasks.plan_key):
    the first mission to run with a key plans and sends its plan back, each later one flies
    it.  The reading family's flight-pid study changes only the flight, so it flies the paper
    study's plans instead of making them again.  A plan is held until its last mission has
    been sent off; one whose mission fails is made again by the next."""

    def __init__(self, specs: Iterable[MissionSpec]) -> None:
        counts = Counter(plan_key(s) for s in specs)
        self.left = {k: n for k, n in counts.items() if n > 1}  # missions yet to fly each
        self.plans: dict[str, MissionPlan] = {}

    def take(self, spec: MissionSpec) -> tuple[MissionPlan | None, bool]:
        """For a mission about to be sent: its plan if one was made, and whether to send the
        one it makes back (a later mission flies it too)."""
        key = plan_key(spec)
        if key not in self.left:
            return None, False
        self.left[key] -= 1
        plan = self.plans.get(key)
        if not self.left[key]:
            del self.left[key]
            self.plans.pop(key, None)
        return plan, plan is None and key in self.left

    def keep(self, spec: MissionSpec, plan: MissionPlan) -> None:
        key = plan_key(spec)
        if key in self.left:
            self.plans[key] = plan


@dataclass
class Study:
    """What the driver writes with: the folder, the missions' stamps and the digests so far."""

    root: Path
    stamps: dict[str, str]  # mission label -> fingerprint
    inputs_of: Callable[[MissionSpec], dict]  # a mission's inputs (pipeline.fingerprint)
    source: str  # the driver's source hash
    digests: dict[str, str] = field(default_factory=dict)
    plans: PlanShare | None = None  # plans shared with the other studies of this run

    def __post_init__(self):
        self.where = str(self.root.resolve())  # as a worker, in whatever folder, names it

    def stamp(self, spec: MissionSpec) -> tuple[str, str]:
        """The mission's fingerprint and its inputs as JSON text (made when needed, not kept:
        a study of 10^5 missions would hold 10^5 texts)."""
        return self.stamps[spec.label], fingerprint.canonical(self.inputs_of(spec))

    def order(self, spec: MissionSpec, executor: str, workers_write: bool) -> Order:
        fp, inputs = self.stamp(spec)
        plan, share = self.plans.take(spec) if self.plans is not None else (None, False)
        return Order(spec, fp, inputs, self.source, self.where if workers_write else None,
                     executor, time.time(), plan, share)

    def land(self, batch: list[tuple[MissionSpec, Landed | None, str | None]]) -> list:
        """Book a batch of finished missions: write what the driver must write (the tables of
        a worker that could not, failure records) with one filesystem sync for the batch, and
        take their digests.  Returns the failures as (label, error).

        The digests are taken before the batch's files are renamed into place, so a manifest
        written at an interrupt lists every mission already visible; a file the interrupt
        kept from its place is dropped from them again."""
        failed, landed = [], []
        group = store.Group(self.root)
        try:
            for spec, result, error in batch:
                if error is not None:
                    fail = failure_path(self.root, spec)
                    fail.parent.mkdir(parents=True, exist_ok=True)
                    store.write_json(fail, {"mission": spec.label, "error": error})
                    failed.append((spec.label, error))
                    continue
                if result.tables is not None:
                    self._write(spec, result, group)
                if result.plan is not None and self.plans is not None:
                    self.plans.keep(spec, result.plan)
                landed.append((spec, result))
        except BaseException:
            group.abort()
            raise
        added = {}
        for spec, result in landed:
            rel = store.relative_paths(spec.key)
            added.update({rel[t]: d for t, d in result.digests.items()})
        self.digests.update(added)
        try:
            group.commit()
        except BaseException:
            group.abort()
            for rel in added:
                if not (self.root / rel).is_file():
                    self.digests.pop(rel, None)
            raise
        if landed and (self.root / "failed").is_dir():  # an earlier failure now landed
            for spec, _ in landed:
                failure_path(self.root, spec).unlink(missing_ok=True)
        return failed

    def _write(self, spec: MissionSpec, result: Landed, group: store.Group) -> None:
        t0 = time.time()
        fp, inputs = self.stamp(spec)
        worker.write_files(self.root, spec.key, result.tables, fp, inputs, result.digests,
                           result.provenance, t0, group)
