"""CPU and wall time of the suite benchmark (configs/benchmark.toml): measured on a subset and
extrapolated, or measured whole.

    .venv/bin/python benchmarks/bench_benchmark.py                 # 2 + 2 instances per tier
    .venv/bin/python benchmarks/bench_benchmark.py --per-tier 1    # 1 + 1 per tier
    .venv/bin/python benchmarks/bench_benchmark.py --full          # into results/benchmark

Target (issue 13): `make benchmark` (60 instances x 6 algorithms x 5 runs = 1800 missions) in
<= 12 minutes on the 2-core machine.  The machine is shared, so wall time alone says little:
the script samples the CPU clocks of the driver and every process below it (Ray's workers)
from /proc and prints the CPU time per mission and the unloaded wall time it implies (the CPU
time over the two workers).

Subset mode runs, as `make benchmark` does (Ray, 2 workers), a study of the benchmark's
protocol on k instances per tier whose spheres accelerate and k whose spheres do not, evenly
spaced through the tier's difficulty order, into its own store (results/benchmark-subset-k,
resumed like `run`; `python -m pipeline report` it for the subset's report).  The two kinds
can cost differently (they did by a factor of 20 while the compiled constraint kernel covered
uniform motion only), so the estimate splits the CPU time between them in proportion to their
missions' measured planning and flight wall time and weighs each by its share of the suite.

Full mode runs the whole benchmark into --out (results/benchmark), the store `make benchmark`
reports.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pipeline.catalog import query
from pipeline.config import load_config
from pipeline.runner import run_study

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


def run_subset(cfg, per_tier: int, out: Path, stream) -> None:
    kinds = subset(cfg, per_tier)
    ids = sorted(kinds[True] + kinds[False])
    sub = replace(cfg, scenarios=tuple(ids), name=f"{cfg.name}-subset-{per_tier}")
    print(f"subset: {len(ids)} instances ({', '.join(ids)}), {len(kinds[True])} of them "
          "accelerating")
    wall, cpu, n = _measured(sub, out, stream)
    if not n:
        return
    cols, rows = query(out, "SELECT scenario, sum(planning_wall_s + flight_wall_s) FROM "
                       "missions GROUP BY scenario ORDER BY scenario")
    busy = {kind: sum(w for s_, w in rows if s_ in kinds[kind]) for kind in (True, False)}
    total = sum(busy.values())
    n_per = len(cfg.algorithms) * cfg.runs
    cost = {k: cpu * busy[k] / total / (len(kinds[k]) * n_per) for k in (True, False)}
    share = {k: sum(accelerates(cfg, s) == k for s in cfg.scenarios) / len(cfg.scenarios)
             for k in (True, False)}
    per_mission = share[True] * cost[True] + share[False] * cost[False]
    n_full = len(cfg.scenarios) * n_per
    estimate = n_full * per_mission / WORKERS
    print(f"CPU per mission: {cost[True]:.2f} s accelerating, {cost[False]:.2f} s uniform "
          f"motion (split by their missions' wall time); the suite has {share[True]:.0%} "
          f"accelerating instances: {per_mission:.2f} s on average, {n_full} missions = "
          f"{n_full * per_mission:.0f} CPU s")
    print(f"estimated `make benchmark` on {WORKERS} unloaded cores: {estimate:.0f} s "
          f"({estimate / 60:.1f} min) plus Ray's start; target <= {TARGET_S / 60:.0f} min: "
          f"{'met' if estimate <= TARGET_S else 'MISSED'}; at this run's load "
          f"{wall * n_full / n / 60:.0f} min")


def _measured(cfg, out: Path, stream) -> tuple[float, float, int]:
    """Run ``cfg`` into ``out`` on Ray's 2 workers; (wall s, CPU s of the tree, missions run)."""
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
        return wall, cpu.total, 0
    print(f"{n} missions run ({summary.skipped} skipped) in {wall:.0f} s wall "
          f"({wall / 60:.1f} min); CPU {cpu.total:.0f} s, {cpu.total / n:.2f} s per mission "
          "(Ray's processes included)")
    return wall, cpu.total, n


def run_full(cfg, out: Path, stream) -> None:
    wall, cpu, n = _measured(cfg, out, stream)
    if not n:
        return
    n_full = len(cfg.scenarios) * len(cfg.algorithms) * cfg.runs
    estimate = n_full * cpu / n / WORKERS
    print(f"unloaded estimate for all {n_full} missions on {WORKERS} cores: {estimate:.0f} s "
          f"({estimate / 60:.1f} min); target <= {TARGET_S / 60:.0f} min: "
          f"{'met' if estimate <= TARGET_S else 'MISSED'}; measured wall at this load: "
          f"{wall * n_full / n / 60:.1f} min")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-tier", type=int, default=2,
                    help="instances per tier and kind (accelerating or not) in subset mode")
    ap.add_argument("--full", action="store_true", help="run the whole benchmark")
    ap.add_argument("--out", type=Path, help="the store (resumed like `run`); default "
                    "results/benchmark, or results/benchmark-subset-K")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    args = ap.parse_args()
    cfg = load_config(ROOT / "configs" / "benchmark.toml")
    stream = open(os.devnull, "w") if args.quiet else sys.stderr
    if args.full:
        run_full(cfg, args.out or ROOT / "results" / "benchmark", stream)
    else:
        out = args.out or ROOT / "results" / f"benchmark-subset-{args.per_tier}"
        run_subset(cfg, args.per_tier, out, stream)


if __name__ == "__main__":
    main()
