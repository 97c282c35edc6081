"""Tables 3-10 of the paper from the study's SQL results, with the paper's value beside ours.

Each table is one long CSV (the paper's values in `paper_*` columns) and a Markdown page:
the paper's layout first, then every scenario. Tables 3-5: the paper names no scenario
(A1), so scenario s1 (else the first) is shown in the paper's layout. A table built from fewer
runs than the config asks for says so in its notes ("n = 7 of 10 runs").
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import paper
from analysis.formatting import alg_order, fmt, md_frame, md_table, pair, stat_label
from analysis.significance import ALPHA, RankAnalysis, friedman_lines, paper_ff_lsd


@dataclass
class Table:
    """One report table: the long CSV, its Markdown, and the caveats that go with it."""

    name: str
    title: str
    data: pd.DataFrame
    markdown: str
    notes: list[str] = field(default_factory=list)

    def write(self, folder: Path) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.data.to_csv(folder / f"{self.name}.csv", index=False)
        body = [f"## {self.title}", "", *[f"> {n}" for n in self.notes],
                *([""] if self.notes else []), self.markdown, ""]
        (folder / f"{self.name}.md").write_text("\n".join(body), encoding="utf-8")


def run_notes(df: pd.DataFrame, runs: int | None, keys: Sequence[str] = ("scenario",
                                                                          "algorithm"),
              column: str = "n") -> list[str]:
    """'n = 7 of 10 runs' for every row built from fewer runs than the config says."""
    if runs is None or df is None or df.empty or column not in df:
        return [] if runs is not None else ["The config is unknown (no manifest): the number "
                                            "of runs each cell should have cannot be checked."]
    short = df[df[column] < runs]
    if short.empty:
        return []
    cells = ", ".join(f"{'/'.join(str(r[k]) for k in keys)}: n = {int(r[column])} of {runs} runs"
                      for _, r in short.iterrows())
    return [f"PARTIAL: {len(short)} of {len(df)} rows are built from fewer runs than the config "
            f"says ({cells})."]


def _paper_cols(df: pd.DataFrame, lookup: Callable[[pd.Series], Mapping | None],
                stats: Sequence[str], prefix: str = "paper_") -> pd.DataFrame:
    """Add the paper's published values as columns beside ours (None where it has none)."""
    out = df.copy()
    for s in stats:
        out[f"{prefix}{s}"] = [(lookup(r) or {}).get(s) for _, r in out.iterrows()]
    return out


def _s1(df: pd.DataFrame) -> str | None:
    """The scenario shown as the paper's table (A1: the paper names none): s1, else the first."""
    scen = sorted(df["scenario"].unique()) if not df.empty else []
    return "s1" if "s1" in scen else (scen[0] if scen else None)


# =========================================================================== Tables 3-6


def front_table(df: pd.DataFrame, name: str, title: str, published: Mapping[str, Mapping],
                runs: int | None, columns: Sequence[str], caption: str,
                stat_cols: Mapping[str, str] | None = None) -> Table:
    """Tables 3 and 4: paper layout (rows Best..STD, columns algorithms) for s1, plus long."""
    stat_cols = stat_cols or {s: s for s in paper.STATS}
    s1 = _s1(df)
    data = _paper_cols(df, lambda r: published.get(r["algorithm"]) if r["scenario"] == s1
                       else None, paper.STATS)
    parts = [caption, ""]
    if s1 is not None:
        sub = df[df["scenario"] == s1].set_index("algorithm")
        algs = alg_order(sub.index)
        rows = [[stat_label(stat)]
                + [pair(sub.loc[a, col], published.get(a, {}).get(stat)) for a in algs]
                for stat, col in stat_cols.items()]
        parts += [f"**The paper's table: scenario {s1}, ours (paper)**", "",
                  md_table(["", *[paper.label(a) for a in algs]], rows), ""]
    parts += ["**All scenarios**", "", md_frame(df[list(columns)])]
    return Table(name, title, data, "\n".join(parts), run_notes(df, runs))


def table3(df: pd.DataFrame, runs: int | None) -> Table:
    return front_table(
        df, "table3_ms", "Table 3: maximum spread (MS) of the first-step fronts",
        paper.TABLE3_MS, runs,
        ["scenario", "algorithm", "n", "best", "mean", "worst", "std", "zitzler_mean",
         "normalized_mean", "front_size_mean", "empty_fronts"],
        "MS = MS_D, the bounding-box diagonal of the preprocessed front in raw units (f1 km, "
        "f2 rad); zitzler_mean is MS_Z (sqrt of the summed ranges, as Zitzler et al. print "
        "it), normalized_mean MS_N against the pooled reference front. Higher is better; an "
        "empty front (no feasible member) scores 0.")


