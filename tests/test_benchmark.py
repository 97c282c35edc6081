"""The benchmark over instances (analysis/benchmark.py, docs/suite.md section 9): the block
values and every test against scipy and brute force on synthetic missions, the verdict's rule,
and a tiny suite study (3 instances x 2 algorithms x 2 runs at 10 x 5) as an ordinary store:
report, sql, verify, resume, the same hash serial and on Ray."""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from analysis import benchmark as B
from analysis import benchmark_power as P
from pipeline.config import load_config

ROOT = Path(__file__).resolve().parent.parent
ALGS = ["mssa", "momvo", "nsga2", "random"]  # the paper's order, then the baseline


def synthetic(seed: int, n: int = 9, algs=ALGS, runs: int = 3, p_fail: float = 0.2,
              shift: dict | None = None) -> pd.DataFrame:
    """Missions of n instances in three tiers: random outcomes, paths and clearances;
    ``shift[a]`` lengthens algorithm a's paths."""
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n):
        sid = f"toy-{('easy', 'medium', 'hard')[i % 3]}-{i + 1:02d}"
        line = 15.0 + 5.0 * rng.random()
        for a in algs:
            for r in range(runs):
                reached = bool(rng.random() > p_fail / 2)
                hit = int(rng.random() < p_fail / 2)
                rows.append({"scenario": sid, "algorithm": a, "run": r,
                             "reached_goal": reached, "collisions_flown": hit,
                             "success": reached and not hit,
                             "path_length_km": line * (1.05 + 0.3 * rng.random()
                                                       + (shift or {}).get(a, 0.0)),
                             "straight_line_km": line,
                             # eighths: sums are exact, so every mean is the same float
                             # however it is summed, and its ties are real ones
                             "flown_min_clearance_km": rng.integers(-1, 5) / 8.0,
                             "planning_wall_s": rng.random()})
    return pd.DataFrame(rows)


def brute_blocks(m: pd.DataFrame, key: str) -> pd.DataFrame:
    """Per-instance means by explicit loops (the definition of docs/suite.md section 9)."""
    out = {}
    for (s, a), g in m.groupby(["scenario", "algorithm"]):
        if key == "success":
            v = sum(g["success"]) / len(g)
        elif key == "clearance":
            v = sum(g["flown_min_clearance_km"]) / len(g)
        else:
            ok = [p / line for p, line, y in zip(g["path_length_km"], g["straight_line_km"],
                                                 g["success"], strict=True) if y]
            v = sum(ok) / len(ok) if ok else np.nan
        out.setdefault(s, {})[a] = v
    return pd.DataFrame(out).T


def holm_brute(p: list[float]) -> list[float]:
    order = sorted(range(len(p)), key=lambda i: p[i])
    adj, running = [0.0] * len(p), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        adj[i] = running
    return adj


# ------------------------------------------------------------------------------ which studies


def test_a_benchmark_is_a_suite_or_at_least_ten_scenarios():
    assert not B.applies(["s1", "s2", "s3", "s4", "s5"])
    assert B.applies([f"x{i}" for i in range(10)]) and not B.applies([f"x{i}" for i in range(9)])
    assert B.applies(["dyn3d-easy-01", "dyn3d-hard-07"])
    assert not B.applies(["dyn3d-easy-01"]) and not B.applies(["dyn3d-easy-01", "s5"])
    assert B.tiers(["d-hard-01", "d-easy-02", "s5", "d-medium-01"]) == ["easy", "medium",
                                                                          "hard", "other"]
    assert B.suite_of(["dyn3d-easy-01", "dyn3d-hard-07"]) == "dyn3d"
    assert B.compute(synthetic(0, n=5).assign(
        scenario=lambda d: d["scenario"].str[4:])) is None  # "easy-01" ... : five ids of no suite


# ------------------------------------------------------------------------------ the numbers


# n <= 9: scipy's signed-rank test with ties is an exact permutation test up to 13 instances,
# 2^n sign patterns a pair, so larger n only costs time here
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 9), runs=st.integers(1, 4),
       p_fail=st.sampled_from([0.0, 0.3, 0.9]))
