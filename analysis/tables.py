"""Tables 3-10 of the paper as data: one long frame each, the paper's value beside ours.

Each table's frame is what `tables/<name>.csv` holds (the paper's values in `paper_*` columns,
None where it prints none) and what the renderer lays out. Tables 3-5: the paper names no
scenario (A1), so scenario s1 (else the first) carries the paper's values. Tables 7-10 rank
the `scores` query's means with analysis.stats, the one place that ranks. A table built from
fewer runs than the config asks for carries its shortfall ("n = 7 of 10 runs").
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis import paper
from analysis import stats as st
from analysis.significance import ALPHA, RankAnalysis

# The criterion Tables 7 and 8 rank: its column of the `scores` query.
RANKED = {"table7_pl_ranks": "path_length", "table8_time_ranks": "elapsed_time"}


@dataclass(frozen=True)
class Shortfall:
    """The rows of a table built from fewer runs than the config asks for."""

    runs: int | None  # runs per cell the config asks for; None: no manifest, unknown
    rows: int  # rows of the table
    short: tuple[tuple[str, int], ...] = ()  # ("s1/mogwo", runs it has)


@dataclass(frozen=True, eq=False)
class Table:
    """One report table: the long frame (the CSV) and the facts its notes state."""

    name: str
    data: pd.DataFrame
    shortfall: Shortfall
    analysis: RankAnalysis | None = None  # Tables 7-10: the Friedman test behind the ranks
    undefined: int = 0  # Table 5: rows with fewer valid runs than paired ones


def shortfall(df: pd.DataFrame | None, runs: int | None,
              keys: Sequence[str] = ("scenario", "algorithm"), column: str = "n") -> Shortfall:
    """Which rows of `df` count fewer than `runs` runs in `column`."""
    if runs is None or df is None or df.empty or column not in df:
        return Shortfall(runs, 0 if df is None else len(df))
    short = df[df[column] < runs]
    return Shortfall(runs, len(df), tuple(("/".join(str(r[k]) for k in keys), int(r[column]))
                                          for _, r in short.iterrows()))


def _paper_cols(df: pd.DataFrame, lookup: Callable[[pd.Series], Mapping | None],
                stats: Sequence[str], prefix: str = "paper_") -> pd.DataFrame:
    """Add the paper's published values as columns beside ours (None where it has none)."""
    out = df.copy()
    for s in stats:
        out[f"{prefix}{s}"] = [(lookup(r) or {}).get(s) for _, r in out.iterrows()]
    return out


def paper_scenario(df: pd.DataFrame) -> str | None:
    """The scenario shown as the paper's table (A1: the paper names none): s1, else the first."""
    scen = sorted(df["scenario"].unique()) if not df.empty else []
    return "s1" if "s1" in scen else (scen[0] if scen else None)


# =========================================================================== Tables 3-6


def front_table(df: pd.DataFrame, name: str, published: Mapping[str, Mapping],
                runs: int | None) -> Table:
    """Tables 3 and 4: the paper's values beside ours in the paper's scenario."""
    s1 = paper_scenario(df)
    data = _paper_cols(df, lambda r: published.get(r["algorithm"]) if r["scenario"] == s1
                       else None, paper.STATS)
    return Table(name, data, shortfall(df, runs))


def table5(df: pd.DataFrame, runs: int | None) -> Table:
    s1 = paper_scenario(df)

    def published(r):
        return paper.TABLE5_C.get((r["a"], r["b"])) if r["scenario"] == s1 else None

    data = _paper_cols(df, published, paper.STATS)
    undefined = int((df["n_valid"] < df["n"]).sum())
    return Table("table5_c", data, shortfall(df, runs, ("scenario", "a", "b")),
                 undefined=undefined)


def table6(df: pd.DataFrame, runs: int | None) -> Table:
    def lookup(published):
        return lambda r: published.get(r["scenario"], {}).get(r["algorithm"])

    data = _paper_cols(df, lookup(paper.TABLE6_PL), paper.STATS, "paper_pl_")
    data = _paper_cols(data, lookup(paper.TABLE6_ET), paper.STATS, "paper_et_")
    return Table("table6_pl_et", data, shortfall(df, runs))


# =========================================================================== Tables 7-10


def scenario_ranks(df: pd.DataFrame, score: str) -> list[float | None]:
    """Each row's rank within its scenario (1 = lowest score, ties averaged; analysis.stats),
    among the algorithms with a finite score there; None where the score is not finite."""
    ranks: dict[int, float] = {}
    for _, sub in df.groupby("scenario", sort=False):
        values = sub[score].to_numpy(dtype=float)
        ok = np.isfinite(values)
        if ok.any():
            ranks.update(zip(sub.index[ok], st.block_ranks([values[ok]])[0].tolist(),
                             strict=True))
    return [ranks.get(i) for i in df.index]


