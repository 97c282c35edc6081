"""Our NSGA-II beside pymoo's at the same budget (issue 3, item 5; docs/optimizers.md section 7).

    .venv/bin/pip install -c constraints.txt pymoo==0.6.2   # the optional extra "peers"
    .venv/bin/python benchmarks/vs_pymoo.py [--seeds 10]

pymoo's ``NSGA2(pop_size=50)`` (binary tournament, SBX eta 15, polynomial mutation eta 20,
duplicate elimination) runs to ``('n_eval', 5000)``; ours runs 50 x 100 in ``clean`` mode
(exactly 5000 evaluations) and, for reference, in ``reference`` mode (5650).  Problems: ZDT1
with 2 and 30 variables, and the waypoint problem of scenario 5's first step, penalty-only
(pymoo sees ``n_ieq_constr=0`` and the penalised objectives, as our optimizers do).

Printed per problem and solver: evaluations, IGD+ and hypervolume (medians over the seeds,
IGD+ with its min-max), and the median solve time with pymoo's time divided by ours.  ZDT1 is
scored against its analytic front, HV normalised with ideal (0, 0) and nadir (1, 1).  The
waypoint problem has no known front: IGD+ is measured against the pooled front of both
solvers over all seeds, and HV after normalising with that pooled front's ideal and nadir,
reference point (1.1, 1.1) (docs/optimizers.md section 12, item 6).  Seeds come from
``SeedSequence(2026).spawn``; pymoo gets an integer drawn from the same child.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from analysis.metrics import igd_plus, normalized_hypervolume, preprocess_front, reference_front
from planner.optimizers import minimize
from planner.problem import first_step_problem
from planner.world import find_scenario
from planner.zdt import zdt1, zdt_front

try:
    import pymoo
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize as pymoo_minimize
except ImportError as e:  # pragma: no cover - the extra is optional
    raise SystemExit("pymoo is not installed: .venv/bin/pip install -c constraints.txt "
                     "pymoo==0.6.2") from e

POP, ITERATIONS = 50, 100
BUDGET = POP * ITERATIONS


class Wrapped(Problem):
    """Our (n, d) -> (n, 2) objective as a pymoo problem, plain dominance (no constraints)."""

    def __init__(self, fun, n_var: int, lower, upper):
        super().__init__(n_var=n_var, n_obj=2, n_ieq_constr=0, xl=lower, xu=upper)
        self.fun = fun

    def _evaluate(self, x, out, *args, **kwargs):
        F = self.fun(x)
        out["F"] = F[0] if isinstance(F, tuple) else F  # (phi, cv): the penalised phi only


def run_pymoo(fun, lower, upper, seed: int) -> tuple[np.ndarray, int, float]:
    problem = Wrapped(fun, len(lower), lower, upper)
    algorithm = NSGA2(pop_size=POP)
    t0 = time.perf_counter()
    res = pymoo_minimize(problem, algorithm, ("n_eval", BUDGET), seed=seed, verbose=False)
    return np.atleast_2d(res.F), int(res.algorithm.evaluator.n_eval), time.perf_counter() - t0


def run_ours(fun, lower, upper, ss: np.random.SeedSequence, variant: str
             ) -> tuple[np.ndarray, int, float]:
    rng = np.random.default_rng(ss)
    t0 = time.perf_counter()
    res = minimize("nsga2", fun, lower, upper, pop_size=POP, iterations=ITERATIONS, rng=rng,
                   variant=variant)
    return res.F, res.n_evals, time.perf_counter() - t0


SOLVERS = ("pymoo NSGA2", "ours clean", "ours reference")


def compare(title: str, fun, d: int, lower, upper, Z: np.ndarray | None, n_seeds: int) -> None:
    children = np.random.SeedSequence(2026).spawn(n_seeds)
    # warm-up: numba kernels, pymoo's imports and caches stay out of the timings
    run_pymoo(fun, lower, upper, 0)
    run_ours(fun, lower, upper, children[0], "clean")
    runs: dict[str, list] = {s: [] for s in SOLVERS}
    for ss in children:
        runs["pymoo NSGA2"].append(run_pymoo(fun, lower, upper, int(ss.generate_state(1)[0])))
        runs["ours clean"].append(run_ours(fun, lower, upper, ss, "clean"))
        runs["ours reference"].append(run_ours(fun, lower, upper, ss, "reference"))
    if Z is None:  # the pooled front of both solvers is the reference set
        pooled = reference_front(preprocess_front(F) for s in SOLVERS for F, _, _ in runs[s])
        Z, ideal, nadir = pooled.points, pooled.ideal, pooled.nadir
        scale = np.where(nadir > ideal, nadir - ideal, 1.0)
        Zn = (Z - ideal) / scale
        label = "vs pooled front, normalised"
    else:
        ideal, nadir = np.zeros(2), np.ones(2)
        scale = np.ones(2)
        Zn = Z
        label = "vs analytic front"
    t_pymoo = np.median([t for _, _, t in runs["pymoo NSGA2"]])
    print(f"\n{title} ({d} variables), {n_seeds} seeds; IGD+ {label}, "
          f"HV normalised, ref (1.1, 1.1)")
    print(f"  {'solver':<16}{'evals':>6}{'IGD+ median':>13}  {'(min-max)':<21}{'HV':>7}"
          f"{'time ms':>10}{'pymoo/this':>12}")
    for s in SOLVERS:
        scores = [igd_plus((F - ideal) / scale, Zn) for F, _, _ in runs[s]]
        hv = [normalized_hypervolume(F, ideal, nadir) for F, _, _ in runs[s]]
        evals = int(np.median([n for _, n, _ in runs[s]]))
        t = np.median([t for _, _, t in runs[s]])
        spread = f"({min(scores):.4g}-{max(scores):.4g})"
        print(f"  {s:<16}{evals:>6}{np.median(scores):>13.4g}  {spread:<21}"
              f"{np.median(hv):>7.4f}{t * 1e3:>10.1f}{t_pymoo / t:>11.1f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    print(f"pymoo {pymoo.__version__}, NSGA2(pop_size={POP}), termination ('n_eval', {BUDGET});"
          f" ours: nsga2 {POP} x {ITERATIONS}")
    Z = zdt_front("zdt1", 1000)
    for d in (2, 30):
        compare("ZDT1", zdt1, d, np.zeros(d), np.ones(d), Z, args.seeds)
    pb = first_step_problem(find_scenario("s5"))
    pb(np.full((2, 2), 0.5))  # compile the problem's kernel outside the timings
    compare("Waypoint problem, scenario s5 step 1, penalised objectives", pb, 2, pb.lower,
            pb.upper, None, args.seeds)


if __name__ == "__main__":
    main()
