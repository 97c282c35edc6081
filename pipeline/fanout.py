"""Ray fan-out with backpressure: a bounded number of tasks in flight, results taken in batches.

Submitting every task up front holds every argument and every result in the object store at
once, and waiting on the whole pending list for one result at a time costs O(N) per result.
Here at most :func:`in_flight_limit` tasks are pending (a small multiple of the cluster's CPUs,
so a worker that finishes finds its next task already queued), each wait scans only those, and
it hands back every task that has finished, so the driver's memory and its cost per mission do
not grow with the study.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

IN_FLIGHT_PER_CPU = 2  # queued behind each running task: enough that no CPU waits for the driver
MIN_IN_FLIGHT = 2
WAIT_S = 30.0  # one wait's timeout; the loop waits again (and signals get their chance)


def in_flight_limit(ray, per_cpu: int = IN_FLIGHT_PER_CPU) -> int:
    """Tasks kept in flight: ``per_cpu`` times the cluster's CPUs as Ray reports them."""
    cpus = float(ray.cluster_resources().get("CPU", 1.0))
    return max(MIN_IN_FLIGHT, int(per_cpu * cpus))


def stream(ray, remote, items: Iterable[tuple[Any, tuple]], limit: int,
           wait_s: float = WAIT_S) -> Iterator[list[tuple[Any, Any, BaseException | None]]]:
    """Run ``remote.remote(*args)`` for each ``(item, args)`` with at most ``limit`` in flight;
    yield batches of ``(item, value, error)`` as they finish (``error`` what ``ray.get`` raised,
    e.g. a RayTaskError wrapping the task's exception), in completion order."""
    pending: dict = {}  # ObjectRef -> item
    todo = iter(items)
    more = True
    while True:
        while more and len(pending) < limit:
            try:
                item, args = next(todo)
            except StopIteration:
                more = False
                break
            pending[remote.remote(*args)] = item
        if not pending:
            return
        ready, rest = ray.wait(list(pending), num_returns=1, timeout=wait_s)
        if not ready:
            continue
        if rest:  # everything else that has finished meanwhile, without waiting
            extra, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
            ready += extra
        batch = []
        for ref in ready:
            item = pending.pop(ref)
            try:
                batch.append((item, ray.get(ref), None))
            except Exception as e:  # the task failed (after its retries): the study goes on
                batch.append((item, None, e))
        yield batch
