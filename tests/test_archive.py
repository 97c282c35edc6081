"""The archive library (docs/optimizers.md section 2) against plain-numpy oracles and brute force.

Every compiled kernel of planner/optimizers/archive is checked against tests/oracles, spin for
spin where both consume the same uniforms, and against hand-worked cases.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from oracles import archive_numpy as O

from planner.optimizers.archive import DUPLICATES, dominance, grid, niche, nondominated_mask, wheels
from planner.optimizers.archive.dominance import Archive

NO_ORDER = np.empty(0, dtype=np.int64)  # an archive's f1 order, unknown: merge sorts afresh

# small integer grids make ties and exact duplicates common
fronts = arrays(np.float64, st.tuples(st.integers(1, 40), st.just(2)),
                elements=st.integers(0, 6).map(float))
finite = st.floats(-3, 3, allow_nan=False, width=32)
coarse = st.integers(0, 4).map(float)
fronts2 = arrays(np.float64, st.tuples(st.integers(1, 60), st.just(2)),
                 elements=st.one_of(finite, coarse))


# ------------------------------------------------------------------------------------------
# dominance and duplicates (2.1)


@settings(max_examples=150, deadline=None)
@given(fronts, st.sampled_from(DUPLICATES))
def test_nondominated_mask_matches_brute_force(F, duplicates):
    assert np.array_equal(nondominated_mask(F, duplicates), O.nondominated_brute(F, duplicates))


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 25), st.just(3)),
              elements=st.integers(0, 4).map(float)), st.sampled_from(DUPLICATES))
def test_general_m_objective_path(F, duplicates):
    assert np.array_equal(nondominated_mask(F, duplicates), O.nondominated_brute(F, duplicates))


@pytest.mark.parametrize("m", [2, 3])
def test_compiled_nondominated_mask_matches_numpy(m):
    rng = np.random.default_rng(m)
    for trial in range(300):
        n = int(rng.integers(1, 60))
        F = rng.integers(0, 5, (n, m)).astype(float) if trial % 2 else rng.random((n, m))
        for mode, name in enumerate(DUPLICATES):
            np.testing.assert_array_equal(dominance.nondominated(F, mode),
                                          O.nondominated_brute(F, name))
        np.testing.assert_array_equal(dominance.nondominated(F, 0),
                                      O.nondominated_mask_general(F))


def test_dominates():
    for a, b in [([1.0, 2.0], [1.0, 3.0]), ([1.0, 2.0], [1.0, 2.0]), ([0.0, 5.0], [1.0, 2.0]),
                 ([2.0, 2.0], [1.0, 2.0])]:
        a, b = np.array(a), np.array(b)
        assert dominance.dominates(a, b) == O.dominates(a, b)


@settings(max_examples=120, deadline=None)
@given(fronts2)
def test_dedupe_matches_the_definition(F):
    assert np.array_equal(dominance.dedupe(F, 1e-12), O.dedupe_mask(F, 1e-12))
    assert np.array_equal(dominance.dedupe(F, 0.5), O.dedupe_mask(F, 0.5))


@settings(max_examples=80, deadline=None)
@given(fronts, fronts, st.sampled_from(DUPLICATES), st.sampled_from([None, 0.0, 0.5]))
def test_merge_matches_the_oracle(FA, F, duplicates, tol):
    FA = FA[O.nondominated_brute(FA, duplicates)]
    if tol is not None:  # an archive is free of near copies (the merge keeps it so)
        FA = FA[O.dedupe_mask(FA, tol)]
    XA, X = FA[:, :1] + 0.25, F[:, :1] + 0.25
    mode = DUPLICATES.index(duplicates)
    XM, FM, _, _ = dominance.merge(Archive(XA, FA, np.zeros(len(FA)), NO_ORDER), X, F,
                                   np.zeros(len(F)), mode,
                                   dominance.KEEP_EVERY_COPY if tol is None else tol)
    XO, FO = O.merge_archive(XA, FA, X, F, duplicates, tol)
    np.testing.assert_array_equal(FM, FO)
    np.testing.assert_array_equal(XM, XO)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(0, 60), st.just(2)),
              elements=st.sampled_from([0.0, 0.5, 1.0, 2.0, np.nan, -0.0, np.inf])))
def test_lex_order_is_numpys_lexsort(F):
    """Rows by (f1, f2), ties by row, NaN f2 last; coarse values make long runs of ties.  NaN
    f1 is left out: lex_order keeps such rows in row order at the end, lexsort sorts them by f2."""
    F[np.isnan(F[:, 0]), 0] = 3.0
    assert np.array_equal(dominance.lex_order(F), np.lexsort((F[:, 1], F[:, 0])))


def test_merge_archive_puts_old_members_first():
    XA, FA = np.array([[0.0], [1.0]]), np.array([[1.0, 2.0], [2.0, 1.0]])
    X, F = np.array([[2.0], [3.0]]), np.array([[1.0, 2.0], [3.0, 3.0]])
    XM, FM, _, _ = dominance.merge(Archive(XA, FA, np.zeros(2), NO_ORDER), X, F, np.zeros(2),
                                   DUPLICATES.index("first"), -1.0)
    assert XM[:, 0].tolist() == [0.0, 1.0]


# ------------------------------------------------------------------------------------------
# roulette wheels (2.4)


def test_roulette_fallbacks():
    rng = np.random.default_rng(0)
    assert wheels.mirjalili(np.zeros(4), 0.0, 0.3) == -1
    assert O.roulette_mirjalili(np.zeros(4), rng) == -1
    assert O.roulette_mirjalili(-np.ones(4), rng) in (0, -1)
    w = -np.ones(4)
    assert wheels.mirjalili(w, wheels.total(w), 0.3) in (0, -1)
    # the Yarpiz wheel: one empty-wheel rule, the first occupied entry (-1 if none)
    assert wheels.yarpiz(np.zeros(4), 0.5) == -1
    assert wheels.yarpiz(np.array([np.inf, 1.0]), 0.5) == 0
    assert O.roulette_yarpiz(np.array([np.inf, 1.0]), rng) == 0
    assert wheels.yarpiz(np.array([0.0, np.inf, 2.0]), 0.5) == 1  # first *occupied* slot
    assert wheels.yarpiz(np.array([0.0, 2.0, 2.0]), 1.0) == 2  # u = 1 is the last sum
    w = np.array([1.0, 3.0])
    counts = np.bincount([wheels.mirjalili(w, 4.0, rng.random()) for _ in range(4000)])
    assert 0.2 < counts[0] / 4000 < 0.3
    counts = np.bincount([O.roulette_mirjalili(w, rng) for _ in range(4000)])
    assert 0.2 < counts[0] / 4000 < 0.3


def test_mirjalili_wheel_matches_the_oracle():
    rng = np.random.default_rng(1)
    for _ in range(200):
        w = rng.random(int(rng.integers(1, 12))) * 5
        u = rng.random()
        assert wheels.mirjalili(w, wheels.total(w), u) == O.roulette_mirjalili(w, O.Scripted([u]))
    # no index whose partial sum exceeds the threshold -> -1, the caller takes the first
    assert wheels.mirjalili(np.zeros(4), 0.0, 0.3) == -1
    w = np.array([1.0, np.inf, 2.0])  # a zero count's 1/0
    assert wheels.mirjalili(w, wheels.total(w), 0.3) == -1
    w = -np.array([3.0, 2.0, 1.0])
    assert wheels.mirjalili(w, wheels.total(w), 0.7) in (-1, 0)
    assert O.roulette_mirjalili(np.zeros(4), O.Scripted([0.3])) == -1


def test_yarpiz_wheel_matches_the_oracle():
    rng = np.random.default_rng(1)
    for _ in range(300):
        w = rng.integers(1, 9, int(rng.integers(1, 7))).astype(float) ** -4.0
        u = rng.random()
        assert wheels.yarpiz(w, u) == O.roulette_yarpiz(w, O.Scripted([u]))
    for _ in range(300):  # with empty cells (weight 0) among them
        w = rng.integers(0, 4, int(rng.integers(1, 7))).astype(float)
        u = rng.random()
        assert wheels.yarpiz(w, u) == O.roulette_yarpiz(w, O.Scripted([u]))


# ------------------------------------------------------------------------------------------
# niche archive (2.2)


@settings(max_examples=100, deadline=None)
@given(fronts, st.floats(1.0, 40.0))
def test_niche_counts_match_brute_force(F, divisor):
    r = (F.max(0) - F.min(0)) / divisor
    brute = [sum(all(abs(F[j, k] - F[i, k]) < r[k] for k in range(2)) for j in range(len(F)))
             for i in range(len(F))]
    assert np.array_equal(niche.counts(F, divisor, False), brute)
    assert np.array_equal(O.niche_counts(F, divisor), brute)
    assert np.all(niche.counts(F, divisor, True) >= 1)


def test_niche_counts_match_the_oracle():
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 40, 150):
        F = rng.random((n, 2))
        for at_least_one in (False, True):
            np.testing.assert_array_equal(niche.counts(F, 20.0, at_least_one),
                                          O.niche_counts(F, 20.0, at_least_one))
    # one member: the range is zero, so the count is 0 (2.2), lifted to 1 in clean mode
    assert niche.counts(np.array([[1.0, 2.0]]), 20.0, False)[0] == 0.0
    assert niche.counts(np.array([[1.0, 2.0]]), 20.0, True)[0] == 1.0


@settings(max_examples=80, deadline=None)
@given(fronts, st.floats(1.0, 40.0), st.booleans(), st.floats(0.0, 0.999))
def test_leader_matches_the_oracle(F, divisor, refresh, u):
    assert niche.leader(F, divisor, refresh, u) == O.select_leader_by_niche(
        F, O.Scripted([u]), divisor, refresh)
    # a one-member archive: count 0, an infinite weight, the wheel fails, member 0 leads
    assert niche.leader(F[:1], divisor, False, u) == 0


def test_an_empty_archive_has_no_leader():
    with pytest.raises(ValueError, match="archive is empty"):
        niche.leader(np.empty((0, 2)), 20.0, False, 0.5)


@settings(max_examples=60, deadline=None)
@given(fronts, st.integers(1, 30), st.integers(0, 2**31), st.booleans())
def test_deletion_keeps_capacity_and_members(F, capacity, seed, refresh):
    extra = len(F) - capacity
    if extra <= 0:
        return
    u = np.random.default_rng(seed).random(len(F))
    for alive in (niche.delete_by_spins(F, extra, u, 20.0, refresh),
                  niche.delete_by_keys(F, extra, np.log(u), 20.0)):
        assert alive.sum() == capacity  # no member removed twice, none invented


def test_refreshed_deletion_matches_the_oracle():
    """Clean deletion (counts refreshed after each removal) = the oracle's sequential wheel."""
    rng = np.random.default_rng(2)
    for n, cap in ((30, 20), (60, 10), (150, 100), (120, 100)):
        x = np.sort(rng.random(n))
        F = np.column_stack([x, 1 - np.sqrt(x) + 0.02 * rng.random(n)])
        F = F[nondominated_mask(F)]
        X = rng.random((len(F), 2))
        cap = min(cap, len(F) - 1)
        u = rng.random(len(F) - cap)
        alive = niche.delete_by_spins(F, len(F) - cap, u, 20.0, True)
        _, F_ref = O.delete_by_niche(X, F, cap, O.Scripted(u), 20.0, refresh=True)
        np.testing.assert_array_equal(F[alive], F_ref)


