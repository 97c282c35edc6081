"""NSGA-II, Yarpiz YPEA120 (docs/optimizers.md section 7) and its section 12 unit checks; what
every optimizer promises is in test_optimizer_contract.py."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from oracles import archive_numpy as O
from zdt_baseline import igd_plus_against_random_search

from planner.optimizers import minimize
from planner.optimizers.archive import sorting
from planner.optimizers.archive.sorting import crowding, fronts_2d, fronts_general, survive
from planner.optimizers.nsga2 import PRESETS, budget, clean_schedule, matlab_round, offspring_counts
from planner.zdt import zdt1, zdt_front

# ------------------------------------------------------------------------------------------
# the ranking kernels seen whole (every front, no truncation)


def rank_and_crowding(F: np.ndarray, general: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Non-domination rank (1 = first front) and crowding distance of each row of F.

    ``general=True`` forces Deb's O(M n^2) sort even for two objectives (the literal port).
    """
    F = np.ascontiguousarray(F, dtype=np.float64)
    if general:
        rank, order, starts = fronts_general(F)
        return rank, crowding(F, order, starts, len(F))
    rank, crowd, _ = sorting.rank_and_crowding(F, np.zeros(len(F)), len(F))
    return rank, crowd


def fronts(F: np.ndarray, general: bool = False) -> list[np.ndarray]:
    """The fronts of F as index arrays, each in Yarpiz's order."""
    F = np.ascontiguousarray(F, dtype=np.float64)
    use_2d = F.shape[1] == 2 and not general and not np.isnan(F).any()
    _, order, starts = fronts_2d(F, len(F)) if use_2d else fronts_general(F)
    return [order[starts[k]:starts[k + 1]] for k in range(len(starts) - 1)]


