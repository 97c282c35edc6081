"""MOGWO (docs/optimizers.md section 5): grid, leaders, archive update, schedule, ZDT1 quality.

The grid archive it uses is checked against its numpy oracle in tests/test_archive.py; here the
MOGWO column of section 2.3 (nGrid - 1 edges) and MOGWO's own leader draw and archive update.
What every optimizer promises (budget, invariants, seeds, parameters) is in
test_optimizer_contract.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from oracles import archive_numpy as O
from zdt_baseline import igd_plus_against_random_search

from planner.optimizers import minimize
from planner.optimizers import mogwo as G
from planner.optimizers.archive import grid, nondominated_mask
from planner.optimizers.archive.dominance import Archive
from planner.zdt import zdt1

DEFAULT_N_GRID = G.PRESETS["reference"].n_grid


def select_leaders(XA, cells, u, beta):
    """MOGWO's draw for an archive whose objectives are its positions (copies of a position
    are then copies of its objectives, as in a real archive), in their f1 order."""
    return G.select_leaders(XA, XA, np.lexsort((XA[:, 1], XA[:, 0])), cells, u, beta)


def spins(n: int) -> np.ndarray:
    """Evenly spread spins (n, 6): frequencies then follow the wheel's weights closely."""
    rng = np.random.default_rng(n)
    u = (np.arange(n) + 0.5) / n
    return np.column_stack([rng.permutation(u) for _ in range(G.N_SPINS)])


# ------------------------------------------------------------------------------------------
# hypercube grid (2.3, MOGWO column)


def test_grid_has_nine_edges_and_ten_cells_per_objective():
    F = np.array([[0.0, 10.0], [1.0, 5.0], [2.0, 0.0]])
    n_edges = DEFAULT_N_GRID - 1
    edges = grid.edges(F, n_edges, 0.1)
    assert edges.shape == (2, 9)
    np.testing.assert_array_equal(edges, O.grid_edges(F, 9, 0.1))  # bit for bit
    # inflated range: [min - 0.1 range, max + 0.1 range]
    np.testing.assert_allclose(edges[0, [0, -1]], [-0.2, 2.2])
    np.testing.assert_allclose(edges[1, [0, -1]], [-1.0, 11.0])
    e = edges[0]
    values = np.array([e[0] - 1.0, e[0], (e[0] + e[1]) / 2, e[1], e[4], e[-2], e[-1], 1e9])
    sub = grid.index(np.column_stack([values, np.full(len(values), e[0] - 5)]),
                           np.vstack([e, e])) // 10
    # below the first edge: open cell 0; at an edge: the cell above it (side="right");
    # at or beyond the last edge: open cell 9.  10 cells: 8 inner + 2 open.
    np.testing.assert_array_equal(sub, [0, 1, 1, 2, 5, 8, 9, 9])
    assert grid.index(np.array([[e[0] - 1, 1e9]]), np.vstack([e, e]))[0] == 0 * 10 + 9


# ------------------------------------------------------------------------------------------
# leader selection


def test_leader_weights_favour_sparse_cells():
    """Delta: cell weight occupancy^-beta, then a uniform member (2.3)."""
    XA = np.array([[0.1, 0.0], [0.2, 0.0], [0.3, 0.0]])
    cells = np.array([4, 7, 7])  # one lone member, two sharing a cell
    picks = select_leaders(XA, cells, spins(17000), 4.0)
    share = np.bincount(picks[:, 0], minlength=3) / len(picks)
    np.testing.assert_allclose(share, [16 / 17, 1 / 34, 1 / 34], atol=2e-3)


def test_three_distinct_leaders_when_possible():
    rng = np.random.default_rng(2)
    XA = rng.random((12, 2))
    cells = rng.integers(0, 5, 12)
    picks = select_leaders(XA, cells, rng.random((500, 6)), 4.0)
    assert np.all(picks[:, 0] != picks[:, 1])
    assert np.all(picks[:, 1] != picks[:, 2])
    assert np.all(picks[:, 0] != picks[:, 2])