def test_block_values_and_tests_match_scipy_and_brute_force(seed, n, runs, p_fail):
    m = synthetic(seed, n, runs=runs, p_fail=p_fail)
    res = B.compute(m)
    algs = list(res.algorithms)
    assert algs == ALGS
    for c in B.CRITERIA:
        t = res.tests[c.key]
        table = brute_blocks(m, c.key).reindex(index=list(t.instances), columns=algs)
        X = table.to_numpy(dtype=float)
        if c.key == "path_ratio":  # no success: worse than every success, tied among them
            assert t.ranked_last == int(np.isnan(X).sum())
            X = np.where(np.isnan(X), np.inf, X)
        Y = -X if c.higher_better else X
        ranks = stats.rankdata(Y, axis=1)
        np.testing.assert_allclose(t.friedman.ranks, ranks)
        tied = np.all(Y == Y[:, :1], axis=1).all()
        if not tied:
            chi2 = stats.friedmanchisquare(*np.where(np.isinf(Y), 1e9, Y).T).statistic
            assert t.friedman.chi2 == pytest.approx(chi2, rel=1e-9)
        raw = []
        for (i, a), (j, b) in combinations(enumerate(algs), 2):
            d = np.where(np.isinf(Y), 1e9, Y)[:, i] - np.where(np.isinf(Y), 1e9, Y)[:, j]
            raw.append(1.0 if not np.any(d) else stats.wilcoxon(d).pvalue)
            pt = t.pair(a, b)
            assert pt.p == pytest.approx(raw[-1], rel=1e-9)
            # A12 by counting: P(a's value better than b's) + ties / 2, over the instances
            wins = sum((ya < yb) + 0.5 * (ya == yb) for ya in Y[:, i] for yb in Y[:, j])
            assert pt.a12 == pytest.approx(wins / len(Y) ** 2)
            assert (pt.better, pt.worse) == (int(np.sum(Y[:, i] < Y[:, j])),
                                             int(np.sum(Y[:, i] > Y[:, j])))
            assert t.pair(b, a).a12 == pytest.approx(1.0 - pt.a12)
        np.testing.assert_allclose([p.p_holm for p in t.pairs], holm_brute(raw), rtol=1e-9)


def test_the_per_tier_table_counts_and_averages_by_definition():
    m = synthetic(3, n=9, runs=4, p_fail=0.5)
    s = B.compute(m).summary
    for (tier, a), r in s.set_index(["tier", "algorithm"]).iterrows():
        g = m[m["algorithm"] == a]
        if tier != B.OVERALL:
            g = g[g["scenario"].str.contains(f"-{tier}-")]
        ok = g[g["success"]]
        assert r["missions"] == len(g) and r["successes"] == int(g["success"].sum())
        assert r["collisions"] == int((g["collisions_flown"] > 0).sum())
        assert r["not_reached"] == int((~g["reached_goal"]).sum())
        assert r["path_ratio_mean"] == pytest.approx(
            (ok["path_length_km"] / ok["straight_line_km"]).mean())
        assert r["clearance_min_km"] == g["flown_min_clearance_km"].min()
    assert list(s["tier"].unique()) == ["easy", "medium", "hard", B.OVERALL]


def test_an_instance_some_algorithm_never_flew_is_left_out_of_the_blocks():
    m = synthetic(4, n=10)
    m = m[~((m["scenario"] == "toy-easy-01") & (m["algorithm"] == "nsga2"))]
    t = B.compute(m).tests["path_ratio"]
    assert t.dropped == ("toy-easy-01",) and len(t.instances) == 9


@settings(max_examples=40, deadline=None)
@given(d=st.lists(st.sampled_from([-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 3.0]), min_size=1,
                  max_size=15))
def test_the_rank_biserial_correlation_is_its_definition(d):
    """Kerby's r = share of favourable minus unfavourable rank mass, by explicit counting: the
    rank of |d_i| among the non-zero |d| (ties averaged) as 1 + #smaller + #equal-others / 2."""
    d = np.array(d)
    nz = d[d != 0]
    rank = [1 + sum(abs(y) < abs(x) for y in nz) + (sum(abs(y) == abs(x) for y in nz) - 1) / 2
            for x in nz]
    fav = sum(r for r, x in zip(rank, nz, strict=True) if x < 0)
    unfav = sum(r for r, x in zip(rank, nz, strict=True) if x > 0)
    expected = (fav - unfav) / (fav + unfav) if nz.size else 0.0
    assert B.rank_biserial(d) == pytest.approx(expected, abs=1e-12)
    assert B.rank_biserial(-d) == pytest.approx(-expected, abs=1e-12)


