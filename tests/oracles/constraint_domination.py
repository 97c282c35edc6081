"""Constraint domination (Deb 2000) by its definition, in plain Python, pair by pair: the oracle
of the clean variants' archives and sorting (docs/optimizers.md section 2.5).

Each point has objectives ``f`` (minimised) and a total violation ``cv >= 0``, 0 meaning
feasible.  Deb's three cases, written out rather than as the kernels' lexicographic test:

1. a feasible point beats an infeasible one;
2. of two infeasible points the one with the smaller violation wins, and equal violations
   fall back to Pareto dominance (the tie-break the optimizers adopt, as pymoo does);
3. two feasible points compare by Pareto dominance.
"""

from __future__ import annotations

import numpy as np


def pareto_dominates(a, b) -> bool:
    return all(x <= y for x, y in zip(a, b, strict=True)) and any(
        x < y for x, y in zip(a, b, strict=True))


def constraint_dominates(a, ca: float, b, cb: float) -> bool:
    a_feasible, b_feasible = ca == 0.0, cb == 0.0
    if a_feasible and not b_feasible:
        return True
    if b_feasible and not a_feasible:
        return False
    if not a_feasible and ca != cb:
        return ca < cb
    return pareto_dominates(a, b)


def nondominated(F, cv, duplicates: str = "keep") -> np.ndarray:
    """Rows no other row constraint-dominates; among identical rows (same f and cv) the
    duplicate rule keeps every copy, the first, or none (docs/optimizers.md section 2.1)."""
    n = len(F)
    out = []
    for i in range(n):
        if any(constraint_dominates(F[j], cv[j], F[i], cv[i]) for j in range(n) if j != i):
            out.append(False)
            continue
        same = [j for j in range(n) if cv[j] == cv[i] and list(F[j]) == list(F[i])]
        out.append(duplicates == "keep" or (duplicates == "first" and same[0] == i)
                   or (duplicates == "drop" and len(same) == 1))
    return np.array(out, dtype=bool)


def ranks(F, cv) -> np.ndarray:
    """Non-domination rank under constraint domination (1: the first front), by peeling off
    the non-dominated rows of what is left, again and again."""
    rank = np.zeros(len(F), dtype=np.int64)
    left = list(range(len(F)))
    r = 0
    while left:
        r += 1
        front = [i for i in left if not any(
            constraint_dominates(F[j], cv[j], F[i], cv[i]) for j in left if j != i)]
        for i in front:
            rank[i] = r
        left = [i for i in left if i not in front]
    return rank
