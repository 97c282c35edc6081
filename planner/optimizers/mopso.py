"""MOPSO as in Yarpiz YPEA121 (docs/optimizers.md section 6; Coello Coello et al. 2004).

Particles fly with inertia ``w`` (damped by ``wdamp`` each iteration) towards their personal
best (pbest) and a leader drawn from the repository by hypercube-grid roulette (section 2.3,
MOPSO column: ``nGrid + 1`` edges, ``nGrid + 2`` cells per objective, weight ``exp(-beta n)``
per occupied cell), one leader per particle.  A mutation whose probability
``pm(t) = (1 - (t - 1) / (T - 1))^(1 / mu)`` decays from 1 to 0 resets one coordinate within
``pm (ub - lb)``.  The repository keeps the non-dominated particles, is re-gridded every
iteration and, when it overflows, loses members one at a time by ``exp(gamma n)`` roulette.

Variants (section 8, :data:`PRESETS`):

* ``reference``: Yarpiz's loop.  Each mutant is evaluated on its own (one extra evaluation,
  about 475 in all, so the count is random, about 5525 at 50 x 100) and replaces the particle
  if it dominates it, or by a coin flip if neither dominates.  The repository keeps exact
  duplicates (identical objective vectors do not dominate each other) [quirk].
* ``clean``: the mutation is applied before the particle is evaluated (Coello 2004), so each
  particle costs one evaluation per iteration, and ``T - 1`` iterations follow the initial
  evaluation: exactly ``N T``; ``pm`` uses ``T - 1`` too.  Velocity components whose position
  was clamped are reversed (``reflect_velocity``).  The repository drops duplicates within
  1e-12 in every objective.  pbest and the repository compare by constraint domination
  (section 2.5).

Both variants fix the [bug] of the 2015 code that reuses the swarm's initial domination flags:
the swarm's non-dominated particles are recomputed every iteration.  The table 2 values are
c1 = c2 = 2 (Yarpiz ships c1 = 1), alpha = 0.1, beta = 2, nGrid = 7.

Speed: the per-particle and repository work runs in numba kernels; every random number comes
from the caller's ``rng`` (one ``random`` call between two evaluations: the repository's
deletion spins, then the next iteration's), drawn in
numpy by the driver's Python loop and in numba by the compiled one: the same stream.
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
from planner.optimizers.archive import dominance, grid
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, Archive, constrained_dominates
from planner.optimizers.archive.grid import GridParams
from planner.optimizers.driver import Algorithm, Budget, Run, schedule


@dataclass(frozen=True)
class MopsoParams(GridParams):
    c1: float = param(2.0, range=(0.0, 10.0), doc="cognitive (personal) acceleration (Table 2)")
    c2: float = param(2.0, range=(0.0, 10.0), doc="social (global) acceleration (Table 2)")
    n_grid: int = param(7, range=(1, 100),
                        doc="grids per dimension (Table 2): nGrid + 1 edges, nGrid + 2 cells "
                        "per objective including the two open ones")
    repository_size: int = param(100, range=(1, 100_000), doc="repository capacity nRep (Yarpiz)")
    w: float = param(0.5, range=(0.0, 10.0), doc="inertia weight (Yarpiz)")
    wdamp: float = param(0.99, range=(0.0, 1.0), doc="inertia damping per iteration (Yarpiz)")
    mu: float = param(0.1, positive=True, range=(0.0, 10.0),
                      doc="mutation rate: pm = (1 - (t - 1) / (T - 1))^(1 / mu) (Yarpiz)")
    reflect_velocity: bool = param(False, doc="velocity components whose position was clamped "
                                   "change sign (Coello 2004)")
    # variant behaviours, set by the presets only
    initial_iteration: bool = False  # the initial evaluation is iteration 1: T - 1 updates
    mutate_in_place: bool = False  # mutate before evaluating, not as an extra evaluation


PRESETS = {
    "reference": MopsoParams(),
    "clean": MopsoParams(reflect_velocity=True, dedupe_tol=1e-12, initial_iteration=True,
                         mutate_in_place=True, constraint_domination=True),
}


def mutation_probability(t: int, T: int, mu: float = 0.1) -> float:
    """``pm(t) = (1 - (t - 1) / (T - 1))^(1 / mu)``, t 1-based: 1 at t = 1, 0 at t = T.

    With T = 1 the formula is 0/0; the single iteration is the first one, so pm = 1.
    """
    if T <= 1:
        return 1.0
    return fpmath.pow(1.0 - (t - 1) / (T - 1), 1.0 / mu)  # (libm's pow is per CPU)


def expected_mutants(pop_size: int, iterations: int, mu: float = 0.1) -> float:
    """Mean number of extra (mutant) evaluations of a reference run, ``N sum_t pm(t)``."""
    return pop_size * sum(mutation_probability(t, iterations, mu)
                          for t in range(1, iterations + 1))


def steps(p: MopsoParams, pop_size: int, iterations: int) -> int:
    """Iterations after the initial evaluation: ``iterations``, or one fewer when the initial
    evaluation counts as the first (section 8)."""
    return iterations - 1 if p.initial_iteration else iterations


def budget(p: MopsoParams, pop_size: int, iterations: int) -> Budget:
    """``N + N T`` with mutation in place (``N T`` in clean); with the reference's separate
    mutants a random count, for which the reference cap (6000 at 50 x 100, section 8) stays
    well above the expected ``N + N T + N sum pm`` (half as many mutants again; the count's
    standard deviation is about sqrt(N sum pm), some 20 at 50 x 100, never hit by chance)."""
    T = steps(p, pop_size, iterations)
    if p.mutate_in_place:
        return Budget(pop_size * (1 + T))
    likely = pop_size * (1 + T) + math.ceil(1.5 * expected_mutants(pop_size, T, p.mu))
    return Budget(likely, exact=False)


# ------------------------------------------------------------------------------------------
# particle kernels


@njit(cache=True)
def _fly(X, V, PB, L, w, c1, c2, lower, upper, reflect, u):
    """Velocity and position update of every particle towards its pbest and leader L (section
    6, steps 2-3); ``u`` holds r1 then r2 for each coordinate.  Positions are clamped to the
    box; with ``reflect`` the clamped velocity components change sign (Coello 2004)."""
    N, D = X.shape
    Xn = np.empty_like(X)
    c = 0
    for i in range(N):
        for d in range(D):
            r1 = u[c]
            r2 = u[c + 1]
            c += 2
            v = w * V[i, d] + c1 * r1 * (PB[i, d] - X[i, d]) + c2 * r2 * (L[i, d] - X[i, d])
            x = X[i, d] + v
            if x < lower[d]:
                x = lower[d]
                if reflect:
                    v = -v
            elif x > upper[d]:
                x = upper[d]
                if reflect:
                    v = -v
            V[i, d] = v
            Xn[i, d] = x
    return Xn


@njit(cache=True)
def _mutants(X, pm, lower, upper, u):
    """Yarpiz ``Mutate`` for the particles whose draw fires (``u[3i] < pm``): one coordinate j
    (from ``u[3i+1]``) redrawn uniformly on ``[x_j - pm (ub_j - lb_j), x_j + pm (ub_j - lb_j)]``
    cut to the box (from ``u[3i+2]``).  Returns the fired particles and their mutants."""
    N, D = X.shape
    fired = np.flatnonzero(u[0:3 * N:3] < pm)
    M = np.empty((len(fired), D))
    for p in range(len(fired)):
        i = fired[p]
        j = min(int(u[3 * i + 1] * D), D - 1)
        dx = pm * (upper[j] - lower[j])
        lo = max(X[i, j] - dx, lower[j])
        hi = min(X[i, j] + dx, upper[j])
        for d in range(D):
            M[p, d] = X[i, d]
        M[p, j] = lo + (hi - lo) * u[3 * i + 2]
    return fired, M


@njit(cache=True)
def _move(X, V, PB, RX, cells, w, c1, c2, beta, pm, lower, upper, reflect, u):
    """Steps 1-4 for every particle: a leader from the repository's grid, the flight towards
    it and pbest, and the mutants; ``u`` is the iteration's batch of uniforms."""
    N, D = X.shape
    a, b = 2 * N, 2 * N + 2 * N * D
    L = RX[grid.leaders(cells, grid.EXP, -beta, u[:a])]
    X = _fly(X, V, PB, L, w, c1, c2, lower, upper, reflect, u[a:b])
    fired, M = _mutants(X, pm, lower, upper, u[b:b + 3 * N])
    return X, fired, M


