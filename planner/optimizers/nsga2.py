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
Ranking, crowding and sorting are numba kernels (an O(n log n) sweep for two objectives, Deb's
O(M n^2) sort otherwise) that list each front in Yarpiz's order and sort stably as MATLAB
does, so ties (clones are common here) break as in the reference code.  Random draws stay in
numpy: two calls per generation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from configmodel import like, param
from planner.optimizers import compiled
from planner.optimizers.archive.dominance import ConstraintParams, dedupe, lex_order, one_violation
from planner.optimizers.archive.grid import GridParams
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


# ------------------------------------------------------------------------------------------
# ranking, crowding and sorting, compiled.  Both ranking paths list each front in Yarpiz's order
# (F1 by index; front k+1 in the order its members lose their last dominator while front k is
# walked), because that order decides which of several tied points (clones are common here) a
# stable sort puts at a front's ends.  Tests check that the two paths agree exactly.


_SMALL = 32  # below this many items an insertion sort beats np.argsort's call and allocation


@njit(cache=True, inline="always")
def _stable_argsort(vals, out):
    """Stable argsort of ``vals`` into ``out`` (an insertion sort for small inputs)."""
    size = len(vals)
    if size > _SMALL:
        out[:] = np.argsort(vals, kind="mergesort")
        return
    for p in range(size):
        v = vals[p]
        q = p
        while q > 0 and vals[out[q - 1]] > v:
            out[q] = out[q - 1]
            q -= 1
        out[q] = p


@njit(cache=True)
def _fronts_general(F):
    """Yarpiz ``NonDominatedSorting`` as written: Deb's O(M n^2) sort, any number of objectives.

    Returns rank (1-based), the fronts one after another in Yarpiz's order, and front offsets.
    """
    n, m = F.shape
    dom = np.zeros((n, n), dtype=np.bool_)
    count = np.zeros(n, dtype=np.int64)
    for i in range(n):
        for j in range(i + 1, n):
            le_ij = True
            lt_ij = False
            le_ji = True
            lt_ji = False
            for k in range(m):
                a = F[i, k]
                b = F[j, k]
                if a > b:
                    le_ij = False
                    lt_ji = True
                elif a < b:
                    le_ji = False
                    lt_ij = True
            if le_ij and lt_ij:
                dom[i, j] = True
                count[j] += 1
            if le_ji and lt_ji:
                dom[j, i] = True
                count[i] += 1
    rank = np.zeros(n, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)
    starts = np.zeros(n + 1, dtype=np.int64)
    filled = 0
    for i in range(n):
        if count[i] == 0:
            order[filled] = i
            rank[i] = 1
            filled += 1
    n_fronts = 1
    starts[1] = filled
    lo = 0
    while filled > lo:
        hi = filled
        for p in range(lo, hi):
            i = order[p]
            for j in range(n):  # a DominationSet is in ascending index order
                if dom[i, j]:
                    count[j] -= 1
                    if count[j] == 0:
                        order[filled] = j
                        rank[j] = n_fronts + 1
                        filled += 1
        lo = hi
        if filled > lo:
            n_fronts += 1
            starts[n_fronts] = filled
    return rank, order, starts[:n_fronts + 1]


