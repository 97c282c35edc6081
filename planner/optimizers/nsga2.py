"""NSGA-II as in Yarpiz YPEA120 (docs/optimizers.md section 7; Deb et al. 2002).

The Table 2 parameters are Yarpiz's offspring *percentages*, not Deb's probabilities: every
generation makes ``nC = 2 round(0.7 N / 2) = 36`` crossover children from parents drawn uniformly
at random (no tournament) by whole-arithmetic crossover, and ``nM = round(0.4 N) = 20`` mutants
that each get ``nMu = ceil(0.02 D) = 1`` gene moved by ``sigma N(0, 1)``,
``sigma = 0.1 (ub - lb)``.  Parents, children and mutants are merged, ranked by a fast
non-dominated sort and crowding distance, and truncated back to N.  The output is the first
front F1 of the final population.

Variants (section 8, :data:`PRESETS`):

* ``reference``: mutants are not clamped [quirk]; ``N + 56 T`` = 5650 evaluations.
* ``clean``: mutants are clamped; exactly ``N T`` evaluations: ``floor(N (T - 1) / 56)`` full
  generations (88 at 50 x 100) and a last, shorter one (22 crossover children at 50 x 100); the
  output F1 is de-duplicated with the Yarpiz-family tolerance 1e-12; the sort is Deb's
  constrained non-dominated sort (section 2.5), so survival and F1 put feasible points first.

The zero-range crowding division (NaN in the reference) is a [bug], guarded in both variants.
Ranking, crowding and sorting are the archive library's numba kernels
(:mod:`planner.optimizers.archive.sorting`: an O(n log n) sweep for two objectives, Deb's
O(M n^2) sort otherwise), which list each front in Yarpiz's order and sort stably as MATLAB
does, so ties (clones are common here) break as in the reference code.  A generation draws
twice, its uniforms and its normals, between the last ``tell`` and its ``ask``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from configmodel import like, param
from planner.optimizers import compiled
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, ConstraintParams, dedupe
from planner.optimizers.archive.grid import GridParams
from planner.optimizers.archive.sorting import sort_population, survive
from planner.optimizers.driver import Algorithm, Budget, Run


@dataclass(frozen=True)
class Nsga2Params(ConstraintParams):
    p_crossover: float = param(0.7, range=(0.0, 1.0),
                               doc="Table 2 'pc': crossover percentage, nC = 2 round(pc N / 2)")
    p_mutation: float = param(0.4, range=(0.0, 1.0),
                              doc="Table 2 'pm': mutation percentage, nM = round(pm N)")
    mutation_rate: float = param(0.02, range=(0.0, 1.0),
                                 doc="Table 2: share of genes per mutant, nMu = ceil(rate D)")
    sigma: float = param(0.1, range=(0.0, 10.0),
                         doc="mutation step as a share of (ub - lb) (Yarpiz)")
    clamp_mutants: bool = param(False, doc="mutants are clamped to the box (the reference's "
                                "are not [quirk])")
    dedupe_tol: float | None = like(GridParams, "dedupe_tol")  # on the output F1
    # variant behaviour, set by the presets only
    fit_budget: bool = False  # cut the generations so that the run spends exactly N T


PRESETS = {
    "reference": Nsga2Params(),
    "clean": Nsga2Params(clamp_mutants=True, dedupe_tol=1e-12, fit_budget=True,
                         constraint_domination=True),
}


def matlab_round(x: float) -> int:
    """MATLAB's ``round``: halves away from zero (Python rounds halves to even), section 7."""
    return int(math.floor(x + 0.5)) if x >= 0 else -int(math.floor(-x + 0.5))


def offspring_sizes(pop_size: int, p_crossover: float = 0.7, p_mutation: float = 0.4
                    ) -> tuple[int, int]:
    """``(nC, nM)``: crossover children and mutants per generation (36, 20 at N = 50)."""
    return 2 * matlab_round(p_crossover * pop_size / 2), matlab_round(p_mutation * pop_size)


