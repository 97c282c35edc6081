"""The significance tests on the study's numbers, as plain data for the report's Section 4.

Across scenarios: Friedman / Iman-Davenport on each algorithm's mean per scenario (blocks =
scenarios, lower is better), with Fisher's LSD on rank sums (the paper's post hoc test),
Nemenyi, Conover and Holm against a control. Within a scenario: Kruskal-Wallis over the runs,
then Holm-adjusted Mann-Whitney pairs with Vargha-Delaney A12.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis import paper
from analysis import stats as st
from analysis.criteria import Criterion, by_key, criteria
from analysis.formatting import alg_order

ALPHA = paper.ALPHA


def paper_ff_lsd(criterion: str) -> tuple[float | None, float | None]:
    """The paper's Iman-Davenport F_F and LSD for a criterion, (None, None) where it has none."""
    keys = by_key(criterion).paper_ff_lsd
    if keys is None:
        return None, None
    ff, lsd = keys
    return paper.CRITICAL_VALUES[ff], paper.CRITICAL_VALUES[lsd]


# =========================================================================== across scenarios


@dataclass(frozen=True, eq=False)
class RankAnalysis:
    """Friedman / Iman-Davenport with its post hoc tests on one criterion's mean scores."""

    criterion: str  # its key in analysis.criteria
    title: str
    algorithms: list[str]  # columns of X, the paper's order
    blocks: list[str]  # scenarios used (every algorithm with a finite mean)
    dropped: list[str]  # scenarios left out, and why
    X: np.ndarray | None = None
    result: st.FriedmanResult | None = None
    conover_p: np.ndarray | None = None
    nemenyi_p: np.ndarray | None = None
    cd: float | None = None
    reason: str = ""

    def index(self, alg: str) -> int:
        return self.algorithms.index(alg)

    def mean_ranks(self) -> dict[str, float]:
        r = self.result
        return {a: float(r.mean_ranks[i]) for i, a in enumerate(self.algorithms)} if r else {}

    def rank_sums(self) -> dict[str, float]:
        r = self.result
        return {a: float(r.rank_sums[i]) for i, a in enumerate(self.algorithms)} if r else {}

    def best(self) -> list[str]:
        ranks = self.mean_ranks()
        if not ranks:
            return []
        low = min(ranks.values())
        return [a for a in self.algorithms if ranks[a] == low]

    def significant(self, a: str, b: str, test: str) -> bool:
        """Whether a and b differ by `test` in {"lsd", "nemenyi"} at ALPHA."""
        if self.result is None:
            return False
        i, j = self.index(a), self.index(b)
        if test == "lsd":
            return bool(self.result.lsd_significant()[i, j])
        return bool(self.nemenyi_p[i, j] < ALPHA)

    def holm(self, control: str) -> st.HolmControlResult:
        """Derrac et al. z-tests of every algorithm against `control`, Holm-adjusted."""
        return st.holm_vs_control(self.X, self.index(control), ALPHA)


def rank_analysis(df: pd.DataFrame | None, c: Criterion) -> RankAnalysis:
    """Friedman and post hoc tests on criterion c's means per scenario, the column ``c.key`` of
    ``df`` (blocks = scenarios; a higher-is-better criterion is ranked negated, so lower is
    better); the ranks come from analysis.stats, the one place that ranks."""
    if df is None or df.empty:
        return RankAnalysis(c.key, c.name, [], [], [], reason="no scores")
    algs = alg_order(df["algorithm"])
    wide = df.pivot(index="scenario", columns="algorithm", values=c.key).reindex(columns=algs)
    if c.higher_better:
        wide = -wide.astype(float)
    ok = wide.notna().all(axis=1) & np.isfinite(wide.to_numpy(dtype=float)).all(axis=1)
    blocks = sorted(wide.index[ok])
    dropped = [f"{s} (an algorithm has no finite mean there)" for s in sorted(wide.index[~ok])]
    if len(blocks) < 2 or len(algs) < 2:
        return RankAnalysis(c.key, c.name, algs, blocks, dropped,
                            reason=f"needs at least 2 complete scenarios and 2 algorithms, has "
                                   f"{len(blocks)} and {len(algs)}")
    X = wide.loc[blocks].to_numpy(dtype=float)
    return RankAnalysis(c.key, c.name, algs, blocks, dropped, X, st.friedman(X, ALPHA),
                        st.conover_p_values(X), st.nemenyi_p_values(X),
                        st.nemenyi_cd(len(algs), len(blocks), ALPHA))


def rank_analyses(means: Mapping[str, pd.DataFrame | None],
                  tested: Sequence[Criterion] | None = None) -> dict[str, RankAnalysis]:
    """The rank analysis of every report criterion (or of ``tested``), keyed by criterion:
    ``means[view]`` holds the per-scenario means of the criteria of that view
    (analysis.criteria.means_sql; a view not given has no scores)."""
    return {c.key: rank_analysis(means.get(c.view), c)
            for c in (criteria("report") if tested is None else tested)}