@settings(max_examples=60, deadline=None)
@given(fronts, st.integers(1, 30), st.integers(0, 2**31), st.booleans())
def test_spun_deletion_matches_the_oracle(F, capacity, seed, refresh):
    extra = len(F) - capacity
    if extra <= 0:
        return
    X = np.arange(len(F), dtype=float)[:, None]
    u = np.random.default_rng(seed).random(extra)
    alive = niche.delete_by_spins(F, extra, u, 20.0, refresh)
    X_ref, _ = O.delete_by_niche(X, F, capacity, O.Scripted(u), 20.0, refresh=refresh)
    np.testing.assert_array_equal(X[alive], X_ref)


def test_fixed_count_deletion_is_the_sequential_wheel():
    """Reference deletion: counts once [quirk], one Mirjalili spin per removal (2.2)."""
    rng = np.random.default_rng(3)
    x = np.sort(rng.random(40)) ** 2  # crowded near f1 = 0, so the counts differ
    F = np.column_stack([x, 1 - np.sqrt(x)])
    n_remove = 15
    u = rng.random(n_remove)
    counts = O.niche_counts(F, 20.0)
    alive = np.ones(len(F), dtype=bool)
    for s in range(n_remove):
        idx = np.flatnonzero(alive)
        alive[idx[max(O.roulette_mirjalili(counts[idx], O.Scripted([u[s]])), 0)]] = False
    np.testing.assert_array_equal(niche.delete_by_spins(F, n_remove, u, 20.0, False), alive)
    # all-zero counts: every spin fails and the first survivor goes
    same = np.zeros((5, 2))
    np.testing.assert_array_equal(niche.delete_by_spins(same, 2, u, 20.0, False),
                                  [False, False, True, True, True])


