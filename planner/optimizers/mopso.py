"""MOPSO as in Yarpiz YPEA121 (specs/optimizers.md section 6; Coello Coello et al. 2004).

Particles fly with inertia ``w`` (damped by ``wdamp`` each iteration) towards their personal
best (pbest) and a leader drawn from the repository by hypercube-grid roulette (section 2.3,
MOPSO column: ``nGrid + 1`` edges, ``nGrid + 2`` cells per objective, weight ``exp(-beta n)``
per occupied cell), one leader per particle.  A mutation whose probability
``pm(t) = (1 - (t - 1) / (T - 1))^(1 / mu)`` decays from 1 to 0 resets one coordinate within
``pm (ub - lb)``.  The repository keeps the non-dominated particles, is re-gridded every
iteration and, when it overflows, loses members one at a time by ``exp(gamma n)`` roulette.

Variants (section 8):

* ``reference``: Yarpiz's loop.  Each mutant is evaluated on its own (one extra evaluation,
  about 475 in all, so the count is random, about 5525 at 50 x 100) and replaces the particle
  if it dominates it, or by a coin flip if neither dominates.  The repository keeps exact
  duplicates (identical objective vectors do not dominate each other) [quirk].
* ``clean``: the mutation is applied before the particle is evaluated (Coello 2004), so each
  particle costs one evaluation per iteration, and ``T - 1`` iterations follow the initial
  evaluation: exactly ``N T``; ``pm`` uses ``T - 1`` too.  Velocity components whose position
  was clamped are reversed (``reflect_velocity``).  The repository drops duplicates within
  1e-12 in every objective.

Both variants fix the [bug] of the 2015 code that reuses the swarm's initial domination flags:
the swarm's non-dominated particles are recomputed every iteration.  The table 2 values are
c1 = c2 = 2 (Yarpiz ships c1 = 1), alpha = 0.1, beta = 2, nGrid = 7.

Speed: every random number is drawn in numpy (one ``rng.random`` call per iteration, one more
per overflow), and the per-particle and repository work runs in small numba kernels.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.optimizers.archive import grid
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, dominates
from planner.optimizers.base import Evaluator, OptimizeResult, check_params, initial_population
from planner.optimizers.base import budget_cap as base_budget_cap

DEFAULTS = {
    "c1": 2.0,  # Table 2: cognitive (personal) acceleration
    "c2": 2.0,  # Table 2: social (global) acceleration
    "alpha": 0.1,  # Table 2: grid inflation
    "beta": 2.0,  # Table 2: leader selection pressure
    "n_grid": 7,  # Table 2: grids per dimension
    "repository_size": 100,  # nRep (Yarpiz)
    "w": 0.5,  # inertia weight (Yarpiz)
    "wdamp": 0.99,  # inertia damping per iteration (Yarpiz)
    "gamma": 2.0,  # deletion selection pressure (Yarpiz)
    "mu": 0.1,  # mutation rate: pm = (1 - (t-1)/(T-1))^(1/mu) (Yarpiz)
    "reflect_velocity": None,  # None: the variant decides (reference off, clean on)
    "dedupe_tol": None,  # None: the variant decides (reference keeps duplicates, clean 1e-12)
}
CLEAN_DEDUPE_TOL = 1e-12


def mutation_probability(t: int, T: int, mu: float = 0.1) -> float:
    """``pm(t) = (1 - (t - 1) / (T - 1))^(1 / mu)``, t 1-based: 1 at t = 1, 0 at t = T.

    With T = 1 the formula is 0/0; the single iteration is the first one, so pm = 1.
    """
    if T <= 1:
        return 1.0
    return (1.0 - (t - 1) / (T - 1)) ** (1.0 / mu)


def expected_mutants(pop_size: int, iterations: int, mu: float = 0.1) -> float:
    """Mean number of extra (mutant) evaluations of a reference run, ``N sum_t pm(t)``."""
    return pop_size * sum(mutation_probability(t, iterations, mu)
                          for t in range(1, iterations + 1))


def budget_cap(variant: str, pop_size: int, iterations: int, mu: float = 0.1) -> int:
    """The evaluator's cap: exactly ``N T`` in clean; 6000 at 50 x 100 in reference (section 8).

    For other sizes the reference cap scales with ``N T`` and stays well above the expected
    ``N + N T + N sum pm`` (half as many mutants again; the count's standard deviation is
    about sqrt(N sum pm), some 20 at 50 x 100, so this is never hit by chance).
    """
    likely = pop_size * (1 + iterations) + math.ceil(1.5 * expected_mutants(pop_size,
                                                                            iterations, mu))
    return base_budget_cap(variant, pop_size, iterations, likely)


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
def _accept_mutants(X, F, fired, M, FM, coin):
    """Reference step 5: a mutant replaces its particle if it dominates it; it is rejected if
    the particle dominates it; otherwise a coin decides (``coin[p] < 0.5``)."""
    for p in range(len(fired)):
        i = fired[p]
        if dominates(FM[p], F[i]) or (not dominates(F[i], FM[p]) and coin[p] < 0.5):
            X[i] = M[p]
            F[i] = FM[p]


@njit(cache=True)
def _update_pbest(X, F, PB, PF, coin):
    """Step 6: pbest := x if x dominates it; kept if it dominates x; else a coin decides."""
    for i in range(X.shape[0]):
        if dominates(F[i], PF[i]) or (not dominates(PF[i], F[i]) and coin[i] < 0.5):
            PB[i] = X[i]
            PF[i] = F[i]


# ------------------------------------------------------------------------------------------


class Repository:
    """The external archive: positions, objectives and each member's grid cell."""

    def __init__(self, D: int, M: int, n_edges: int):
        self.X = np.empty((0, D))
        self.F = np.empty((0, M))
        self.cells = np.empty(0, dtype=np.int64)
        self.grid = np.empty((M, n_edges))  # nGrid + 1 edges per objective

    def update(self, X: np.ndarray, F: np.ndarray, prm: dict, tol: float,
               rng: np.random.Generator) -> None:
        """Merge the swarm, re-grid, and delete the overflow (end of each iteration).

        Yarpiz adds the swarm's non-dominated particles and filters again; filtering the union
        once keeps the same rows, since a particle dominated within the swarm is dominated in
        the union too.  Either way the swarm's domination is computed afresh (the 2015 code
        reuses stale flags, a [bug]).  The grid is built from the merged repository, and the
        survivors of a deletion keep its cells.
        """
        XR, FR, cells, self.grid = grid.merge(self.X, self.F, self.grid, X, F, tol,
                                              prm["alpha"], True)
        extra = len(FR) - prm["repository_size"]
        if extra > 0:
            XR, FR, cells, self.grid = grid.shrink(XR, FR, cells, self.grid, extra, grid.EXP,
                                                   prm["gamma"], rng.random(2 * extra),
                                                   prm["alpha"], False)
        self.X, self.F, self.cells = XR, FR, cells