@njit(cache=True, inline="always")
def _replaces(F_new, c_new, F_old, c_old, coin):
    """Yarpiz's rule for a newcomer against an incumbent: it replaces it if it dominates it,
    is rejected if the incumbent dominates it, and otherwise a coin decides (``coin < 0.5``);
    dominance is constraint domination (section 2.5), Pareto dominance when both are 0."""
    if constrained_dominates(F_new, c_new, F_old, c_old):
        return True
    return not constrained_dominates(F_old, c_old, F_new, c_new) and coin < 0.5


@njit(cache=True)
def _accept_mutants(X, F, C, fired, M, FM, CM, coin):
    """Reference step 5: a mutant takes its particle's place by :func:`_replaces`."""
    for p in range(len(fired)):
        i = fired[p]
        if _replaces(FM[p], CM[p], F[i], C[i], coin[p]):
            X[i] = M[p]
            F[i] = FM[p]
            C[i] = CM[p]


@njit(cache=True)
def _update_pbest(X, F, C, PB, PF, PC, coin):
    """Step 6: the particle takes the place of its pbest by :func:`_replaces`."""
    for i in range(X.shape[0]):
        if _replaces(F[i], C[i], PF[i], PC[i], coin[i]):
            PB[i] = X[i]
            PF[i] = F[i]
            PC[i] = C[i]