@settings(max_examples=120, deadline=None)
@given(fronts, st.integers(0, 40), st.integers(0, 2**31), st.booleans())
def test_keyed_deletion_matches_the_oracle(F, n_remove, seed, coarse):
    """Coarse uniforms make ties among the keys, and u = 0 infinite ones, as count-0 members
    have: ties go in archive order."""
    n_remove = min(n_remove, len(F))
    rng = np.random.default_rng(seed)
    u = rng.choice([0.0, 0.25, 0.5], len(F)) if coarse else rng.random(len(F))
    with np.errstate(divide="ignore"):
        log_u = np.log(u)
    np.testing.assert_array_equal(niche.delete_by_keys(F, n_remove, log_u, 20.0),
                                  O.delete_by_keys(F, n_remove, u, 20.0))


def test_keyed_deletion_is_weighted_sampling_by_count():
    """One removal by keys picks member i with probability count_i / sum(count)."""
    F = np.array([[0.0, 1.0], [0.01, 0.99], [0.02, 0.98], [1.0, 0.0]])
    c = niche.counts(F, 20.0, False)
    rng = np.random.default_rng(4)
    n = 20000
    gone = np.zeros(4)
    for _ in range(n):
        gone += ~niche.delete_by_keys(F, 1, np.log(rng.random(4)), 20.0)
    np.testing.assert_allclose(gone / n, c / c.sum(), atol=0.01)


