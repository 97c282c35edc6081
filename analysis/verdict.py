"""What the study finds (the report's Section 1), as data computed from the numbers.

Per criterion (path length, ET, flight time): the best algorithm by mean rank, whether the
Iman-Davenport test rejects, and how strongly the post hoc tests (on the scenario means) and
the run-level tests (on the runs) separate the best from each other algorithm. Then what ET
is made of, the front quality at the first step and the paper's claims (analysis.claims).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis import paper
from analysis.claims import Claim, per_scenario_best
from analysis.significance import RankAnalysis, RunLevel

# =========================================================================== one criterion


@dataclass(frozen=True)
class Separation:
    """The post hoc procedures that separate the best algorithm from these others."""

    tests: tuple[str, ...]  # of "LSD", "Holm", "Nemenyi"; empty: none does
    algorithms: tuple[str, ...]


@dataclass(frozen=True)
class RunEvidence:
    """The best algorithm against one other on the runs, over the scenarios."""

    other: str
    wins: int  # scenarios where the best is significantly better
    losses: tuple[str, ...]  # scenarios where it is significantly worse
    median_a12: float


@dataclass(frozen=True)
class RunSummary:
    scenarios: int  # scenarios with run-level tests
    runs: tuple[int, ...]  # the distinct runs per algorithm and scenario
    versus: tuple[RunEvidence, ...]


@dataclass(frozen=True, eq=False)
class CriterionFinding:
    """The verdict on one criterion; `same_as` names the analysis whose ranks it repeats."""

    key: str
    analysis: RankAnalysis
    run_level: RunLevel
    best: tuple[str, ...] = ()
    ranking: tuple[tuple[str, float], ...] = ()  # (algorithm, mean rank), best first
    same_as: RankAnalysis | None = None
    level: str = ""  # strong | moderate | partial | weak | none: how the post hoc tests separate
    separations: tuple[Separation, ...] = ()
    runs: RunSummary | None = None  # with a single best algorithm and run-level tests
    collisions: dict[str, list[tuple[str, int]]] | None = None  # scenario -> (alg, flights)


def _separations(ra: RankAnalysis, best: str) -> tuple[str, tuple[Separation, ...]]:
    """How the post hoc tests on the N scenario means separate `best` from the others."""
    others = [a for a in ra.algorithms if a != best]
    holm = ra.holm(best)
    groups: dict[tuple[str, ...], list[str]] = {}
    for o in others:
        tests = tuple(name for name, hit in (
            ("LSD", ra.significant(best, o, "lsd")),
            ("Holm", bool(holm.significant[ra.index(o)])),
            ("Nemenyi", ra.significant(best, o, "nemenyi"))) if hit)
        groups.setdefault(tests, []).append(o)
    full = groups.get(("LSD", "Holm", "Nemenyi"), [])
    controlled = [o for t, g in groups.items() if "Holm" in t or "Nemenyi" in t for o in g]
    if not ra.result.rejects_null:
        level = "none"
    elif len(full) == len(others):
        level = "strong"
    elif len(controlled) == len(others):
        level = "moderate"
    elif not controlled:
        level = "weak"
    else:
        level = "partial"
    ordered = sorted(groups.items(), key=lambda kv: -len(kv[0]))
    return level, tuple(Separation(t, tuple(g)) for t, g in ordered)


def _run_summary(rl: RunLevel, best: str, others: Sequence[str]) -> RunSummary | None:
    """How the per-scenario Mann-Whitney tests on the runs separate `best` from the others."""
    if not rl.results:
        return None
    versus = []
    for o in others:
        wins, losses, a12s = rl.better(best, o)
        if a12s:
            versus.append(RunEvidence(o, len(wins), tuple(losses), float(np.median(a12s))))
    runs = tuple(sorted({x for r in rl.results.values() for x in r.n}))
    return RunSummary(len(rl.results), runs, tuple(versus))


def criterion_finding(ra: RankAnalysis, rl: RunLevel,
                      collisions: dict[str, list[tuple[str, int]]] | None = None,
                      same_as: RankAnalysis | None = None) -> CriterionFinding:
    """The verdict on one criterion; `same_as` is kept when its ranks equal this one's."""
    if ra.result is None:
        return CriterionFinding(ra.criterion, ra, rl)
    best = ra.best()
    ranks = ra.mean_ranks()
    ranking = tuple((a, ranks[a]) for a in sorted(ra.algorithms, key=lambda a: (ranks[a], a)))
    runs = (_run_summary(rl, best[0], [a for a in ra.algorithms if a != best[0]])
            if len(best) == 1 else None)
    if not (same_as is not None and same_as.result is not None
            and same_as.algorithms == ra.algorithms and same_as.blocks == ra.blocks
            and np.array_equal(same_as.result.ranks, ra.result.ranks)):
        same_as = None
    level, separations = _separations(ra, best[0]) if len(best) == 1 else ("", ())
    return CriterionFinding(ra.criterion, ra, rl, tuple(best), ranking, same_as, level,
                            separations, runs, collisions)


# =========================================================================== the rest