@njit(cache=True)
def spins(N, D):
    """The uniforms of one iteration: leaders (2 per particle), r1 and r2 (2 per coordinate),
    mutation (fire, coordinate, value), the mutant's coin and pbest's coin; and where the
    coins start."""
    return N * (2 + 2 * D + 5), 2 * N + 2 * N * D + 3 * N


@njit(cache=True)
def _to_evaluate(X, fired, M, in_place):
    """What the iteration evaluates: the swarm mutated in place (one evaluation per particle),
    or the swarm and then its mutants, each counted as an evaluation."""
    if in_place:
        for q in range(fired.shape[0]):
            X[fired[q]] = M[q]
        return X
    return np.concatenate((X, M))


# ------------------------------------------------------------------------------------------


class State(NamedTuple):
    X: np.ndarray  # the swarm
    V: np.ndarray  # its velocities
    PB: np.ndarray  # pbest positions
    PF: np.ndarray  # pbest objectives
    PC: np.ndarray  # pbest violations
    A: Archive  # the repository
    cells: np.ndarray  # its members' grid cells
    edges: np.ndarray  # its grid, (m, nGrid + 1) edges
    fired: np.ndarray  # the particles whose mutants M are evaluated this iteration
    M: np.ndarray
    coins: np.ndarray  # the mutants' coins (N), then pbest's (N)
    w: float  # the inertia weight of the next flight
    pm: np.ndarray  # the mutation probability of the iterations t = 1, 2, ...
    move: tuple  # c1, c2, beta, lower, upper, reflect, in place
    keep: tuple  # tol, alpha, gamma, capacity, wdamp


