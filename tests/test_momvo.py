"""MOMVO (docs/optimizers.md section 3) and its unit checks of section 12; what every optimizer
promises is in test_optimizer_contract.py."""

import numpy as np
import pytest
from oracles import archive_numpy as O
from zdt_baseline import igd_plus_against_random_search

from planner.optimizers.momvo import normalized_inflation, tdr, wep, white_holes
from planner.zdt import zdt_front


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
    by_f1 = np.argsort(I[:, 0], kind="stable")  # the caller's f1 order sorts the same
    again = normalized_inflation(I, by_f1)
    assert np.array_equal(again[0], I_sorted) and np.array_equal(again[1], NI)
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