# =========================================================================== within a scenario


def _a12(res: st.RunLevelResult, a: str, b: str) -> tuple[st.PairComparison, float]:
    """The Mann-Whitney comparison of a and b, and A12 = P(a > b) whichever way it is stored."""
    c = res.pair(a, b)
    return c, (c.a12 if c.a == a else 1.0 - c.a12)


@dataclass(frozen=True)
class RunLevel:
    """Per scenario, Kruskal-Wallis over the runs, then Holm-adjusted Mann-Whitney pairs."""

    criterion: Criterion
    results: dict[str, st.RunLevelResult]
    skipped: dict[str, str]

    def better(self, a: str, b: str) -> tuple[list[str], list[str], list[float]]:
        """Scenarios where a is significantly better / worse than b, and a's A12 over b."""
        wins, losses, a12s = [], [], []
        for s, res in sorted(self.results.items()):
            if a not in res.labels or b not in res.labels:
                continue
            c, a12 = _a12(res, a, b)
            a12s.append(a12)
            a_better = a12 > 0.5 if self.criterion.higher_better else a12 < 0.5
            if c.significant:
                (wins if a_better else losses).append(s)
        return wins, losses, a12s


def run_level(df: pd.DataFrame | None, q: Criterion) -> RunLevel:
    """The run-level tests of criterion q (its column per mission) in every scenario with two
    algorithms or more."""
    out = RunLevel(q, {}, {})
    if df is None or df.empty:
        return out
    for s in sorted(df["scenario"].unique()):
        sub = df[df["scenario"] == s]
        samples = {a: sub.loc[sub["algorithm"] == a, q.column].to_numpy(dtype=float)
                   for a in alg_order(sub["algorithm"])}
        # inf (IGD+ of an empty front) is a value in the ordering, but NaN is not.
        samples = {a: v[~np.isnan(v)] for a, v in samples.items()}
        samples = {a: v for a, v in samples.items() if v.size}
        if len(samples) < 2:
            out.skipped[s] = "fewer than two algorithms with values"
            continue
        try:
            out.results[s] = st.kruskal_mannwhitney(samples, ALPHA)
        except ValueError as e:
            out.skipped[s] = str(e)
    return out


def run_levels(runs: Mapping[str, pd.DataFrame | None]) -> dict[str, RunLevel]:
    """The run-level tests of every report criterion, keyed as the rank analyses are:
    ``runs[view]`` holds one row per mission of that view (analysis.criteria.runs_sql)."""
    return {c.key: run_level(runs.get(c.view), c) for c in criteria("report")}


# =========================================================================== per criterion


@dataclass(frozen=True)
class Versus:
    """The best algorithm against one other in one scenario's run-level tests."""

    other: str
    a12: float  # P(best > other)
    p_holm: float
    significant: bool


@dataclass(frozen=True)
class ScenarioRuns:
    """One scenario's Kruskal-Wallis test, then the best algorithm against each other one."""

    scenario: str
    n: tuple[int, ...]  # runs per algorithm
    h: float
    p_value: float
    versus: tuple[Versus | None, ...]  # one per CriterionTests.others; None: a side is missing


@dataclass(frozen=True, eq=False)
class CriterionTests:
    """Every test on one criterion: across scenarios (the rank analysis, Holm against the
    control) and within each scenario (the run-level tests of the best algorithm)."""

    key: str
    analysis: RankAnalysis
    run_level: RunLevel
    control: str | None  # the Holm control: the paper's proposed method if present
    holm: st.HolmControlResult | None
    best: str | None  # the first algorithm with the best mean rank
    others: tuple[str, ...]  # every other algorithm with runs, the paper's order
    scenarios: tuple[ScenarioRuns, ...]


def criterion_tests(key: str, ra: RankAnalysis, rl: RunLevel) -> CriterionTests:
    control = holm = None
    if ra.result is not None:
        control = paper.PROPOSED if paper.PROPOSED in ra.algorithms else ra.algorithms[0]
        holm = ra.holm(control)
    best = ra.best()[0] if ra.best() else None
    others = tuple(a for a in alg_order({x for r in rl.results.values() for x in r.labels})
                   if a != best)
    scenarios = []
    for s, res in sorted(rl.results.items()):
        versus = []
        for o in others:
            if best not in res.labels or o not in res.labels:
                versus.append(None)
                continue
            c, a12 = _a12(res, best, o)
            versus.append(Versus(o, a12, c.p_holm, c.significant))
        scenarios.append(ScenarioRuns(s, res.n, res.h, res.p_value, tuple(versus)))
    return CriterionTests(key, ra, rl, control, holm, best, others, tuple(scenarios))


def all_criterion_tests(analyses: Mapping[str, RankAnalysis],
                        levels: Mapping[str, RunLevel]) -> tuple[CriterionTests, ...]:
    """Every test of every report criterion, in the criterion table's order (Section 4's)."""
    return tuple(criterion_tests(c.key, analyses[c.key], levels[c.key])
                 for c in criteria("report"))