def table4(df: pd.DataFrame, runs: int | None) -> Table:
    return front_table(
        df, "table4_hv", "Table 4: hypervolume (HV) of the first-step fronts",
        paper.TABLE4_HV, runs,
        ["scenario", "algorithm", "n", "best", "mean", "worst", "std", "best_ref_1_0",
         "mean_ref_1_0", "worst_ref_1_0", "std_ref_1_0", "igd_plus_mean", "empty_fronts"],
        "HV after pooled min-max normalisation with the scenario's reference front (the "
        "non-dominated union of every run's first-step front); best/mean/worst/std use the "
        "reference point (1.1, 1.1) (maximum 1.21), the *_ref_1_0 columns (1, 1), the paper's "
        "[0, 1] scale, which the paper-layout table compares. igd_plus_mean: IGD+ to the "
        "reference front, normalised (lower is better; inf when a run's front is empty).",
        {"best": "best_ref_1_0", "mean": "mean_ref_1_0", "worst": "worst_ref_1_0",
         "std": "std_ref_1_0"})


def table5(df: pd.DataFrame, runs: int | None) -> Table:
    s1 = _s1(df)

    def published(r):
        return paper.TABLE5_C.get((r["a"], r["b"])) if r["scenario"] == s1 else None

    data = _paper_cols(df, published, paper.STATS)
    notes = run_notes(df, runs, ("scenario", "a", "b"))
    undefined = df[df["n_valid"] < df["n"]]
    if not undefined.empty:
        notes.append(f"C(A, B) is undefined when B's front is empty; {len(undefined)} of "
                     f"{len(df)} rows average fewer valid runs than paired ones (n_valid < n).")
    parts = ["C(A, B): the share of B's first-step front weakly dominated by A's, run i against "
             "run i. As in the paper, Best is the maximum and Worst the minimum.", ""]
    if s1 is not None:
        sub = df[df["scenario"] == s1].set_index(["a", "b"])
        rows = []
        for (a, b), pub in paper.TABLE5_C.items():
            if (a, b) not in sub.index:
                continue
            r = sub.loc[(a, b)]
            rows.append([f"C({paper.LABELS[a]}, {paper.LABELS[b]})"]
                        + [pair(r[s], pub[s]) for s in paper.STATS] + [fmt(r["n_valid"])])
        parts += [f"**The paper's table: scenario {s1}, ours (paper)**", "",
                  md_table(["", "Best", "Mean", "Worst", "STD", "valid runs"], rows), ""]
    parts += ["**All scenarios and ordered pairs**", "",
              md_frame(df[["scenario", "a", "b", "n", "n_valid", "best", "mean", "worst",
                           "std"]])]
    return Table("table5_c", "Table 5: C-metric of the first-step fronts", data,
                 "\n".join(parts), notes)


def table6(df: pd.DataFrame, runs: int | None) -> Table:
    def lookup(published):
        return lambda r: published.get(r["scenario"], {}).get(r["algorithm"])

    data = _paper_cols(df, lookup(paper.TABLE6_PL), paper.STATS, "paper_pl_")
    data = _paper_cols(data, lookup(paper.TABLE6_ET), paper.STATS, "paper_et_")
    parts = ["PL: planned path length (km). ET: elapsed time (s) = simulated flight time + "
             "measured planning time (`mission_time_wall_s`, the paper's ET: the drone waits "
             "for each next waypoint); both parts are in the CSV. Best = minimum. Cells: ours "
             "(paper).", ""]
    for s in sorted(df["scenario"].unique()):
        sub = df[df["scenario"] == s].set_index("algorithm")
        algs = alg_order(sub.index)
        header = ["", *[f"{paper.label(a)} {q}" for a in algs for q in ("PL", "ET")]]
        rows = []
        for stat in paper.STATS:
            row = [stat_label(stat)]
            for a in algs:
                pl = paper.TABLE6_PL.get(s, {}).get(a, {}).get(stat)
                et = paper.TABLE6_ET.get(s, {}).get(a, {}).get(stat)
                row += [pair(sub.loc[a, f"pl_{stat}"], pl), pair(sub.loc[a, f"et_{stat}"], et)]
            rows.append(row)
        parts += [f"**Scenario {s}** (straight line {fmt(sub['straight_line_km'].min())} km)",
                  "", md_table(header, rows), ""]
    parts += ["**Flight and planning time separately, outcomes**", "",
              md_frame(df[["scenario", "algorithm", "n", "n_reached_goal", "n_collided",
                           "planned_clearance_min_km", "flown_clearance_min_km",
                           "flight_mean", "flight_std", "planning_mean", "planning_std",
                           "et_mean"]])]
    return Table("table6_pl_et", "Table 6: path length and elapsed time", data,
                 "\n".join(parts), run_notes(df, runs))