@njit(cache=True)
def _fronts_2d(F, limit):
    """The same output as :func:`_fronts_general` for two objectives, in about O(n log n).

    Ranks: sweep the points in lexicographic (f1, f2) order; front k dominates the next point
    iff its last member (the one with the least f2) has a smaller f2, or the same f2 and a
    smaller f1, and that test is monotone in k, so a binary search finds the rank.  Identical
    points never dominate each other and share a rank.  Yarpiz's order of front k+1 is by the
    position, in front k's order, of each member's last dominator there, then by index.
    Fronts that start at or after position ``limit`` (cut by truncation anyway) keep their
    lexicographic order.
    """
    n = F.shape[0]
    o = lex_order(F)
    rank = np.zeros(n, dtype=np.int64)
    tail1 = np.empty(n)
    tail2 = np.empty(n)
    n_fronts = 0
    for p in range(n):
        i = o[p]
        a1 = F[i, 0]
        a2 = F[i, 1]
        lo = 0
        hi = n_fronts  # first front that does not dominate i lies in [lo, hi]
        while lo < hi:
            mid = (lo + hi) // 2
            if tail2[mid] < a2 or (tail2[mid] == a2 and tail1[mid] < a1):
                lo = mid + 1
            else:
                hi = mid
        rank[i] = lo + 1
        tail1[lo] = a1
        tail2[lo] = a2
        if lo == n_fronts:
            n_fronts += 1
    sizes = np.zeros(n_fronts + 1, dtype=np.int64)
    for i in range(n):
        sizes[rank[i]] += 1
    starts = np.zeros(n_fronts + 1, dtype=np.int64)
    for k in range(n_fronts):
        starts[k + 1] = starts[k] + sizes[k + 1]
    # members of each front in lexicographic order, then Yarpiz's order
    lex = np.empty(n, dtype=np.int64)
    fill = starts[:n_fronts].copy()
    for p in range(n):
        i = o[p]
        k = rank[i] - 1
        lex[fill[k]] = i
        fill[k] += 1
    order = np.empty(n, dtype=np.int64)
    pos = np.empty(n, dtype=np.int64)  # position of each point within its front's order
    p = 0
    for i in range(n):  # F1 in index order
        if rank[i] == 1:
            order[p] = i
            pos[i] = p
            p += 1
    key = np.empty(n, dtype=np.int64)
    srt = np.empty(n, dtype=np.int64)
    for k in range(1, n_fronts):
        ps, pe = starts[k - 1], starts[k]
        s0, s1 = starts[k], starts[k + 1]
        if s0 >= limit:
            order[s0:] = lex[s0:]
            break
        size = s1 - s0
        if size == 1:  # nothing to order (common: penalised problems give chains of fronts)
            order[s0] = lex[s0]
            pos[lex[s0]] = 0
            continue
        # Along front k-1 in lexicographic order f1 rises and f2 falls, so j's dominators
        # there (f1 and f2 no larger than j's) are a window [b, a); both ends only move
        # forward as j walks front k in the same order.
        a = ps
        b = ps
        for p in range(s0, s1):
            j = lex[p]
            while a < pe and F[lex[a], 0] <= F[j, 0]:
                a += 1
            while b < pe and F[lex[b], 1] > F[j, 1]:
                b += 1
            last = -1
            for q in range(b, a):
                last = max(last, pos[lex[q]])
            key[p - s0] = last * n + j
        _stable_argsort(key[:size], srt[:size])
        for p in range(size):
            j = lex[s0 + srt[p]]
            order[s0 + p] = j
            pos[j] = p
    return rank, order, starts


@njit(cache=True)
def _fronts(F, limit):
    """The fronts by Pareto dominance in Yarpiz's order: the sweep for two objectives, else
    Deb's sort.  NaN objectives never dominate nor are dominated in Yarpiz's test; the sweep's
    ordering cannot express that, so such sets take the literal path."""
    if F.shape[1] == 2 and not np.isnan(F).any():
        return _fronts_2d(F, limit)
    return _fronts_general(F)


@njit(cache=True)
def _constrained_fronts(F, cv, limit):
    """Deb's constrained non-dominated sort (section 2.5): the rows grouped by violation in
    ascending order, the feasible ones (0) first, and each group sorted into Pareto fronts by
    :func:`_fronts` (its rows in index order), the fronts of one group ranked after those of
    the last.  With one violation for every row (all feasible) this is :func:`_fronts` of F.
    Same output as :func:`_fronts`: rank (1-based), the fronts in order, front offsets."""
    n = F.shape[0]
    if one_violation(cv):
        return _fronts(F, limit)
    o = np.argsort(cv, kind="mergesort")  # stable: each group in index order
    rank = np.zeros(n, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)
    starts = np.zeros(n + 1, dtype=np.int64)
    n_fronts = 0
    s = 0
    while s < n:
        e = s + 1
        while e < n and cv[o[e]] == cv[o[s]]:
            e += 1
        if e - s == 1:  # the common case among infeasible points: a front of its own
            order[s] = o[s]
            rank[o[s]] = n_fronts + 1
            n_fronts += 1
            starts[n_fronts] = e
        else:
            group = o[s:e]
            g_rank, g_order, g_starts = _fronts(F[group], max(limit - s, 0))
            for p in range(e - s):
                order[s + p] = group[g_order[p]]
                rank[group[p]] = n_fronts + g_rank[p]
            for k in range(1, g_starts.shape[0]):
                starts[n_fronts + k] = s + g_starts[k]
            n_fronts += g_starts.shape[0] - 1
        s = e
    return rank, order, starts[:n_fronts + 1]


@njit(cache=True)
def _f2_order(F, members, by_f1, out):
    """The stable f2 order of a front's ``members`` from their stable f1 order, two objectives
    without NaN: along a front f2 falls as f1 rises, and equal f1 means a copy (equal f2), so
    the f2 order is the f1 order's runs of copies taken last to first, each run as it is."""
    size = by_f1.shape[0]
    q = 0
    e = size
    while e > 0:
        b = e - 1
        while b > 0 and F[members[by_f1[b - 1]], 0] == F[members[by_f1[e - 1]], 0]:
            b -= 1
        for p in range(b, e):
            out[q] = by_f1[p]
            q += 1
        e = b


