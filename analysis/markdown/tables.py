"""Tables 3-10 in Markdown, laid out from each table's long frame (analysis.tables).

Each page: the paper's layout first (ours beside the paper's value), then every scenario.
"""

from __future__ import annotations

from collections.abc import Callable

from analysis import paper
from analysis.formatting import alg_order, fmt
from analysis.markdown.cells import known, md_frame, md_table, pair, quote, stat_label
from analysis.markdown.statistics import friedman_lines
from analysis.significance import paper_ff_lsd
from analysis.tables import Shortfall, Table, paper_scenario

TITLES = {
    "table3_ms": "Table 3: maximum spread (MS) of the first-step fronts",
    "table4_hv": "Table 4: hypervolume (HV) of the first-step fronts",
    "table5_c": "Table 5: C-metric of the first-step fronts",
    "table6_pl_et": "Table 6: path length and elapsed time",
    "table7_pl_ranks": "Table 7: rank sums of the mean path length",
    "table8_time_ranks": "Table 8: rank sums of the mean elapsed time (ET)",
    "table9_pl_pairs": "Table 9: paired comparison, path length",
    "table10_time_pairs": "Table 10: paired comparison, elapsed time (ET)",
}


def shortfall_lines(s: Shortfall) -> list[str]:
    """'n = 7 of 10 runs' for every row built from fewer runs than the config says."""
    if s.runs is None:
        return ["The config is unknown (no manifest): the number of runs each cell should "
                "have cannot be checked."]
    if not s.short:
        return []
    cells = ", ".join(f"{cell}: n = {n} of {s.runs} runs" for cell, n in s.short)
    return [f"PARTIAL: {len(s.short)} of {s.rows} rows are built from fewer runs than the "
            f"config says ({cells})."]


def notes(t: Table) -> list[str]:
    """The caveats printed above a table."""
    out = shortfall_lines(t.shortfall)
    if t.name == "table5_c" and t.undefined:
        out.append(f"C(A, B) is undefined when B's front is empty; {t.undefined} of "
                   f"{len(t.data)} rows average fewer valid runs than paired ones "
                   "(n_valid < n).")
    if t.name in ("table7_pl_ranks", "table8_time_ranks") and out:
        out.append("The Friedman test then ranks means of fewer runs in those cells.")
    return out


def section(t: Table, level: str) -> list[str]:
    """A table under a heading of `level` ('##' on its own page, '###' in report.md)."""
    n = notes(t)
    return [f"{level} {TITLES[t.name]}", "", *quote(n), *([""] if n else []), body(t), ""]


def page(t: Table) -> str:
    """tables/<name>.md."""
    return "\n".join(section(t, "##"))


def body(t: Table) -> str:
    return "\n".join(_LAYOUTS[t.name](t))


# =========================================================================== Tables 3-6


def _front(t: Table, caption: str, columns: list[str], ours: dict[str, str]) -> list[str]:
    """Tables 3 and 4: paper layout (rows Best..STD, columns algorithms) for s1, plus long."""
    df = t.data
    s1 = paper_scenario(df)
    parts = [caption, ""]
    if s1 is not None:
        sub = df[df["scenario"] == s1].set_index("algorithm")
        algs = alg_order(sub.index)
        rows = [[stat_label(stat)] + [pair(sub.loc[a, col], sub.loc[a, f"paper_{stat}"])
                                      for a in algs]
                for stat, col in ours.items()]
        parts += [f"**The paper's table: scenario {s1}, ours (paper)**", "",
                  md_table(["", *[paper.label(a) for a in algs]], rows), ""]
    return parts + ["**All scenarios**", "", md_frame(df[columns])]


def _table3(t: Table) -> list[str]:
    return _front(
        t, "MS = MS_D, the bounding-box diagonal of the preprocessed front in raw units (f1 km, "
        "f2 rad); zitzler_mean is MS_Z (sqrt of the summed ranges, as Zitzler et al. print "
        "it), normalized_mean MS_N against the pooled reference front. Higher is better; an "
        "empty front (no feasible member) scores 0.",
        ["scenario", "algorithm", "n", "best", "mean", "worst", "std", "zitzler_mean",
         "normalized_mean", "front_size_mean", "empty_fronts"],
        {s: s for s in paper.STATS})


def _table4(t: Table) -> list[str]:
    return _front(
        t, "HV after pooled min-max normalisation with the scenario's reference front (the "
        "non-dominated union of every run's first-step front); best/mean/worst/std use the "
        "reference point (1.1, 1.1) (maximum 1.21), the *_ref_1_0 columns (1, 1), the paper's "
        "[0, 1] scale, which the paper-layout table compares. igd_plus_mean: IGD+ to the "
        "reference front, normalised (lower is better; inf when a run's front is empty).",
        ["scenario", "algorithm", "n", "best", "mean", "worst", "std", "best_ref_1_0",
         "mean_ref_1_0", "worst_ref_1_0", "std_ref_1_0", "igd_plus_mean", "empty_fronts"],
        {s: f"{s}_ref_1_0" for s in paper.STATS})