def test_leader_exclusion_with_positional_duplicates_falls_back_to_full_archive():
    """rep2 / rep3 empty (every member at delta's position) -> the full archive [bug fixed]."""
    XA = np.array([[0.5, 0.5]] * 3)
    picks = select_leaders(XA, np.array([3, 3, 3]), spins(300), 4.0)
    for q in range(3):  # all three draws range over the whole archive
        assert set(picks[:, q]) == {0, 1, 2}
    # [p, p, q]: delta at p -> beta is q; delta at q -> beta among the p's.  rep3 is then empty
    # in both cases, so alpha comes from the full archive.
    XA = np.array([[0.1, 0.1], [0.1, 0.1], [0.9, 0.9]])
    picks = select_leaders(XA, np.array([0, 0, 8]), spins(3000), 4.0)
    for d, b in picks[:, :2]:
        assert not np.array_equal(XA[d], XA[b])
    assert set(picks[:, 2]) == {0, 1, 2}
    # two members: beta from rep2 (the other one), alpha independent from the full archive
    XA = np.array([[0.1, 0.1], [0.9, 0.9]])
    picks = select_leaders(XA, np.array([0, 8]), spins(400), 4.0)
    assert np.all(picks[:, 0] != picks[:, 1])
    assert set(picks[:, 2]) == {0, 1}
    # one member: all three coincide
    picks = select_leaders(XA[:1], np.array([0]), spins(10), 4.0)
    assert np.all(picks == 0)


def _partition(group: np.ndarray) -> set[frozenset]:
    return {frozenset(np.flatnonzero(group == g).tolist()) for g in np.unique(group)}