@njit(cache=True)
def _crowding(F, order, starts, limit):
    """Yarpiz ``CalcCrowdingDistance`` per front, with the zero-range [bug] guarded; fronts
    starting at or after ``limit`` are skipped (left at 0)."""
    n, m = F.shape
    crowd = np.zeros(n)
    vals = np.empty(n)
    so = np.empty(n, dtype=np.int64)
    by_f1 = np.empty(n, dtype=np.int64)
    for f in range(len(starts) - 1):
        if starts[f] >= limit:
            break
        members = order[starts[f]:starts[f + 1]]
        size = len(members)
        if size <= 2:  # both ends of every objective: infinite
            for p in range(size):
                crowd[members[p]] = np.inf
            continue
        nan = False
        for k in range(m):
            for p in range(size):
                vals[p] = F[members[p], k]
                nan = nan or np.isnan(vals[p])
            if k == 1 and m == 2 and not nan:
                _f2_order(F, members, by_f1[:size], so[:size])
            else:
                _stable_argsort(vals[:size], so[:size])  # MATLAB's sort is stable
            if k == 0:
                by_f1[:size] = so[:size]
            span = abs(vals[so[0]] - vals[so[size - 1]])
            crowd[members[so[0]]] += np.inf
            if span > 0.0:  # a zero range (only clones) leaves interiors at 0, not 0/0 = NaN
                for p in range(1, size - 1):
                    crowd[members[so[p]]] += abs(vals[so[p + 1]] - vals[so[p - 1]]) / span
            crowd[members[so[size - 1]]] += np.inf
    return crowd


@njit(cache=True)
def _rank_and_crowding(F, cv, limit):
    """Rank (by constraint domination, violations ``cv``) and crowding (on F), exact for every
    front that starts before position ``limit``."""
    rank, order, starts = _constrained_fronts(F, cv, limit)
    return rank, _crowding(F, order, starts, limit), starts


@njit(cache=True)
def _sort_population(F, cv, limit):
    """Yarpiz ``SortPopulation``: stable sort by crowding descending, then stable by rank.

    Equivalently: the fronts in rank order, each in index order and then stably by crowding
    descending.  Only the first ``limit`` positions are guaranteed (truncation cuts the rest).
    Returns the permutation, and rank and crowding in the new order.
    """
    rank, crowd, starts = _rank_and_crowding(F, cv, limit)
    return _by_rank_and_crowding(rank, crowd, starts, limit)


@njit(cache=True)
def _by_rank_and_crowding(rank, crowd, starts, limit):
    """:func:`_sort_population`'s permutation (and rank and crowding in its order) from the
    rank, crowding and front offsets."""
    n = rank.shape[0]
    perm = np.empty(n, dtype=np.int64)
    fill = starts[:-1].copy()
    for i in range(n):
        perm[fill[rank[i] - 1]] = i
        fill[rank[i] - 1] += 1
    vals = np.empty(n)
    so = np.empty(n, dtype=np.int64)
    seg = np.empty(n, dtype=np.int64)
    for k in range(len(starts) - 1):
        s0, s1 = starts[k], starts[k + 1]
        if s0 >= limit:
            break
        size = s1 - s0
        if size < 2:
            continue
        for p in range(size):
            seg[p] = perm[s0 + p]
            vals[p] = -crowd[seg[p]]
        _stable_argsort(vals[:size], so[:size])
        for p in range(size):
            perm[s0 + p] = seg[so[p]]
    return perm, rank[perm], crowd[perm]


@njit(cache=True)
def _survive(F, cv, n_keep):
    """One generation's selection: sort the merged set, keep the first ``n_keep``, then rank,
    crowd and sort the survivors again (Yarpiz does both).  Indices into F, and their ranks."""
    perm, rank, _ = _sort_population(F, cv, n_keep)
    keep = perm[:n_keep]
    Fk = np.empty((n_keep, F.shape[1]))
    for p in range(n_keep):
        Fk[p] = F[keep[p]]
    if rank[n_keep - 1] == 1:  # every survivor in the first front (common once converged)
        perm2, rank, _ = _sort_one_front(Fk, n_keep)
    else:
        perm2, rank, _ = _sort_population(Fk, cv[keep], n_keep)
    return keep[perm2], rank


@njit(cache=True)
def _sort_one_front(F, limit):
    """:func:`_sort_population` of points that are all in the first front, as survivors from
    the first front of a larger set are: no point dominates another, and all have the least
    violation of that set, so each ranking path (:func:`_constrained_fronts`) makes them one
    front in index order; only the crowding is left to compute."""
    n = F.shape[0]
    order = np.arange(n)
    starts = np.array([0, n])
    return _by_rank_and_crowding(np.ones(n, dtype=np.int64), _crowding(F, order, starts, limit),
                                 starts, limit)