def run(fun, lower: np.ndarray, upper: np.ndarray, *, pop_size: int, iterations: int,
        rng: np.random.Generator, variant: str = "reference", x0=None,
        **params) -> OptimizeResult:
    """One MOPSO run (section 6); the output is the repository."""
    prm = check_params("mopso", params, DEFAULTS)
    clean = variant == "clean"
    N, D = pop_size, len(lower)
    # clean: the initial evaluation plus T - 1 iterations of one evaluation per particle
    T = iterations - 1 if clean else iterations
    reflect = clean if prm["reflect_velocity"] is None else bool(prm["reflect_velocity"])
    tol = prm["dedupe_tol"]
    tol = (CLEAN_DEDUPE_TOL if clean else KEEP_EVERY_COPY) if tol is None else float(tol)
    evaluate = Evaluator(fun, budget_cap(variant, N, iterations, prm["mu"]))

    X = initial_population(rng, lower, upper, N, x0)
    V = np.zeros_like(X)
    F = evaluate(X)
    PB, PF = X.copy(), F.copy()
    rep = Repository(D, F.shape[1], prm["n_grid"] + 1)
    rep.update(X, F, prm, tol, rng)  # the non-dominated particles, gridded (cap kept if N > nRep)
    w = prm["w"]
    for t in range(1, T + 1):
        pm = mutation_probability(t, T, prm["mu"])
        # every uniform of the iteration: leaders (2 per particle), r1 and r2 (2 per
        # coordinate), mutation (fire, coordinate, value), the mutant's coin and pbest's coin
        u = rng.random(N * (2 + 2 * D + 5))
        a, b, c = 2 * N, 2 * N + 2 * N * D, 2 * N + 2 * N * D + 3 * N
        leaders = grid.leaders(rep.cells, grid.EXP, -prm["beta"], u[:a])
        X = _fly(X, V, PB, rep.X[leaders], w, prm["c1"], prm["c2"], lower, upper, reflect,
                 u[a:b])
        fired, M = _mutants(X, pm, lower, upper, u[b:c])
        if clean:  # mutate before evaluating: one evaluation per particle
            X[fired] = M
            F = evaluate(X)
        else:  # evaluate the particles and their mutants in one call, counted per row
            FF = evaluate(np.concatenate((X, M)))
            F, FM = FF[:N], FF[N:]
            _accept_mutants(X, F, fired, M, FM, u[c:c + N])
        _update_pbest(X, F, PB, PF, u[c + N:])
        rep.update(X, F, prm, tol, rng)
        w *= prm["wdamp"]
    if clean and evaluate.n_evals != N * iterations:
        raise AssertionError(f"mopso clean spent {evaluate.n_evals} evaluations, "
                             f"not {N * iterations}")
    return OptimizeResult(rep.X, rep.F, evaluate.n_evals, "mopso", variant, prm)