def ranks_table(df: pd.DataFrame, ra: RankAnalysis, name: str, p_scores: Mapping,
                p_ranks: Mapping, p_sums: Mapping, runs: int | None) -> Table:
    """Tables 7 and 8: per scenario the mean score and its rank, with the rank sums."""
    score = RANKED[name]
    sums = ra.rank_sums()
    data = df[["scenario", "algorithm", "n", score]].rename(columns={score: "score"})
    data["rank"] = scenario_ranks(data, "score")
    data["rank_sum"] = [sums.get(a) for a in data["algorithm"]]
    cells = list(zip(data["scenario"], data["algorithm"], strict=True))
    data["paper_score"] = [p_scores.get(s, {}).get(a) for s, a in cells]
    data["paper_rank"] = [p_ranks.get(s, {}).get(a) for s, a in cells]
    data["paper_rank_sum"] = [p_sums.get(a) for a in data["algorithm"]]
    return Table(name, data, shortfall(df, runs), ra)


def pairs_table(ra: RankAnalysis, name: str, p_diff: Mapping, p_under: frozenset,
                ranked: Shortfall) -> Table:
    """Tables 9 and 10: |R_i - R_j| with the LSD, Nemenyi and Conover decisions.

    Needs ra's Friedman result; `ranked` is the shortfall of the ranks table behind it.
    """
    r = ra.result
    sums = ra.rank_sums()
    keys = [(a, b) for i, a in enumerate(ra.algorithms) for b in ra.algorithms[i + 1:]]
    idx = [(ra.index(a), ra.index(b)) for a, b in keys]
    data = pd.DataFrame({
        "algorithm_i": [a for a, _ in keys],
        "algorithm_j": [b for _, b in keys],
        "blocks": r.n_blocks,
        "rank_sum_i": [sums[a] for a, _ in keys],
        "rank_sum_j": [sums[b] for _, b in keys],
        "difference": [abs(sums[a] - sums[b]) for a, b in keys],
    })
    data["lsd"] = r.lsd
    data["lsd_significant"] = [bool(r.lsd_significant()[i, j]) for i, j in idx]
    data["conover_p"] = [float(ra.conover_p[i, j]) for i, j in idx]
    data["nemenyi_cd_rank_sums"] = ra.cd * r.n_blocks
    data["nemenyi_p"] = [float(ra.nemenyi_p[i, j]) for i, j in idx]
    data["nemenyi_significant"] = data["nemenyi_p"] < ALPHA
    data["paper_difference"] = [p_diff.get(k) for k in keys]
    data["paper_underlined"] = [k in p_under if k in p_diff else None for k in keys]
    return Table(name, data, ranked, ra)


# =========================================================================== all of them


@dataclass(frozen=True)
class Skipped:
    """A table the store could not give, and why."""

    name: str
    reason: str


def build_tables(q: Mapping[str, pd.DataFrame | None], analyses: Mapping[str, RankAnalysis],
                 runs: int | None) -> tuple[list[Table], list[Skipped]]:
    """Tables 3-10 from the query results `q` (keyed by SQL file), and those not built."""
    pl, et = analyses["path_length"], analyses["elapsed_time"]
    scores = q["scores"]

    def ranks(name: str, ra: RankAnalysis, scores_: Mapping, ranks_: Mapping,
              sums: Mapping) -> Callable[[], Table]:
        return lambda: ranks_table(scores, ra, name, scores_, ranks_, sums, runs)

    def pairs(name: str, ra: RankAnalysis, diff: Mapping, under: frozenset) -> Callable:
        return lambda: pairs_table(ra, name, diff, under, shortfall(scores, runs))

    # (table, the query it lays out, the analysis whose Friedman result it needs, the builder)
    builders: list[tuple[str, str, RankAnalysis | None, Callable[[], Table]]] = [
        ("table3_ms", "table3_ms", None,
         lambda: front_table(q["table3_ms"], "table3_ms", paper.TABLE3_MS, runs)),
        ("table4_hv", "table4_hv", None,
         lambda: front_table(q["table4_hv"], "table4_hv", paper.TABLE4_HV, runs)),
        ("table5_c", "table5_c", None, lambda: table5(q["table5_c"], runs)),
        ("table6_pl_et", "table6_pl_et", None, lambda: table6(q["table6_pl_et"], runs)),
        ("table7_pl_ranks", "scores", None, ranks(
            "table7_pl_ranks", pl, paper.TABLE7_SCORES, paper.TABLE7_RANKS,
            paper.TABLE7_RANK_SUMS)),
        ("table8_time_ranks", "scores", None, ranks(
            "table8_time_ranks", et, paper.TABLE8_SCORES, paper.TABLE8_RANKS,
            paper.TABLE8_RANK_SUMS)),
        ("table9_pl_pairs", "scores", pl, pairs(
            "table9_pl_pairs", pl, paper.TABLE9_DIFFERENCES, paper.TABLE9_UNDERLINED)),
        ("table10_time_pairs", "scores", et, pairs(
            "table10_time_pairs", et, paper.TABLE10_DIFFERENCES, paper.TABLE10_UNDERLINED)),
    ]
    tables, skipped = [], []
    for name, query, needs, build in builders:
        if q[query] is None or q[query].empty:
            skipped.append(Skipped(name, "its query returned nothing"))
            continue
        if needs is not None and needs.result is None:
            skipped.append(Skipped(name, f"no Friedman test ({needs.reason})"))
            continue
        table = build()
        table.data["runs_expected"] = runs  # the CSV says it too, not only the Markdown
        tables.append(table)
    return tables, skipped