def _table5(t: Table) -> list[str]:
    df = t.data
    s1 = paper_scenario(df)
    parts = ["C(A, B): the share of B's first-step front weakly dominated by A's, run i against "
             "run i. As in the paper, Best is the maximum and Worst the minimum.", ""]
    if s1 is not None:
        sub = df[df["scenario"] == s1].set_index(["a", "b"])
        rows = []
        for a, b in paper.TABLE5_C:  # the paper's row order
            if (a, b) not in sub.index:
                continue
            r = sub.loc[(a, b)]
            rows.append([f"C({paper.label(a)}, {paper.label(b)})"]
                        + [pair(r[s], r[f"paper_{s}"]) for s in paper.STATS]
                        + [fmt(r["n_valid"])])
        parts += [f"**The paper's table: scenario {s1}, ours (paper)**", "",
                  md_table(["", "Best", "Mean", "Worst", "STD", "valid runs"], rows), ""]
    return parts + ["**All scenarios and ordered pairs**", "",
                    md_frame(df[["scenario", "a", "b", "n", "n_valid", "best", "mean", "worst",
                                 "std"]])]


def _table6(t: Table) -> list[str]:
    df = t.data
    parts = ["PL: planned path length (km). ET: elapsed time (s) = simulated flight time + "
             "measured planning time (`mission_time_wall_s`, the paper's ET: the drone waits "
             "for each next waypoint); both parts are in the CSV. Best = minimum. Cells: ours "
             "(paper).", ""]
    for s in sorted(df["scenario"].unique()):
        sub = df[df["scenario"] == s].set_index("algorithm")
        algs = alg_order(sub.index)
        header = ["", *[f"{paper.label(a)} {q}" for a in algs for q in ("PL", "ET")]]
        rows = [[stat_label(stat)] + [pair(sub.loc[a, f"{q}_{stat}"],
                                           sub.loc[a, f"paper_{q}_{stat}"])
                                      for a in algs for q in ("pl", "et")]
                for stat in paper.STATS]
        parts += [f"**Scenario {s}** (straight line {fmt(sub['straight_line_km'].min())} km)",
                  "", md_table(header, rows), ""]
    return parts + ["**Flight and planning time separately, outcomes**", "",
                    md_frame(df[["scenario", "algorithm", "n", "n_reached_goal", "n_collided",
                                 "planned_clearance_min_km", "flown_clearance_min_km",
                                 "flight_mean", "flight_std", "planning_mean", "planning_std",
                                 "et_mean"]])]


# =========================================================================== Tables 7-10


def _ranks(t: Table, unit: str) -> list[str]:
    """Tables 7 and 8: per scenario the mean score and its rank, with the rank sums."""
    df, ra = t.data, t.analysis
    scen = sorted(df["scenario"].unique())
    cell = df.set_index(["scenario", "algorithm"])
    rows = []
    for a in alg_order(df["algorithm"]):
        mine = df[df["algorithm"] == a].iloc[0]
        row = [paper.label(a)]
        for s in scen:
            if (s, a) in cell.index:
                c = cell.loc[(s, a)]
                row += [pair(c["score"], c["paper_score"]), pair(c["rank"], c["paper_rank"])]
            else:
                row += ["–", "–"]
        row.append(pair(mine["rank_sum"], mine["paper_rank_sum"]))
        rows.append(row)
    header = ["", *[f"{s} {q}" for s in scen for q in (f"score ({unit})", "rank")],
              "rank sum"]
    return ["Mean over the runs per scenario; rank 1 = lowest, ties share the average rank. "
            "Cells: ours (paper). Rank sums over the complete scenarios only.", "",
            md_table(header, rows), "", *friedman_lines(ra, *paper_ff_lsd(ra.criterion))]


def _pairs(t: Table) -> list[str]:
    """Tables 9 and 10: |R_i - R_j| with the LSD and Nemenyi decisions, the paper's beside."""
    ra, r = t.analysis, t.analysis.result
    cols_alg = ra.algorithms[1:]
    cell = {(c.algorithm_i, c.algorithm_j): c for c in t.data.itertuples(index=False)}
    rows = []
    for a in ra.algorithms[:-1]:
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
            theirs = known(c.paper_difference)
            if theirs is not None:
                v += f" ({fmt(theirs)}{'*' if c.paper_underlined else ''})"
            row.append(v)
        rows.append(row)
    return ["Absolute differences of the rank sums, |R_i - R_j|. **Bold**: greater than the LSD "
            f"({r.lsd:.4f}), the paper's underlining; †: also significant by Nemenyi (CD "
            f"{ra.cd * r.n_blocks:.3f} in rank sums). In parentheses the paper's value, * where "
            "the paper underlines it.", "",
            md_table(["|R_i - R_j|", *[paper.label(b) for b in cols_alg]], rows)]


_LAYOUTS: dict[str, Callable[[Table], list[str]]] = {
    "table3_ms": _table3, "table4_hv": _table4, "table5_c": _table5, "table6_pl_et": _table6,
    "table7_pl_ranks": lambda t: _ranks(t, "km"), "table8_time_ranks": lambda t: _ranks(t, "s"),
    "table9_pl_pairs": _pairs, "table10_time_pairs": _pairs,
}
