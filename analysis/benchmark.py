"""The benchmark over instances: outcomes per tier and the tests with instances as blocks
(docs/suite.md section 9).

A study is a benchmark when it holds at least :data:`MIN_BLOCKS` scenarios, or when every
scenario is an instance of a suite (an id ``<suite>-<tier>-NN``, docs/suite.md section 5): the
paper's five hand-made scenarios are too few blocks for the tests to have power, and a suite's
tiers are what its per-tier table is about.

Per mission (the ``missions`` view): success (reached the goal, no flown collision), path length
over the straight line, flown minimum clearance, planning wall time.  Per instance and
algorithm, the block value of a criterion is the mean over its runs:

* success: the share of successful runs (higher is better);
* path length over the straight line: the mean over the *successful* runs only, since a path
  that collides or stops short is no path; a cell without any successful run is ranked last
  on its instance (given a value worse than every successful cell of the study, the same for
  every such cell, so they tie among themselves).  The tests use ranks and signed ranks only,
  so how much worse does not matter beyond that;
* flown minimum clearance: the mean over every run, collisions included (negative inside a
  sphere; higher is better).

Over the instances as blocks: Friedman with Iman-Davenport (analysis.stats.friedman), the
Nemenyi critical difference, Wilcoxon signed-rank tests of every pair, Holm-adjusted over the
pairs of the criterion (analysis.stats.wilcoxon_holm), and Vargha-Delaney's A12 of every pair
over the instance values.  The verdict on the proposed algorithm (analysis.paper.PROPOSED)
against each peer is "better" or "worse" only when the Holm-adjusted test rejects at alpha and
A12 shows at least a small effect in the same direction; otherwise "no difference shown".
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import rankdata

from analysis import paper
from analysis import stats as st
from analysis.benchmark_power import Power, power
from analysis.criteria import Criterion, criteria
from analysis.painter import FigureFile, Job
from analysis.plots import cd_groups as rank_groups
from analysis.plots import plot_cd

MIN_BLOCKS = 10  # fewer scenarios than this and no suite: no benchmark section
INSTANCE = re.compile(r"^(?P<suite>[A-Za-z0-9_]+)-(?P<tier>[A-Za-z0-9_]+)-(?P<nn>\d+)$")
TIER_ORDER = ("easy", "medium", "hard")
OVERALL = "all"
FIGURE_PREFIX = "benchmark_cd_"
# Vargha & Delaney (2000): |A12 - 0.5| below 0.06 negligible, 0.14 small, 0.21 medium
A12_BOUNDS = ((0.06, "negligible"), (0.14, "small"), (0.21, "medium"))
_OUTCOMES = ("scenario", "algorithm", "run", "success", "reached_goal", "collisions_flown",
             "path_length_km", "straight_line_km", "flown_min_clearance_km", "planning_wall_s")


def mission_columns(tested: Sequence[Criterion]) -> tuple[str, ...]:
    """The ``missions`` columns the outcomes and the criteria ``tested`` read (``ratio`` is
    computed from two of them, :func:`with_ratio`)."""
    return tuple(dict.fromkeys([*_OUTCOMES, *(c.column for c in tested if c.column != "ratio")]))


def tier_of(scenario: str) -> str | None:
    """The tier of a suite instance id ``<suite>-<tier>-NN``; None for any other id."""
    m = INSTANCE.match(scenario)
    return m["tier"] if m else None


def suite_of(scenarios) -> str | None:
    """The suite every scenario belongs to, if they all belong to one."""
    names = {m["suite"] if (m := INSTANCE.match(s)) else None for s in scenarios}
    return names.pop() if len(names) == 1 and None not in names else None


def applies(scenarios) -> bool:
    """Whether a study of these scenarios is a benchmark over instances (module docstring)."""
    scenarios = set(scenarios)
    return len(scenarios) >= MIN_BLOCKS or (len(scenarios) >= 2 and
                                             suite_of(scenarios) is not None)


def tiers(scenarios) -> list[str]:
    """The tiers present, in the suite's order (easy, medium, hard, then others by name);
    scenarios of no suite are tier "other"."""
    found = {tier_of(s) or "other" for s in scenarios}
    return sorted(found, key=lambda t: (TIER_ORDER.index(t) if t in TIER_ORDER else 9, t))


def magnitude(a12: float) -> str:
    d = abs(a12 - 0.5)
    return next((name for bound, name in A12_BOUNDS if d < bound), "large")


# ------------------------------------------------------------------------------ per tier


def outcome_row(g: pd.DataFrame) -> dict:
    """One group of missions (with a ``ratio`` column) summed up: missions, successes,
    collisions, the path ratio over the successful missions, clearance, planning time."""
    ok = g[g["success"]]
    return {
        "instances": g["scenario"].nunique(), "missions": len(g),
        "successes": int(g["success"].sum()),
        "success_rate": float(g["success"].mean()) if len(g) else float("nan"),
        "collisions": int((g["collisions_flown"] > 0).sum()),
        "not_reached": int((~g["reached_goal"]).sum()),
        "path_ratio_mean": float(ok["ratio"].mean()) if len(ok) else float("nan"),
        "path_ratio_median": float(ok["ratio"].median()) if len(ok) else float("nan"),
        "clearance_mean_km": float(g["flown_min_clearance_km"].mean()),
        "clearance_min_km": float(g["flown_min_clearance_km"].min()),
        "planning_mean_s": float(g["planning_wall_s"].mean()),
    }


def with_ratio(missions: pd.DataFrame) -> pd.DataFrame:
    return missions.assign(ratio=missions["path_length_km"] / missions["straight_line_km"])


def tier_summary(missions: pd.DataFrame) -> pd.DataFrame:
    """Per tier (and over all instances) and algorithm: :func:`outcome_row`."""
    m = with_ratio(missions).assign(tier=[tier_of(s) or "other" for s in missions["scenario"]])
    rows = []
    for tier in [*tiers(m["scenario"]), OVERALL]:
        sub = m if tier == OVERALL else m[m["tier"] == tier]
        for a in paper.ordered(sub["algorithm"]):
            rows.append({"tier": tier, "algorithm": a,
                         **outcome_row(sub[sub["algorithm"] == a])})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------ blocks


def block_values(missions: pd.DataFrame, tested: Sequence[Criterion] | None = None,
                 algorithms: list[str] | None = None
                 ) -> tuple[dict[str, pd.DataFrame], pd.DataFrame]:
    """Per criterion (default: the benchmark's), the instances x algorithms table of
    per-instance means of its column (over the successful runs only where the criterion says
    so: NaN for a cell without one), and which cells hold any mission at all.  Columns in
    ``algorithms`` order (default: the paper's)."""
    tested = criteria("benchmark") if tested is None else tested
    m = with_ratio(missions)
    g = m.groupby(["scenario", "algorithm"])

    def mean(c: Criterion) -> pd.Series:
        runs = m[m["success"]] if c.successful_only else m
        return runs.groupby(["scenario", "algorithm"])[c.column].mean().astype(float)

    cells = pd.DataFrame({c.key: mean(c) for c in tested}).reindex(g.size().index)
    algs = list(algorithms) if algorithms is not None else paper.ordered(m["algorithm"])
    flown = g.size().unstack("algorithm").reindex(columns=algs).notna()
    return ({c.key: cells[c.key].unstack("algorithm").reindex(index=flown.index, columns=algs)
             for c in tested}, flown)


def ranked_last(X: np.ndarray) -> tuple[np.ndarray, int]:
    """A path-ratio table (lower is better) with every cell lacking a success set to one value
    worse than every finite cell, and how many cells that was."""
    X = np.asarray(X, dtype=float)
    missing = np.isnan(X)
    finite = X[~missing]
    worst = 2.0 * finite.max() - finite.min() + 1.0 if finite.size else 1.0
    return np.where(missing, worst, X), int(missing.sum())


def tested_blocks(c: Criterion, table: pd.DataFrame, flown: pd.DataFrame
                ) -> tuple[pd.DataFrame, tuple[str, ...], np.ndarray, int]:
    """The blocks a criterion is tested on (every algorithm flew there, and for a criterion
    over every run every value is known), the blocks left out, the values as "lower is
    better" with cells lacking a success ranked last (:func:`ranked_last`, for a criterion
    over the successful runs only, such as path ratio), and how many."""
    keep = flown.all(axis=1).to_numpy().copy()
    if not c.successful_only:  # a value the store lacks (NULL clearance) drops its instance
        keep &= table.notna().all(axis=1).to_numpy()
    sub = table.loc[keep]
    X, n_last = ranked_last(sub) if c.successful_only else (sub.to_numpy(dtype=float), 0)
    return sub, tuple(table.index[~keep]), (-X if c.higher_better else X), n_last


def rank_biserial(d: np.ndarray) -> float:
    """The matched-pairs rank-biserial correlation of differences d = a - b, lower is better
    (Kerby 2014): (W- - W+) / (W- + W+) over the ranks of |d|, zero differences dropped as the
    signed-rank test drops them; +1 when a is better on every instance, 0 with no difference."""
    d = d[d != 0]
    if d.size == 0:
        return 0.0
    r = rankdata(np.abs(d))
    return float((r[d < 0].sum() - r[d > 0].sum()) / r.sum())


@dataclass(frozen=True)
class PairTest:
    a: str
    b: str
    p: float  # Wilcoxon signed-rank, two-sided, over the instances
    p_holm: float  # Holm over the criterion's pairs
    a12: float  # Vargha-Delaney A12 of a over b on the instance values, as "a is better"
    better: int  # instances where a is better than b
    worse: int  # instances where a is worse
    r_rb: float  # matched-pairs rank-biserial correlation, > 0 when a is better (paired effect)


@dataclass(frozen=True, eq=False)
class CriterionTests:
    """The tests of one criterion over the instances as blocks."""

    criterion: Criterion
    instances: tuple[str, ...]  # the blocks (instances with every algorithm present)
    dropped: tuple[str, ...]  # instances left out: some algorithm has no mission there
    ranked_last: int  # path ratio: cells without a successful run, ranked last
    friedman: st.FriedmanResult | None
    mean_ranks: dict[str, float]  # 1 = best
    cd: float  # Nemenyi critical difference in average ranks
    pairs: tuple[PairTest, ...]
    reason: str = ""  # why no test was run, if none was

    def pair(self, a: str, b: str) -> PairTest:
        """The comparison of a and b, as "a against b"."""
        for p in self.pairs:
            if (p.a, p.b) == (a, b):
                return p
            if (p.b, p.a) == (a, b):
                return PairTest(a, b, p.p, p.p_holm, 1.0 - p.a12, p.worse, p.better, -p.r_rb)
        raise KeyError((a, b))


def criterion_tests(c: Criterion, table: pd.DataFrame, flown: pd.DataFrame,
                    alpha: float = paper.ALPHA) -> CriterionTests:
    """Friedman / Iman-Davenport, Nemenyi CD, Holm-adjusted Wilcoxon and A12 of every pair.

    The blocks are the instances where every algorithm flew a mission (a partial store can
    lack some); a path-ratio cell without a successful run is ranked last (:func:`ranked_last`).
    """
    algs = list(table.columns)
    sub, dropped, Y, n_last = tested_blocks(c, table, flown)
    if len(sub) < 2 or len(algs) < 2:
        return CriterionTests(c, tuple(sub.index), dropped, 0, None, {}, float("nan"), (),
                              reason=f"too few to test: {len(sub)} instances and {len(algs)} "
                              "algorithms")
    fr = st.friedman(Y, alpha)
    p, p_holm = st.wilcoxon_holm(Y, alpha)
    pairs = []
    for i in range(len(algs)):
        for j in range(i + 1, len(algs)):
            d = Y[:, i] - Y[:, j]
            pairs.append(PairTest(algs[i], algs[j], float(p[i, j]), float(p_holm[i, j]),
                                  st.vargha_delaney_a12(Y[:, j], Y[:, i]),
                                  int(np.sum(d < 0)), int(np.sum(d > 0)), rank_biserial(d)))
    ranks = dict(zip(algs, map(float, fr.mean_ranks), strict=True))
    return CriterionTests(c, tuple(sub.index), dropped, n_last, fr, ranks,
                          st.nemenyi_cd(len(algs), len(sub), alpha), tuple(pairs))


# ------------------------------------------------------------------------------ verdict


@dataclass(frozen=True)
class Verdict:
    """The proposed algorithm against one peer on one criterion."""

    peer: str
    criterion: str
    outcome: str  # "better", "worse", "no difference shown"
    p_holm: float
    a12: float  # P(proposed better than peer) over the instance values, ties 1/2
    effect: str  # negligible, small, medium, large
    note: str  # why it is "no difference shown" when the test rejects


def outcome(p_holm: float, a12: float, better: int, worse: int,
            alpha: float = paper.ALPHA) -> tuple[str, str]:
    """"better" / "worse" only when the Holm-adjusted test rejects at alpha and A12 (the chance
    that A is better) shows at least a small effect in the direction of the blocks won; else
    "no difference shown", with the reason when the test rejected."""
    if p_holm >= alpha:
        return "no difference shown", ""
    if magnitude(a12) == "negligible":
        return "no difference shown", "the test rejects but the effect is negligible"
    if (a12 > 0.5) != (better > worse):
        return "no difference shown", "the test and the effect size disagree"
    return ("better" if a12 > 0.5 else "worse"), ""


def verdict(t: CriterionTests, proposed: str, peer: str, alpha: float = paper.ALPHA) -> Verdict:
    """Better or worse only when the Holm-adjusted Wilcoxon rejects and A12 agrees with at
    least a small effect; otherwise no difference shown (which is not a proof of equality)."""
    pt = t.pair(proposed, peer)
    result, note = outcome(pt.p_holm, pt.a12, pt.better, pt.worse, alpha)
    return Verdict(peer, t.criterion.key, result, pt.p_holm, pt.a12, magnitude(pt.a12), note)


# ------------------------------------------------------------------------------ all of it


@dataclass(frozen=True, eq=False)
class BenchmarkResults:
    """Everything the section "Benchmark over instances" shows."""

    suite: str | None  # the suite's name when every scenario is one of its instances
    instances: int
    tiers: tuple[str, ...]
    algorithms: tuple[str, ...]
    runs: int  # most runs in a cell
    summary: pd.DataFrame  # tier_summary
    tests: dict[str, CriterionTests]  # by criterion key
    proposed: str | None  # analysis.paper.PROPOSED when it is in the study
    verdicts: tuple[Verdict, ...]
    figures: list[FigureFile]
    alpha: float
    power: Power | None  # the pairwise tests' power over the instances (analysis.benchmark_power)


def compute(missions: pd.DataFrame, alpha: float = paper.ALPHA) -> BenchmarkResults | None:
    """The benchmark section's data from the missions table, or None when the study is no
    benchmark (:func:`applies`).  The CD diagrams are drawn from :func:`figure_jobs`."""
    if missions is None or missions.empty or not applies(missions["scenario"]):
        return None
    tested = criteria("benchmark")
    m = missions.loc[:, list(mission_columns(tested))].copy()
    m["success"] = m["success"].astype(bool)
    m["reached_goal"] = m["reached_goal"].astype(bool)
    algs = tuple(paper.ordered(m["algorithm"]))
    if len(algs) < 2:
        return None
    tables, flown = block_values(m, tested)
    tests = {c.key: criterion_tests(c, tables[c.key], flown, alpha) for c in tested}
    proposed = paper.PROPOSED if paper.PROPOSED in algs else None
    verdicts = tuple(verdict(tests[c.key], proposed, peer, alpha)
                     for c in tested if tests[c.key].friedman is not None and proposed
                     for peer in algs if peer != proposed)
    n = max((len(t.instances) for t in tests.values() if t.friedman is not None), default=0)
    pairs = len(algs) * (len(algs) - 1) // 2
    return BenchmarkResults(suite_of(m["scenario"]), m["scenario"].nunique(),
                            tuple(tiers(m["scenario"])), algs,
                            int(m.groupby(["scenario", "algorithm"]).size().max()),
                            tier_summary(m), tests, proposed, verdicts, [], alpha,
                            power(n, pairs, alpha) if n >= 2 else None)


def cd_groups(t: CriterionTests) -> list[tuple[int, int]]:
    """The Nemenyi groups of a criterion's CD diagram (index spans of the ascending ranks)."""
    return rank_groups(sorted(t.mean_ranks.values()), t.cd)


def figure_jobs(b: BenchmarkResults, out: Path) -> list[Job]:
    """The critical-difference diagram of every tested criterion, as jobs drawing into out
    (files ``benchmark_cd_<criterion>.png``)."""
    jobs = []
    for key, t in b.tests.items():
        if t.friedman is None:
            continue
        jobs.append(Job(
            plot_cd, (t.mean_ranks, t.cd, out / f"{FIGURE_PREFIX}{key}.png",
                              f"{t.criterion.label}: mean rank over {len(t.instances)} "
                              "instances (Nemenyi CD)"),
            f"Benchmark: critical-difference diagram, {t.criterion.label} "
            f"({len(t.instances)} instances, rank 1 best; a bar joins algorithms the Nemenyi "
            "test does not separate)"))
    return jobs


def is_figure(f: FigureFile) -> bool:
    """Whether a drawn figure is one of :func:`figure_jobs`'."""
    return f.path.name.startswith(FIGURE_PREFIX)