# ------------------------------------------------------------------------------------------
# hypercube grid (2.3)


def test_edges_are_spaced_per_objective():
    """An objective of zero range does not move the other objective's edges (numpy's linspace
    over both at once would, by an ulp: 3 * 0.2 is not 3 / 5)."""
    edges = grid.edges(np.array([[0.0, 0.0], [0.0, 1.0]]), 6, 0.0)
    np.testing.assert_array_equal(edges[0], np.zeros(6))
    np.testing.assert_array_equal(edges[1], np.arange(6) * 0.2)
    assert edges[1, 3] == 3 * 0.2 != 0.6


def test_grid_indexing_at_edges_and_open_cells():
    F = np.array([[0.0, 0.0], [10.0, 10.0]])
    edges = grid.edges(F, 9, 0.1)  # MOGWO: 9 edges, 10 cells per objective
    assert edges.shape == (2, 9) and np.isclose(edges[0, 0], -1.0) and np.isclose(edges[0, -1], 11)
    # the inflated minimum sits on the first edge: first inner cell (index 1)
    assert grid.index(np.array([[-1.0, -1.0]]), edges)[0] == 1 * 10 + 1
    # below / above the range: the open cells 0 and 9
    assert grid.index(np.array([[-5.0, 50.0]]), edges)[0] == 0 * 10 + 9
    cells = grid.index(F, edges)
    assert len(set(cells.tolist())) == 2


