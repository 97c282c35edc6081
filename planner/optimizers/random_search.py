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

import numpy as np
from numba import njit

from configmodel import param
from planner.optimizers import compiled
from planner.optimizers.archive import nondominated_mask
from planner.optimizers.archive.dominance import DUPLICATES, ConstraintParams, merge
from planner.optimizers.driver import Algorithm, Run

RULES = ("first", "keep")  # "drop" (Mirjalili's bug) is no rule for a baseline
NO_TOLERANCE = -1.0  # merge's tolerance rule off: only exact copies are duplicates


@dataclass(frozen=True)
class RandomParams(ConstraintParams):
    duplicates: str = param("first", choices=RULES,
                            doc="identical objective vectors in the output: the earliest "
                            "evaluated copy stays, or every copy")


PRESETS = {"reference": RandomParams(), "clean": RandomParams(constraint_domination=True)}


def archive_mask(F: np.ndarray, cv: np.ndarray | None, duplicates: str) -> np.ndarray:
    """Rows of F no other row dominates, under ``duplicates``; with violations ``cv``, under
    constraint domination (less violation wins, equal violation falls back to Pareto)."""
    return nondominated_mask(F, duplicates, cv)


@njit(cache=True)
def _compiled_steps(X, XA, FA, CA, order, rng, t0, t1, T, args, violation, cap, lower, upper,
                    dup_mode):
    """:func:`step` for t = t0..t1 against the waypoint kernel (planner.optimizers.compiled),
    the same merge and draws: the state after them, the evaluations spent, and whether an
    evaluation was refused (then X is the batch it refused)."""
    spent = 0
    for t in range(t0, t1 + 1):
        F, cv, ok = compiled.evaluate(X, args, violation, spent, cap)
        if not ok:
            return X, XA, FA, CA, order, spent, True
        spent += X.shape[0]
        XA, FA, CA, order = merge(XA, FA, CA, X, F, cv, dup_mode, NO_TOLERANCE, order)
        if t < T:  # the same draw layout as the driver's initial population
            X = lower + rng.random((X.shape[0], X.shape[1])) * (upper - lower)
    return X, XA, FA, CA, order, spent, False


@dataclass(slots=True)
class State:
    X: np.ndarray  # the batch about to be evaluated
    XA: np.ndarray  # the archive: non-dominated among everything evaluated so far
    FA: np.ndarray | None  # its objectives (None before the first batch)
    CA: np.ndarray  # its violations (0 unless constraint domination is on)
    order: np.ndarray  # its members in f1 order (merge)


def start(run: Run, X0: np.ndarray) -> State:
    return State(X0, np.empty((0, X0.shape[1])), None, np.empty(0), np.empty(0, dtype=np.int64))


def step(run: Run, state: State, t: int) -> None:
    """Evaluate batch t, merge it into the archive, draw batch t + 1 (none after the last)."""
    F, cv = run.evaluate(state.X)
    FA = np.empty((0, F.shape[1])) if state.FA is None else state.FA
    state.XA, state.FA, state.CA, state.order = merge(
        state.XA, FA, state.CA, state.X, F, cv, DUPLICATES.index(run.params.duplicates),
        NO_TOLERANCE, state.order)
    if t < run.iterations:  # the same draw layout as the driver's initial population
        state.X = run.lower + run.rng.random((run.pop_size, len(run.lower))) * (
            run.upper - run.lower)


def compiled_steps(run: Run, state: State, t0: int, t1: int, args: tuple):
    """:func:`step` for t = t0..t1 in one compiled call (planner.optimizers.compiled)."""
    FA = np.empty((0, compiled.M)) if state.FA is None else state.FA
    ev = run.evaluate
    state.X, state.XA, FA, state.CA, state.order, spent, refused = _compiled_steps(
        state.X, state.XA, FA, state.CA, state.order, run.rng, t0, t1, run.iterations, args,
        ev.violation, ev.cap - ev.n_evals, run.lower, run.upper,
        DUPLICATES.index(run.params.duplicates))
    state.FA = FA if spent else state.FA
    return spent, state.X if refused else None


def output(run: Run, state: State) -> tuple[np.ndarray, np.ndarray]:
    return state.XA, state.FA


ALGORITHM = Algorithm("random", RandomParams, PRESETS, start, step, output,
                      compiled=compiled_steps)
