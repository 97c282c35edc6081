"""analysis.stats against docs/analysis.md sections 2 and 5, and against scipy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import stats as sps

from analysis.stats import (
    cliffs_delta,
    conover_p_values,
    friedman,
    holm,
    holm_vs_control,
    kruskal_mannwhitney,
    nemenyi_cd,
    nemenyi_p_values,
    sd_bounds,
    sd_possible,
    vargha_delaney_a12,
)

# Spec section 5 inputs: rows = scenarios 1-5, columns = MSSA, MOMVO, MOGWO, NSGA-II, MOPSO.
COLS = ("MSSA", "MOMVO", "MOGWO", "NSGA-II", "MOPSO")
MSSA, MOMVO, MOGWO, NSGA2, MOPSO = range(5)
T7 = np.array(
    [
        [13.066, 12.427, 14.861, 12.326, 19.857],
        [12.462, 12.384, 15.214, 12.841, 20.241],
        [17.149, 16.443, 18.899, 16.512, 27.317],
        [16.715, 16.682, 20.415, 16.784, 28.145],
        [21.286, 20.275, 22.730, 19.115, 33.281],
    ]
)
T8 = np.array(
    [
        [496.08, 493.66, 854.5, 1265.4, 821.5],
        [556.23, 524.24, 863.2, 1354.2, 854.2],
        [855.41, 848.05, 1570.6, 7646.5, 2909.3],
        [1064.5, 917.64, 1845.8, 8142.2, 3584.2],
        [1188.1, 1129.0, 2263.7, 9293.3, 4422.4],
    ]
)
TIED = np.array([[1, 2, 3], [1, 1, 3], [2, 1, 3], [1, 3, 2]], dtype=float)
EXACT = 1e-9


def _not_significant_pairs(result) -> set[tuple[int, int]]:
    sig = result.lsd_significant()
    k = result.n_treatments
    return {(i, j) for i in range(k) for j in range(i + 1, k) if not sig[i, j]}


# --------------------------------------------------------------------------- paper reproduction


def test_table7_path_length():
    r = friedman(T7)
    np.testing.assert_array_equal(r.rank_sums, [13, 7, 20, 10, 25])
    np.testing.assert_allclose(r.mean_ranks, [2.6, 1.4, 4.0, 2.0, 5.0], atol=EXACT)
    assert np.sum(r.rank_sums**2) == 1343 and r.a1 == 275 and r.c1 == 225
    assert r.chi2 == pytest.approx(17.44, abs=EXACT)
    assert r.p_value == pytest.approx(0.001587, abs=5e-7)
    assert r.iman_davenport == pytest.approx(27.25, abs=EXACT)
    assert r.iman_davenport_p == pytest.approx(5.747e-7, rel=1e-3)
    assert r.critical_f == pytest.approx(3.006917, abs=1e-6)
    assert r.t_crit == pytest.approx(2.119905, abs=1e-6)
    assert r.lsd == pytest.approx(4.239811, abs=1e-5)
    assert r.lsd == pytest.approx(2 * r.t_crit, abs=EXACT)
    assert r.kendall_w == pytest.approx(0.872, abs=EXACT)
    assert r.df == (4, 16)
    assert r.rejects_null
    assert _not_significant_pairs(r) == {(MSSA, NSGA2), (MOMVO, NSGA2)}


def test_table8_travel_time():
    r = friedman(T8)
    np.testing.assert_array_equal(r.rank_sums, [10, 5, 17, 25, 18])
    np.testing.assert_allclose(r.mean_ranks, [2.0, 1.0, 3.4, 5.0, 3.6], atol=EXACT)
    assert np.sum(r.rank_sums**2) == 1363 and r.a1 == 275
    assert r.chi2 == pytest.approx(19.04, abs=EXACT)
    assert r.p_value == pytest.approx(0.000772, abs=5e-7)
    assert r.iman_davenport == pytest.approx(79.333333, abs=1e-6)
    assert r.iman_davenport_p == pytest.approx(2.428e-10, rel=1e-3)
    assert r.lsd == pytest.approx(2.596343, abs=1e-5)
    assert r.lsd == pytest.approx(r.t_crit * math.sqrt(1.5), abs=EXACT)
    assert r.kendall_w == pytest.approx(0.952, abs=EXACT)
    assert _not_significant_pairs(r) == {(MOGWO, MOPSO)}


def test_differences_matrix():
    d = friedman(T7).differences()
    assert d.shape == (5, 5) and np.all(np.diag(d) == 0)
    np.testing.assert_array_equal(d, d.T)
    assert d[MSSA, MOMVO] == 6 and d[MOMVO, MOPSO] == 18 and d[MOGWO, MOPSO] == 5
    assert not np.any(np.diag(friedman(T7).lsd_significant()))


def test_critical_values():
    assert sps.f.ppf(0.95, 4, 16) == pytest.approx(3.006917, abs=1e-6)
    assert friedman(T7, alpha=0.05).t_crit == pytest.approx(2.119905, abs=1e-6)
    assert nemenyi_cd(5, 5) == pytest.approx(2.727774, abs=1e-6)
    assert 5 * nemenyi_cd(5, 5) == pytest.approx(13.639, abs=1e-3)
    # A stricter alpha widens every critical value.
    strict = friedman(T7, alpha=0.01)
    assert strict.lsd > friedman(T7).lsd and strict.critical_f > 3.006917
    assert nemenyi_cd(5, 5, alpha=0.01) > nemenyi_cd(5, 5)


# --------------------------------------------------------------------------- tied example


def test_tied_example():
    r = friedman(TIED)
    np.testing.assert_array_equal(r.rank_sums, [5.5, 7.5, 11])
    assert r.a1 == 55.5
    assert r.chi2 == pytest.approx(4.133333, abs=5e-7)
    assert r.chi2 == pytest.approx(sps.friedmanchisquare(*TIED.T).statistic, abs=EXACT)
    assert r.p_value == pytest.approx(sps.friedmanchisquare(*TIED.T).pvalue, abs=EXACT)
    untied = 12 / (4 * 3 * 4) * np.sum(r.rank_sums**2) - 3 * 4 * 4
    assert untied == pytest.approx(3.875, abs=EXACT)  # the formula without tie correction
    assert r.iman_davenport == pytest.approx(3.206897, abs=5e-7)
    assert r.t_crit == pytest.approx(2.446912, abs=5e-7)
    assert r.lsd == pytest.approx(5.379497, abs=1e-6)
    p = conover_p_values(TIED)
    assert [p[0, 1], p[0, 2], p[1, 2]] == pytest.approx([0.398041, 0.046420, 0.162490], abs=5e-7)
    np.testing.assert_array_equal(np.diag(p), 1.0)
    np.testing.assert_array_equal(p, p.T)


def test_conover_p_paper_values():
    p7, p8 = conover_p_values(T7), conover_p_values(T8)
    assert p7[MSSA, NSGA2] == pytest.approx(0.153088, abs=5e-7)
    assert p7[MOMVO, NSGA2] == pytest.approx(0.153088, abs=5e-7)
    assert p7[MOGWO, MOPSO] == pytest.approx(0.023674, abs=5e-7)
    assert p8[MOGWO, MOPSO] == pytest.approx(0.426206, abs=5e-7)


@pytest.mark.parametrize("X", [T7, T8, TIED])
def test_lsd_decisions_equal_conover_p_below_alpha(X):
    r = friedman(X)
    p = conover_p_values(X)
    off = ~np.eye(r.n_treatments, dtype=bool)
    np.testing.assert_array_equal(r.lsd_significant()[off], (p < 0.05)[off])


# --------------------------------------------------------------------------- stronger procedures


def test_holm_vs_control_path_length():
    h = holm_vs_control(T7, control=MOMVO)
    others = [MSSA, MOGWO, NSGA2, MOPSO]
    assert h.se == pytest.approx(1.0, abs=EXACT)
    np.testing.assert_allclose(h.z[others], [1.2, 2.6, 0.6, 3.6], atol=EXACT)
    np.testing.assert_allclose(h.p_holm[others], [0.4603, 0.0280, 0.5485, 0.0013], atol=5e-5)
    assert math.isnan(h.z[MOMVO]) and math.isnan(h.p_holm[MOMVO])
    np.testing.assert_array_equal(h.significant, [False, False, True, False, True])


def test_holm_vs_control_travel_time():
    h = holm_vs_control(T8, control=MOMVO)
    others = [MSSA, MOGWO, NSGA2, MOPSO]
    np.testing.assert_allclose(h.z[others], [1.0, 2.4, 4.0, 2.6], atol=EXACT)
    np.testing.assert_allclose(h.p_holm[others], [0.3173, 0.0328, 0.00025, 0.0280], atol=5e-5)
    np.testing.assert_array_equal(h.significant, [False, False, True, True, True])
    assert holm_vs_control(T8, control=-4).control == MOMVO
    with pytest.raises(ValueError, match="control"):
        holm_vs_control(T8, control=5)


def test_nemenyi_p_values_match_spec():
    p7, p8 = nemenyi_p_values(T7), nemenyi_p_values(T8)
    assert p7[MOMVO, MOPSO] == pytest.approx(0.0029, abs=5e-5)
    assert p7[NSGA2, MOPSO] == pytest.approx(0.0227, abs=5e-5)
    assert p8[MOMVO, NSGA2] == pytest.approx(0.0006, abs=5e-5)
    assert p8[MSSA, NSGA2] == pytest.approx(0.0227, abs=5e-5)
    # Significance by p agrees with the critical difference on mean ranks.
    for X, p in ((T7, p7), (T8, p8)):
        mr = friedman(X).mean_ranks
        beyond = np.abs(mr[:, None] - mr[None, :]) > nemenyi_cd(5, 5)
        np.testing.assert_array_equal(beyond, p < 0.05)
        assert int(beyond.sum()) == 4  # two pairs each, both orders


def test_holm_adjustment():
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.005]), [0.03, 0.06, 0.06, 0.02])
    np.testing.assert_allclose(holm([0.2, 0.9]), [0.4, 0.9])
    np.testing.assert_allclose(holm([0.3, 0.35]), [0.6, 0.6])  # step-down keeps it monotone
    np.testing.assert_allclose(holm([0.6, 0.7]), [1.0, 1.0])  # capped at 1
    out = holm([[0.01, np.nan], [0.02, 0.5]])
    assert out.shape == (2, 2) and math.isnan(out[0, 1])
    np.testing.assert_allclose(out[~np.isnan(out)], [0.03, 0.04, 0.5])
    assert holm([]).shape == (0,)
    with pytest.raises(ValueError):
        holm([1.5])


@settings(max_examples=100, deadline=None)
@given(arrays(float, st.integers(1, 12), elements=st.floats(0, 1)))
def test_holm_properties(p):
    adj = holm(p)
    assert np.all(adj >= p - 1e-15) and np.all(adj <= 1.0)
    order = np.argsort(p, kind="stable")
    assert np.all(np.diff(adj[order]) >= -1e-15)  # monotone in the raw p


# --------------------------------------------------------------------------- scipy agreement


blocks = arrays(
    float,
    st.tuples(st.integers(2, 7), st.integers(2, 6)),
    elements=st.integers(0, 4).map(float),  # small integers -> many ties
)


@settings(max_examples=150, deadline=None)
@given(blocks)
def test_chi2_equals_scipy_friedmanchisquare(X):
    r = friedman(X)
    if r.a1 == r.c1:
        assert r.chi2 == 0.0 and r.p_value == 1.0  # scipy divides 0 by 0 here
        return
    if X.shape[1] >= 3:  # scipy refuses fewer than 3 treatments
        ref = sps.friedmanchisquare(*X.T)
        assert r.chi2 == pytest.approx(ref.statistic, rel=1e-9, abs=1e-9)
        assert r.p_value == pytest.approx(ref.pvalue, rel=1e-9, abs=1e-12)
    n, k = X.shape
    assert r.kendall_w == pytest.approx(r.chi2 / (n * (k - 1)), abs=EXACT)
    assert -EXACT <= r.kendall_w <= 1 + EXACT
    if math.isfinite(r.iman_davenport):
        ff = (n - 1) * r.chi2 / (n * (k - 1) - r.chi2)
        assert r.iman_davenport == pytest.approx(ff, rel=1e-9, abs=1e-9)
    np.testing.assert_array_equal(r.ranks, sps.rankdata(X, axis=1))


# --------------------------------------------------------------------------- degenerate cases


def test_identical_rankings_give_infinite_f():
    X = np.array([[1, 2, 3], [4, 5, 6], [0, 7, 9]], dtype=float)  # A1 = B1, Kendall W = 1
    r = friedman(X)
    assert r.iman_davenport == math.inf and r.iman_davenport_p == 0.0
    assert r.lsd == 0.0 and r.kendall_w == pytest.approx(1.0)
    assert r.chi2 == pytest.approx(3 * 2)  # N (k - 1)
    assert r.lsd_significant()[0, 1] and not r.lsd_significant()[0, 0]
    p = conover_p_values(X)
    assert p[0, 2] == 0.0 and p[1, 1] == 1.0


def test_fully_tied_blocks_give_no_evidence():
    X = np.array([[1, 1, 1], [2, 2, 2]], dtype=float)  # A1 = C1
    r = friedman(X)
    assert r.chi2 == 0.0 and r.p_value == 1.0
    assert r.iman_davenport == 0.0 and r.iman_davenport_p == 1.0 and not r.rejects_null
    assert math.isnan(r.lsd) and not r.lsd_significant().any()
    np.testing.assert_array_equal(conover_p_values(X), np.ones((3, 3)))


@pytest.mark.parametrize("X", [[[1, 2, 3]], [[1], [2]], [1, 2, 3], [[1, np.nan], [2, 3]]])
def test_bad_shapes_raise(X):
    with pytest.raises(ValueError):
        friedman(X)


def test_bad_alpha_and_cd_arguments():
    with pytest.raises(ValueError):
        friedman(T7, alpha=1.5)
    with pytest.raises(ValueError):
        nemenyi_cd(1, 5)


# --------------------------------------------------------------------------- run level


def test_effect_sizes():
    x, y = [1, 2, 3], [2, 3, 4]
    # pairs x > y: (3, 2); ties: (2, 2), (3, 3) -> (1 + 0.5 * 2) / 9
    assert vargha_delaney_a12(x, y) == pytest.approx(2 / 9, abs=EXACT)
    assert vargha_delaney_a12(y, x) == pytest.approx(7 / 9, abs=EXACT)
    assert cliffs_delta(x, y) == pytest.approx(-5 / 9, abs=EXACT)
    assert vargha_delaney_a12([1, np.nan], [1]) == 0.5
    with pytest.raises(ValueError):
        vargha_delaney_a12([np.nan], [1])


def test_kruskal_mannwhitney_against_scipy():
    rng = np.random.default_rng(7)
    samples = {
        "momvo": rng.normal(12.4, 0.2, 10),
        "mssa": rng.normal(13.0, 0.2, 10),
        "mopso": rng.normal(19.8, 0.5, 10),
    }
    res = kruskal_mannwhitney(samples)
    kw = sps.kruskal(*samples.values())
    assert res.h == pytest.approx(kw.statistic, abs=EXACT)
    assert res.p_value == pytest.approx(kw.pvalue, abs=EXACT)
    assert res.labels == ("momvo", "mssa", "mopso") and res.n == (10, 10, 10)
    assert [(c.a, c.b) for c in res.pairs] == [
        ("momvo", "mssa"),
        ("momvo", "mopso"),
        ("mssa", "mopso"),
    ]
    raw = [sps.mannwhitneyu(samples[c.a], samples[c.b]).pvalue for c in res.pairs]
    np.testing.assert_allclose([c.p_value for c in res.pairs], raw, atol=EXACT)
    np.testing.assert_allclose([c.p_holm for c in res.pairs], holm(raw), atol=EXACT)
    pair = res.pair("mopso", "momvo")
    assert (pair.a, pair.b) == ("momvo", "mopso")
    assert pair.a12 == 0.0 and pair.cliffs_delta == -1.0  # momvo always shorter
    assert pair.u == sps.mannwhitneyu(samples["momvo"], samples["mopso"]).statistic
    assert pair.significant
    for c in res.pairs:
        assert c.a12 == pytest.approx(c.u / (10 * 10), abs=EXACT)
        assert c.cliffs_delta == pytest.approx(2 * c.a12 - 1, abs=EXACT)
    with pytest.raises(KeyError):
        res.pair("momvo", "nsga2")


def test_kruskal_mannwhitney_degenerate_inputs():
    res = kruskal_mannwhitney({"a": [1.0, 1.0], "b": [1.0, 1.0, np.nan]})
    assert res.h == 0.0 and res.p_value == 1.0 and res.n == (2, 2)
    assert res.pairs[0].a12 == 0.5 and not res.pairs[0].significant
    with pytest.raises(ValueError, match="two samples"):
        kruskal_mannwhitney({"a": [1.0, 2.0]})
    with pytest.raises(ValueError, match="non-NaN"):
        kruskal_mannwhitney({"a": [1.0, 2.0], "b": [np.nan]})


def test_sd_bounds_are_tight_and_detect_impossible_summaries():
    x = np.array([0.0, 10.0])  # population SD 5 = lower bound, sample SD = upper bound
    lower, upper = sd_bounds(0.0, 5.0, 10.0, 2)
    assert lower == pytest.approx(np.std(x), abs=EXACT)
    assert upper == pytest.approx(np.std(x, ddof=1), abs=EXACT)
    rng = np.random.default_rng(3)
    for _ in range(50):
        y = rng.exponential(size=10)
        lo, hi = sd_bounds(y.min(), y.mean(), y.max(), 10)
        assert lo <= np.std(y) <= np.std(y, ddof=1) <= hi
        assert sd_possible(np.std(y, ddof=1), y.min(), y.mean(), y.max(), 10)
    assert math.isnan(sd_bounds(1.0, 0.5, 2.0, 10)[1])  # mean outside [min, max]
    assert not sd_possible(0.1, 1.0, 0.5, 2.0, 10)
    with pytest.raises(ValueError):
        sd_bounds(0.0, 0.0, 0.0, 1)