def offspring_counts(pop_size: int, n_var: int, p_crossover: float = 0.7,
                     p_mutation: float = 0.4, mutation_rate: float = 0.02
                     ) -> tuple[int, int, int]:
    """``(nC, nM, nMu)``: crossover children, mutants, genes per mutant (36, 20, 1 at N = 50)."""
    n_mu = min(max(math.ceil(mutation_rate * n_var), 1 if mutation_rate > 0 else 0), n_var)
    return (*offspring_sizes(pop_size, p_crossover, p_mutation), n_mu)


def clean_schedule(pop_size: int, iterations: int, n_c: int, n_m: int
                   ) -> list[tuple[int, int]]:
    """(children, mutants) per generation so that the run spends exactly ``N T`` (section 8).

    Full generations while they fit, then one shorter generation with the remainder: crossover
    pairs first (at most nC / 2), any odd evaluation left becomes a mutant.  At 50 x 100 this is
    88 x (36, 20) then (22, 0): 50 + 4928 + 22 = 5000.
    """
    remaining = pop_size * (iterations - 1)
    per_gen = n_c + n_m
    if per_gen <= 0:
        return []
    full, rest = divmod(remaining, per_gen)
    schedule = [(n_c, n_m)] * full
    if rest:
        children = min(n_c, rest - rest % 2)
        schedule.append((children, rest - children))
    return schedule


def generations(p: Nsga2Params, pop_size: int, iterations: int) -> list[tuple[int, int]]:
    """(children, mutants) of each generation: ``(nC, nM)`` T times (``N + (nC + nM) T``
    evaluations, 5650 at 50 x 100), or cut to fit exactly ``N T`` (:func:`clean_schedule`)."""
    n_c, n_m = offspring_sizes(pop_size, p.p_crossover, p.p_mutation)
    if p.fit_budget:
        return clean_schedule(pop_size, iterations, n_c, n_m)
    return [(n_c, n_m)] * iterations


def steps(p: Nsga2Params, pop_size: int, iterations: int) -> int:
    return len(generations(p, pop_size, iterations))


def budget(p: Nsga2Params, pop_size: int, iterations: int) -> Budget:
    return Budget(pop_size + sum(c + m for c, m in generations(p, pop_size, iterations)))


@njit(cache=True)
def _next_population(X, F, C, Y, FY, CY, n_keep):
    """Parents and offspring merged, sorted and truncated to ``n_keep`` (:func:`survive`):
    the next population, its objectives, violations and ranks."""
    XM = np.concatenate((X, Y))
    FM = np.concatenate((F, FY))
    CM = np.concatenate((C, CY))
    idx, rank = survive(FM, CM, n_keep)
    return XM[idx], FM[idx], CM[idx], rank


# ------------------------------------------------------------------------------------------
# variation


@njit(cache=True)
def _make_offspring(P, pairs, n_mutants, n_mu, sigma, u, z, lower, upper, clamp):
    """Crossover children then mutants, in the order Yarpiz merges them (``popc(:)``, popm).

    ``u`` holds every uniform draw of the generation and ``z`` the normal ones; integers are
    ``floor(u k)`` (uniform on 0..k-1, as MATLAB's ``randi``).  Crossover: parents uniformly
    with replacement, ``y1 = a p1 + (1 - a) p2``, ``y2 = a p2 + (1 - a) p1`` with a per-gene
    ``a ~ U(0, 1)``; ``popc(:)`` lists all first children, then all second children.
    Mutation: a uniform parent, ``nMu`` distinct genes, each moved by ``sigma_j N(0, 1)``.
    """
    N, D = P.shape
    Y = np.empty((2 * pairs + n_mutants, D))
    c = 0
    for k in range(pairs):
        i1 = min(int(u[c] * N), N - 1)
        i2 = min(int(u[c + 1] * N), N - 1)
        c += 2
        for d in range(D):
            a = u[c]
            c += 1
            Y[k, d] = a * P[i1, d] + (1.0 - a) * P[i2, d]
            Y[pairs + k, d] = a * P[i2, d] + (1.0 - a) * P[i1, d]
    genes = np.empty(D, dtype=np.int64)
    for k in range(n_mutants):
        row = 2 * pairs + k
        i = min(int(u[c] * N), N - 1)
        c += 1
        for d in range(D):
            Y[row, d] = P[i, d]
        # nMu distinct genes: a partial Fisher-Yates shuffle (MATLAB randsample)
        for d in range(D):
            genes[d] = d
        for g in range(n_mu):
            r = g + min(int(u[c] * (D - g)), D - g - 1)
            c += 1
            genes[g], genes[r] = genes[r], genes[g]
            j = genes[g]
            Y[row, j] += sigma[j] * z[k * n_mu + g]
            if clamp:
                Y[row, j] = min(max(Y[row, j], lower[j]), upper[j])
    return Y


