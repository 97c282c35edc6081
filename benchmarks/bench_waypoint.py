"""Median solve time of one waypoint (pop 50 x 100 iterations, scenario 5's first step).

    .venv/bin/python benchmarks/bench_waypoint.py [--repeats 15] [--variant reference]

Prints one row per algorithm: median and best wall time, evaluations, archive size,
and the time of the same run on a zero-cost objective (the algorithm's own overhead).
Run it on an otherwise idle machine; it uses one core.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from planner.optimizers import REGISTRY, minimize
from planner.problem import WaypointProblem
from planner.world import find_scenario

TARGET_MS = 15.0


def first_step_problem(sid: str = "s5") -> WaypointProblem:
    sc = find_scenario(sid)
    x = sc.waypoint_x()
    return WaypointProblem(sc, sc.start_km, sc.initial_heading(), float(x[1]), 0.0)


def zero_cost(U: np.ndarray) -> np.ndarray:
    """A free two-objective function (ZDT1-like on two variables)."""
    U = np.clip(U, 0.0, 1.0)  # NSGA-II reference mutants may leave the box
    g = 1.0 + 9.0 * U[:, 1]
    return np.column_stack([U[:, 0], g * (1.0 - np.sqrt(U[:, 0] / g))])


def time_runs(name: str, fun, lower, upper, repeats: int, variant: str) -> tuple[list, object]:
    times, res = [], None
    for r in range(repeats):
        rng = np.random.default_rng(np.random.SeedSequence([2026, r]))
        t0 = time.perf_counter()
        res = minimize(name, fun, lower, upper, pop_size=50, iterations=100, rng=rng,
                       variant=variant)
        times.append(time.perf_counter() - t0)
    return times, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--variant", default="reference", choices=["reference", "clean"])
    args = ap.parse_args()
    pb = first_step_problem()
    pb(np.full((2, 2), 0.5))  # compile the kernel outside the timing
    print(f"waypoint solve, scenario s5 step 1, 50 x 100, variant {args.variant}, "
          f"median of {args.repeats} (target <= {TARGET_MS:.0f} ms)")
    print(f"{'algorithm':<10}{'median ms':>11}{'best ms':>9}{'evals':>7}{'archive':>9}"
          f"{'zero-cost ms':>14}  target")
    for name in REGISTRY:
        minimize(name, pb, pb.lower, pb.upper, pop_size=50, iterations=5,
                 rng=np.random.default_rng(0), variant=args.variant)  # warm up
        t, res = time_runs(name, pb, pb.lower, pb.upper, args.repeats, args.variant)
        t0, _ = time_runs(name, zero_cost, np.zeros(2), np.ones(2), max(3, args.repeats // 3),
                          args.variant)
        med = 1e3 * float(np.median(t))
        print(f"{name:<10}{med:>11.2f}{1e3 * min(t):>9.2f}{res.n_evals:>7}{len(res.X):>9}"
              f"{1e3 * float(np.median(t0)):>14.2f}  {'met' if med <= TARGET_MS else 'MISSED'}")


if __name__ == "__main__":
    main()
