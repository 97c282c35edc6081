"""Waypoint solves and mission planning: CPU and wall time per algorithm and variant.

    .venv/bin/python benchmarks/bench_waypoint.py [--repeats 15] [--missions 2]

Prints, for both variants of every algorithm, the median CPU time (``process_time``) and wall
time of one solve of scenario 5's first waypoint at 50 x 100, its evaluations and archive, and
the same run on a zero-cost objective (the algorithm's own cost); then the planning of paper
missions (``--missions`` runs of every scenario x algorithm, in one process, warm): CPU ms per
mission by algorithm and over all.  Targets (issue 27; issue 15's were 2 and 40 ms): every
algorithm <= 1 ms a solve and planning <= 20 ms per paper mission, both medians of CPU time.
Wall time is printed beside it with the load average: on a shared machine it includes other
processes' turns.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

from pipeline.warm import fresh_cache
from planner.optimizers import REGISTRY, VARIANTS, minimize
from planner.problem import first_step_problem
from planner.world import find_scenario

ROOT = Path(__file__).resolve().parent.parent
SOLVE_TARGET_MS = 1.0
MISSION_TARGET_MS = 20.0


def zero_cost(U: np.ndarray) -> np.ndarray:
    """A free two-objective function (ZDT1-like on two variables)."""
    U = np.clip(U, 0.0, 1.0)  # NSGA-II reference mutants may leave the box
    g = 1.0 + 9.0 * U[:, 1]
    return np.column_stack([U[:, 0], g * (1.0 - np.sqrt(U[:, 0] / g))])


def time_runs(name: str, fun, repeats: int, variant: str) -> tuple[list, list, object]:
    """CPU and wall seconds of ``repeats`` solves with seeds (2026, r)."""
    cpu, wall, res = [], [], None
    for r in range(repeats):
        rng = np.random.default_rng(np.random.SeedSequence([2026, r]))
        c0, w0 = time.process_time(), time.perf_counter()
        res = minimize(name, fun, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                       rng=rng, variant=variant)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return cpu, wall, res


def ms(seconds: list[float]) -> float:
    return 1e3 * statistics.median(seconds)


def bench_solves(repeats: int) -> None:
    pb = first_step_problem(find_scenario("s5"))
    pb(np.full((2, 2), 0.5))  # compile the kernel outside the timing
    print(f"waypoint solve, scenario s5 step 1, 50 x 100, median of {repeats}; CPU and wall "
          f"ms; load average {os.getloadavg()[0]:.1f} (target <= {SOLVE_TARGET_MS:.0f} ms CPU)")
    print(f"{'algorithm':<10}{'variant':<11}{'CPU ms':>8}{'wall ms':>9}{'evals':>7}"
          f"{'archive':>9}{'zero-cost CPU ms':>18}  target")
    for variant in VARIANTS:
        for name in REGISTRY:
            minimize(name, pb, pb.lower, pb.upper, pop_size=50, iterations=5,
                     rng=np.random.default_rng(0), variant=variant)  # warm up
            cpu, wall, res = time_runs(name, pb, repeats, variant)
            cpu0, _, _ = time_runs(name, zero_cost, max(3, repeats // 3), variant)
            met = "met" if ms(cpu) <= SOLVE_TARGET_MS else "MISSED"
            print(f"{name:<10}{variant:<11}{ms(cpu):>8.2f}{ms(wall):>9.2f}{res.n_evals:>7}"
                  f"{len(res.X):>9}{ms(cpu0):>18.2f}  {met}")


def bench_missions(runs: int) -> None:
    from pipeline.config import load_config
    from pipeline.tasks import mission_specs, plan_for

    cfg = load_config(ROOT / "configs" / "paper.toml")
    specs = [s for s in mission_specs(cfg) if s.run < runs]
    for algorithm in cfg.algorithms:  # warm up
        plan_for(next(s for s in specs if s.algorithm == algorithm))
    cpu: dict[str, list[float]] = {a: [] for a in cfg.algorithms}
    wall: dict[str, list[float]] = {a: [] for a in cfg.algorithms}
    for spec in specs:
        c0, w0 = time.process_time(), time.perf_counter()
        plan_for(spec)
        cpu[spec.algorithm].append(time.process_time() - c0)
        wall[spec.algorithm].append(time.perf_counter() - w0)
    print(f"\nplanning per paper mission: {len(specs)} missions ({runs} run(s) of every "
          f"scenario x algorithm), one process, warm; median CPU and wall ms; load average "
          f"{os.getloadavg()[0]:.1f} (target <= {MISSION_TARGET_MS:.0f} ms CPU)")
    print(f"{'algorithm':<10}{'CPU ms':>8}{'wall ms':>9}{'per solve':>11}")
    for a in cfg.algorithms:
        print(f"{a:<10}{ms(cpu[a]):>8.1f}{ms(wall[a]):>9.1f}{ms(cpu[a]) / 19:>11.2f}")
    every = [t for ts in cpu.values() for t in ts]
    every_wall = [t for ts in wall.values() for t in ts]
    met = "met" if ms(every) <= MISSION_TARGET_MS else "MISSED"
    print(f"{'all':<10}{ms(every):>8.1f}{ms(every_wall):>9.1f}{ms(every) / 19:>11.2f}  {met}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--missions", type=int, default=2, help="runs of each scenario x algorithm")
    args = ap.parse_args()
    fresh_cache()  # never time stale kernels (pipeline.warm)
    bench_solves(args.repeats)
    if args.missions > 0:
        bench_missions(args.missions)


if __name__ == "__main__":
    main()