@settings(max_examples=120, deadline=None)
@given(fronts2, st.integers(1, 12), st.sampled_from([0.0, 0.1, 0.5]))
def test_grid_matches_the_oracle(F, n_edges, alpha):
    edges = grid.edges(F, n_edges, alpha)
    np.testing.assert_array_equal(edges, O.grid_edges(F, n_edges, alpha))  # bit for bit
    np.testing.assert_array_equal(grid.edges(F[:, ::-1].copy(), n_edges, alpha), edges[::-1])
    probe = np.vstack([F, F + 0.3, F - 7.0, edges.T, [[np.nan, 0.0], [0.0, np.nan]]])
    np.testing.assert_array_equal(grid.index(probe, edges), O.grid_index(probe, edges))


def test_grid_index_matches_the_oracle_on_spread_points():
    rng = np.random.default_rng(0)
    for n in (1, 3, 50, 150):
        F = rng.random((n, 2)) * [3.0, 7.0]
        edges = grid.edges(F, 9, 0.1)
        np.testing.assert_array_equal(edges, O.grid_edges(F, 9, 0.1))
        probe = np.vstack([F, rng.random((40, 2)) * 12 - 3, edges.T])
        np.testing.assert_array_equal(grid.index(probe, edges), O.grid_index(probe, edges))
    # a single member: zero range, every edge at the value, which lands in the top open cell
    one = np.array([[0.5, 0.5]])
    assert grid.index(one, grid.edges(one, 9, 0.1))[0] == 9 * 10 + 9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 6), min_size=1, max_size=40), st.integers(0, 2**32 - 1),
       st.sampled_from([(grid.EXP, 2.0), (grid.POWER, 4.0)]))
def test_leader_and_deletion_roulettes_match_the_oracle(cells, seed, form_pressure):
    form, pressure = form_pressure
    cells = np.array(cells, dtype=np.int64)
    u = np.random.default_rng(seed).random(2 * len(cells))

    def weight(p):
        return lambda n: np.exp(p * n) if form == grid.EXP else n ** p

    leaders = grid.leaders(cells, form, -pressure, u)
    rng = O.Scripted(u)
    for k in leaders:
        assert k == O.grid_select(cells, rng, weight(-pressure))
    n_remove = len(cells) // 2
    alive = grid.delete(cells, n_remove, form, pressure, u)
    assert np.array_equal(alive, O.grid_delete(cells, n_remove, O.Scripted(u), weight(pressure)))


def test_grid_select_and_delete():
    rng = np.random.default_rng(5)
    cells = np.array([7, 7, 7, 3])
    picks = grid.leaders(cells, grid.EXP, -2.0, rng.random(2 * 3000))
    assert np.mean(picks == 3) > 0.9  # the sparse cell is preferred
    alive = grid.delete(cells, 2, grid.POWER, 2.0, rng.random(4))
    assert alive.sum() == 2


def test_grid_deletion_thins_crowded_cells():
    cells = np.array([1] * 8 + [2, 3])
    u = np.random.default_rng(3).random(2 * 3)
    alive = grid.delete(cells, 3, grid.POWER, 2.0, u)
    assert alive.sum() == 7
    survivors = np.bincount(cells[alive], minlength=4)
    assert survivors[1] >= 5  # weights 64:1:1, then 49:1:1, 36:1:1
    assert grid.delete(cells, 10, grid.POWER, 2.0, np.full(20, 0.5)).sum() == 0