@njit(cache=True)
def _next_population(X, F, C, Y, FY, CY, n_keep):
    """Parents and offspring merged, sorted and truncated to ``n_keep`` (:func:`_survive`):
    the next population, its objectives, violations and ranks."""
    XM = np.concatenate((X, Y))
    FM = np.concatenate((F, FY))
    CM = np.concatenate((C, CY))
    idx, rank = _survive(FM, CM, n_keep)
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


@njit(cache=True)
def _compiled_steps(X, F, C, rank, rng, schedule, t0, t1, args, violation, cap, n_mu, sigma,
                    lower, upper, clamp):
    """:func:`step` for t = t0..t1 against the waypoint kernel (planner.optimizers.compiled),
    the same kernels and draws: the population after them, the evaluations spent, and the
    offspring whose evaluation was refused, if one was."""
    spent = 0
    N = X.shape[0]
    for t in range(t0, t1 + 1):
        pairs, n_mutants = schedule[t - 1, 0] // 2, schedule[t - 1, 1]
        n_u, n_z = draws(pairs, n_mutants, n_mu, X.shape[1])
        u = rng.random(n_u)
        z = rng.standard_normal(n_z)
        Y = _make_offspring(X, pairs, n_mutants, n_mu, sigma, u, z, lower, upper, clamp)
        FY, CY, ok = compiled.evaluate(Y, args, violation, spent, cap)
        if not ok:
            return X, F, C, rank, spent, Y, True
        spent += Y.shape[0]
        X, F, C, rank = _next_population(X, F, C, Y, FY, CY, N)
    return X, F, C, rank, spent, X, False


@dataclass(slots=True)
class State:
    X: np.ndarray  # the population, sorted by rank and crowding
    F: np.ndarray
    C: np.ndarray  # violations (0 without constraint domination)
    rank: np.ndarray
    schedule: np.ndarray  # (children, mutants) of each generation
    n_mu: int  # genes per mutant
    sigma: np.ndarray  # mutation step per gene


def start(run: Run, X: np.ndarray) -> State:
    """Evaluate and sort the initial population."""
    p, N = run.params, run.pop_size
    F, C = run.evaluate(X)
    perm, rank, _ = _sort_population(F, C, N)
    _, _, n_mu = offspring_counts(N, len(run.lower), p.p_crossover, p.p_mutation,
                                  p.mutation_rate)
    schedule = np.array(generations(p, N, run.iterations), dtype=np.int64).reshape(-1, 2)
    return State(X[perm], F[perm], C[perm], rank, schedule, n_mu,
                 p.sigma * (run.upper - run.lower))


def step(run: Run, s: State, t: int) -> None:
    """Generation t (section 7): children and mutants, evaluation, sort and truncation."""
    pairs, n_mutants = int(s.schedule[t - 1, 0]) // 2, int(s.schedule[t - 1, 1])
    n_u, n_z = draws(pairs, n_mutants, s.n_mu, len(run.lower))
    u = run.rng.random(n_u)
    z = run.rng.standard_normal(n_z)
    Y = _make_offspring(s.X, pairs, n_mutants, s.n_mu, s.sigma, u, z, run.lower, run.upper,
                        run.params.clamp_mutants)
    s.X, s.F, s.C, s.rank = _next_population(s.X, s.F, s.C, Y, *run.evaluate(Y), run.pop_size)


def compiled_steps(run: Run, s: State, t0: int, t1: int, args: tuple):
    """:func:`step` for t = t0..t1 in one compiled call (planner.optimizers.compiled)."""
    ev = run.evaluate
    s.X, s.F, s.C, s.rank, spent, Y, refused = _compiled_steps(
        s.X, s.F, s.C, s.rank, run.rng, s.schedule, t0, t1, args, ev.violation,
        ev.cap - ev.n_evals, s.n_mu, s.sigma, run.lower, run.upper, run.params.clamp_mutants)
    return spent, Y if refused else None


def output(run: Run, s: State) -> tuple[np.ndarray, np.ndarray]:
    """F1 of the final population; with a tolerance, without near copies (section 2.1)."""
    first = s.rank == 1
    XF, FF = s.X[first], s.F[first]
    if run.params.dedupe_tol is not None:
        keep = dedupe(FF, run.params.dedupe_tol)
        XF, FF = XF[keep], FF[keep]
    return XF, FF


ALGORITHM = Algorithm("nsga2", Nsga2Params, PRESETS, start, step, output, steps, budget,
                      compiled_steps)