def start(run: Run, X: np.ndarray) -> tuple[State, np.ndarray]:
    """The state before the initial evaluation (step 0): a swarm at rest, where pbest and the
    repository will start."""
    p = run.params
    T = steps(p, run.pop_size, run.iterations)
    pm = schedule(mutation_probability, T, p.mu)
    D = X.shape[1]
    tol = KEEP_EVERY_COPY if p.dedupe_tol is None else p.dedupe_tol
    none = np.empty(0)
    return State(X, np.zeros_like(X), X, np.empty((0, 0)), none, dominance.empty(D),
                 np.empty(0, dtype=np.int64), np.empty((0, p.n_grid + 1)),
                 np.empty(0, dtype=np.int64), np.empty((0, D)), none, p.w, pm,
                 (p.c1, p.c2, p.beta, run.lower, run.upper, p.reflect_velocity,
                  p.mutate_in_place),
                 (tol, p.alpha, p.gamma, p.repository_size, p.wdamp)), X


@njit(cache=True)
def solve(state, X, t0, t1, rng, args, violation, cap):  # the driver's loop, compiled
    return compiled.loop(tell, ask, state, X, t0, t1, rng, args, violation, cap)


@njit(cache=True, inline="always")
def tell(s, t, E, FF, CC):
    """Iteration t's evaluations (section 6 steps 5-7): with separate mutants (rows N.. of
    ``E``) each against its particle, pbest, then the repository merged and re-gridded, its
    overflow left to :func:`ask` (the deletion spins come first in the next batch).  Step 0:
    pbest is where each particle starts and the repository takes the non-dominated ones.

    Yarpiz adds the swarm's non-dominated particles and filters again; filtering the union
    once keeps the same rows, since a particle dominated within the swarm is dominated in
    the union too.  Either way the swarm's domination is computed afresh (the 2015 code
    reuses stale flags, a [bug])."""
    tol, alpha, _, capacity, wdamp = s.keep
    N, D = s.X.shape
    F, C = FF[:N], CC[:N]
    PB, PF, PC, w = s.PB, s.PF, s.PC, s.w
    if t == 0:
        PB, PF, PC = s.X.copy(), F.copy(), C.copy()
    else:
        if not s.move[6]:
            _accept_mutants(s.X, F, C, s.fired, s.M, FF[N:], CC[N:], s.coins[:N])
        _update_pbest(s.X, F, C, PB, PF, PC, s.coins[N:])
        w *= wdamp
    R, cells, edges = grid.merge(s.A, s.edges, s.X, F, C, tol, alpha, True)
    n = 2 * max(R.F.shape[0] - capacity, 0) + (spins(N, D)[0] if t < s.pm.shape[0] else 0)
    return State(s.X, s.V, PB, PF, PC, R, cells, edges, s.fired, s.M, s.coins, w, s.pm,
                 s.move, s.keep), n, 0


@njit(cache=True, inline="always")
def ask(s, t, u, z):
    """The repository's overflow deleted (two spins each; the survivors keep their cells),
    then iteration t + 1's leaders, flight and mutants (steps 1-4): what it evaluates (nothing
    after the last iteration)."""
    _, alpha, gamma, capacity, _ = s.keep
    R, cells, edges = s.A, s.cells, s.edges
    extra = R.F.shape[0] - capacity
    if extra > 0:
        R, cells, edges = grid.shrink(R, cells, edges, extra, grid.EXP, gamma, u[:2 * extra],
                                      alpha, False)
        u = u[2 * extra:]
    if t == s.pm.shape[0]:
        return State(s.X, s.V, s.PB, s.PF, s.PC, R, cells, edges, s.fired, s.M, s.coins, s.w,
                     s.pm, s.move, s.keep), s.X[:0]
    c1, c2, beta, lower, upper, reflect, in_place = s.move
    X, fired, M = _move(s.X, s.V, s.PB, R.X, cells, s.w, c1, c2, beta, s.pm[t], lower, upper,
                        reflect, u)
    E = _to_evaluate(X, fired, M, in_place)
    coins = u[spins(X.shape[0], X.shape[1])[1]:]
    return State(X, s.V, s.PB, s.PF, s.PC, R, cells, edges, fired, M, coins, s.w, s.pm,
                 s.move, s.keep), E


ALGORITHM = Algorithm("mopso", "MOPSO", MopsoParams, PRESETS, start, tell, ask, solve,
                      capacity="repository_size", steps=steps, budget=budget,
                      initial_evaluation=True)
