"""Ray fan-out with backpressure: a bounded number of tasks in flight, results taken in batches.

Submitting every task up front holds every argument and every result in the object store at
once, and waiting on the whole pending list for one result at a time costs O(N) per result.
Here at most :func:`in_flight_limit` tasks are pending (a small multiple of the cluster's CPUs,
so a worker that finishes finds its next task already queued), each wait scans only those, and
it hands back every task that has finished, so the driver's memory and its cost per mission do
not grow with the study.  Missions much shorter than Ray's cost per task are grouped, a few per
task, once the first ones have shown how long they take, and no more per task than an even
share of what is left among the tasks in flight, so the last tasks are single missions and the
workers finish together instead of one waiting for the other's last group.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator
from typing import Any

IN_FLIGHT_PER_CPU = 2  # queued behind each running task: enough that no CPU waits for the driver
MIN_IN_FLIGHT = 2
WAIT_S = 30.0  # one wait's timeout; the loop waits again (and signals get their chance)
TARGET_TASK_S = 0.25  # short missions are grouped into tasks of about this long
MAX_CHUNK = 64


def in_flight_limit(ray, per_cpu: int = IN_FLIGHT_PER_CPU) -> int:
    """Tasks kept in flight: ``per_cpu`` times the cluster's CPUs as Ray reports them."""
    cpus = float(ray.cluster_resources().get("CPU", 1.0))
    return max(MIN_IN_FLIGHT, int(per_cpu * cpus))


def chunk_size(mean_s: float | None, target_s: float = TARGET_TASK_S) -> int:
    """Missions per task: one while their duration is unknown or long, enough to make a task
    last about ``target_s`` when they are short (Ray's own cost per task, about a millisecond
    of the driver's time, then no longer bounds the missions per second one driver can take)."""
    if not mean_s or mean_s >= target_s:
        return 1
    return max(1, min(MAX_CHUNK, int(target_s / mean_s)))


def stream(ray, remote, items: Iterable[tuple[Any, Any]], limit: int,
           duration: Callable[[Any], float] | None = None, wait_s: float = WAIT_S,
           total: int | None = None) -> Iterator[list[tuple[Any, Any, BaseException | None]]]:
    """Run ``items`` (``(item, args)`` pairs) as tasks ``remote.remote([args, ...])``, a chunk of
    them per task (:func:`chunk_size`, from the mean of ``duration(value)`` so far; always one
    without ``duration``; with ``total``, the number of items, at most ``ceil(left / limit)``
    of the ``left`` not yet submitted), with at most ``limit`` tasks in flight.  The task
    returns one value
    per args, an exception standing for a failed one.  Yields batches of ``(item, value,
    error)`` as tasks finish, in completion order; ``error`` is the item's exception, or what
    ``ray.get`` raised for its whole task (e.g. its worker died more often than retried)."""
    pending: dict = {}  # ObjectRef -> the items of its task
    todo = iter(items)
    more = True
    seen, spent = 0, 0.0  # values seen and their summed durations
    submitted = 0
    while True:
        k = chunk_size(spent / seen if seen else None) if duration else 1
        while more and len(pending) < limit:
            if total is not None:
                k = max(1, min(k, -(-(total - submitted) // limit)))
            chunk = list(itertools.islice(todo, k))
            if not chunk:
                more = False
                break
            submitted += len(chunk)
            pending[remote.remote([args for _, args in chunk])] = [item for item, _ in chunk]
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
            chunk = pending.pop(ref)
            try:
                values = ray.get(ref)
            except Exception as e:  # the whole task failed (after its retries)
                batch += [(item, None, e) for item in chunk]
                continue
            for item, value in zip(chunk, values, strict=True):
                if isinstance(value, BaseException):
                    batch.append((item, None, value))
                else:
                    batch.append((item, value, None))
                    if duration:
                        seen, spent = seen + 1, spent + duration(value)
        yield batch