def test_a_pair_and_its_mirror_have_opposite_paired_effects():
    t = B.compute(synthetic(3, n=14, shift={"random": 0.2})).tests["path_ratio"]
    ab, ba = t.pair("momvo", "random"), t.pair("random", "momvo")
    assert ab.r_rb > 0.5 and ba.r_rb == -ab.r_rb


def test_the_exact_signed_rank_floor_is_scipy_s():
    for n in range(1, 9):
        assert P.min_p(n) == pytest.approx(stats.wilcoxon(np.arange(1.0, n + 1),
                                                          method="exact").pvalue)


def test_the_power_simulation_is_calibrated_and_monotone():
    # under the null (s = 1/2) the rejection rate is the level, within 3 binomial SDs
    rate = P.rejection_rate(40, 0.5, 0.05, np.random.default_rng(1), replications=4000)
    assert abs(rate - 0.05) < 3 * np.sqrt(0.05 * 0.95 / 4000)
    w = P.power(60, 15, 0.05, replications=500)
    strict = [e[2] for e in w.effects]
    assert strict == sorted(strict) and all(e[2] <= e[3] for e in w.effects)
    assert w == P.power(60, 15, 0.05, replications=500)  # seeded
    # the paper's five blocks: the exact test's floor 0.0625 is above every level
    assert all(e[2] == e[3] == 0.0 for e in P.power(5, 10, 0.05, replications=200).effects)


# ------------------------------------------------------------------------------ the verdict


def test_the_verdict_needs_the_test_and_the_effect():
    # MOMVO's paths 20 % shorter on every one of 30 instances than MSSA's; NSGA-II's the same
    # as MOMVO's up to noise; random's longer
    m = synthetic(5, n=30, p_fail=0.0, shift={"mssa": 0.2, "random": 0.4})
    res = B.compute(m)
    v = {x.peer: x for x in res.verdicts if x.criterion == "path_ratio"}
    assert v["mssa"].outcome == "better" and v["mssa"].effect == "large"
    assert v["random"].outcome == "better"
    assert v["nsga2"].outcome == "no difference shown"
    # with no failure at all every success rate is 1: nothing to tell apart
    assert {x.outcome for x in res.verdicts if x.criterion == "success"} == {
        "no difference shown"}
    worse = B.verdict(res.tests["path_ratio"], "mssa", "momvo")
    assert worse.outcome == "worse" and worse.a12 == pytest.approx(1.0 - v["mssa"].a12)


def test_a_significant_but_negligible_difference_is_no_difference_shown():
    # b better than a on every instance by a hair, but by A12 over the instance values the
    # two samples overlap almost entirely
    base = np.linspace(1.1, 1.9, 40)
    table = pd.DataFrame({"momvo": base + 1e-4, "mssa": base},
                         index=[f"d-easy-{i:02d}" for i in range(40)])
    flown = table.notna()
    t = B.criterion_tests(B.CRITERIA[1], table, flown)
    v = B.verdict(t, "momvo", "mssa")
    assert t.pair("momvo", "mssa").p_holm < 0.05
    assert v.outcome == "no difference shown" and v.effect == "negligible"
    assert "negligible" in v.note


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_verdict_is_antisymmetric(seed):
    res = B.compute(synthetic(seed, n=14, shift={"random": 0.1}))
    mirror = {"better": "worse", "worse": "better", "no difference shown": "no difference shown"}
    for t in res.tests.values():
        for a, b in combinations(res.algorithms, 2):
            assert B.verdict(t, a, b).outcome == mirror[B.verdict(t, b, a).outcome]


def test_the_benchmark_config_is_the_issue_s_protocol():
    cfg = load_config(ROOT / "configs" / "benchmark.toml")
    assert len(cfg.scenarios) == 60 and all(B.tier_of(s) for s in cfg.scenarios)
    assert cfg.algorithms == ("momvo", "mssa", "mogwo", "mopso", "nsga2", "random")
    assert (cfg.runs, cfg.pop_size, cfg.iterations, cfg.variant) == (5, 50, 100, "reference")
    world = cfg.scenario(cfg.scenarios[0]).world
    assert world.fallback == ("wait", "resolve") and world.topsis_normalization == "sum"
