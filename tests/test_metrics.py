"""analysis.metrics against docs/analysis.md section 5, plus property tests."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from analysis.metrics import (
    coverage,
    epsilon_additive,
    hypervolume,
    igd,
    igd_plus,
    maximum_spread,
    normalize,
    normalized_hypervolume,
    per_front_hypervolume,
    preprocess_front,
    reference_front,
)

TOL = 1e-9

# Spec section 5 fronts.
A = np.array([(1, 3), (2, 2), (3, 1)], dtype=float)
B = np.array([(1, 3.5), (2, 3), (2.5, 1.5), (3, 1)])
D = np.array([(2, 2)], dtype=float)
E = np.array([(1, 3), (5, 0.5)])


# --------------------------------------------------------------------------- reference values


@pytest.mark.parametrize(("front", "expected"), [(A, 6.0), (B, 5.25), (D, 4.0), (E, 3.0)])
def test_hypervolume_reference_values(front, expected):
    assert hypervolume(front, (4, 4)) == pytest.approx(expected, abs=TOL)


@pytest.mark.parametrize(
    ("front", "diag", "zitzler"),
    [(A, 2.828427, 2.0), (B, 3.201562, 2.121320), (E, 4.716991, 2.549510)],
)
def test_maximum_spread_reference_values(front, diag, zitzler):
    # The spec prints six digits; the exact values are sqrt of simple sums.
    assert maximum_spread(front) == pytest.approx(diag, abs=5e-7)
    assert maximum_spread(front, "diagonal") == maximum_spread(front)
    assert maximum_spread(front, "zitzler") == pytest.approx(zitzler, abs=5e-7)


def test_maximum_spread_exact_forms():
    assert maximum_spread(A) == pytest.approx(math.sqrt(8), abs=TOL)
    assert maximum_spread(B) == pytest.approx(math.sqrt(4 + 6.25), abs=TOL)
    assert maximum_spread(E, "zitzler") == pytest.approx(math.sqrt(4 + 2.5), abs=TOL)
    assert maximum_spread(A, "normalized", R=B) == pytest.approx(math.sqrt(0.82), abs=TOL)
    assert maximum_spread(A, "normalized", R=B) == pytest.approx(0.905539, abs=5e-7)


@pytest.mark.parametrize("variant", ["diagonal", "zitzler", "normalized"])
def test_maximum_spread_single_point_and_empty_are_zero(variant):
    assert maximum_spread(D, variant, R=B) == 0.0
    assert maximum_spread(np.empty((0, 2)), variant, R=B) == 0.0
    assert maximum_spread([], variant, R=B) == 0.0


def test_maximum_spread_normalized_details():
    with pytest.raises(ValueError, match="reference front"):
        maximum_spread(A, "normalized")
    with pytest.raises(ValueError, match="variant"):
        maximum_spread(A, "goh")
    # No overlap with R in f1 -> clamped to 0; f2 overlaps fully.
    far = np.array([(10, 1), (11, 3)], dtype=float)
    assert maximum_spread(far, "normalized", R=A) == pytest.approx(math.sqrt(0.5), abs=TOL)
    # R with zero range in f2: that objective is skipped, f1 alone decides.
    flat_r = np.array([(0, 1), (4, 1)], dtype=float)
    assert maximum_spread(A, "normalized", R=flat_r) == pytest.approx(0.5, abs=TOL)
    assert maximum_spread(A, "normalized", R=D) == 0.0


def test_coverage_reference_values():
    assert coverage(A, B) == pytest.approx(0.75, abs=TOL)
    assert coverage(B, A) == pytest.approx(1 / 3, abs=TOL)
    assert coverage(A, D) == 1.0
    assert coverage(D, A) == pytest.approx(1 / 3, abs=TOL)


def test_coverage_empty_cases():
    assert math.isnan(coverage(A, np.empty((0, 2))))
    assert math.isnan(coverage([], []))
    assert coverage([], A) == 0.0
    assert coverage(np.empty((0, 2)), A) == 0.0


def test_igd_reference_values():
    assert igd(B, A) == pytest.approx(0.402369, abs=5e-7)
    assert igd(B, A) == pytest.approx((0.5 + math.sqrt(0.5)) / 3, abs=TOL)
    assert igd_plus(B, A) == pytest.approx(1 / 3, abs=TOL)
    assert igd(A, B) == pytest.approx(0.551777, abs=5e-7)
    assert igd_plus(A, B) == pytest.approx(0.125, abs=TOL)
    assert epsilon_additive(A, B) == pytest.approx(0.5, abs=TOL)
    assert epsilon_additive(B, A) == pytest.approx(0.5, abs=TOL)


def test_igd_empty_cases():
    assert igd([], A) == math.inf
    assert igd_plus(np.empty((0, 2)), A) == math.inf
    assert epsilon_additive([], A) == math.inf
    for f in (igd, igd_plus, epsilon_additive):
        with pytest.raises(ValueError, match="empty"):
            f(A, [])


def test_reference_front_of_a_and_b():
    ref = reference_front([A, B])
    expected = np.array([(1, 3), (2, 2), (2.5, 1.5), (3, 1)])
    np.testing.assert_array_equal(ref.points, expected)
    np.testing.assert_array_equal(ref.ideal, [1, 1])
    np.testing.assert_array_equal(ref.nadir, [3, 3])


def test_normalized_hypervolume_reference_values():
    ref = reference_front([A, B])
    hv = {
        r: [normalized_hypervolume(F, ref.ideal, ref.nadir, r) for F in (A, B)]
        for r in ((1.1, 1.1), (1.0, 1.0))
    }
    assert hv[(1.1, 1.1)] == pytest.approx([0.46, 0.3475], abs=TOL)
    assert hv[(1.0, 1.0)] == pytest.approx([0.25, 0.1875], abs=TOL)
    # Default reference point is (1.1, 1.1); B's (1, 3.5) maps to f2' = 1.25, beyond it.
    assert normalized_hypervolume(A, ref.ideal, ref.nadir) == pytest.approx(0.46, abs=TOL)
    assert ref.normalize(B)[0, 1] == pytest.approx(1.25, abs=TOL)


def test_normalized_igd_plus_reference_values():
    ref = reference_front([A, B])
    Z = ref.normalize(ref.points)
    assert igd_plus(ref.normalize(A), Z) == pytest.approx(0.0625, abs=TOL)
    assert igd_plus(ref.normalize(B), Z) == pytest.approx(0.125, abs=TOL)


# --------------------------------------------------------------------------- edge cases


def test_hypervolume_edges():
    assert hypervolume([], (1, 1)) == 0.0
    assert hypervolume(np.empty((0, 2)), (1, 1)) == 0.0
    # On the boundary of r: not strictly better, contributes nothing.
    assert hypervolume([(1, 0), (0, 1)], (1, 1)) == 0.0
    assert hypervolume([(2, 2)], (1, 1)) == 0.0
    # Duplicates and dominated points change nothing.
    assert hypervolume(np.vstack([A, A, [(3, 3)]]), (4, 4)) == pytest.approx(6.0, abs=TOL)
    with pytest.raises(ValueError, match="2-D"):
        hypervolume([(1, 1, 1)], (2, 2, 2))
    with pytest.raises(ValueError, match="NaN"):
        hypervolume([(np.nan, 1)], (2, 2))
    with pytest.raises(ValueError, match="2-D"):
        hypervolume([1.0, 2.0], (2, 2))


def test_normalize_zero_range_divides_by_one():
    F = np.array([(1.0, 5.0), (3.0, 5.0)])
    np.testing.assert_allclose(normalize(F, (1, 5), (3, 5)), [(0, 0), (1, 0)])
    np.testing.assert_allclose(normalize([(2.0, 7.0)], (1, 5), (3, 5)), [(0.5, 2.0)])
    assert normalize([], (0, 0), (1, 1)).shape == (0, 2)
    with pytest.raises(ValueError, match="nadir"):
        normalize(F, (1, 1), (0, 0))


def test_per_front_hypervolume_is_scale_free():
    # Diagnostic only: any affine rescaling of a front leaves it unchanged.
    assert per_front_hypervolume(A) == pytest.approx(0.25, abs=TOL)
    assert per_front_hypervolume(A * 7 + 3) == pytest.approx(0.25, abs=TOL)
    assert per_front_hypervolume([]) == 0.0


def test_preprocess_front_conventions():
    F = np.array([(3, 1), (1, 3), (2, 2), (2, 2), (2, 3), (0.5, 0.5), (np.nan, np.inf)])
    feasible = np.array([True, True, True, True, True, False, False])
    out = preprocess_front(F, feasible)
    np.testing.assert_array_equal(out, A)  # infeasible (0.5, 0.5) would dominate all
    np.testing.assert_array_equal(preprocess_front(F[:5]), A)
    # Same f1, different f2: only the smaller f2 survives.
    np.testing.assert_array_equal(preprocess_front([(1, 2), (1, 1)]), [(1, 1)])
    assert preprocess_front([]).shape == (0, 0)
    assert preprocess_front(F, np.zeros(7, dtype=bool)).shape == (0, 2)
    with pytest.raises(ValueError, match="feasible"):
        preprocess_front(F, [1, 0, 1])
    with pytest.raises(ValueError, match="NaN"):
        preprocess_front(F)


def test_preprocess_front_three_objectives():
    F = np.array([(1, 1, 1), (2, 2, 2), (0, 3, 1), (1, 1, 1), (3, 0, 0)], dtype=float)
    np.testing.assert_array_equal(preprocess_front(F), [(0, 3, 1), (1, 1, 1), (3, 0, 0)])


def test_reference_front_empty_and_mixed():
    ref = reference_front([[], np.empty((0, 2))])
    assert ref.points.shape == (0, 2)
    assert np.all(np.isnan(ref.ideal)) and np.all(np.isnan(ref.nadir))
    assert normalized_hypervolume([], ref.ideal, ref.nadir) == 0.0
    ref = reference_front([[], A, D])
    np.testing.assert_array_equal(ref.points, A)
    with pytest.raises(ValueError, match="objective counts"):
        reference_front([A, [(1, 2, 3)]])


def test_dimension_mismatch_raises():
    with pytest.raises(ValueError, match="objective counts"):
        coverage(A, [(1, 2, 3)])
    with pytest.raises(ValueError, match="objective counts"):
        igd(A, [(1, 2, 3)])


# --------------------------------------------------------------------------- oracles


def _raster_hv(F: np.ndarray, ref: tuple[int, int]) -> float:
    """Count the unit cells of [0, r1] x [0, r2] dominated by an integer front."""
    count = 0
    for x in range(ref[0]):
        for y in range(ref[1]):
            # Cell [x, x+1] x [y, y+1] lies inside the box [a, r] iff a <= (x, y).
            if any(a[0] <= x and a[1] <= y for a in F):
                count += 1
    return float(count)


def _inclusion_exclusion_hv(F: np.ndarray, ref: np.ndarray) -> float:
    """HV as the inclusion-exclusion sum of box intersections (exponential, small fronts)."""
    pts = [p for p in F if np.all(p < ref)]
    total = 0.0
    for size in range(1, len(pts) + 1):
        for subset in itertools.combinations(pts, size):
            corner = np.max(subset, axis=0)  # the intersection of the boxes [a, r]
            total += (-1) ** (size + 1) * float(np.prod(ref - corner))
    return total


def _brute_nondominated(F: np.ndarray) -> np.ndarray:
    U = np.unique(F, axis=0)
    keep = [p for p in U if not any(np.all(q <= p) and np.any(q < p) for q in U)]
    return np.array(keep).reshape(-1, F.shape[1])


int_points = st.tuples(st.integers(0, 6), st.integers(0, 6))
int_fronts = st.lists(int_points, min_size=0, max_size=8)
coord = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
float_fronts = st.lists(st.tuples(coord, coord), min_size=1, max_size=7)
float_refs = st.tuples(st.floats(-5, 12), st.floats(-5, 12))


def _arr(points) -> np.ndarray:
    return np.array(points, dtype=float).reshape(-1, 2)


@settings(max_examples=150, deadline=None)
@given(int_fronts, st.tuples(st.integers(1, 8), st.integers(1, 8)))
def test_hv_equals_rasterisation_on_integer_fronts(points, ref):
    F = _arr(points)
    assert hypervolume(F, ref) == _raster_hv(F, ref)


@settings(max_examples=150, deadline=None)
@given(float_fronts, float_refs)
def test_hv_equals_inclusion_exclusion(points, ref):
    F, r = _arr(points), np.array(ref)
    assert hypervolume(F, r) == pytest.approx(_inclusion_exclusion_hv(F, r), rel=1e-9, abs=1e-9)


@settings(max_examples=150, deadline=None)
@given(float_fronts, st.tuples(coord, coord), float_refs)
def test_hv_monotone_under_adding_a_point(points, extra, ref):
    F = _arr(points)
    assert hypervolume(np.vstack([F, extra]), ref) >= hypervolume(F, ref) - 1e-12


@settings(max_examples=100, deadline=None)
@given(float_fronts, float_refs, st.randoms(use_true_random=False))
def test_hv_ignores_order_duplicates_and_dominated_points(points, ref, rnd):
    F = _arr(points)
    shuffled = F[rnd.sample(range(len(F)), len(F))]
    hv = hypervolume(F, ref)
    assert hypervolume(np.vstack([shuffled, F]), ref) == pytest.approx(hv, abs=1e-12)
    assert hypervolume(preprocess_front(F), ref) == pytest.approx(hv, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(float_fronts)
def test_coverage_of_itself_is_one(points):
    assert coverage(_arr(points), _arr(points)) == 1.0


offsets = st.tuples(st.floats(0, 5), st.floats(0, 5))


@settings(max_examples=150, deadline=None)
@given(
    float_fronts,
    st.lists(st.tuples(st.integers(0, 6), offsets), min_size=1, max_size=8),
    float_refs,
)
def test_weakly_dominated_set_has_no_larger_hv(points, picks, ref):
    F = _arr(points)
    # Every point of G is some point of F shifted by a non-negative offset: C(F, G) = 1.
    G = np.array([F[i % len(F)] + np.array(off) for i, off in picks])
    assert coverage(F, G) == 1.0
    assert hypervolume(F, ref) >= hypervolume(G, ref) - 1e-12


@settings(max_examples=150, deadline=None)
@given(float_fronts, float_fronts)
def test_igd_plus_never_exceeds_igd(points, ref_points):
    F, Z = _arr(points), _arr(ref_points)
    assert igd_plus(F, Z) <= igd(F, Z) + 1e-12
    assert igd_plus(F, Z) >= 0.0


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), max_size=12))
def test_preprocess_matches_brute_force_2d(points):
    F = _arr(points)
    out = preprocess_front(F)
    np.testing.assert_array_equal(out, _brute_nondominated(F))
    assert np.all(np.diff(out[:, 0]) > 0) and np.all(np.diff(out[:, 1]) < 0)
    if len(F):
        assert coverage(out, F) == 1.0  # every dropped point is covered by a kept one


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(*[st.integers(0, 3)] * 3), max_size=12))
def test_preprocess_matches_brute_force_3d(points):
    F = np.array(points, dtype=float).reshape(-1, 3)
    np.testing.assert_array_equal(preprocess_front(F), _brute_nondominated(F))


@settings(max_examples=100, deadline=None)
@given(st.lists(float_fronts, min_size=1, max_size=4))
@example(fronts=[[(0.0, -1.0), (1.0, 0.0), (-5e-324, 0.0)]])  # a subnormal range: once inf
def test_reference_front_covers_every_front(fronts):
    arrays = [_arr(f) for f in fronts]
    ref = reference_front(arrays)
    for F in arrays:
        assert coverage(ref.points, F) == 1.0
        # Normalised HV against the pooled front stays within the 1.1 x 1.1 box.
        assert 0.0 <= normalized_hypervolume(F, ref.ideal, ref.nadir) <= 1.21 + 1e-12
        assert 0.0 <= maximum_spread(F, "normalized", R=ref.points) <= 1.0 + 1e-12
    np.testing.assert_array_equal(ref.ideal, np.vstack(arrays).min(axis=0))
