"""MSSA (specs/optimizers.md section 4): schedule, archive kernels, budgets, seeds, ZDT1 quality.

The compiled kernels of planner/optimizers/mssa.py are checked against the numpy machinery of
planner/optimizers/archive.py (the reference semantics of section 2), spin for spin where both
consume the same uniforms.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from zdt_baseline import igd_plus_against_random_search

from planner.optimizers import archive as A
from planner.optimizers import minimize
from planner.optimizers import mssa as S
from planner.zdt import zdt1


class ScriptedRng:
    """Stands in for a Generator where archive.py spins ``rng.random()`` one value at a time."""

    def __init__(self, values):
        self.values = iter(values)

    def random(self, size=None):
        assert size is None
        return next(self.values)


def coarse(U: np.ndarray) -> np.ndarray:
    """ZDT1 rounded to 1/8: many exact duplicates and ties, the case 2.1 is about."""
    return np.round(zdt1(U) * 8.0) / 8.0




# ------------------------------------------------------------------------------------------
# section 12 unit checks


def test_c1_schedule():
    assert S.c1_schedule(1, 100) == pytest.approx(1.9968, abs=5e-5)
    assert S.c1_schedule(100, 100) == pytest.approx(2.25e-7, rel=1e-2)
    c = [S.c1_schedule(t, 100) for t in range(1, 101)]
    assert all(a > b for a, b in zip(c, c[1:], strict=False))


def test_half_the_chain_leads():
    assert S.n_leaders(50) == 25
    assert S.n_leaders(51) == 25  # i <= N/2, 1-based
    assert S.n_leaders(2) == 1


@pytest.mark.parametrize("m", [2, 3])
def test_compiled_nondominated_mask_matches_numpy(m):
    rng = np.random.default_rng(m)
    for trial in range(300):
        n = int(rng.integers(1, 60))
        F = rng.integers(0, 5, (n, m)).astype(float) if trial % 2 else rng.random((n, m))
        for name, mode in A.DUPLICATE_MODES.items():
            np.testing.assert_array_equal(A.nondominated_mask_jit(F, mode),
                                          A.nondominated_mask(F, name))


def test_niche_counts_match_archive():
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 40, 150):
        F = rng.random((n, 2))
        for at_least_one in (False, True):
            np.testing.assert_array_equal(S.niche_counts_jit(F, 20.0, at_least_one),
                                          A.niche_counts(F, 20.0, at_least_one))
    # one member: the range is zero, so the count is 0 (2.2), lifted to 1 in clean mode
    assert S.niche_counts_jit(np.array([[1.0, 2.0]]), 20.0, False)[0] == 0.0
    assert S.niche_counts_jit(np.array([[1.0, 2.0]]), 20.0, True)[0] == 1.0


def test_mirjalili_wheel_matches_archive_and_falls_back():
    rng = np.random.default_rng(1)
    for _ in range(200):
        w = rng.random(int(rng.integers(1, 12))) * 5
        u = rng.random()
        assert S.wheel_mirjalili(w, u) == A.roulette_mirjalili(w, ScriptedRng([u]))
    # fallbacks (2.4): no index whose partial sum exceeds the threshold -> -1, caller takes 0
    assert S.wheel_mirjalili(np.zeros(4), 0.3) == -1
    assert S.wheel_mirjalili(np.array([1.0, np.inf, 2.0]), 0.3) == -1  # a zero count's 1/0
    assert S.wheel_mirjalili(-np.array([3.0, 2.0, 1.0]), 0.7) in (-1, 0)
    assert A.roulette_mirjalili(np.zeros(4), ScriptedRng([0.3])) == -1


def test_refreshed_deletion_matches_archive():
    """Clean deletion (counts refreshed after each removal) = archive.delete_by_niche(refresh)."""
    rng = np.random.default_rng(2)
    for n, cap in ((30, 20), (60, 10), (150, 100), (120, 100)):
        x = np.sort(rng.random(n))
        F = np.column_stack([x, 1 - np.sqrt(x) + 0.02 * rng.random(n)])
        F = F[A.nondominated_mask(F)]
        X = rng.random((len(F), 2))
        cap = min(cap, len(F) - 1)
        u = rng.random(len(F) - cap)
        alive = S.delete_by_niche_jit(F, len(F) - cap, u, 20.0, True)
        _, F_ref = A.delete_by_niche(X, F, cap, ScriptedRng(u), 20.0, refresh=True)
        np.testing.assert_array_equal(F[alive], F_ref)


def test_fixed_count_deletion_is_the_sequential_wheel():
    """Reference deletion: counts once [quirk], one Mirjalili spin per removal (2.2)."""
    rng = np.random.default_rng(3)
    x = np.sort(rng.random(40)) ** 2  # crowded near f1 = 0, so the counts differ
    F = np.column_stack([x, 1 - np.sqrt(x)])
    n_remove = 15
    u = rng.random(n_remove)
    counts = A.niche_counts(F, 20.0)
    alive = np.ones(len(F), dtype=bool)
    for s in range(n_remove):
        idx = np.flatnonzero(alive)
        alive[idx[max(A.roulette_mirjalili(counts[idx], ScriptedRng([u[s]])), 0)]] = False
    np.testing.assert_array_equal(S.delete_by_niche_jit(F, n_remove, u, 20.0, False), alive)
    # all-zero counts: every spin fails and the first survivor goes
    same = np.zeros((5, 2))
    np.testing.assert_array_equal(S.delete_by_niche_jit(same, 2, u, 20.0, False),
                                  [False, False, True, True, True])


def test_chain_move_by_hand():
    lower, upper = np.array([0.0, 1.0]), np.array([1.0, 3.0])
    X = np.array([[0.1, 1.1], [0.2, 1.2], [0.9, 2.9], [0.5, 2.0]])
    food = np.array([0.5, 2.0])
    c2 = np.array([[0.5, 0.25], [0.1, 0.2]])
    c3 = np.array([[0.2, 0.7], [0.9, 0.5]])
    c1 = 0.1
    Xn = S.move_chain(X, food, c1, c2, c3, lower, upper, 2, True)
    # leader 1: + c1*((ub-lb) c2 + lb) in x (c3 < 0.5), - in y (lb-offset step [quirk])
    np.testing.assert_allclose(Xn[0], [0.5 + 0.1 * 0.5, 2.0 - 0.1 * (2 * 0.25 + 1)])
    np.testing.assert_allclose(Xn[1], [0.5 - 0.1 * 0.1, 2.0 - 0.1 * (2 * 0.2 + 1)])
    # followers average their old position with the salp in front, already moved
    np.testing.assert_allclose(Xn[2], (X[2] + Xn[1]) / 2)
    np.testing.assert_allclose(Xn[3], (X[3] + Xn[2]) / 2)
    # "range" form and clamping: a big c1 throws leaders onto the box faces
    Xr = S.move_chain(X, food, 5.0, c2, c3, lower, upper, 2, False)
    np.testing.assert_array_equal(Xr[0], [1.0, 1.0])
    assert np.all((Xr >= lower) & (Xr <= upper))


# ------------------------------------------------------------------------------------------
# budgets, seeds, parameters


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_budget_is_5000(variant):
    res = minimize("mssa", zdt1, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                   rng=np.random.default_rng(0), variant=variant)
    assert res.n_evals == 5000
    assert res.algorithm == "mssa" and res.variant == variant
    assert 1 <= len(res.X) <= 100


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_same_seed_same_archive(variant):
    runs = [minimize("mssa", zdt1, np.zeros(3), np.ones(3), pop_size=30, iterations=40,
                     rng=np.random.default_rng(np.random.SeedSequence(7)), variant=variant)
            for _ in range(2)]
    assert runs[0].X.tobytes() == runs[1].X.tobytes()
    assert runs[0].F.tobytes() == runs[1].F.tobytes()
    other = minimize("mssa", zdt1, np.zeros(3), np.ones(3), pop_size=30, iterations=40,
                     rng=np.random.default_rng(8), variant=variant)
    assert other.F.tobytes() != runs[0].F.tobytes()


def test_parameters_by_name():
    res = minimize("mssa", zdt1, np.zeros(2), np.ones(2), pop_size=20, iterations=20,
                   rng=np.random.default_rng(0), archive_size=7, niche_divisor=10.0,
                   step_form="range", duplicates="drop", c1_scale=1.0, leader_share=0.3)
    assert len(res.X) <= 7
    assert res.params["archive_size"] == 7 and res.params["step_form"] == "range"
    with pytest.raises(ValueError, match="unknown parameter"):
        minimize("mssa", zdt1, np.zeros(2), np.ones(2), pop_size=20, iterations=2,
                 rng=np.random.default_rng(0), nGrid=3)
    with pytest.raises(ValueError):
        minimize("mssa", zdt1, np.zeros(2), np.ones(2), pop_size=20, iterations=2,
                 rng=np.random.default_rng(0), duplicates="some")


def test_shared_initial_population_is_evaluated_first():
    x0 = np.random.default_rng(5).random((10, 2))
    seen = []

    def spy(U):
        seen.append(U.copy())
        return zdt1(U)

    minimize("mssa", spy, np.zeros(2), np.ones(2), pop_size=10, iterations=3,
             rng=np.random.default_rng(0), x0=x0)
    np.testing.assert_array_equal(seen[0], x0)
    assert len(seen) == 3


# ------------------------------------------------------------------------------------------
# archive invariants (hypothesis)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), pop=st.integers(2, 16), iters=st.integers(1, 12),
       cap=st.integers(1, 12), variant=st.sampled_from(["reference", "clean"]),
       fun=st.sampled_from([zdt1, coarse]))
def test_archive_invariants(seed, pop, iters, cap, variant, fun):
    res = minimize("mssa", fun, np.zeros(2), np.ones(2), pop_size=pop, iterations=iters,
                   rng=np.random.default_rng(seed), variant=variant, archive_size=cap)
    assert 1 <= len(res.F) <= cap
    assert res.n_evals == pop * iters
    assert A.nondominated_mask(res.F, "keep").all()  # no member dominated by another
    assert len(np.unique(res.F, axis=0)) == len(res.F)  # duplicates keep one copy (2.1)
    np.testing.assert_array_equal(fun(res.X), res.F)  # X and F stay paired
    assert np.all((res.X >= 0) & (res.X <= 1))


# ------------------------------------------------------------------------------------------
# quality on ZDT1 with 2 variables, 50 x 100

SEEDS = (0, 1, 2, 3, 4)
# Measured IGD+ against 1001 points of the true front, seeds 0-4:
#   reference 0.0112 0.0127 0.0103 0.0107 0.0107 (median 0.0107)
#   clean     0.0101 0.0115 0.0159 0.0167 0.0141 (median 0.0141)
#   random search, 5000 uniform points, non-dominated: 0.0207 0.0264 0.0197 0.0215 0.0249
#   (median 0.0215; over 20 seeds never below 0.019).
# The bound 0.016 on the median sits between MSSA's medians and random search's; each seed must
# also beat random search on the same seed.  On two variables random search is strong (its
# non-dominated set of 5000 points is already close), which is why the margin is only ~1.5x.
MEDIAN_BOUND = 0.016


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_zdt1_quality(variant):
    ours, rand = igd_plus_against_random_search("mssa", variant, SEEDS)
    assert np.median(ours) < MEDIAN_BOUND < np.median(rand)
    assert all(a < b for a, b in zip(ours, rand, strict=True))
