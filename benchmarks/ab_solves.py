"""Waypoint and zero-cost solves of two checkouts, before against after, in one run.

    .venv/bin/python benchmarks/ab_solves.py BEFORE AFTER [--rounds 6] [--repeats 12]

BEFORE and AFTER are checkouts of this repository, each with its own ``.venv`` (``make
install``) and kernel cache (``build/numba-cache``): for example a worktree of the commit
before a change and this one.  The rounds alternate the two, each round one process per
checkout that times every algorithm and variant on scenario 5's first waypoint at 50 x 100 (the
compiled path every mission takes) and on a zero-cost Python objective (the algorithm's own
cost: the driver, its kernels and the crossings between Python and numba).  The figure per
checkout is the minimum over rounds of the minimum CPU time (``process_time``) of ``repeats``
solves: on a shared machine whose speed drifts over minutes (docs/performance.md), the fastest
of many alternated runs is the figure other processes disturbed least.  Both checkouts run the
same measuring code (this file, in child mode), which uses only the API every commit since the
ask/tell split's predecessor has: ``minimize``, ``WaypointProblem``, ``find_scenario``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
       "PYTHONHASHSEED": "0"}
TOLERANCE = 1.05  # issue 25: each algorithm within 5 % or faster


def measure(repeats: int) -> None:
    """Child mode, run in a checkout's folder with its interpreter: one line per solve kind,
    ``kind algorithm/variant min_ms``."""
    import numpy as np

    from planner.optimizers import REGISTRY, VARIANTS, minimize
    from planner.problem import WaypointProblem
    from planner.world import find_scenario

    def zero_cost(U):
        U = np.clip(U, 0.0, 1.0)  # NSGA-II's reference mutants may leave the box
        g = 1.0 + 9.0 * U[:, 1]
        return np.column_stack([U[:, 0], g * (1.0 - np.sqrt(U[:, 0] / g))])

    sc = find_scenario("s5")
    pb = WaypointProblem(sc, sc.start_km, sc.initial_heading(), float(sc.waypoint_x()[1]), 0.0)
    kinds = (("waypoint", pb, pb.lower, pb.upper),
             ("zero-cost", zero_cost, np.zeros(2), np.ones(2)))
    for variant in VARIANTS:
        for name in REGISTRY:
            for kind, fun, lower, upper in kinds:
                best = float("inf")
                for r in range(repeats + 1):  # the first compiles or loads, untimed
                    rng = np.random.default_rng(np.random.SeedSequence([2026, r]))
                    c0 = time.process_time()
                    minimize(name, fun, lower, upper, pop_size=50, iterations=100, rng=rng,
                             variant=variant)
                    if r:
                        best = min(best, time.process_time() - c0)
                print(f"{kind} {name}/{variant} {1e3 * best:.4f}", flush=True)


def run_checkout(root: Path, repeats: int) -> dict[tuple[str, str], float]:
    python = root / ".venv" / "bin" / "python"
    env = {**os.environ, **ENV, "NUMBA_CACHE_DIR": str(root / "build" / "numba-cache"),
           "PYTHONPATH": str(root)}
    out = subprocess.run([str(python), str(Path(__file__).resolve()), "--child",
                          "--repeats", str(repeats)], cwd=root, env=env, check=True,
                         capture_output=True, text=True).stdout
    times = {}
    for line in out.splitlines():
        kind, which, value = line.split()
        times[(kind, which)] = float(value)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", nargs="?", type=Path)
    ap.add_argument("after", nargs="?", type=Path)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=12)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        measure(args.repeats)
        return
    if args.before is None or args.after is None:
        ap.error("give two checkouts: BEFORE AFTER")
    for root in (args.before, args.after):
        if not (root / ".venv" / "bin" / "python").is_file():
            sys.exit(f"{root}: no .venv/bin/python (run make install there)")
    best: dict[str, dict] = {"before": {}, "after": {}}
    for r in range(args.rounds):
        for label, root in (("before", args.before), ("after", args.after)):
            for key, value in run_checkout(root, args.repeats).items():
                best[label][key] = min(value, best[label].get(key, float("inf")))
        print(f"round {r + 1} of {args.rounds} done, load average {os.getloadavg()[0]:.1f}",
              file=sys.stderr, flush=True)
    print(f"min over {args.rounds} alternated rounds of the min of {args.repeats} solves, CPU ms;"
          f" before {args.before}, after {args.after}")
    print(f"{'solve':<11}{'algorithm':<18}{'before':>9}{'after':>9}{'ratio':>7}  within 5 %")
    for kind in ("waypoint", "zero-cost"):
        for key in (k for k in best["before"] if k[0] == kind):
            b, a = best["before"][key], best["after"].get(key, float("nan"))
            ok = "yes" if a <= TOLERANCE * b else "NO"
            print(f"{kind:<11}{key[1]:<18}{b:9.3f}{a:9.3f}{a / b:7.2f}  {ok}")


if __name__ == "__main__":
    main()