@pytest.mark.parametrize("seed", range(40))
def test_position_groups_along_the_f1_order_are_the_positions(seed):
    """The groups found along the archive's f1 order (objectives a function of the position,
    with ties in f1 between different positions, copies, and NaN objectives) are the sets of
    members at one position (numpy's unique rows), and each group's members are listed under
    it."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 40))
    spots = rng.integers(0, 6, (int(rng.integers(1, 12)), 2)) / 5.0  # few distinct positions
    XA = spots[rng.integers(0, len(spots), n)]
    FA = np.column_stack([np.round(XA[:, 0] + XA[:, 1], 1), XA[:, 0] - XA[:, 1]])
    if seed % 4 == 0:
        FA[XA[:, 0] == XA[0, 0], 0] = np.nan
    order = np.lexsort((FA[:, 1], FA[:, 0])) if seed % 2 else np.argsort(FA[:, 0], kind="stable")
    _, at = np.unique(XA, axis=0, return_inverse=True)
    group, gstart, members = G._position_groups(XA, FA, order)
    assert _partition(group) == _partition(at.ravel())
    assert np.array_equal(np.sort(members), np.arange(n))
    for g in range(len(gstart) - 1):
        assert set(group[members[gstart[g]:gstart[g + 1]]]) == {g}


def test_wolf_move_by_hand():
    XA = np.array([[0.2, 0.4], [0.6, 0.8], [0.5, 0.5]])
    X = np.array([[0.3, 0.3]])
    leaders = np.array([[0, 1, 2]])
    uC = np.array([[[0.5, 0.25], [0.75, 1.0], [0.0, 0.5]]])
    uA = np.array([[[0.1, 0.9], [0.3, 0.6], [0.8, 0.2]]])
    a = 1.5
    lo, hi = np.zeros(2), np.ones(2)

    def expected(scalar):
        acc = np.zeros(2)
        for q in range(3):
            L = XA[leaders[0, q]]
            D = np.abs(2 * uC[0, q] * L - X[0])
            r = np.full(2, uA[0, q, 0]) if (scalar and q > 0) else uA[0, q]
            acc += L - (2 * a * r - a) * D
        return np.clip(acc / 3, lo, hi)

    for scalar in (True, False):
        out = G.move_wolves(X, XA, leaders, uC, uA, a, lo, hi, scalar)
        np.testing.assert_allclose(out[0], expected(scalar))
    assert not np.allclose(expected(True), expected(False))


# ------------------------------------------------------------------------------------------
# archive update: duplicates, grid lag

NO_ORDER = np.empty(0, dtype=np.int64)  # the archive's f1 order, unknown: sorted afresh


def test_reference_keeps_duplicates_clean_dedupes():
    X = np.array([[0.0, 0.0], [0.0, 0.0], [0.5, 0.0], [0.5, 1e-15]])
    F = np.array([[0.0, 1.0], [0.0, 1.0], [0.5, 0.3], [0.5, 0.3 + 1e-13]])
    empty_X, empty_F, no_edges = np.empty((0, 2)), np.empty((0, 2)), np.empty((2, 9))
    none, zero = np.empty(0), np.zeros(len(F))  # violations: every point feasible
    u = np.zeros(8)
    FA = G.update_archive(Archive(empty_X, empty_F, none, NO_ORDER), no_edges, X, F, zero, u,
                          100, 0.1, 2.0, -1.0, True)[0].F
    assert len(FA) == 3  # DetermineDomination: the copies stand [quirk]; 0.3 + 1e-13 dominated
    FA = G.update_archive(Archive(empty_X, empty_F, none, NO_ORDER), no_edges, X, F, zero, u,
                          100, 0.1, 2.0, 1e-12, True)[0].F
    assert len(FA) == 2
    # near-duplicates within the tolerance: the earliest one (the archive's) stays
    Xa, Fa = X[2:3], F[2:3]
    Fn = np.array([[0.5 - 1e-13, 0.3 + 5e-13], [0.2, 0.6]])
    keep = nondominated_mask(np.vstack([Fa, Fn]), "keep")
    FA = G.update_archive(Archive(Xa, Fa, np.zeros(1), NO_ORDER), grid.edges(Fa, 9, 0.1), X[:2],
                          Fn, np.zeros(2), u, 100, 0.1, 2.0, 1e-12, True)[0].F
    survivors = np.vstack([Fa, Fn])[keep]
    np.testing.assert_array_equal(FA, survivors[O.dedupe_mask(survivors, 1e-12)])
    np.testing.assert_array_equal(FA, [[0.5, 0.3], [0.2, 0.6]])


def test_grid_rebuilt_after_overflow_and_reference_indices_lag():
    rng = np.random.default_rng(4)
    x = np.sort(rng.random(30))
    F = np.column_stack([x, 1 - np.sqrt(x)])
    X = np.column_stack([x, np.zeros(30)])
    old = grid.edges(F[:5] * 0.5, 9, 0.1)  # a stale grid, as after early iterations
    u = rng.random(60)
    for clean in (False, True):
        A, cells, edges = G.update_archive(Archive(np.empty((0, 2)), np.empty((0, 2)),
                                                   np.empty(0), NO_ORDER), old, X, F,
                                           np.zeros(30), u, 10, 0.1, 2.0,
                                           1e-12 if clean else -1.0, clean)
        FA = A.F
        assert len(FA) == 10
        np.testing.assert_array_equal(edges, O.grid_edges(FA, 9, 0.1))  # rebuilt on overflow
        if clean:
            np.testing.assert_array_equal(cells, O.grid_index(FA, edges))
        else:  # indexed on the grid of the merge, re-indexed only next iteration [quirk]
            np.testing.assert_array_equal(cells, O.grid_index(FA, old))


# ------------------------------------------------------------------------------------------
# schedule and evaluation pattern


def test_schedules():
    assert G.a_schedule(1, 100) == pytest.approx(1.98)
    assert G.a_schedule(100, 100) == 0.0
    assert G.steps(G.PRESETS["reference"], 50, 100) == 100
    assert G.steps(G.PRESETS["clean"], 50, 100) == 99
    assert G.a_schedule(99, 99) == 0.0
    assert G.a_schedule(1, 99) == pytest.approx(2 - 2 / 99)


@pytest.mark.parametrize(("variant", "evals"), [("reference", 5050), ("clean", 5000)])
def test_budget(variant, evals):
    calls = []

    def counted(U):
        calls.append(len(U))
        return zdt1(U)

    res = minimize("mogwo", counted, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                   rng=np.random.default_rng(0), variant=variant)
    assert res.n_evals == evals == sum(calls)
    assert len(calls) == evals // 50  # the initial wolves, then one sweep per iteration


# ------------------------------------------------------------------------------------------
# quality on ZDT1 with 2 variables, 50 x 100

SEEDS = (0, 1, 2, 3, 4)
# Measured IGD+ against 1001 points of the true front, seeds 0-4:
#   reference (5050 evals) 0.0105 0.0073 0.0063 0.0081 0.0096 (median 0.0081)
#   clean     (5000 evals) 0.0062 0.0084 0.0073 0.0084 0.0084 (median 0.0084)
#   random search, 5000 uniform points, non-dominated: 0.0207 0.0264 0.0197 0.0215 0.0249
#   (median 0.0215; over 20 seeds never below 0.019).
# The bound 0.012 on the median leaves MOGWO ~45 % headroom and random search nearly twice the
# bound; each seed must also beat random search on the same seed.
MEDIAN_BOUND = 0.012


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_zdt1_quality(variant):
    ours, rand = igd_plus_against_random_search("mogwo", variant, SEEDS)
    assert np.median(ours) < MEDIAN_BOUND < np.median(rand)
    assert all(a < b for a, b in zip(ours, rand, strict=True))