def sort_population(F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(perm, rank, crowding)``: F's rows ordered by rank, then crowding descending."""
    F = np.ascontiguousarray(F, dtype=np.float64)
    return sorting.sort_population(F, np.zeros(len(F)), len(F))


# ------------------------------------------------------------------------------------------


def test_offspring_counts_are_36_20_1():
    assert offspring_counts(50, 2) == (36, 20, 1)
    assert offspring_counts(50, 2, p_crossover=0.5) == (26, 20, 1)  # 2 round(12.5) = 26
    assert offspring_counts(50, 100) == (36, 20, 2)  # ceil(0.02 * 100) genes
    assert matlab_round(2.5) == 3 and matlab_round(12.5) == 13 and round(12.5) == 12


def test_clean_schedule_spends_exactly_the_budget():
    sched = clean_schedule(50, 100, 36, 20)
    assert sched[:-1] == [(36, 20)] * 88 and sched[-1] == (22, 0)
    assert 50 + sum(c + m for c, m in sched) == 5000
    for N, T in [(10, 3), (20, 7), (50, 2), (7, 11)]:
        n_c, n_m, _ = offspring_counts(N, 2)
        assert N + sum(c + m for c, m in clean_schedule(N, T, n_c, n_m)) == N * T


def test_crowding_with_a_zero_range_gives_no_nan():
    # a first front made of four clones and a second front of three clones: 0/0 in the
    # reference; the ends get inf as always and the interiors 0
    F = np.array([[1.0, 1.0]] * 4 + [[2.0, 2.0]] * 3)
    rank, crowd = rank_and_crowding(F)
    assert list(rank) == [1, 1, 1, 1, 2, 2, 2]
    assert not np.isnan(crowd).any()
    assert np.isinf(crowd).sum() == 4 and np.sum(crowd == 0) == 3
    _, _, sorted_crowd = sort_population(F)
    assert not np.isnan(sorted_crowd).any()


def test_crowding_by_hand():
    F = np.array([[0.0, 3.0], [1.0, 2.0], [2.0, 1.0], [3.0, 0.0], [3.0, 3.0]])
    rank, crowd = rank_and_crowding(F)
    assert list(rank) == [1, 1, 1, 1, 2]
    assert np.isinf(crowd[[0, 3, 4]]).all()
    assert np.allclose(crowd[[1, 2]], 2 * (2 / 3))


def test_sort_population_is_rank_then_crowding_descending():
    rng = np.random.default_rng(0)
    F = rng.random((60, 2))
    perm, rank, crowd = sort_population(F)
    assert sorted(perm) == list(range(60))
    assert np.all(np.diff(rank) >= 0)
    for r in np.unique(rank):
        c = crowd[rank == r]
        assert np.all(c[:-1] >= c[1:])  # (inf - inf is NaN, so no np.diff)


def _peel(F):
    """Ranks by repeatedly removing the non-dominated set, O(n^3): the definition."""
    rank = np.zeros(len(F), dtype=int)
    left = np.arange(len(F))
    r = 1
    while left.size:
        nd = O.nondominated_mask_general(F[left])
        rank[left[nd]] = r
        left = left[~nd]
        r += 1
    return rank


lattice = hnp.arrays(np.float64, st.tuples(st.integers(1, 40), st.just(2)),
                     elements=st.integers(0, 6).map(float))
reals = hnp.arrays(np.float64, st.tuples(st.integers(1, 40), st.just(2)),
                   elements=st.floats(-5, 5, allow_nan=False, width=32))


@settings(max_examples=150, deadline=None)
@given(st.one_of(lattice, reals))
def test_2d_sort_equals_yarpiz_sort(F):
    """The O(n log n) two-objective path gives Deb's ranks, and the same fronts in the same
    (Yarpiz) order and the same crowding as the literal O(M n^2) port."""
    rank, crowd = rank_and_crowding(F)
    rank_g, crowd_g = rank_and_crowding(F, general=True)
    assert np.array_equal(rank, _peel(F))
    assert np.array_equal(rank, rank_g) and np.array_equal(crowd, crowd_g)
    assert all(np.array_equal(a, b) for a, b in zip(fronts(F), fronts(F, general=True),
                                                    strict=True))
    assert not np.isnan(crowd).any()


def crowding_by_definition(F: np.ndarray, fronts_: list[np.ndarray]) -> np.ndarray:
    """Yarpiz ``CalcCrowdingDistance`` read literally: per front and objective a stable sort
    of the members in front order, infinite ends, interior gaps over the range (none when the
    range is zero)."""
    crowd = np.zeros(len(F))
    for members in fronts_:
        if len(members) <= 2:
            crowd[members] = np.inf
            continue
        for k in range(F.shape[1]):
            v = F[members, k]
            so = np.argsort(v, kind="stable")
            span = abs(v[so[0]] - v[so[-1]])
            crowd[members[so[0]]] += np.inf
            if span > 0:
                for p in range(1, len(members) - 1):
                    crowd[members[so[p]]] += abs(v[so[p + 1]] - v[so[p - 1]]) / span
            crowd[members[so[-1]]] += np.inf
    return crowd


@settings(max_examples=200, deadline=None)
@given(st.one_of(lattice, reals, hnp.arrays(np.float64, st.tuples(st.integers(1, 40),
                                                                  st.just(3)),
                                            elements=st.integers(0, 3).map(float))))
def test_crowding_is_yarpiz_crowding(F):
    """The kernel's crowding (which takes a two-objective front's f2 order from its f1 order)
    is the literal definition on every front, clones and three objectives included."""
    F = np.ascontiguousarray(F)
    for general in (False, True):
        _, crowd = rank_and_crowding(F, general)
        assert np.array_equal(crowd, crowding_by_definition(F, fronts(F, general)))


@settings(max_examples=150, deadline=None)
@given(st.one_of(lattice, reals), st.integers(1, 40))
def test_sorting_and_truncation_follow_yarpiz(F, n_keep):
    """SortPopulation is a stable sort by crowding descending, then a stable sort by rank;
    one generation keeps the first N of that order and sorts the survivors again.  The
    kernels take shortcuts (fronts past the cut are not crowded) that must not show."""
    rank, crowd = rank_and_crowding(F, general=True)
    by_crowd = np.argsort(-crowd, kind="stable")
    perm = by_crowd[np.argsort(rank[by_crowd], kind="stable")]
    assert np.array_equal(sort_population(F)[0], perm)
    n_keep = min(n_keep, len(F))
    keep = perm[:n_keep]
    rank2, crowd2 = rank_and_crowding(F[keep], general=True)
    by_crowd = np.argsort(-crowd2, kind="stable")
    perm2 = by_crowd[np.argsort(rank2[by_crowd], kind="stable")]
    idx, r = survive(np.ascontiguousarray(F), np.zeros(len(F)), n_keep)
    assert np.array_equal(idx, keep[perm2]) and np.array_equal(r, rank2[perm2])


@pytest.mark.parametrize("seed", range(10))
def test_survivors_of_the_first_front_are_sorted_as_yarpiz_sorts_them(seed):
    """When every survivor comes from the first front (the common case once a run has
    converged) the second sort takes a shortcut; it must give Yarpiz's order all the same:
    clones on a front of 60 points, and 20 dominated points behind it."""
    rng = np.random.default_rng(seed)
    f1 = rng.integers(0, 30, 60) / 30.0  # clones: repeated f1 values on one front
    front = np.column_stack([f1, 1.0 - f1])
    F = np.ascontiguousarray(rng.permutation(np.vstack([front, front[:20] + 0.5])))
    n_keep = int(rng.integers(2, 50))
    perm = sort_population(F)[0]
    keep = perm[:n_keep]
    rank2, crowd2 = rank_and_crowding(F[keep], general=True)
    assert (rank2 == 1).all()
    by_crowd = np.argsort(-crowd2, kind="stable")
    idx, r = survive(F, np.zeros(len(F)), n_keep)
    assert np.array_equal(idx, keep[by_crowd]) and (r == 1).all()


def test_three_objectives_use_the_general_sort():
    rng = np.random.default_rng(2)
    F = rng.integers(0, 4, (40, 3)).astype(float)
    rank, crowd = rank_and_crowding(F)
    assert np.array_equal(rank, _peel(F)) and not np.isnan(crowd).any()


def test_budgets():
    for variant, expected in [("reference", 50 + (36 + 20) * 100), ("clean", 5000)]:
        assert budget(PRESETS[variant], 50, 100).needed == expected
    res = minimize("nsga2", zdt1, np.zeros(2), np.ones(2), pop_size=50, iterations=10,
                   rng=np.random.default_rng(1), p_crossover=0.5)
    assert res.n_evals == 50 + (26 + 20) * 10


def test_reference_mutants_leave_the_box_clean_ones_do_not():
    seen = {}

    def recording(variant):
        def fun(X):
            seen[variant] = min(seen.get(variant, 0.0), X.min(), 1.0 - X.max())
            return zdt1(X)
        return fun

    for variant in ("reference", "clean"):
        minimize("nsga2", recording(variant), np.zeros(2), np.ones(2), pop_size=50,
                 iterations=30, rng=np.random.default_rng(4), variant=variant)
    assert seen["reference"] < 0.0  # unclamped mutants [quirk]
    assert seen["clean"] == 0.0 or seen["clean"] > -1e-15


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_quality_on_zdt1_beats_random_search(variant):
    """IGD+ on 2-variable ZDT1 at 50 x 100, seeds 0-9, against a 1000-point front.

    Measured: reference median 0.0069 (seeds 0.0063-0.0080), clean 0.0066 (0.0062-0.0076).
    NSGA-II outputs at most 50 points, and 50 points spread perfectly along the front score
    0.0047, so these are within 1.5x of what its output size allows.  A random search with
    the same 5000 evaluations (its non-dominated subset) scores 0.0175-0.0229, median 0.0204.
    The bound 0.010 is met by every seed of ours and by no seed of random search; the median
    bound 0.0075 is a third of random search's median.
    """
    ours, rand = igd_plus_against_random_search("nsga2", variant, range(10),
                                                front=zdt_front("zdt1", 1000),
                                                random_seed_offset=100)
    assert max(ours) < 0.010 < min(rand)
    assert np.median(ours) < 0.0075