@njit(cache=True)
def draws(pairs, n_mutants, n_mu, D):
    """A generation's draws: uniforms for the parents and blend weights, then the mutant
    parents and genes (first call), and normal mutation steps (second call)."""
    return pairs * (2 + D) + n_mutants * (1 + n_mu), n_mutants * n_mu


class State(NamedTuple):
    X: np.ndarray  # the population, sorted by rank and crowding
    F: np.ndarray
    C: np.ndarray  # violations (0 without constraint domination)
    rank: np.ndarray
    schedule: np.ndarray  # (children, mutants) of each generation
    n_mu: int  # genes per mutant
    sigma: np.ndarray  # mutation step per gene
    lower: np.ndarray  # the box
    upper: np.ndarray
    clamp: bool  # mutants are clamped to the box
    tol: float  # the output F1's de-duplication tolerance (KEEP_EVERY_COPY: none)


def start(run: Run, X: np.ndarray) -> tuple[State, np.ndarray]:
    """The state before the initial population's evaluation (step 0)."""
    p, N = run.params, run.pop_size
    _, _, n_mu = offspring_counts(N, len(run.lower), p.p_crossover, p.p_mutation,
                                  p.mutation_rate)
    schedule = np.array(generations(p, N, run.iterations), dtype=np.int64).reshape(-1, 2)
    tol = KEEP_EVERY_COPY if p.dedupe_tol is None else p.dedupe_tol
    none = np.empty(0)
    return State(X, np.empty((0, 0)), none, np.empty(0, dtype=np.int64), schedule, n_mu,
                 p.sigma * (run.upper - run.lower), run.lower, run.upper, p.clamp_mutants,
                 tol), X


@njit(cache=True)
def solve(state, X, t0, t1, rng, args, violation, cap):  # the driver's loop, compiled
    return compiled.loop(tell, ask, state, X, t0, t1, rng, args, violation, cap)


@njit(cache=True, inline="always")
def tell(s, t, Y, FY, CY):
    """Generation t's offspring merged with the parents, sorted and truncated (step 0: the
    initial population sorted); generation t + 1 then draws its uniforms and normals."""
    N = Y.shape[0] if t == 0 else s.X.shape[0]
    if t == 0:
        perm, rank, _ = sort_population(FY, CY, N)
        X, F, C = Y[perm], FY[perm], CY[perm]
    else:
        X, F, C, rank = _next_population(s.X, s.F, s.C, Y, FY, CY, N)
    n_u, n_z = 0, 0
    if t < s.schedule.shape[0]:
        n_u, n_z = draws(s.schedule[t, 0] // 2, s.schedule[t, 1], s.n_mu, X.shape[1])
    return State(X, F, C, rank, s.schedule, s.n_mu, s.sigma, s.lower, s.upper, s.clamp,
                 s.tol), n_u, n_z


@njit(cache=True, inline="always")
def ask(s, t, u, z):
    """Generation t + 1's crossover children and mutants (section 7): what it evaluates
    (nothing after the last generation)."""
    if t == s.schedule.shape[0]:
        return s, s.X[:0]
    Y = _make_offspring(s.X, s.schedule[t, 0] // 2, s.schedule[t, 1], s.n_mu, s.sigma, u, z,
                        s.lower, s.upper, s.clamp)
    return s, Y


def output(s: State) -> tuple[np.ndarray, np.ndarray]:
    """F1 of the final population; with a tolerance, without near copies (section 2.1)."""
    first = s.rank == 1
    XF, FF = s.X[first], s.F[first]
    if s.tol >= 0.0:
        keep = dedupe(FF, s.tol)
        XF, FF = XF[keep], FF[keep]
    return XF, FF


ALGORITHM = Algorithm("nsga2", "NSGA-II", Nsga2Params, PRESETS, start, tell, ask, solve, output,
                      steps=steps, budget=budget, initial_evaluation=True)
