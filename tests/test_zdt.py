"""ZDT1-3 and their analytic fronts (planner/zdt.py)."""

import numpy as np
import pytest

from planner.optimizers import archive as A
from planner.zdt import ZDT, zdt1, zdt2, zdt3, zdt3_pieces, zdt_front


def test_known_values():
    X = np.array([[0.25, 0.0, 0.0], [0.25, 1.0, 1.0], [1.0, 0.5, 0.5]])
    g = np.array([1.0, 10.0, 5.5])  # 1 + 9 / (d - 1) * sum of the tail
    h = X[:, 0] / g
    assert np.allclose(zdt1(X)[:, 1], g * (1 - np.sqrt(h)))
    assert np.allclose(zdt1(X)[:, 1], [0.5, 10 * (1 - np.sqrt(0.025)), 5.5 - np.sqrt(5.5)])
    assert np.allclose(zdt2(X)[:, 1], g * (1 - h**2))
    assert np.allclose(zdt3(X[:1])[:, 1], 1 - 0.5 - 0.25 * np.sin(2.5 * np.pi))
    assert np.all(zdt1(X)[:, 0] == X[:, 0])
    # one variable: g = 1, the function is its own front
    x = np.linspace(0, 1, 5)[:, None]
    assert np.allclose(zdt1(x)[:, 1], 1 - np.sqrt(x[:, 0]))


@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3"])
def test_front_is_reached_at_zero_tail_and_is_a_lower_bound(name):
    fun = ZDT[name]
    Z = zdt_front(name, 400)
    assert Z.shape == (400, 2) and np.all(np.diff(Z[:, 0]) > 0)
    assert A.nondominated_mask(Z, "first").all()  # the sample is strictly non-dominated
    X = np.zeros((len(Z), 5))
    X[:, 0] = Z[:, 0]
    assert np.allclose(fun(X), Z)
    # f2 grows with g >= 1, so no point of the box lies below the curve at x_2.. = 0
    rng = np.random.default_rng(0)
    U = rng.random((2000, 5))
    base = U.copy()
    base[:, 1:] = 0
    assert np.all(fun(U)[:, 1] >= fun(base)[:, 1] - 1e-12)


def test_zdt3_pieces_match_the_published_intervals():
    published = [(0.0, 0.0830015349), (0.1822287280, 0.2577623634),
                 (0.4093136748, 0.4538821041), (0.6183967944, 0.6525117038),
                 (0.8233317983, 0.8518328654)]
    assert np.allclose(zdt3_pieces(), published, atol=1e-8)
    Z = zdt_front("zdt3", 1000)
    # dense brute force: the non-dominated part of the curve lies inside the pieces
    f1 = np.linspace(0, 0.852, 200_001)
    F = np.column_stack([f1, 1 - np.sqrt(f1) - f1 * np.sin(10 * np.pi * f1)])
    nd = F[A.nondominated_mask(F, "first"), 0]
    inside = np.zeros(len(nd), dtype=bool)
    for a, b in zdt3_pieces():
        inside |= (nd >= a - 1e-5) & (nd <= b + 1e-5)
        assert np.sum((Z[:, 0] >= a) & (Z[:, 0] <= b)) >= 2
    assert inside.all()


def test_points_outside_the_box_are_scored_at_their_projection():
    X = np.array([[-0.2, -0.5], [1.3, 0.2]])
    assert np.allclose(zdt1(X), zdt1(np.clip(X, 0, 1)))
    assert np.isfinite(zdt3(X)).all()


def test_unknown_problem():
    with pytest.raises(ValueError):
        zdt_front("zdt4")
