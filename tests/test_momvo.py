"""MOMVO (specs/optimizers.md section 3) and its unit checks of section 12."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import archive_numpy as O
from zdt_baseline import igd_plus_against_random_search

from planner.optimizers import minimize
from planner.optimizers.archive import nondominated_mask
from planner.optimizers.momvo import normalized_inflation, tdr, wep, white_holes
from planner.zdt import zdt1, zdt_front


def test_schedules():
    assert tdr(1, 100) == pytest.approx(0.5358, abs=1e-4)
    assert tdr(100, 100) == 0.0
    assert wep(1, 100) == pytest.approx(0.208)
    assert wep(100, 100) == pytest.approx(1.0)


def test_white_hole_is_always_the_first_universe_for_positive_objectives():
    rng = np.random.default_rng(0)
    I = rng.uniform(0.1, 30, (50, 2))
    I_sorted, NI = normalized_inflation(I)
    assert np.all(np.diff(I_sorted, axis=0) >= 0)
    assert np.allclose(NI, I_sorted[:, 0] / np.linalg.norm(I_sorted, axis=1))
    k = white_holes(-I_sorted[:, 0], rng.random((49, 2)))
    assert np.all(k == 0)
    # the same answer from the scalar Mirjalili wheel it stands for
    for _ in range(200):
        assert max(O.roulette_mirjalili(-I_sorted[:, 0], rng), 0) == 0


def test_white_holes_match_the_scalar_wheel_for_positive_weights():
    rng = np.random.default_rng(1)
    w = rng.uniform(0, 1, 10)
    u = rng.random((5, 2))
    k = white_holes(w, u)
    c = np.cumsum(w)
    for idx in np.ndindex(u.shape):
        assert k[idx] == np.flatnonzero(c > u[idx] * c[-1])[0]


@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_budget_and_archive(variant):
    res = minimize("momvo", zdt1, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                   rng=np.random.default_rng(3), variant=variant)
    assert res.n_evals == 5000
    assert 1 <= len(res.F) <= 100
    assert nondominated_mask(res.F, "keep").all()
    assert np.allclose(zdt1(res.X), res.F)  # the archive's X and F agree (row-1 bug fixed)


def test_same_seed_same_archive():
    runs = [minimize("momvo", zdt1, np.zeros(2), np.ones(2), pop_size=30, iterations=40,
                     rng=np.random.default_rng(7)) for _ in range(2)]
    assert np.array_equal(runs[0].X, runs[1].X) and np.array_equal(runs[0].F, runs[1].F)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.integers(2, 30), st.integers(1, 20),
       st.sampled_from(["reference", "clean"]))
def test_archive_invariants(seed, pop, iters, variant):
    res = minimize("momvo", zdt1, np.zeros(3), np.ones(3), pop_size=pop, iterations=iters,
                   rng=np.random.default_rng(seed), variant=variant, archive_size=15)
    assert len(res.F) <= 15 and res.n_evals == pop * iters
    assert nondominated_mask(res.F, "first").all()  # no dominated member, no duplicate


def test_quality_on_zdt1_beats_random_search():
    """IGD+ on 2-variable ZDT1 at 50 x 100, seeds 0-9.

    Measured: MOMVO's median IGD+ is 0.012 (reference and clean alike; seeds range 0.010-0.019,
    the degenerate white hole of section 3.3 keeps it from doing better), while a random search
    with the same 5000 evaluations, non-dominated filtered, gets 0.0175-0.023 (median 0.020).
    The bound 0.016 lies between our median and random search's best seed, so an optimizer no
    better than random search fails it.
    """
    ours, rand = igd_plus_against_random_search("momvo", "reference", range(10),
                                                front=zdt_front("zdt1", 500),
                                                random_seed_offset=100)
    assert np.median(ours) < 0.016 < np.min(rand)
