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
Eq. 15, in both.  The clean preset sets ``constraint_domination``: when the objective also
reports each point's total violation (the (F, cv) protocol of issue 11's constraint
domination), the archive keeps the non-dominated rows among the least violating ones, Deb's
rule; an objective that reports no violation (main's today) makes every point equally
feasible, and both variants are the same run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from configmodel import Validated, param
from planner.optimizers.archive import nondominated_mask
from planner.optimizers.driver import Algorithm, Run

RULES = ("first", "keep")  # "drop" (Mirjalili's bug) is no rule for a baseline


@dataclass(frozen=True)
class RandomParams(Validated):
    duplicates: str = param("first", choices=RULES,
                            doc="identical objective vectors in the output: the earliest "
                            "evaluated copy stays, or every copy")
    # variant behaviour, set by the presets only: Deb's rule when the objective reports a
    # violation (docs/optimizers.md section 14)
    constraint_domination: bool = False


PRESETS = {"reference": RandomParams(), "clean": RandomParams(constraint_domination=True)}


def archive_mask(F: np.ndarray, cv: np.ndarray | None, duplicates: str) -> np.ndarray:
    """Rows of F no other row dominates, under ``duplicates``; with violations ``cv``, among
    the rows of the least violation only (constraint domination: less violation wins, equal
    violation falls back to Pareto dominance)."""
    if cv is None:
        return nondominated_mask(F, duplicates)
    least = cv == cv.min()
    mask = np.zeros(len(F), dtype=bool)
    mask[np.flatnonzero(least)[nondominated_mask(F[least], duplicates)]] = True
    return mask


def _answer(out) -> tuple[np.ndarray, np.ndarray | None]:
    """``run.evaluate``'s answer as (F, cv): an array (the penalised objectives alone), or
    the pair a constraint-aware evaluator returns."""
    if isinstance(out, tuple):
        return out[0], np.asarray(out[1], dtype=np.float64)
    return out, None


@dataclass(slots=True)
class State:
    X: np.ndarray  # the batch about to be evaluated
    XA: np.ndarray  # the archive: non-dominated among everything evaluated so far
    FA: np.ndarray | None  # its objectives (None before the first batch)
    CA: np.ndarray | None  # its violations (None unless the rule uses them)


def start(run: Run, X0: np.ndarray) -> State:
    return State(X0, np.empty((0, X0.shape[1])), None, None)


def step(run: Run, state: State, t: int) -> None:
    """Evaluate batch t, merge it into the archive, draw batch t + 1 (none after the last)."""
    p = run.params
    F, cv = _answer(run.evaluate(state.X))
    use_cv = p.constraint_domination and cv is not None
    if state.FA is None:
        XA, FA, CA = state.X, F, (cv if use_cv else None)
    else:
        XA = np.concatenate((state.XA, state.X))
        FA = np.concatenate((state.FA, F))
        CA = np.concatenate((state.CA, cv)) if use_cv else None
    keep = archive_mask(FA, CA, p.duplicates)
    state.XA, state.FA = XA[keep], FA[keep]
    state.CA = CA[keep] if CA is not None else None
    if t < run.iterations:  # the same draw layout as the driver's initial population
        state.X = run.lower + run.rng.random((run.pop_size, len(run.lower))) * (
            run.upper - run.lower)


def output(run: Run, state: State) -> tuple[np.ndarray, np.ndarray]:
    return state.XA, state.FA


ALGORITHM = Algorithm("random", RandomParams, PRESETS, start, step, output)
