"""``random``: uniform random search, the no-skill floor of every comparison
(docs/optimizers.md section 14).

The run draws T batches of N uniform points in the box (the driver's initial population is the
first) and evaluates each once: exactly N T evaluations in both variants, the clean budget of
the five optimizers.  Its output is the non-dominated set of *everything* it evaluated, kept
incrementally: after every batch the archive is the non-dominated rows of ``[archive; batch]``,
archive rows first.  Dominance is transitive, so this equals the non-dominated set of all N T
points at once, in evaluation order (tests/test_random_search.py checks it against a brute
force).  The archive is unbounded: a random search has no use for a crowding rule, and with
two objectives its front stays small (tens of points at 50 x 100).

Duplicates (identical objective vectors): the earliest evaluated copy stays (``"first"``, the
rule MOMVO and MSSA use; ``"keep"`` on request), so the output holds no repeated vector.

Variants (:data:`PRESETS`): the objective an optimizer sees is the penalised (phi1, phi2) of
Eq. 15, in both.  The clean preset sets ``constraint_domination`` (docs/optimizers.md section
2.5): the archive keeps the non-dominated rows among the least violating ones, Deb's rule, by
the shared archive merge (planner.optimizers.archive.dominance.merge); off, every violation is
0 and the merge is plain Pareto dominance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from configmodel import param
from planner.optimizers import compiled
from planner.optimizers.archive import dominance
from planner.optimizers.archive.dominance import DUPLICATES, Archive, ConstraintParams
from planner.optimizers.driver import Algorithm, Run

RULES = ("first", "keep")  # "drop" (Mirjalili's bug) is no rule for a baseline
NO_TOLERANCE = -1.0  # merge's tolerance rule off: only exact copies are duplicates


@dataclass(frozen=True)
class RandomParams(ConstraintParams):
    duplicates: str = param("first", choices=RULES,
                            doc="identical objective vectors in the output: the earliest "
                            "evaluated copy stays, or every copy")


PRESETS = {"reference": RandomParams(), "clean": RandomParams(constraint_domination=True)}


class State(NamedTuple):
    A: Archive  # non-dominated among everything evaluated so far
    lower: np.ndarray  # the box
    upper: np.ndarray
    T: int  # batches in all
    dup_mode: int  # the duplicate rule's code (DUPLICATES)


def start(run: Run, X0: np.ndarray) -> tuple[State, np.ndarray]:
    return State(dominance.empty(X0.shape[1]), run.lower, run.upper, run.iterations,
                 DUPLICATES.index(run.params.duplicates)), X0


@njit(cache=True)
def solve(state, X, t0, t1, rng, args, violation, cap):  # the driver's loop, compiled
    return compiled.loop(tell, ask, state, X, t0, t1, rng, args, violation, cap)


@njit(cache=True, inline="always")
def tell(s, t, X, F, C):
    """Batch t merged into the archive; batch t + 1 draws N D uniforms (none after the last)."""
    A = dominance.merge(s.A, X, F, C, s.dup_mode, NO_TOLERANCE)
    return State(A, s.lower, s.upper, s.T, s.dup_mode), X.size if t < s.T else 0, 0


@njit(cache=True, inline="always")
def ask(s, t, u, z):
    """Batch t + 1: the same draw layout as the driver's initial population."""
    D = s.lower.shape[0]
    return s, s.lower + u.reshape((u.shape[0] // D, D)) * (s.upper - s.lower)


ALGORITHM = Algorithm("random", "random search", RandomParams, PRESETS, start, tell, ask, solve)
