"""MSSA (docs/optimizers.md section 4): schedule, leaders, chain move, ZDT1 quality.

The niche archive it uses is checked against its numpy oracle in tests/test_archive.py, and what
every optimizer promises (budget, invariants, seeds, parameters) in test_optimizer_contract.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from zdt_baseline import igd_plus_against_random_search

from planner.optimizers import mssa as S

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
