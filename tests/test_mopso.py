"""MOPSO, Yarpiz YPEA121 (docs/optimizers.md section 6) and its section 12 unit checks.

The grid archive it uses is checked against its numpy oracle in tests/test_archive.py; here the
MOPSO column of section 2.3 (nGrid + 1 edges), the particles and the repository.  What every
optimizer promises (budget, invariants, seeds, parameters) is in test_optimizer_contract.py.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from oracles import archive_numpy as O
from zdt_baseline import igd_plus_against_random_search

from planner.optimizers import minimize, parameters
from planner.optimizers.archive import grid, nondominated_mask
from planner.optimizers.archive.dominance import KEEP_EVERY_COPY, empty
from planner.optimizers.driver import budget_cap
from planner.optimizers.mopso import PRESETS, _fly, budget, expected_mutants, mutation_probability
from planner.zdt import zdt_front


def test_mutation_schedule():
    assert mutation_probability(1, 100) == 1.0
    assert mutation_probability(10, 100) == pytest.approx(0.39, abs=0.005)
    assert mutation_probability(30, 100) == pytest.approx(0.03, abs=0.002)
    assert mutation_probability(100, 100) == 0.0
    assert mutation_probability(1, 1) == 1.0  # T = 1: 0/0 in the formula
    # about 9.5 N extra evaluations over 100 iterations (section 6), so about 5525 in all
    assert 50 + 5000 + expected_mutants(50, 100) == pytest.approx(5525, abs=5)
    for variant, cap in (("reference", 6000), ("clean", 5000)):
        assert budget_cap(variant, 50, 100, budget(PRESETS[variant], 50, 100).needed) == cap


DEFAULTS = PRESETS["reference"]


def test_grid_has_8_edges_and_9_cells_per_objective():
    rng = np.random.default_rng(0)
    F = rng.random((30, 2))
    edges = O.grid_edges(F, DEFAULTS.n_grid + 1, DEFAULTS.alpha)
    assert edges.shape == (2, 8)
    cells = grid.index(F, grid.edges(F, DEFAULTS.n_grid + 1, DEFAULTS.alpha))
    assert np.array_equal(cells, O.grid_index(F, edges))
    sub = np.column_stack([cells // 9, cells % 9])
    assert sub.min() >= 1 and sub.max() <= 7  # members fill the 7 inner cells only
    # the inflated minimum is in the first inner cell; beyond the range, the open cells
    probe = np.vstack([edges[:, 0], edges[:, 0] - 1.0, edges[:, -1] + 1.0])
    assert list(grid.index(probe, edges)) == [1 * 9 + 1, 0, 8 * 9 + 8]


coarse = st.integers(0, 4).map(float)


def test_velocity_reflection_flag():
    X = np.array([[0.9, 0.5]])
    V = np.array([[0.5, 0.0]])
    u = np.zeros(4)  # r1 = r2 = 0: only inertia moves the particle
    for reflect, sign in [(False, 1.0), (True, -1.0)]:
        Vc = V.copy()
        Xn = _fly(X, Vc, X, X, 1.0, 2.0, 2.0, np.zeros(2), np.ones(2), reflect, u)
        assert np.array_equal(Xn, [[1.0, 0.5]]) and Vc[0, 0] == sign * 0.5


swarms = st.lists(hnp.arrays(np.float64, st.tuples(st.integers(1, 25), st.just(2)),
                             elements=st.one_of(coarse, st.floats(0, 4, width=32))),
                  min_size=1, max_size=8)


@settings(max_examples=80, deadline=None)
@given(swarms, st.integers(2, 12), st.sampled_from(["reference", "clean"]),
       st.integers(0, 2**32 - 1))
def test_repository_never_holds_a_dominated_member_nor_exceeds_capacity(seq, cap, variant,
                                                                        seed):
    prm = parameters("mopso", variant, {"repository_size": cap})
    rng = np.random.default_rng(seed)
    tol = KEEP_EVERY_COPY if prm.dedupe_tol is None else prm.dedupe_tol
    rep, cells, edges = empty(1), np.empty(0, dtype=np.int64), np.empty((0, prm.n_grid + 1))
    for F in seq:  # mopso.tell's merge and re-grid, then mopso.ask's deletions
        rep, cells, edges = grid.merge(rep, edges, F[:, :1].copy(), F, np.zeros(len(F)), tol,
                                       prm.alpha, True)
        extra = len(rep.F) - cap
        if extra > 0:
            rep, cells, edges = grid.shrink(rep, cells, edges, extra, grid.EXP, prm.gamma,
                                            rng.random(2 * extra), prm.alpha, False)
        assert 1 <= len(rep.F) <= cap
        assert nondominated_mask(rep.F, "keep").all()  # duplicates may stay, dominated not
        assert len(cells) == len(rep.F)  # cells of the grid built before deleting
        if variant == "clean":
            assert O.dedupe_mask(rep.F, 1e-12).all()
        assert np.array_equal(rep.X[:, 0], rep.F[:, 0])  # X and F rows stay paired


def test_reference_repository_keeps_exact_duplicates_clean_drops_them():
    # every particle lands on the same two objective vectors: Yarpiz keeps every copy [quirk]
    def coarse_fun(X):
        return np.column_stack([X[:, 0] > 0.5, X[:, 0] <= 0.5]).astype(float)

    sizes = {}
    for variant in ("reference", "clean"):
        res = minimize("mopso", coarse_fun, np.zeros(2), np.ones(2), pop_size=20,
                       iterations=10, rng=np.random.default_rng(0), variant=variant,
                       repository_size=30)
        assert nondominated_mask(res.F, "keep").all() and len(res.F) <= 30
        sizes[variant] = len(np.unique(res.F, axis=0)), len(res.F)
    assert sizes["reference"][1] > sizes["reference"][0]  # duplicates piled up
    assert sizes["clean"][0] == sizes["clean"][1] == 2


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_quality_on_zdt1_beats_random_search(variant):
    """IGD+ on 2-variable ZDT1 at 50 x 100, seeds 0-9, against a 1000-point front.

    Measured: reference median 0.0055 (seeds 0.0050-0.0065), clean 0.0056 (0.0050-0.0071).
    The repository holds 100 members; 100 points spread perfectly along the front would score
    0.0023, and grid-based deletion keeps a less even spread.  A random search with the same
    5000 evaluations (its non-dominated subset) scores 0.0175-0.0229, median 0.0204.  The
    bound 0.009 is met by every seed of ours and by no seed of random search; the median bound
    0.0065 is a third of random search's median.
    """
    ours, rand = igd_plus_against_random_search("mopso", variant, range(10),
                                                front=zdt_front("zdt1", 1000),
                                                random_seed_offset=100)
    assert max(ours) < 0.009 < min(rand)
    assert np.median(ours) < 0.0065
