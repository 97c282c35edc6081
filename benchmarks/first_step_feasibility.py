"""How often a first-step archive holds a feasible member, per algorithm and variant.

    .venv/bin/python benchmarks/first_step_feasibility.py [--scenarios s5] [--runs 10]
        [--variants reference clean] [--seed 20260101]

Each run is the first planning step of a mission (planner.problem.first_step_problem)
at 50 x 100 with that mission's own generator (pipeline.seeds, study seed ``--seed``), so the
counts are the ones a study's ``steps.front_feasible`` at step 1 would give.  Beside each count,
how many runs evaluated at least one feasible point: constraint domination (the clean variants,
docs/optimizers.md section 2.5) promises a feasible archive in every such run.
"""

from __future__ import annotations

import argparse

import numpy as np

from pipeline.seeds import mission_entropy, step_rng
from planner.optimizers import REGISTRY, minimize
from planner.problem import first_step_problem
from planner.world import find_scenario


class Recording:
    """The problem as the optimizer sees it, noting whether any evaluated point was feasible."""

    def __init__(self, problem):
        self.problem = problem
        self.saw_feasible = False

    def __call__(self, U):
        self.saw_feasible |= bool(self.problem.evaluate(U).feasible.any())
        return self.problem(U)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["s5"])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--variants", nargs="+", default=["reference", "clean"])
    ap.add_argument("--seed", type=int, default=20260101)
    args = ap.parse_args()
    print(f"{'scenario':8} {'variant':9} {'algorithm':9} feasible archive / evaluated a "
          f"feasible point / runs")
    for sid in args.scenarios:
        problem = first_step_problem(find_scenario(sid))
        for variant in args.variants:
            for name in REGISTRY:
                feasible = saw = 0
                for r in range(1, args.runs + 1):
                    rng = step_rng(mission_entropy(args.seed, sid, name, r), 1)
                    fun = Recording(problem)
                    res = minimize(name, fun, problem.lower, problem.upper, pop_size=50,
                                   iterations=100, rng=rng, variant=variant)
                    feasible += bool(np.any(problem.evaluate(res.X).feasible))
                    saw += fun.saw_feasible
                print(f"{sid:8} {variant:9} {name:9} {feasible:2d} / {saw:2d} / {args.runs}")


if __name__ == "__main__":
    main()
