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

The archive update, the counts, the deletions, the food and the chain move run in one numba
kernel per iteration; every random number comes from the caller's ``rng``, one batch per
iteration (sections 12.1 and 13), drawn in numpy by the Python step and in numba by the
compiled loop: the same stream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from configmodel import param
from planner import fpmath
from planner.optimizers import compiled
from planner.optimizers.archive import DUPLICATES, dominance, niche
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY
from planner.optimizers.archive.niche import NicheParams
from planner.optimizers.driver import Algorithm, Run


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


@njit(cache=True)
def _iteration(XA, FA, CA, order, X, F, C, u, c1, lower, upper, capacity, divisor, dup_mode,
               refresh, canonical, n_lead):
    """Section 4 steps 2-4 after the evaluation of step 1: archive (its members in f1 order:
    ``order``, returned for the next merge), food, chain move."""
    N, D = X.shape
    XA, FA, CA, by_f1 = dominance.merge(XA, FA, CA, X, F, C, dup_mode, KEEP_EVERY_COPY, order)
    n = FA.shape[0]
    if n > capacity:
        alive = niche.delete_by_spins(FA, n - capacity, u[:N], divisor, refresh, by_f1)
        XA = XA[alive]
        FA = FA[alive]
        CA = CA[alive]
        by_f1 = dominance.suborder(by_f1, alive)
    food_idx = niche.leader(FA, divisor, refresh, u[N], by_f1)
    m = n_lead * D
    c2 = u[N + 1:N + 1 + m].reshape((n_lead, D))
    c3 = u[N + 1 + m:N + 1 + 2 * m].reshape((n_lead, D))
    Xn = move_chain(X, XA[food_idx], c1, c2, c3, lower, upper, n_lead, canonical)
    return XA, FA, CA, by_f1, Xn


@njit(cache=True)
def _compiled_steps(X, XA, FA, CA, order, rng, n_spins, c1, t0, t1, args, violation, cap,
                    fixed):
    """:func:`step` for t = t0..t1 against the waypoint kernel (planner.optimizers.compiled),
    the same kernel and draws: the state after them, the evaluations spent, and whether an
    evaluation was refused (then X is the chain it refused)."""
    spent = 0
    for t in range(t0, t1 + 1):
        F, C, ok = compiled.evaluate(X, args, violation, spent, cap)
        if not ok:
            return X, XA, FA, CA, order, spent, True
        spent += X.shape[0]
        XA, FA, CA, order, X = _iteration(XA, FA, CA, order, X, F, C, rng.random(n_spins),
                                          c1[t - 1], *fixed)
    return X, XA, FA, CA, order, spent, False


# ------------------------------------------------------------------------------------------


@dataclass(slots=True)
class State:
    X: np.ndarray  # the salp chain, about to be evaluated
    XA: np.ndarray  # the archive
    FA: np.ndarray | None  # its objectives (None until the first evaluation)
    CA: np.ndarray  # its violations (0 without constraint domination)
    order: np.ndarray  # its members in f1 order (dominance.merge)
    c1: np.ndarray  # c1(t) for t = 1..T
    n_spins: int  # uniforms per iteration
    fixed: tuple  # the kernel's arguments that stay fixed for the run


def start(run: Run, X: np.ndarray) -> State:
    p = run.params
    N, D = run.pop_size, len(run.lower)
    n_lead = n_leaders(N, p.leader_share)
    # spins: N deletions at most (archive <= capacity before the merge), the food, c2, c3
    n_spins = N + 1 + 2 * n_lead * D
    fixed = (run.lower, run.upper, p.archive_size, p.niche_divisor,
             DUPLICATES.index(p.duplicates), p.refresh_counts, p.step_form == "canonical",
             n_lead)
    T = run.iterations
    c1 = np.array([c1_schedule(t, T, p.c1_scale, p.c1_decay) for t in range(1, T + 1)])
    return State(X, np.empty((0, D)), None, np.empty(0), np.empty(0, dtype=np.int64), c1,
                 n_spins, fixed)


def step(run: Run, s: State, t: int) -> None:
    """Iteration t (section 4): evaluate the chain, then archive, food and move in one kernel."""
    F, C = run.evaluate(s.X)
    FA = np.empty((0, F.shape[1])) if s.FA is None else s.FA
    u = run.rng.random(s.n_spins)
    s.XA, s.FA, s.CA, s.order, s.X = _iteration(s.XA, FA, s.CA, s.order, s.X, F, C, u,
                                                s.c1[t - 1], *s.fixed)


def compiled_steps(run: Run, s: State, t0: int, t1: int, args: tuple):
    """:func:`step` for t = t0..t1 in one compiled call (planner.optimizers.compiled)."""
    FA = np.empty((0, compiled.M)) if s.FA is None else s.FA
    ev = run.evaluate
    s.X, s.XA, FA, s.CA, s.order, spent, refused = _compiled_steps(
        s.X, s.XA, FA, s.CA, s.order, run.rng, s.n_spins, s.c1, t0, t1, args, ev.violation,
        ev.cap - ev.n_evals, s.fixed)
    s.FA = FA if spent else s.FA
    return spent, s.X if refused else None


def output(run: Run, s: State) -> tuple[np.ndarray, np.ndarray]:
    return s.XA, s.FA


ALGORITHM = Algorithm("mssa", MssaParams, PRESETS, start, step, output,
                      compiled=compiled_steps)