# =========================================================================== Tables 7-10


def ranks_table(df: pd.DataFrame, ra: RankAnalysis, name: str, title: str, score: str,
                rank: str, p_scores: Mapping, p_ranks: Mapping, p_sums: Mapping,
                runs: int | None, unit: str) -> Table:
    """Tables 7 and 8: per scenario the mean score and its rank, with the rank sums."""
    sums = ra.rank_sums()
    data = df[["scenario", "algorithm", "n", score, rank]].rename(
        columns={score: "score", rank: "rank_sql"})
    py_rank = {}
    if ra.result is not None:
        for bi, s in enumerate(ra.blocks):
            for ai, a in enumerate(ra.algorithms):
                py_rank[(s, a)] = float(ra.result.ranks[bi, ai])
    data["rank"] = [py_rank.get((s, a)) for s, a in zip(data["scenario"], data["algorithm"],
                                                          strict=True)]
    data["rank_sum"] = [sums.get(a) for a in data["algorithm"]]
    data["paper_score"] = [p_scores.get(s, {}).get(a) for s, a in
                           zip(data["scenario"], data["algorithm"], strict=True)]
    data["paper_rank"] = [p_ranks.get(s, {}).get(a) for s, a in
                          zip(data["scenario"], data["algorithm"], strict=True)]
    data["paper_rank_sum"] = [p_sums.get(a) for a in data["algorithm"]]
    scen = sorted(df["scenario"].unique())
    algs = alg_order(df["algorithm"])
    cell = data.set_index(["scenario", "algorithm"])
    rows = []
    for a in algs:
        row = [paper.label(a)]
        for s in scen:
            if (s, a) in cell.index:
                c = cell.loc[(s, a)]
                rk = c["rank"] if c["rank"] is not None and not pd.isna(c["rank"]) else (
                    c["rank_sql"])
                row += [pair(c["score"], p_scores.get(s, {}).get(a)),
                        pair(rk, p_ranks.get(s, {}).get(a))]
            else:
                row += ["–", "–"]
        row.append(pair(sums.get(a), p_sums.get(a)))
        rows.append(row)
    header = ["", *[f"{s} {q}" for s in scen for q in (f"score ({unit})", "rank")],
              "rank sum"]
    text = ["Mean over the runs per scenario; rank 1 = lowest, ties share the average rank. "
            "Cells: ours (paper). Rank sums over the complete scenarios only.", "",
            md_table(header, rows), "", *friedman_lines(ra, *paper_ff_lsd(ra.criterion))]
    notes = run_notes(df, runs)
    if notes:
        notes.append("The Friedman test then ranks means of fewer runs in those cells.")
    return Table(name, title, data, "\n".join(text), notes)


