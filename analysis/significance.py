"""The report's significance tests on the study's numbers, and Section 4 that prints them.

Across scenarios: Friedman / Iman-Davenport on each algorithm's mean per scenario (blocks =
scenarios, lower is better), with Fisher's LSD on rank sums (the paper's post hoc test),
Nemenyi, Conover and Holm against a control. Within a scenario: Kruskal-Wallis over the runs,
then Holm-adjusted Mann-Whitney pairs with Vargha-Delaney A12.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis import paper
from analysis import stats as st
from analysis.formatting import alg_order, fmt, md_table, p_fmt

ALPHA = paper.ALPHA
CONTROL = "momvo"  # the paper's proposed method, the control of the Holm test

# The keys of the paper's printed F_F and LSD (paper.CRITICAL_VALUES) for the criteria it tests.
PAPER_FF_LSD = {"path_length": ("ff_path_length", "lsd_path_length"),
                "elapsed_time": ("ff_travel_time", "lsd_travel_time")}


def paper_ff_lsd(criterion: str) -> tuple[float | None, float | None]:
    """The paper's Iman-Davenport F_F and LSD for a criterion, (None, None) where it has none."""
    if criterion not in PAPER_FF_LSD:
        return None, None
    ff, lsd = PAPER_FF_LSD[criterion]
    return paper.CRITICAL_VALUES[ff], paper.CRITICAL_VALUES[lsd]


# =========================================================================== across scenarios


@dataclass
class RankAnalysis:
    """Friedman / Iman-Davenport with its post hoc tests on one criterion's mean scores."""

    criterion: str  # path_length | elapsed_time | flight_time | hv | ms
    title: str
    algorithms: list[str]  # columns of X, the paper's order
    blocks: list[str]  # scenarios used (every algorithm with a finite mean)
    dropped: list[str]  # scenarios left out, and why
    X: np.ndarray | None
    result: st.FriedmanResult | None = None
    conover_p: np.ndarray | None = None
    nemenyi_p: np.ndarray | None = None
    cd: float | None = None
    reason: str = ""
    sql_ranks_agree: bool | None = None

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


def rank_analysis(df: pd.DataFrame | None, score: str, rank: str | None, criterion: str,
                  title: str) -> RankAnalysis:
    """Friedman and post hoc tests on the SQL scores (blocks = scenarios, lower is better).

    With `rank`, the SQL's own ranks are checked against analysis.stats' ranks.
    """
    if df is None or df.empty:
        return RankAnalysis(criterion, title, [], [], [], None, reason="no scores")
    algs = alg_order(df["algorithm"])
    wide = df.pivot(index="scenario", columns="algorithm", values=score).reindex(columns=algs)
    ok = wide.notna().all(axis=1) & np.isfinite(wide.to_numpy(dtype=float)).all(axis=1)
    blocks = sorted(wide.index[ok])
    dropped = [f"{s} (an algorithm has no finite mean there)" for s in sorted(wide.index[~ok])]
    ra = RankAnalysis(criterion, title, algs, blocks, dropped, None)
    if len(blocks) < 2 or len(algs) < 2:
        ra.reason = (f"needs at least 2 complete scenarios and 2 algorithms, has "
                     f"{len(blocks)} and {len(algs)}")
        return ra
    X = wide.loc[blocks].to_numpy(dtype=float)
    ra.X = X
    ra.result = st.friedman(X, ALPHA)
    ra.conover_p = st.conover_p_values(X)
    ra.nemenyi_p = st.nemenyi_p_values(X)
    ra.cd = st.nemenyi_cd(len(algs), len(blocks), ALPHA)
    if rank is None:
        return ra
    sql = df.pivot(index="scenario", columns="algorithm", values=rank).reindex(columns=algs)
    ra.sql_ranks_agree = bool(np.array_equal(sql.loc[blocks].to_numpy(dtype=float),
                                             ra.result.ranks))
    return ra


