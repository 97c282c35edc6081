"""Shared archive machinery (specs/optimizers.md section 2) against brute-force oracles."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from planner.optimizers import archive as A

# small integer grids make ties and exact duplicates common
fronts = arrays(np.float64, st.tuples(st.integers(1, 40), st.just(2)),
                elements=st.integers(0, 6).map(float))


def brute_nondominated(F, duplicates):
    n = len(F)
    dominated = [any(A.dominates(F[j], F[i]) for j in range(n) if j != i) for i in range(n)]
    out = []
    for i in range(n):
        same = [j for j in range(n) if np.array_equal(F[j], F[i])]
        if dominated[i]:
            out.append(False)
        elif duplicates == "keep":
            out.append(True)
        elif duplicates == "first":
            out.append(same[0] == i)
        else:
            out.append(len(same) == 1)
    return np.array(out, dtype=bool)


@settings(max_examples=150, deadline=None)
@given(fronts, st.sampled_from(["keep", "first", "drop"]))
def test_nondominated_mask_matches_brute_force(F, duplicates):
    assert np.array_equal(A.nondominated_mask(F, duplicates), brute_nondominated(F, duplicates))


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 25), st.just(3)),
              elements=st.integers(0, 4).map(float)), st.sampled_from(["keep", "first", "drop"]))
def test_general_m_objective_path(F, duplicates):
    assert np.array_equal(A.nondominated_mask(F, duplicates), brute_nondominated(F, duplicates))


@settings(max_examples=100, deadline=None)
@given(fronts, st.floats(1.0, 40.0))
def test_niche_counts_match_brute_force(F, divisor):
    r = (F.max(0) - F.min(0)) / divisor
    brute = [sum(all(abs(F[j, k] - F[i, k]) < r[k] for k in range(2)) for j in range(len(F)))
             for i in range(len(F))]
    assert np.array_equal(A.niche_counts(F, divisor), brute)
    assert np.all(A.niche_counts(F, divisor, at_least_one=True) >= 1)


@settings(max_examples=60, deadline=None)
@given(fronts, st.integers(1, 30), st.integers(0, 2**31), st.booleans())
def test_deletion_keeps_capacity_and_members(F, capacity, seed, refresh):
    X = np.arange(len(F), dtype=float)[:, None]
    X2, F2 = A.delete_by_niche(X, F, capacity, np.random.default_rng(seed), refresh=refresh)
    assert len(F2) == min(capacity, len(F))
    assert len(np.unique(X2)) == len(X2)  # no member removed twice, none invented
    assert np.array_equal(F[X2[:, 0].astype(int)], F2)


def test_roulette_fallbacks():
    rng = np.random.default_rng(0)
    assert A.roulette_mirjalili(np.zeros(4), rng) == -1
    assert A.roulette_mirjalili(-np.ones(4), rng) in (0, -1)
    assert A.roulette_yarpiz(np.zeros(4), rng) == 0
    assert A.roulette_yarpiz(np.array([np.inf, 1.0]), rng) == 0
    counts = np.bincount([A.roulette_mirjalili(np.array([1.0, 3.0]), rng) for _ in range(4000)])
    assert 0.2 < counts[0] / 4000 < 0.3


def test_grid_indexing_at_edges_and_open_cells():
    F = np.array([[0.0, 0.0], [10.0, 10.0]])
    edges = A.grid_edges(F, n_edges=9, alpha=0.1)  # MOGWO: 9 edges, 10 cells per objective
    assert edges.shape == (2, 9) and np.isclose(edges[0, 0], -1.0) and np.isclose(edges[0, -1], 11)
    # the inflated minimum sits on the first edge: first inner cell (index 1)
    assert A.grid_index(np.array([[-1.0, -1.0]]), edges)[0] == 1 * 10 + 1
    # below / above the range: the open cells 0 and 9
    assert A.grid_index(np.array([[-5.0, 50.0]]), edges)[0] == 0 * 10 + 9
    cells = A.grid_index(F, edges)
    assert len(set(cells.tolist())) == 2


def test_grid_select_and_delete():
    rng = np.random.default_rng(5)
    cells = np.array([7, 7, 7, 3])
    picks = [A.grid_select(cells, rng, lambda n: np.exp(-2.0 * n), "yarpiz") for _ in range(3000)]
    assert np.mean(np.array(picks) == 3) > 0.9  # the sparse cell is preferred
    alive = A.grid_delete(cells, 2, rng, lambda n: n**2, "mirjalili")
    assert alive.sum() == 2


def test_merge_archive_puts_old_members_first():
    XA, FA = np.array([[0.0], [1.0]]), np.array([[1.0, 2.0], [2.0, 1.0]])
    X, F = np.array([[2.0], [3.0]]), np.array([[1.0, 2.0], [3.0, 3.0]])
    XM, FM = A.merge_archive(XA, FA, X, F, "first")
    assert XM[:, 0].tolist() == [0.0, 1.0]