def test_weights():
    # planner.fpmath's exp and pow (the same bits on every CPU) are within an ulp or two of
    # the C library's, not correctly rounded: 3.0 ** 2 comes out 1 ulp above 9
    np.testing.assert_array_max_ulp(grid.weights(3, grid.POWER, 2.0), [0.0, 1.0, 4.0, 9.0], 2)
    np.testing.assert_array_max_ulp(grid.weights(2, grid.EXP, -2.0),
                                    [0.0, np.exp(-2), np.exp(-4)], 2)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 40), st.integers(0, 40)), min_size=1, max_size=60),
       st.floats(1.0, 40.0), st.integers(0, 2**32 - 1))
def test_niche_counts_on_a_staircase_match_brute_force(steps, divisor, seed):
    """An archive is a staircase (f2 falls as f1 rises): its counts come from two windows that
    slide along the f1 order.  Coarse grids make ties, copies and values exactly a radius apart;
    dead rows (a deletion's survivors) are skipped."""
    f1 = np.cumsum([a for a, _ in steps]) / 8.0
    f2 = -np.cumsum([b for _, b in steps]) / 8.0
    rng = np.random.default_rng(seed)
    F = np.column_stack([f1, f2])[rng.permutation(len(steps))]
    alive = rng.random(len(F)) < 0.8
    alive[0] = True
    r = niche.radius(F, alive, divisor)
    got = niche._counts(F, alive, r)
    live = np.flatnonzero(alive)
    brute = np.zeros(len(F))
    for i in live:
        brute[i] = sum(all(abs(F[j, k] - F[i, k]) < r[k] for k in range(2)) for j in live)
    assert np.array_equal(got, brute)


@settings(max_examples=150, deadline=None)
@given(fronts2, st.lists(fronts2, min_size=1, max_size=4), st.integers(0, 2), st.booleans(),
       st.sampled_from([-1.0, 0.0, 0.05]), st.integers(0, 2**32 - 1))
def test_merge_lists_its_rows_by_f1_and_takes_that_order_back(FA0, batches, mode, violated, tol,
                                                               seed):
    """merge's f1 order is numpy's lexsort of the merged archive (f1, f2, then row); handed
    back, with deletions between the merges carried by dominance.suborder, it changes nothing:
    each merge keeps the rows a merge that sorts afresh keeps, and the niche counts taken with
    the order are the counts taken by sorting."""
    rng = np.random.default_rng(seed)
    FA = FA0[dominance.nondominated(FA0, 1)]  # an archive
    XA, CA = rng.random((len(FA), 2)), np.zeros(len(FA))
    order = np.empty(0, dtype=np.int64)  # unknown: the first merge sorts
    for F in batches:
        X = rng.random((len(F), 2))
        C = rng.integers(0, 2, len(F)) * 0.5 if violated else np.zeros(len(F))
        *got, by_f1 = dominance.merge(Archive(XA, FA, CA, order), X, F, C, mode, tol)
        *want, _ = dominance.merge(Archive(XA, FA, CA, NO_ORDER), X, F, C, mode, tol)
        for a, b in zip(got, want, strict=True):
            assert np.array_equal(a, b)
        XA, FA, CA = got
        assert np.array_equal(by_f1, np.lexsort((FA[:, 1], FA[:, 0])))
        if len(FA):
            assert np.array_equal(niche.counts(FA, 20.0, False, by_f1),
                                  niche.counts(FA, 20.0, False))
        alive = rng.random(len(FA)) < 0.7
        alive[:1] = True
        XA, FA, CA, order = XA[alive], FA[alive], CA[alive], dominance.suborder(by_f1, alive)
        assert np.array_equal(order, np.lexsort((FA[:, 1], FA[:, 0])))
        if len(FA):
            assert np.array_equal(niche.counts(FA, 20.0, True, order),
                                  niche.counts(FA, 20.0, True))