def mission_analyses(t7: pd.DataFrame | None, t8: pd.DataFrame | None,
                     ) -> dict[str, RankAnalysis]:
    """Path length (Table 7's scores), ET and flight time (Table 8's)."""
    return {"path_length": rank_analysis(t7, "score", "rank", "path_length", "Path length"),
            "elapsed_time": rank_analysis(t8, "score", "rank", "elapsed_time",
                                          "Elapsed time (ET = flight + planning)"),
            "flight_time": rank_analysis(t8, "flight_score", "flight_rank", "flight_time",
                                         "Flight time (simulated, no wall clock)")}


def _negated(df: pd.DataFrame | None, column: str) -> pd.DataFrame | None:
    """Scores where lower is better, for a higher-is-better column (MS, HV)."""
    if df is None:
        return None
    out = df[["scenario", "algorithm", "n"]].copy()
    out["score"] = -df[column].astype(float)
    return out


def front_analyses(t3: pd.DataFrame | None, t4: pd.DataFrame | None,
                   ) -> dict[str, RankAnalysis]:
    """HV (Table 4's means) and MS (Table 3's), negated so that lower is better."""
    return {"hv": rank_analysis(_negated(t4, "mean"), "score", None, "hv",
                                "Hypervolume of the first-step front"),
            "ms": rank_analysis(_negated(t3, "mean"), "score", None, "ms",
                                "Maximum spread of the first-step front")}


def friedman_lines(ra: RankAnalysis, paper_ff: float | None = None,
                   paper_lsd: float | None = None) -> list[str]:
    """The omnibus test, the post hoc thresholds and the SQL check, the paper's beside ours."""
    r = ra.result
    if r is None:
        return [f"No Friedman test: {ra.reason}."]
    df1, df2 = r.df
    lines = [
        f"Friedman over N = {r.n_blocks} scenarios ({', '.join(ra.blocks)}) and k = "
        f"{r.n_treatments} algorithms: chi2 = {r.chi2:.3f} ({p_fmt(r.p_value)}); "
        f"Iman-Davenport F_F = {r.iman_davenport:.3f} on ({df1}, {df2}) df "
        f"({p_fmt(r.iman_davenport_p)}), critical F = {r.critical_f:.3f}"
        + (f" (paper: F_F = {paper_ff}, critical 3.01)" if paper_ff is not None else "") + ".",
        f"Fisher LSD on rank sums = {r.lsd:.4f}"
        + (f" (paper: {paper_lsd})" if paper_lsd is not None else "")
        + f"; Nemenyi CD = {ra.cd:.4f} in average ranks ({ra.cd * r.n_blocks:.3f} in rank "
        f"sums); Kendall W = {r.kendall_w:.3f}.",
    ]
    if ra.sql_ranks_agree is not None:
        lines.append("SQL ranks (rank() with ties averaged) equal analysis.stats ranks: "
                     + ("yes." if ra.sql_ranks_agree else "NO — check the SQL."))
    if ra.dropped:
        lines.append(f"Left out of the test: {', '.join(ra.dropped)}.")
    return lines


# =========================================================================== within a scenario


@dataclass(frozen=True)
class Quantity:
    """A per-run column of the `runs` / `front_runs` queries and which way is better."""

    column: str
    label: str
    higher_better: bool = False


PATH_LENGTH = Quantity("path_length_km", "path length")
ELAPSED = Quantity("mission_time_wall_s", "elapsed time (ET)")
FLIGHT = Quantity("flight_time_s", "flight time")
HV = Quantity("hv_ref_1_1", "HV", higher_better=True)
MS = Quantity("ms_diagonal", "MS", higher_better=True)


def _a12(res: st.RunLevelResult, a: str, b: str) -> tuple[st.PairComparison, float]:
    """The Mann-Whitney comparison of a and b, and A12 = P(a > b) whichever way it is stored."""
    c = res.pair(a, b)
    return c, (c.a12 if c.a == a else 1.0 - c.a12)


