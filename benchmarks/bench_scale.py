"""Scaling on paper, checked: replay a store's measured missions on a simulated cluster.

The missions of a study folder, with the durations its ``provenance`` table measured (start to
end on the worker, writes included), are replayed in the driver's submission order (sorted by
key) by a discrete-event model of pipeline.fanout on N workers:

* the driver keeps ``IN_FLIGHT_PER_CPU x N`` tasks submitted; a free worker starts the next
  submitted task after the measured per-task gap (Ray's dispatch, measured between consecutive
  missions of one worker);
* every result costs the driver ``driver_ms`` of its own time, one at a time (the bookkeeping
  rate benchmarks/bench_ingest.py measures), and only then is the next task submitted;
* a worker's first mission carries its start-up (imports, kernels from the cache): the excess
  of each worker's first mission over its algorithm's median, averaged, is charged to every
  simulated worker once instead;
* the fixed cost (Ray start and stop, fingerprints, manifest, catalog) is the measured run's
  wall time minus its missions' wall time (the manifest's ``execution``), less the kernels'
  compilation when the run found the cache cold (``compile_wall_s``, a cost of the code, paid
  once, not of the worker count): each run's own compilation is added back when it is checked.

It prints the predicted wall time and efficiency (T1 / (N x TN)) for N = 1, 2, 8, 64, 512 and,
for each further study folder given with ``--check`` (the same study run with another number of
workers), the measured wall time beside the prediction for that many workers.

    python benchmarks/bench_scale.py results/paper-2w --check results/paper-1w
"""

from __future__ import annotations

import argparse
import heapq
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.execution import read  # noqa: E402
from pipeline.catalog import reading  # noqa: E402
from pipeline.fanout import IN_FLIGHT_PER_CPU  # noqa: E402

SIZES = (1, 2, 8, 64, 512)
DRIVER_MS = 0.5  # per result; replaced by --driver-ms (bench_ingest's figure)


def measured(root: Path) -> dict:
    """The store's missions in submission order, its run's execution record and its gaps."""
    with reading(root) as con:
        p = read(con)
    if p is None:
        raise SystemExit(f"{root}: no provenance table (a store written before it)")
    order = np.lexsort((p["run"], p["algorithm"], p["scenario"]))
    start, end = p["start_wall_s"][order].astype(float), p["end_wall_s"][order].astype(float)
    durations = end - start
    algorithm = p["algorithm"][order]
    typical = {a: float(np.median(durations[algorithm == a])) for a in set(algorithm)}
    gaps, firsts = [], []
    lanes: dict = {}
    for i in np.argsort(start):
        lane = (p["node"][order][i], int(p["worker_pid"][order][i]))
        if lane in lanes:
            gaps.append(max(start[i] - lanes[lane], 0.0))
        else:  # a worker's first mission also loads the code and the kernels
            firsts.append(i)
        lanes[lane] = end[i]
    excess = [max(durations[i] - typical[algorithm[i]], 0.0) for i in firsts]
    startup = float(np.mean(excess)) if excess else 0.0
    for i in firsts:  # the start-up belongs to the worker, not to the mission it ran first
        durations[i] = max(durations[i] - startup, 0.0)
    manifest = json.loads((root / "manifest.json").read_text())
    ex = manifest.get("execution") or {}
    return {"durations": durations, "gap_s": float(np.median(gaps)) if gaps else 0.0,
            "startup_s": startup,
            "wall_s": ex.get("wall_s"), "missions_wall_s": ex.get("missions_wall_s"),
            "workers": ex.get("workers"), "compile_s": ex.get("compile_wall_s", 0.0),
            "fixed_s": (ex["wall_s"] - ex["missions_wall_s"] - ex.get("compile_wall_s", 0.0))
            if "wall_s" in ex else 0.0}


def simulate(durations: np.ndarray, workers: int, driver_s: float, gap_s: float,
             startup_s: float = 0.0) -> float:
    """Seconds from the first submission to the driver's booking of the last result.

    Task k is submitted at once when k < the in-flight limit, else when the driver has booked
    result k - limit; it starts on the first free worker (after the dispatch gap when that
    worker ran something before) and its result is booked in arrival order, ``driver_s`` each.
    """
    n = len(durations)
    limit = max(2, IN_FLIGHT_PER_CPU * workers)
    free = [0.0] * workers  # a heap: when each worker is next free
    arrivals: list[float] = []  # a heap of results not yet booked
    bookings: list[float] = []
    last = 0.0

    def book() -> None:
        nonlocal last
        last = max(last, heapq.heappop(arrivals)) + driver_s
        bookings.append(last)

    for k in range(n):
        while k >= limit and len(bookings) <= k - limit:
            book()
        submitted = bookings[k - limit] if k >= limit else 0.0
        worker_free = heapq.heappop(free)
        begin = max(submitted, worker_free) + (gap_s if worker_free > 0 else startup_s)
        end = begin + float(durations[k])
        heapq.heappush(free, end)
        heapq.heappush(arrivals, end)
    while arrivals:
        book()
    return last


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store", type=Path, help="a study folder with a provenance table")
    ap.add_argument("--check", type=Path, nargs="*", default=[],
                    help="the same study run with other worker counts: measured vs predicted")
    ap.add_argument("--driver-ms", type=float, default=DRIVER_MS,
                    help=f"driver time per result, ms (default {DRIVER_MS})")
    args = ap.parse_args()
    m = measured(args.store)
    d = m["durations"]
    measured_on = (f"; measured on {m['workers']} workers: {m['wall_s']:.1f} s"
                   if m["wall_s"] else "")
    print(f"{args.store}: {len(d)} missions, {d.sum():.1f} worker-seconds (mean {d.mean():.3f}"
          f" s, max {d.max():.2f} s), worker start-up {m['startup_s']:.1f} s, dispatch gap "
          f"{1000 * m['gap_s']:.1f} ms, fixed cost {m['fixed_s']:.1f} s (compilation "
          f"{m['compile_s']:.1f} s left out), driver "
          f"{args.driver_ms:.2f} ms per result{measured_on}")
    print("| workers | predicted wall s | missions s | efficiency |")
    print("|---|---|---|---|")
    t1 = None
    for n in SIZES:
        missions = simulate(d, n, args.driver_ms / 1000, m["gap_s"], m["startup_s"])
        wall = missions + m["fixed_s"]
        t1 = t1 or wall
        print(f"| {n} | {wall:.1f} | {missions:.1f} | {t1 / (n * wall):.2f} |")
    worst = 0.0
    for other in [args.store, *args.check]:
        o = measured(other)
        if not o["wall_s"]:
            print(f"{other}: no execution record in its manifest")
            continue
        wall = simulate(d, int(o["workers"]), args.driver_ms / 1000, m["gap_s"],
                        m["startup_s"]) + m["fixed_s"] + o["compile_s"]
        err = (wall - o["wall_s"]) / o["wall_s"]
        worst = max(worst, abs(err))
        print(f"check {other} ({o['workers']} workers): measured {o['wall_s']:.1f} s, "
              f"predicted {wall:.1f} s ({100 * err:+.1f} %)")
    return 0 if worst <= 0.10 else 1


if __name__ == "__main__":
    sys.exit(main())
