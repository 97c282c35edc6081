"""MSSA: the multi-objective salp swarm algorithm (docs/optimizers.md section 4).

A salp chain moves towards one food source per iteration.  The first half of the chain are
leaders: each component jumps to ``food +/- c1 * ((ub - lb) c2 + lb)`` (the SSA code's N/2
leaders and 0.5 threshold, not the paper's single leader, section 10.6).  The others are
followers: each moves to the midpoint of itself and the salp in front of it, which has already
moved (Gauss-Seidel along the chain).  The archive is Mirjalili's (section 2.2): niche counts
pick the food (roulette on ``1 / count``) and delete members when it overflows (roulette on
``count``, Eq. 19).

Variants (section 1 conventions, :data:`PRESETS`):

* ``"reference"``: the MSSA v1.0 loop with its [quirk]s - the lb-offset leader step, counts
  computed once before an overflow deletion and not refreshed, a zero count (a one-member
  archive) giving an infinite food weight that the Mirjalili wheel resolves to member 1.
* ``"clean"``: counts lifted to at least 1 and refreshed after every deletion (2.2); the archive
  compares by constraint domination (2.5).

Both variants fix the [bug] of 2.1: identical objective vectors keep their first copy
(``duplicates="first"``; ``"drop"`` restores the wholesale drop for bug-compatibility only).
Both spend exactly ``pop_size * iterations`` evaluations (section 8); the last move is never
evaluated.

The archive update (``tell``), then the counts, the deletions, the food and the chain move
(``ask``) run in numba kernels; every random number comes from the caller's ``rng``, one batch per
iteration (sections 12.1 and 13), drawn in numpy by the driver's Python loop and in numba by the
compiled one: the same stream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from configmodel import param
from planner import fpmath
from planner.optimizers import compiled
from planner.optimizers.archive import DUPLICATES, dominance, niche
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, Archive
from planner.optimizers.archive.niche import NicheParams
from planner.optimizers.driver import Algorithm, Run, schedule


@dataclass(frozen=True)
class MssaParams(NicheParams):
    # Table 2 calls MSSA "parameter-free"; these are the values the paper leaves out (section 9).
    c1_scale: float = param(2.0, range=(0.0, 100.0),
                            doc="c1(t) = c1_scale exp(-(c1_decay t / T)^2), Eq. 3.2 of the SSA "
                            "paper")
    c1_decay: float = param(4.0, range=(0.0, 100.0), doc="see c1_scale")
    leader_share: float = param(0.5, range=(0.0, 1.0),
                                doc="salps i <= share N lead (the code's N/2; at least one)")
    step_form: str = param("canonical", choices=("canonical", "range"),
                           doc="leader step: c1 ((ub - lb) c2 + lb) as the code has it [quirk], "
                           "or c1 (ub - lb) c2")


PRESETS = {"reference": MssaParams(),
           "clean": MssaParams(refresh_counts=True, constraint_domination=True)}


def c1_schedule(t: int, T: int, scale: float = 2.0, decay: float = 4.0) -> float:
    """Leader step coefficient ``c1(t) = 2 exp(-(4t/T)^2)`` (section 4; t is 1-based)."""
    x = decay * t / T
    return scale * fpmath.exp(-(x * x))  # (libm's exp is per CPU)


def n_leaders(pop_size: int, share: float = 0.5) -> int:
    """Salps ``i <= share * N`` (1-based) are leaders: 25 of 50; at least one heads the chain."""
    return max(1, min(pop_size, int(math.floor(share * pop_size))))


@njit(cache=True)
def move_chain(X, food, c1, c2, c3, lower, upper, n_lead, canonical):
    """The salp chain move of section 4 step 4, salp by salp, each clamped at once.

    Leaders (rows < ``n_lead``): ``food_j +/- c1 ((ub_j - lb_j) c2 + lb_j)``, plus when
    ``c3 < 0.5``.  Followers: midpoint of the old self and the already moved salp in front.
    """
    N, D = X.shape
    Xn = np.empty((N, D))
    for i in range(N):
        for j in range(D):
            if i < n_lead:
                span = (upper[j] - lower[j]) * c2[i, j]
                step = c1 * (span + lower[j]) if canonical else c1 * span
                x = food[j] + step if c3[i, j] < 0.5 else food[j] - step
            else:
                x = (X[i, j] + Xn[i - 1, j]) / 2.0
            Xn[i, j] = min(max(x, lower[j]), upper[j])
    return Xn


class State(NamedTuple):
    X: np.ndarray  # the salp chain as last evaluated
    A: Archive
    c1: np.ndarray  # c1(t) for t = 1..T
    n_spins: int  # uniforms per iteration
    fixed: tuple  # the run's lower, upper, capacity, divisor, duplicate rule, refresh,
    #               canonical step, leaders


def start(run: Run, X: np.ndarray) -> tuple[State, np.ndarray]:
    p = run.params
    N, D = run.pop_size, len(run.lower)
    n_lead = n_leaders(N, p.leader_share)
    # spins: N deletions at most (archive <= capacity before the merge), the food, c2, c3
    n_spins = N + 1 + 2 * n_lead * D
    fixed = (run.lower, run.upper, p.archive_size, p.niche_divisor,
             DUPLICATES.index(p.duplicates), p.refresh_counts, p.step_form == "canonical",
             n_lead)
    T = run.iterations
    c1 = schedule(c1_schedule, T, p.c1_scale, p.c1_decay)
    return State(X, dominance.empty(D), c1, n_spins, fixed), X


@njit(cache=True)
def solve(state, X, t0, t1, rng, args, violation, cap):  # the driver's loop, compiled
    return compiled.loop(tell, ask, state, X, t0, t1, rng, args, violation, cap)


@njit(cache=True, inline="always")
def tell(s, t, X, F, C):
    """Iteration t's evaluation (section 4 step 2): the archive; the iteration then draws one
    batch of uniforms."""
    A = dominance.merge(s.A, X, F, C, s.fixed[4], KEEP_EVERY_COPY)
    return State(X, A, s.c1, s.n_spins, s.fixed), s.n_spins, 0


@njit(cache=True, inline="always")
def ask(s, t, u, z):
    """Iteration t's deletions on overflow, food and chain move (steps 2-4): the chain of
    iteration t + 1 (the last iteration's goes unevaluated, as in the reference loop)."""
    lower, upper, capacity, divisor, _, refresh, canonical, n_lead = s.fixed
    N, D = s.X.shape
    A = s.A
    if A.F.shape[0] > capacity:
        A = niche.shrink(A, A.F.shape[0] - capacity, u[:N], divisor, refresh)
    food = niche.leader(A.F, divisor, refresh, u[N], A.order)
    m = n_lead * D
    c2 = u[N + 1:N + 1 + m].reshape((n_lead, D))
    c3 = u[N + 1 + m:N + 1 + 2 * m].reshape((n_lead, D))
    X = move_chain(s.X, A.X[food], s.c1[t - 1], c2, c3, lower, upper, n_lead, canonical)
    return State(X, A, s.c1, s.n_spins, s.fixed), X


ALGORITHM = Algorithm("mssa", "MSSA", MssaParams, PRESETS, start, tell, ask, solve,
                      capacity="archive_size")
