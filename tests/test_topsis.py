"""TOPSIS (Eq. 20-24) against the reference cases of docs/analysis.md section 5."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from planner.topsis import topsis

CASES = [
    ([[1, 4], [2, 2], [4, 1]], None, [0.5, 0.666667, 0.5], 1),
    ([[1, 4], [2, 2], [4, 1]], [0.7, 0.3], [0.604356, 0.666667, 0.395644], 1),
    ([[1, 3], [2, 2], [3, 1]], None, [0.5, 0.5, 0.5], 0),
    ([[12.3, 0.5], [12.6, 0.2], [13.5, 0.05], [12.1, 1.2]], None,
     [0.609181, 0.868699, 0.955102, 0.044898], 2),
    ([[12, 0.3]], None, [1.0], 0),
]


@pytest.mark.parametrize("F, w, closeness, choice", CASES)
def test_reference_cases(F, w, closeness, choice):
    k, C = topsis(np.array(F, dtype=float), w)
    assert k == choice
    assert np.allclose(C, closeness, atol=5e-7)


def test_ties_go_to_the_smallest_f1_whatever_the_order():
    F = np.array([[3, 1], [1, 3], [2, 2]], dtype=float)
    k, _ = topsis(F)
    assert F[k].tolist() == [1, 3]


def test_degenerate_and_bad_input():
    k, C = topsis(np.array([[1.0, 0.0], [2.0, 0.0]]))  # f2 column sums to zero
    assert k == 0 and np.allclose(C, [1.0, 0.0])
    k, C = topsis(np.array([[2.0, 1.0], [2.0, 1.0]]))  # identical rows
    assert k == 0 and np.allclose(C, 1.0)
    for bad in (np.empty((0, 2)), np.array([[1.0, np.nan]]), np.array([[-1.0, 1.0]])):
        with pytest.raises(ValueError):
            topsis(bad)
    with pytest.raises(ValueError):
        topsis(np.array([[1.0, 2.0], [2.0, 1.0]]), [-1, 2])


@settings(max_examples=80, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 12), st.just(2)),
              elements=st.floats(0.01, 50, allow_nan=False)), st.randoms())
def test_properties(F, rnd):
    k, C = topsis(F)
    assert np.all((C >= -1e-12) & (C <= 1 + 1e-12))
    assert C[k] >= C.max() - 1e-12
    # row order never changes which alternative wins
    perm = list(range(len(F)))
    rnd.shuffle(perm)
    k2, C2 = topsis(F[perm])
    assert np.array_equal(F[perm][k2], F[k]) or np.isclose(C2[k2], C[k], atol=1e-9)
    assert np.allclose(C2, C[perm])
    # sum normalisation ignores the scale of a column
    k3, C3 = topsis(F * np.array([1000.0, 1.0]))
    assert np.allclose(C3, C, atol=1e-9)


def test_minmax_normalization_gives_both_objectives_a_say():
    F = np.array([[12.3, 0.5], [12.6, 0.2], [13.5, 0.05], [12.1, 1.2]])
    k, C = topsis(F, normalization="minmax")
    # min-max: ideal (0, 0), anti-ideal (1, 1) after scaling; (12.6, 0.2) balances best
    S = (F - F.min(0)) / (F.max(0) - F.min(0))
    dp = np.sqrt(0.5 * (S**2).sum(1))
    dm = np.sqrt(0.5 * ((1 - S) ** 2).sum(1))
    assert np.allclose(C, dm / (dp + dm)) and k == int(np.argmax(dm / (dp + dm))) == 1
    with pytest.raises(ValueError, match="unknown normalization"):
        topsis(F, normalization="max")