@dataclass
class RunLevel:
    """Per scenario, Kruskal-Wallis over the runs, then Holm-adjusted Mann-Whitney pairs."""

    quantity: Quantity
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
            a_better = a12 > 0.5 if self.quantity.higher_better else a12 < 0.5
            if c.significant:
                (wins if a_better else losses).append(s)
        return wins, losses, a12s


def run_level(df: pd.DataFrame | None, q: Quantity) -> RunLevel:
    """The run-level tests of quantity q in every scenario with two algorithms or more."""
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


def run_levels(runs: pd.DataFrame | None, front_runs: pd.DataFrame | None,
               ) -> dict[str, RunLevel]:
    """The run-level tests of every criterion, keyed as the rank analyses are."""
    return {"path_length": run_level(runs, PATH_LENGTH),
            "elapsed_time": run_level(runs, ELAPSED),
            "flight_time": run_level(runs, FLIGHT),
            "hv": run_level(front_runs, HV),
            "ms": run_level(front_runs, MS)}


def run_level_table(rl: RunLevel, best: str | None) -> str:
    """Markdown: per scenario H, p and the best algorithm's A12 against each other one."""
    if not rl.results:
        return "No run-level test could be run."
    others = [a for a in alg_order({x for r in rl.results.values() for x in r.labels})
              if a != best]
    header = ["scenario", "runs per algorithm", "Kruskal-Wallis H", "p",
              *[f"{paper.label(best)} vs {paper.label(o)}: A12"
                for o in others]]
    rows = []
    for s, res in sorted(rl.results.items()):
        row = [s, "/".join(str(n) for n in res.n), fmt(res.h), fmt(res.p_value)]
        for o in others:
            if best not in res.labels or o not in res.labels:
                row.append("–")
                continue
            c, a12 = _a12(res, best, o)
            row.append(f"{a12:.2f}{'*' if c.significant else ''} (p_Holm {c.p_holm:.3g})")
        rows.append(row)
    return md_table(header, rows)


# =========================================================================== Section 4

SECTION_TITLES = {"path_length": "Path length", "elapsed_time": "Elapsed time (ET)",
                  "flight_time": "Flight time", "hv": "HV (ref 1.1)", "ms": "MS"}


def statistics_section(analyses: Mapping[str, RankAnalysis],
                       levels: Mapping[str, RunLevel]) -> list[str]:
    """Section 4 of report.md: per criterion the tests across scenarios, then per scenario."""
    out = ["## 4. Statistics", ""]
    for key, title in SECTION_TITLES.items():
        ra, rl = analyses[key], levels[key]
        out += [f"### {title}", "", *[f"- {line}" for line in
                                      friedman_lines(ra, *paper_ff_lsd(key))]]
        if ra.result is not None:
            control = CONTROL if CONTROL in ra.algorithms else ra.algorithms[0]
            h = ra.holm(control)
            out.append(f"- Holm against {paper.label(control)} (Derrac z-test): "
                       + ", ".join(f"{paper.label(a)} p_Holm {h.p_holm[i]:.3g}"
                                   f"{' (significant)' if h.significant[i] else ''}"
                                   for i, a in enumerate(ra.algorithms) if a != control) + ".")
        best = ra.best()[0] if ra.best() else None
        out += ["", f"Run level, per scenario: Kruskal-Wallis, then Mann-Whitney of "
                f"{paper.label(best)} against each other algorithm (Holm over all "
                f"pairs of the scenario); A12 = P({paper.label(best)} > other), "
                f"{'above' if rl.quantity.higher_better else 'below'} 0.5 favours it; * "
                "significant.", "", run_level_table(rl, best), ""]
        for s, why in rl.skipped.items():
            out.append(f"- {s}: no run-level test ({why}).")
    return out