def pairs_table(df: pd.DataFrame, ra: RankAnalysis, name: str, title: str,
                p_diff: Mapping, p_under: frozenset, notes: list[str]) -> Table:
    """Tables 9 and 10: |R_i - R_j| with the LSD, Nemenyi and Conover decisions.

    Needs ra's Friedman result; `notes` are those of the ranks table the pairs come from.
    """
    data = df.copy()
    r = ra.result
    idx = [(ra.index(i), ra.index(j)) for i, j in zip(data["algorithm_i"], data["algorithm_j"],
                                                       strict=True)]
    data["lsd"] = r.lsd
    data["lsd_significant"] = [bool(r.lsd_significant()[i, j]) for i, j in idx]
    data["conover_p"] = [float(ra.conover_p[i, j]) for i, j in idx]
    data["nemenyi_cd_rank_sums"] = ra.cd * r.n_blocks
    data["nemenyi_p"] = [float(ra.nemenyi_p[i, j]) for i, j in idx]
    data["nemenyi_significant"] = data["nemenyi_p"] < ALPHA
    keys = list(zip(data["algorithm_i"], data["algorithm_j"], strict=True))
    data["paper_difference"] = [p_diff.get(k) for k in keys]
    data["paper_underlined"] = [k in p_under if k in p_diff else None for k in keys]
    sql_sums = dict(zip(data["algorithm_i"], data["rank_sum_i"], strict=True))
    sql_sums.update(zip(data["algorithm_j"], data["rank_sum_j"], strict=True))
    agree = all(np.isclose(v, r.rank_sums[ra.index(a)]) for a, v in sql_sums.items())
    rows_alg, cols_alg = ra.algorithms[:-1], ra.algorithms[1:]
    cell = {k: row for k, row in zip(keys, data.itertuples(index=False), strict=True)}
    rows = []
    for a in rows_alg:
        row = [paper.label(a)]
        for b in cols_alg:
            c = cell.get((a, b))
            if c is None:
                row.append("–")
                continue
            v = fmt(c.difference)
            v = f"**{v}**" if c.lsd_significant else v
            if c.nemenyi_significant:
                v += "†"
            pd_ = p_diff.get((a, b))
            if pd_ is not None:
                v += f" ({pd_}{'*' if (a, b) in p_under else ''})"
            row.append(v)
        rows.append(row)
    text = ["Absolute differences of the rank sums, |R_i - R_j|. **Bold**: greater than the LSD "
            f"({r.lsd:.4f}), the paper's underlining; †: also significant by Nemenyi (CD "
            f"{ra.cd * r.n_blocks:.3f} in rank sums). In parentheses the paper's value, * where "
            "the paper underlines it.", "",
            md_table(["|R_i - R_j|", *[paper.label(b) for b in cols_alg]], rows), "",
            "SQL rank sums equal analysis.stats rank sums: " + ("yes." if agree else "NO.")]
    return Table(name, title, data, "\n".join(text), notes)


# =========================================================================== all of them


def build_tables(q: Mapping[str, pd.DataFrame | None], analyses: Mapping[str, RankAnalysis],
                 runs: int | None, notes: list[str]) -> list[Table]:
    """Tables 3-10 from the query results `q` (keyed by SQL file); what is not built is noted."""
    pl, et = analyses["path_length"], analyses["elapsed_time"]
    # (table = its query, the rank analysis whose Friedman result it needs, how to build it)
    builders: list[tuple[str, RankAnalysis | None, Callable[[], Table]]] = [
        ("table3_ms", None, lambda: table3(q["table3_ms"], runs)),
        ("table4_hv", None, lambda: table4(q["table4_hv"], runs)),
        ("table5_c", None, lambda: table5(q["table5_c"], runs)),
        ("table6_pl_et", None, lambda: table6(q["table6_pl_et"], runs)),
        ("table7_pl_ranks", None, lambda: ranks_table(
            q["table7_pl_ranks"], pl, "table7_pl_ranks",
            "Table 7: rank sums of the mean path length", "score", "rank",
            paper.TABLE7_SCORES, paper.TABLE7_RANKS, paper.TABLE7_RANK_SUMS, runs, "km")),
        ("table8_time_ranks", None, lambda: ranks_table(
            q["table8_time_ranks"], et, "table8_time_ranks",
            "Table 8: rank sums of the mean elapsed time (ET)", "score", "rank",
            paper.TABLE8_SCORES, paper.TABLE8_RANKS, paper.TABLE8_RANK_SUMS, runs, "s")),
        ("table9_pl_pairs", pl, lambda: pairs_table(
            q["table9_pl_pairs"], pl, "table9_pl_pairs",
            "Table 9: paired comparison, path length", paper.TABLE9_DIFFERENCES,
            paper.TABLE9_UNDERLINED, run_notes(q["table7_pl_ranks"], runs))),
        ("table10_time_pairs", et, lambda: pairs_table(
            q["table10_time_pairs"], et, "table10_time_pairs",
            "Table 10: paired comparison, elapsed time (ET)", paper.TABLE10_DIFFERENCES,
            paper.TABLE10_UNDERLINED, run_notes(q["table8_time_ranks"], runs))),
    ]
    tables = []
    for name, needs, build in builders:
        if q[name] is None or q[name].empty:
            notes.append(f"{name} not built: its query returned nothing.")
            continue
        if needs is not None and needs.result is None:
            notes.append(f"{name} not built: no Friedman test ({needs.reason}).")
            continue
        table = build()
        table.data["runs_expected"] = runs  # the CSV says it too, not only the Markdown
        tables.append(table)
    return tables
