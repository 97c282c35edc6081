"""IGD+ of every optimizer on ZDT1, ZDT2 and ZDT3 at the paper's budget (issue 3, item 4).

    .venv/bin/python benchmarks/validate_zdt.py [--seeds 10] [--pop 50] [--iterations 100]

For each problem (2 and 10 variables), algorithm and variant: the median of IGD+ over the seeds
and its spread (interquartile range and min-max), measured on the native output (archive,
repository or NSGA-II's F1) against a 1000-point sample of the analytic front
(docs/analysis.md section 1.4).  The library's random search (``random``, the registry's
baseline: N T uniform points, their non-dominated set) is the floor rows: an optimizer that does
not beat it has not optimised.  Seeds come from ``SeedSequence([problem, d, seed])`` so every
algorithm sees the same seeds.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from analysis.metrics import igd_plus
from planner.optimizers import REGISTRY, VARIANTS, minimize
from planner.zdt import ZDT, ZDT_NAMES, zdt_front


def seed_rng(problem: str, d: int, seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([ZDT_NAMES.index(problem), d, seed]))


def summarise(values: list[float]) -> str:
    v = np.asarray(values)
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return f"{med:9.4f}  [{q1:.4f}, {q3:.4f}]  ({v.min():.4f}-{v.max():.4f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--pop", type=int, default=50)
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 10])
    args = ap.parse_args()
    names = list(REGISTRY)
    print(f"IGD+ on ZDT at {args.pop} x {args.iterations}, {args.seeds} seeds: "
          "median  [IQR]  (min-max); evals = median evaluations per run")
    print(f"algorithms: {', '.join(names)}; reference front: 1000 points")
    t0 = time.perf_counter()
    for problem in ZDT_NAMES:
        fun = ZDT[problem]
        Z = zdt_front(problem, 1000)
        for d in args.dims:
            lower, upper = np.zeros(d), np.ones(d)
            print(f"\n{problem.upper()}, {d} variables")
            print(f"  {'algorithm':<10}{'variant':<11}{'median':>9}  {'[IQR]':<18}  "
                  f"{'(min-max)':<15}{'evals':>7}{'size':>6}")
            for name in names:
                for variant in VARIANTS:
                    scores, evals, sizes = [], [], []
                    for seed in range(args.seeds):
                        res = minimize(name, fun, lower, upper, pop_size=args.pop,
                                       iterations=args.iterations,
                                       rng=seed_rng(problem, d, seed), variant=variant)
                        scores.append(igd_plus(res.F, Z))
                        evals.append(res.n_evals)
                        sizes.append(len(res.F))
                    print(f"  {name:<10}{variant:<11}{summarise(scores)}"
                          f"{int(np.median(evals)):>7}{int(np.median(sizes)):>6}")
    print(f"\n{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
