"""One mission where it runs: compute it, time its phases, and write it when the store is shared.

The driver sends an :class:`Order` (the mission, its stamp, the driver's source hash and, when
every node sees the store, the store's folder) and gets back a :class:`Landed`: the tables'
digests, the one-row ``missions`` table and the provenance row, plus the tables themselves only
when the driver writes them (a cluster without shared storage).  A worker of other code than the
driver's refuses before it writes anything.  The worker writes under the driver's lock: the
driver holds it for the whole study and is the only one that hands out missions.
"""

from __future__ import annotations

import os
import socket
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa

from pipeline import fingerprint, isolated, schema, store
from pipeline.tasks import MissionSpec, maybe_die, plan_for, run_mission
from planner.mission import MissionPlan
from planner.optimizers import REGISTRY


class OtherCode(RuntimeError):
    """The worker's source tree is not the driver's."""


@dataclass(frozen=True)
class Order:
    """What the driver sends with a mission."""

    spec: MissionSpec
    fingerprint: str  # the mission's (pipeline.fingerprint)
    inputs: str  # its inputs as canonical JSON text
    source: str  # the driver's source hash
    root: str | None  # the store, when the worker writes the files; None: the driver does
    executor: str  # the provenance table's executor column
    queued_wall_s: float  # when the driver submitted it (epoch)
    plan: MissionPlan | None = None  # its plan, made for a mission of an earlier study alike
    share: bool = False  # send the plan back: a later study's mission flies it too
    timeout_s: float | None = None  # a plugin mission's limit (--mission-timeout)


@dataclass(frozen=True)
class Landed:
    """What comes back: digests and small rows, the tables only when the driver writes them."""

    digests: dict[str, str]
    missions: dict  # the one-row missions table as plain values (cheap to send back)
    provenance: dict  # PROVENANCE column -> value; the driver completes write/end if it writes
    tables: dict[str, pa.Table] | None
    plan: MissionPlan | None = None  # the mission's plan, when the order asked to share it


def _where() -> tuple[str, int]:
    """The Ray node id and attempt number of the running task (hostname and 0 outside Ray)."""
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return socket.gethostname(), 0
    ctx = ray.get_runtime_context()
    try:
        attempt = int(ray._private.worker.global_worker.core_worker
                      .get_current_task_attempt_number())
    except Exception:  # a Ray without it: the column says 'first try'
        attempt = 0
    return ctx.get_node_id() or socket.gethostname(), attempt


def execute(order: Order, run: Callable[..., dict] = run_mission) -> Landed:
    """Run one mission and, when ``order.root`` is set, write its files (atomically, fsync).

    ``run(spec)`` plans and flies it; ``run(spec, plan)`` flies a plan made before: the one
    the order brings, or, when the order asks to share it, the one made here first.  A
    brought plan's planning time is the one it took where it was made: the missions table
    keeps it (the mission's elapsed time), the provenance row says no planning ran here."""
    start = time.time()
    source = fingerprint.code()["source"]
    if source != order.source:
        raise OtherCode(f"its worker runs other code (source {source[:12]}) than the driver "
                        f"({order.source[:12]}); install the same tree on every node")
    if order.spec.algorithm not in REGISTRY and run is run_mission:
        # a plugin's mission: in a process of its own, which runs nothing else (isolated)
        tables, plan = isolated.run(order.spec.algorithm,
                                    (mission, (order.spec, order.plan, order.share)),
                                    order.timeout_s)
    else:
        tables, plan = mission(order.spec, order.plan, order.share, run)
    computed = time.time()
    digests = {name: store.table_digest(t) for name, t in tables.items()}
    node, attempt = _where()
    plan_s = (0.0 if order.plan is not None
              else float(tables["missions"]["planning_wall_s"][0].as_py()))
    prov = {"run": order.spec.run, "executor": order.executor, "node": node,
            "host": socket.gethostname(), "worker_pid": os.getpid(), "attempt": attempt,
            "queued_wall_s": order.queued_wall_s, "start_wall_s": start,
            "end_wall_s": computed, "plan_wall_s": plan_s,
            "fly_wall_s": max(computed - start - plan_s, 0.0), "write_wall_s": 0.0}
    shared = plan if order.share else None
    if order.root is None:
        return Landed(digests, tables["missions"].to_pylist()[0], prov, tables, shared)
    prov = write_files(Path(order.root), order.spec.key, tables, order.fingerprint,
                       order.inputs, digests, prov, computed)
    return Landed(digests, tables["missions"].to_pylist()[0], prov, None, shared)


def mission(spec: MissionSpec, plan: MissionPlan | None, share: bool,
            run: Callable[..., dict] = run_mission) -> tuple[dict[str, pa.Table],
                                                             MissionPlan | None]:
    """The mission's tables and the plan it flew (planned here when ``share`` asks for it,
    so that it can go back to the driver; else the brought one, or None)."""
    if plan is None and share:
        plan = plan_for(spec)
    return (run(spec) if plan is None else run(spec, plan)), plan


def write_files(root: Path, key: store.MissionKey, tables: dict[str, pa.Table],
                fingerprint: str, inputs: str, digests: dict[str, str], prov: dict,
                since: float, group: store.Group | None = None) -> dict:
    """Write a mission's run tables, then its provenance row completed with when they were on
    disk and how long writing took from ``since`` (epoch); returns that row.  The worker and the
    driver (with a ``group``) both write through here."""
    store.write_mission(root, key, tables, fingerprint, inputs, digests, group)
    end = time.time()
    prov = {**prov, "end_wall_s": end, "write_wall_s": end - since}
    store.write_provenance(root, key, provenance_table(prov), group)
    return prov


def execute_many(orders: list[Order]) -> list[Landed | Exception]:
    """:func:`execute` for each order of one Ray task; a mission that raises gives its
    exception in its place, and the others go on."""
    maybe_die()
    out: list[Landed | Exception] = []
    for order in orders:
        try:
            out.append(execute(order))
        except Exception as e:
            out.append(e)
    return out


def duration(landed: Landed) -> float:
    """Seconds the mission took on its worker (start to files written)."""
    return landed.provenance["end_wall_s"] - landed.provenance["start_wall_s"]


def provenance_table(row: dict) -> pa.Table:
    """The one-row provenance table (pipeline.schema.PROVENANCE) of a provenance dict."""
    return schema.table(store.PROVENANCE, {
        k: (np.array([v], dtype=np.int32) if k in ("run", "worker_pid", "attempt") else [v])
        for k, v in row.items()})