@dataclass(frozen=True)
class EtGap:
    """Where the paper's mean ET differs most between two algorithms, beside ours there."""

    scenario: str
    slow: str
    fast: str
    paper_slow: float
    paper_fast: float
    ours_slow: float
    ours_fast: float


@dataclass(frozen=True)
class TimeReading:
    """What our ET is made of, and how far our paths are from the straight line."""

    planning_share: float  # median over the cells of planning time / ET
    over_straight_line: float  # median over the cells of mean path / straight line - 1
    gap: EtGap | None  # the paper's widest ET gap in a scenario of ours, if it has one

    @property
    def planning_negligible(self) -> bool:
        """Whether ET is in effect the flight time (planning under 1 % of it)."""
        return self.planning_share < 0.01


def widest_paper_gap(t6: pd.DataFrame) -> EtGap | None:
    """Among our scenarios and algorithms, the paper's slowest against its fastest mean ET
    where the two differ most (the scenario the paper's ET ranking leans on hardest)."""
    gaps = []
    for s, sub in t6.groupby("scenario"):
        ours = dict(zip(sub["algorithm"], sub["et_mean"].astype(float), strict=True))
        published = {a: paper.TABLE6_ET[s][a]["mean"] for a in ours
                     if a in paper.TABLE6_ET.get(s, {})}
        if len(published) < 2:
            continue
        slow = max(published, key=lambda a: (published[a], a))
        fast = min(published, key=lambda a: (published[a], a))
        gaps.append(EtGap(s, slow, fast, published[slow], published[fast], ours[slow],
                          ours[fast]))
    return max(gaps, key=lambda g: (g.paper_slow - g.paper_fast, g.scenario), default=None)


def time_reading(t6: pd.DataFrame) -> TimeReading:
    share = float((t6["planning_mean"] / t6["et_mean"]).median())
    over = float((t6["pl_mean"] / t6["straight_line_km"]).median() - 1)
    return TimeReading(share, over, widest_paper_gap(t6))


@dataclass(frozen=True)
class FrontFindings:
    """Front quality at the first step (Tables 3-5)."""

    # ("ms" | "hv" | "igd_plus", {scenario: best algorithms}), where the table is present
    best: tuple[tuple[str, dict[str, list[str]]], ...]
    # (scenario, highest mean C(A, .), that mean); None without Table 5
    coverage: tuple[tuple[str, str, float], ...] | None
    analyses: tuple[RankAnalysis, ...]  # MS and HV across scenarios, those with a result
    empty: tuple[tuple[str, str, int, int], ...]  # (scenario, alg, empty fronts, runs)


def front_findings(t3: pd.DataFrame | None, t4: pd.DataFrame | None, t5: pd.DataFrame | None,
                   analyses: Mapping[str, RankAnalysis]) -> FrontFindings:
    best = []
    for key, df, col, higher_better in (("ms", t3, "mean", True), ("hv", t4, "mean", True),
                                        ("igd_plus", t4, "igd_plus_mean", False)):
        by_scenario = per_scenario_best(df, col, higher_better)
        if by_scenario:
            best.append((key, by_scenario))
    coverage = None
    if t5 is not None and not t5.empty:
        coverage = []
        for s, sub in t5.groupby("scenario"):
            m = sub.groupby("a")["mean"].mean().dropna()
            if len(m):
                coverage.append((s, m.idxmax(), float(m.max())))
        coverage = tuple(coverage)
    empty = t3[t3["empty_fronts"] > 0] if t3 is not None else None
    empties = (tuple((r.scenario, r.algorithm, int(r.empty_fronts), int(r.n))
                     for r in empty.itertuples()) if empty is not None else ())
    return FrontFindings(tuple(best), coverage,
                         tuple(analyses[k] for k in ("ms", "hv") if analyses[k].result),
                         empties)


@dataclass(frozen=True, eq=False)
class Findings:
    partial: bool  # built from a partial store: the verdict covers the missions present only
    criteria: tuple[CriterionFinding, ...]  # path length, ET, flight time
    time: TimeReading | None
    fronts: FrontFindings
    claims: tuple[Claim, ...]


def findings(frames: Mapping[str, pd.DataFrame | None], analyses: Mapping[str, RankAnalysis],
             levels: Mapping[str, RunLevel], claims: Sequence[Claim],
             partial: bool) -> Findings:
    """Section 1 from the query results (`frames`, keyed by SQL file) and the tests."""
    t6 = frames.get("table6_pl_et")
    collisions: dict[str, list[tuple[str, int]]] = {}
    if t6 is not None:
        for r in t6[t6["n_collided"] > 0].itertuples():
            collisions.setdefault(r.scenario, []).append((r.algorithm, int(r.n_collided)))
    pl = analyses["path_length"]
    criteria = (criterion_finding(pl, levels["path_length"], collisions),
                criterion_finding(analyses["elapsed_time"], levels["elapsed_time"], None, pl),
                criterion_finding(analyses["flight_time"], levels["flight_time"], None, pl))
    time = time_reading(t6) if t6 is not None and not t6.empty else None
    t3, t4, t5 = (frames.get(k) for k in ("table3_ms", "table4_hv", "table5_c"))
    return Findings(partial, criteria, time, front_findings(t3, t4, t5, analyses),
                    tuple(claims))
