"""CPU and wall time of the suite benchmark (configs/benchmark.toml): measured on a subset and
extrapolated, or measured whole.

    .venv/bin/python benchmarks/bench_benchmark.py                 # 1 + 1 instances per tier
    .venv/bin/python benchmarks/bench_benchmark.py --per-tier 2    # 2 + 2 per tier
    .venv/bin/python benchmarks/bench_benchmark.py --full --out results/benchmark

Target (issue 13): `make benchmark` (60 instances x 6 algorithms x 5 runs = 1800 missions) in
<= 12 minutes on the 2-core machine.  The machine is shared, so wall time alone says little:
the script prints the CPU time per mission and the unloaded wall time it implies.

Subset mode runs, in-process and serially (so the process's own CPU clock is the missions'
cost, store writes included), k instances per tier whose spheres accelerate and k whose spheres
do not: the two kinds cost very differently (the compiled constraint kernel covers only
uniform motion, planner/problem.py), and the suite has 30 of each.  The estimate weighs each
kind's CPU per mission by its share of the suite and divides by the two workers.

Full mode runs the study as `make benchmark` does (Ray, 2 workers, resuming into --out) and
samples the CPU clocks of the driver and every process below it (Ray's workers) from /proc.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pipeline.config import load_config
from pipeline.runner import LOCAL_RAY_ENV, run_study

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 12 * 60.0
WORKERS = 2
TICK = os.sysconf("SC_CLK_TCK")


def accelerates(cfg, sid: str) -> bool:
    return bool(np.any(cfg.scenario(sid).accel_kmps2))


def subset(cfg, per_tier: int) -> dict[bool, list[str]]:
    """``per_tier`` instances of each tier whose spheres accelerate and as many whose spheres
    do not, evenly spaced through the tier's difficulty order (its NN)."""
    out: dict[bool, list[str]] = {True: [], False: []}
    for tier in ("easy", "medium", "hard"):
        for kind in (True, False):
            ids = [s for s in cfg.scenarios if f"-{tier}-" in s and accelerates(cfg, s) == kind]
            pos = np.linspace(0, len(ids) - 1, per_tier).round().astype(int)
            out[kind] += [ids[i] for i in dict.fromkeys(pos)]
    return out


def _tree_cpu(root: int) -> dict[int, float]:
    """CPU seconds (user + system) of ``root`` and every process below it, by pid."""
    stats = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                fields = Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            stats[int(d)] = (int(fields[1]), (int(fields[11]) + int(fields[12])) / TICK)
    found, frontier = {root}, [root]
    while frontier:
        p = frontier.pop()
        kids = [c for c, (pp, _) in stats.items() if pp == p and c not in found]
        found.update(kids)
        frontier.extend(kids)
    return {p: stats[p][1] for p in found if p in stats}


class CpuSampler:
    """The CPU time of this process's tree, sampled every second: a process keeps the last
    value seen, so one that ends between samples loses at most a second of its time."""

    def __init__(self):
        self.seen: dict[int, float] = {}
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._loop, daemon=True)

    def _loop(self) -> None:
        while not self.stop.wait(1.0):
            self.seen.update(_tree_cpu(os.getpid()))

    def __enter__(self):
        self.base = dict(_tree_cpu(os.getpid()))
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()
        self.seen.update(_tree_cpu(os.getpid()))

    @property
    def total(self) -> float:
        return sum(v - self.base.get(p, 0.0) for p, v in self.seen.items())


def load_line() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.1f} / {five:.1f} / {fifteen:.1f} on {os.cpu_count()} CPUs"


def run_subset(cfg, per_tier: int, stream) -> None:
    kinds = subset(cfg, per_tier)
    n_full = len(cfg.scenarios) * len(cfg.algorithms) * cfg.runs
    share = {k: sum(accelerates(cfg, s) == k for s in cfg.scenarios) / len(cfg.scenarios)
             for k in (True, False)}
    cost = {}
    print(load_line())
    with tempfile.TemporaryDirectory(prefix="bench-benchmark-") as tmp:
        for kind, ids in kinds.items():
            sub = replace(cfg, scenarios=tuple(ids), name=f"{cfg.name}-sub")
            n = len(ids) * len(cfg.algorithms) * cfg.runs
            c0, w0 = time.process_time(), time.perf_counter()
            summary = run_study(sub, Path(tmp) / str(kind), executor="serial", stream=stream)
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            if summary.failed:
                sys.exit(f"{len(summary.failed)} missions failed: {summary.failed[0]}")
            cost[kind] = cpu / n
            what = "accelerating" if kind else "uniform motion"
            print(f"{what:<15} {len(ids)} instances ({', '.join(ids)}): {n} missions, "
                  f"CPU {cpu:.1f} s ({cost[kind]:.2f} s per mission), wall {wall:.1f} s "
                  f"(serial)")
    per_mission = share[True] * cost[True] + share[False] * cost[False]
    estimate = n_full * per_mission / WORKERS
    print(load_line())
    print(f"the suite: {share[True]:.0%} of its instances accelerate; CPU per mission "
          f"{per_mission:.2f} s on average; {n_full} missions = {n_full * per_mission:.0f} CPU s")
    print(f"estimated `make benchmark` on {WORKERS} unloaded cores: {estimate:.0f} s "
          f"({estimate / 60:.1f} min) plus Ray's start (about 10 s); target <= "
          f"{TARGET_S / 60:.0f} min: {'met' if estimate <= TARGET_S else 'MISSED'}")


def run_full(cfg, out: Path, stream) -> None:
    print(load_line())
    t0 = time.perf_counter()
    with CpuSampler() as cpu:
        summary = run_study(cfg, out, executor="ray", workers=WORKERS, stream=stream)
    wall = time.perf_counter() - t0
    print(load_line())
    if summary.failed:
        print(f"{len(summary.failed)} missions failed, first: {summary.failed[0]}")
    n = summary.done
    if not n:
        print(f"{out}: every mission was already complete; nothing measured")
        return
    per = cpu.total / n
    n_full = summary.total
    print(f"{n} missions run ({summary.skipped} skipped) in {wall:.0f} s wall "
          f"({wall / 60:.1f} min); CPU {cpu.total:.0f} s, {per:.2f} s per mission "
          "(Ray's processes included)")
    estimate = n_full * per / WORKERS
    print(f"unloaded estimate for all {n_full} missions on {WORKERS} cores: {estimate:.0f} s "
          f"({estimate / 60:.1f} min); target <= {TARGET_S / 60:.0f} min: "
          f"{'met' if estimate <= TARGET_S else 'MISSED'}; measured wall "
          f"{'met' if wall * n_full / n <= TARGET_S else 'MISSED'} at this load")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-tier", type=int, default=1,
                    help="instances per tier and kind (accelerating or not) in subset mode")
    ap.add_argument("--full", action="store_true", help="run the whole benchmark (Ray)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "benchmark",
                    help="the store of --full (resumed like `run`)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    args = ap.parse_args()
    for k, v in LOCAL_RAY_ENV.items():
        os.environ.setdefault(k, v)
    cfg = load_config(ROOT / "configs" / "benchmark.toml")
    stream = open(os.devnull, "w") if args.quiet else sys.stderr
    if args.full:
        run_full(cfg, args.out, stream)
    else:
        run_subset(cfg, args.per_tier, stream)


if __name__ == "__main__":
    main()
