"""`build_report(root)`: DIR/report/ with Tables 3-10, the statistics, the figures and report.md.

Reads only the store: the manifest, the Parquet run tables (through `analysis.derive`, which
writes the derived `metrics` / `coverage` tables and rebuilds the catalog) and the DuckDB views,
queried with the files in `analysis/sql/`. Every table is written as CSV and Markdown under
DIR/report/tables/, with the paper's published value beside ours (analysis.paper). The verdict
is composed from the computed numbers; the only fixed prose is the list of the paper's errata.

A missing folder, or one with neither a manifest nor a mission, is a ConfigError (the CLI's
one line, exit 2). A partial store builds what it can: the missing missions are named and every
table built from fewer runs than the config asks for says so ("n = 7 of 10 runs").
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats as sps

from analysis import figures, paper
from analysis import stats as st
from analysis.derive import MissionKey, complete_missions, derive
from pipeline import store
from pipeline.catalog import connect
from planner.world import ConfigError

SQL_DIR = Path(__file__).resolve().parent / "sql"
REPORT = "report"
ALPHA = paper.ALPHA
CONTROL = "momvo"  # the paper's proposed method, the control of the Holm test

# DESIGN.md section 5: the paper's errata and how the project reads them (documentation, not
# findings; the numeric checks on the paper's own tables are computed in `paper_checks`).
ERRATA = (
    "Eq. 2: phi is printed as w_{i-1} - w_i, which makes minimising f2 reward U-turns; read as "
    "the turning angle between consecutive legs.",
    "Eqs. 4-6: v(t+dt) dt + a dt^2 / 2 double-counts the acceleration; exact kinematics used.",
    "Eq. 7 writes x_{i-1} where the text means the segment w_i -> w_{i+1}.",
    "Eq. 13 tests the infinite line at one instant; the text means the segment, and the "
    "obstacle moves (default constraint: swept closest approach).",
    "Eqs. 16-18 (MOMVO) are garbled; read as in specs/optimizers.md section 3 (wormhole "
    "Best +- TDR((ub-lb) r4 + lb), second branch r3 >= 0.5, TDR = 1 - t^(1/p)/T^(1/p), p = 6).",
    "Table 1, scenario 3: the last speed [3, 0.5, 0, 2] has four components; read as "
    "[3, 0.5, 2].",
    "Table 1 prints speeds in km/s (read as m/s); R, dt, n, bounds, mu, archive size and p are "
    "not given (DESIGN section 2 fixes them).",
    "Table 6: Best > Mean (scenario 2), best path lengths below the straight-line lower bound "
    "(scenarios 3 and 5), most STD cells impossible for 10 runs (checked below).",
    "Section 5 calls F_F = 27.25 the elapsed-time statistic; it is the path-length one "
    "(Table 7); 79.33 is Table 8's.",
    "Tables 4 and 5 contradict each other (C(MOMVO, MOGWO) = 0.99 with HV(MOMVO) < "
    "HV(MOGWO)); no Pareto-compliant HV reproduces both.",
)


# =========================================================================== the store


@dataclass
class Inventory:
    """What the store holds against what its config asks for."""

    root: Path
    manifest: dict | None
    expected: list[MissionKey]
    present: list[MissionKey]
    failures: list[dict]
    content_now: str | None

    @property
    def config(self) -> dict | None:
        return (self.manifest or {}).get("config")

    @property
    def runs(self) -> int | None:
        return self.config["runs"] if self.config else None

    @property
    def missing(self) -> list[MissionKey]:
        have = set(self.present)
        return [k for k in self.expected if k not in have]

    @property
    def extra(self) -> list[MissionKey]:
        want = set(self.expected)
        return [k for k in self.present if want and k not in want]

    @property
    def partial(self) -> bool:
        return (self.manifest is None or not self.manifest.get("complete", False)
                or bool(self.missing))

    def scenarios(self) -> dict[str, dict]:
        return dict((self.manifest or {}).get("scenarios", {}))


def inventory(root: Path) -> Inventory:
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: no such study folder; run `python -m pipeline run CONFIG "
                          f"--out {root}` first")
    manifest = store.read_manifest(root)
    present = complete_missions(root)
    if manifest is None and not present:
        raise ConfigError(f"{root}: not a study folder (no manifest.json and no missions)")
    cfg = (manifest or {}).get("config")
    expected = ([(s, a, r) for s, a, r in product(sorted(cfg["scenarios"]),
                                                    sorted(cfg["algorithms"]),
                                                    range(cfg["runs"]))] if cfg else [])
    failed = root / "failed"
    failures = ([json.loads(p.read_text(encoding="utf-8")) for p in sorted(failed.glob("*.json"))]
                if failed.is_dir() else [])
    content = store.combine(store.content_digests(root)) if present else None
    return Inventory(root, manifest, expected, present, failures, content)


def status_line(root: Path) -> str:
    """One line for the console: complete, or how many missions are missing (no hashing)."""
    manifest = store.read_manifest(root)
    have = set(complete_missions(root))
    if manifest is None:
        return f"PARTIAL: no manifest, {len(have)} complete missions"
    cfg = manifest["config"]
    want = {(s, a, r) for s in cfg["scenarios"] for a in cfg["algorithms"]
            for r in range(cfg["runs"])}
    missing = len(want - have)
    if missing:
        return f"PARTIAL: {missing} of {len(want)} missions missing"
    return f"complete: {len(want)} missions"


def inferred_missing(present: Sequence[MissionKey]) -> list[MissionKey]:
    """Without a config: the holes in the grid spanned by the missions that are present."""
    if not present:
        return []
    scen = sorted({k[0] for k in present})
    algs = sorted({k[1] for k in present})
    runs = range(max(k[2] for k in present) + 1)
    have = set(present)
    return [k for k in product(scen, algs, runs) if k not in have]


def compress_missing(keys: Sequence[MissionKey]) -> list[str]:
    """Missing missions grouped per scenario x algorithm: 's1/mogwo runs 3, 7-9'."""
    groups: dict[tuple[str, str], list[int]] = {}
    for s, a, r in keys:
        groups.setdefault((s, a), []).append(r)
    out = []
    for (s, a), runs in sorted(groups.items()):
        runs.sort()
        spans, start = [], runs[0]
        for prev, cur in zip(runs, [*runs[1:], None], strict=True):
            if cur != prev + 1:
                spans.append(f"{start}" if start == prev else f"{start}-{prev}")
                start = cur
        out.append(f"{s}/{a} run{'s' if len(runs) > 1 else ''} {', '.join(spans)}")
    return out


# =========================================================================== SQL


def sql_files() -> list[Path]:
    return sorted(SQL_DIR.glob("*.sql"))


def run_sql(con, name: str) -> pd.DataFrame:
    """Run analysis/sql/<name>.sql over the study's views and return its rows."""
    return con.execute((SQL_DIR / f"{name}.sql").read_text(encoding="utf-8")).df()


def try_sql(con, name: str, notes: list[str]) -> pd.DataFrame | None:
    import duckdb

    try:
        return run_sql(con, name)
    except duckdb.Error as e:  # a view missing in a partial store, e.g. no coverage yet
        notes.append(f"`{name}.sql` could not run: {str(e).strip().splitlines()[0]}")
        return None


# =========================================================================== formatting


def fmt(v, digits: int = 4) -> str:
    """A table cell: integers plain, floats with sensible precision, gaps as '–'."""
    if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA:
        return "–"
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        v = float(v)
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if v == int(v) and abs(v) < 1e6 and digits >= 0:
            return f"{v:.0f}" if abs(v) >= 1000 else f"{v:g}"
        a = abs(v)
        if a >= 1000:
            return f"{v:.1f}"
        if a >= 1:
            return f"{v:.3f}"
        if a >= 1e-3:
            return f"{v:.{digits}f}"
        return f"{v:.3g}"
    return str(v)


def md_table(header: Sequence[str], rows: Iterable[Sequence]) -> str:
    def cell(c) -> str:  # a literal | would end the cell: |R_i - R_j|, |dz|
        return (c if isinstance(c, str) else fmt(c)).replace("|", "\\|")

    lines = ["| " + " | ".join(map(cell, header)) + " |",
             "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(map(cell, r)) + " |" for r in rows]
    return "\n".join(lines)


def md_frame(df: pd.DataFrame) -> str:
    return md_table(list(df.columns), df.itertuples(index=False, name=None))


def pair(ours, theirs) -> str:
    """'ours (paper)' cell."""
    return f"{fmt(ours)} ({fmt(theirs)})" if theirs is not None else fmt(ours)


def alg_order(algs: Iterable[str]) -> list[str]:
    return sorted(set(algs), key=lambda a: (paper.ALGORITHMS.index(a)
                                            if a in paper.ALGORITHMS else 99, a))


def names(algs: Iterable[str]) -> str:
    items = [paper.LABELS.get(a, a) for a in alg_order(algs)]
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def p_fmt(p: float) -> str:
    return "p < 1e-12" if p < 1e-12 else f"p = {p:.3g}"


# =========================================================================== tables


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
        rows = [[stat.upper() if stat == "std" else stat.capitalize()]
                + [pair(sub.loc[a, col], published.get(a, {}).get(stat)) for a in algs]
                for stat, col in stat_cols.items()]
        parts += [f"**The paper's table: scenario {s1}, ours (paper)**", "",
                  md_table(["", *[paper.LABELS.get(a, a) for a in algs]], rows), ""]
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
        header = ["", *[f"{paper.LABELS.get(a, a)} {q}" for a in algs for q in ("PL", "ET")]]
        rows = []
        for stat in paper.STATS:
            row = [stat.upper() if stat == "std" else stat.capitalize()]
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


@dataclass
class RankAnalysis:
    """Friedman / Iman-Davenport with its post hoc tests on one criterion's mean scores."""

    criterion: str  # path_length | elapsed_time | flight_time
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
    """Friedman and post hoc tests on the SQL scores (blocks = scenarios, lower is better)."""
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


def friedman_lines(ra: RankAnalysis, paper_ff: float | None = None,
                   paper_lsd: float | None = None) -> list[str]:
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


def ranks_table(df: pd.DataFrame, ra: RankAnalysis, name: str, title: str, score: str,
                rank: str, p_scores: Mapping, p_ranks: Mapping, p_sums: Mapping,
                runs: int | None, paper_ff: float | None, paper_lsd: float | None,
                unit: str) -> Table:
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
        row = [paper.LABELS.get(a, a)]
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
            md_table(header, rows), "", *friedman_lines(ra, paper_ff, paper_lsd)]
    notes = run_notes(df, runs)
    if notes:
        notes.append("The Friedman test then ranks means of fewer runs in those cells.")
    return Table(name, title, data, "\n".join(text), notes)


def pairs_table(df: pd.DataFrame | None, ra: RankAnalysis, name: str, title: str,
                p_diff: Mapping, p_under: frozenset) -> Table | None:
    """Tables 9 and 10: |R_i - R_j| with the LSD, Nemenyi and Conover decisions."""
    if df is None or ra.result is None:
        return None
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
        row = [paper.LABELS.get(a, a)]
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
            md_table(["|R_i - R_j|", *[paper.LABELS.get(b, b) for b in cols_alg]], rows), "",
            "SQL rank sums equal analysis.stats rank sums: " + ("yes." if agree else "NO.")]
    return Table(name, title, data, "\n".join(text))


# =========================================================================== run level


@dataclass(frozen=True)
class Quantity:
    column: str
    label: str
    higher_better: bool = False


PATH_LENGTH = Quantity("path_length_km", "path length")
ELAPSED = Quantity("mission_time_wall_s", "elapsed time (ET)")
FLIGHT = Quantity("flight_time_s", "flight time")
HV = Quantity("hv_ref_1_1", "HV", higher_better=True)
MS = Quantity("ms_diagonal", "MS", higher_better=True)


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
            c = res.pair(a, b)
            a12 = c.a12 if c.a == a else 1.0 - c.a12
            a12s.append(a12)
            a_better = a12 > 0.5 if self.quantity.higher_better else a12 < 0.5
            if c.significant:
                (wins if a_better else losses).append(s)
        return wins, losses, a12s


def run_level(df: pd.DataFrame | None, q: Quantity) -> RunLevel:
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


def run_level_table(rl: RunLevel, best: str | None) -> str:
    """Markdown: per scenario H, p and the best algorithm's A12 against each other one."""
    if not rl.results:
        return "No run-level test could be run."
    others = [a for a in alg_order({x for r in rl.results.values() for x in r.labels})
              if a != best]
    header = ["scenario", "runs per algorithm", "Kruskal-Wallis H", "p",
              *[f"{paper.LABELS.get(best, best)} vs {paper.LABELS.get(o, o)}: A12"
                for o in others]]
    rows = []
    for s, res in sorted(rl.results.items()):
        row = [s, "/".join(str(n) for n in res.n), fmt(res.h), fmt(res.p_value)]
        for o in others:
            if best not in res.labels or o not in res.labels:
                row.append("–")
                continue
            c = res.pair(best, o)
            a12 = c.a12 if c.a == best else 1.0 - c.a12
            row.append(f"{a12:.2f}{'*' if c.significant else ''} (p_Holm {c.p_holm:.3g})")
        rows.append(row)
    return md_table(header, rows)


# =========================================================================== verdict


def _scenario_evidence(ra: RankAnalysis, best: str) -> str:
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
        level = "none (the omnibus test does not reject)"
    elif len(full) == len(others):
        level = "strong"
    elif len(controlled) == len(others):
        level = "moderate"
    elif not controlled:
        level = "weak"
    else:
        level = "partial"
    def who(t: tuple[str, ...]) -> str:
        if not t:
            return "no procedure separates"
        if len(t) == 1:
            return f"{t[0]} alone separates"
        return f"{', '.join(t[:-1])} and {t[-1]} separate"

    parts = [f"{who(t)} it from {names(g)}"
             for t, g in sorted(groups.items(), key=lambda kv: -len(kv[0]))]
    return (f"on the {ra.result.n_blocks} scenario means the evidence is {level} (LSD is "
            "unadjusted; Holm and Nemenyi control multiplicity): " + "; ".join(parts))


def _run_evidence(rl: RunLevel, best: str, others: Sequence[str]) -> str | None:
    """How the per-scenario Mann-Whitney tests on the runs separate `best` from the others."""
    n = len(rl.results)
    if not n:
        return None
    bits = []
    for o in others:
        wins, losses, a12s = rl.better(best, o)
        if not a12s:
            continue
        bit = (f"{paper.LABELS.get(o, o)} in {len(wins)} of {n}"
               + (f" and worse in {', '.join(losses)}" if losses else "")
               + f" (median A12 {np.median(a12s):.2f})")
        bits.append(bit)
    runs = "/".join(sorted({str(x) for r in rl.results.values() for x in r.n}))
    return (f"on the runs ({runs} per algorithm and scenario; Mann-Whitney, Holm-adjusted) it "
            "is significantly better than " + "; ".join(bits))


def criterion_verdict(ra: RankAnalysis, rl: RunLevel, tables: str,
                      collisions: Mapping[str, list[tuple[str, int]]] | None = None,
                      same_as: RankAnalysis | None = None) -> list[str]:
    """The verdict on one criterion; `same_as` shortens it when the ranks equal another's."""
    q = rl.quantity
    head = f"**{ra.title}** ({tables})."
    if ra.result is None:
        return [f"{head} No Friedman test: {ra.reason}."]
    r = ra.result
    best = ra.best()
    ranks = ra.mean_ranks()
    order = sorted(ra.algorithms, key=lambda a: (ranks[a], a))
    ranking = " < ".join(f"{paper.LABELS.get(a, a)} {ranks[a]:.2f}" for a in order)
    decision = ("the algorithms differ" if r.rejects_null
                else "no significant difference between the algorithms")
    run_line = _run_evidence(rl, best[0], [a for a in ra.algorithms if a != best[0]]) \
        if len(best) == 1 else None
    if (same_as is not None and same_as.result is not None
            and same_as.algorithms == ra.algorithms and same_as.blocks == ra.blocks
            and np.array_equal(same_as.result.ranks, r.ranks)):
        lines = [f"{head} The same ranks as {same_as.title.lower()} in every scenario, so the "
                 f"same Friedman and post hoc results (best {names(best)})."]
        if run_line:
            lines.append(f"{run_line[0].upper()}{run_line[1:]}.")
        return lines
    lines = [f"{head} Best: {names(best)} (mean rank over {r.n_blocks} scenarios; "
             f"{'higher' if q.higher_better else 'lower'} {q.label} is better): {ranking}. "
             f"Iman-Davenport F_F = {r.iman_davenport:.2f} against critical "
             f"{r.critical_f:.2f} ({p_fmt(r.iman_davenport_p)}): {decision}."]
    if len(best) == 1:
        lines.append(f"That {names(best)} is best: {_scenario_evidence(ra, best[0])}"
                     + (f"; {run_line}" if run_line else "") + ".")
    else:
        lines.append(f"{names(best)} tie for the best mean rank.")
    if collisions:
        lines.append("Caveat: a short path is no merit if the flight enters an obstacle; flown "
                     "trajectories that collide, per scenario: " + "; ".join(
                         f"{s} {', '.join(f'{paper.LABELS.get(a, a)} {n}' for a, n in c)}"
                         for s, c in sorted(collisions.items())) + ".")
    return lines


def per_scenario_best(df: pd.DataFrame | None, column: str, higher_better: bool) -> dict:
    if df is None or df.empty:
        return {}
    out = {}
    for s, sub in df.groupby("scenario"):
        v = sub.set_index("algorithm")[column].astype(float)
        target = v.max() if higher_better else v.min()
        out[s] = [a for a in alg_order(v.index) if v[a] == target]
    return out


@dataclass(frozen=True)
class Claim:
    claim: str
    verdict: str  # holds | partly | does not hold | cannot be checked
    evidence: str


def _tally(hits: Sequence[str], total: Sequence[str]) -> str:
    return f"{len(hits)} of {len(total)} scenarios" + (f" ({', '.join(hits)})" if hits else "")


def paper_claims(t3: pd.DataFrame | None, t4: pd.DataFrame | None, t5: pd.DataFrame | None,
                 t6: pd.DataFrame | None, zfl: pd.DataFrame | None, analyses: Mapping,
                 missions: pd.DataFrame | None) -> list[Claim]:
    """The paper's Section 5 claims, each checked against our numbers."""
    claims: list[Claim] = []
    M = CONTROL
    L = paper.LABELS

    def majority(hits, total) -> str:
        if not total:
            return "cannot be checked"
        if len(hits) == len(total):
            return "holds"
        return "partly" if hits else "does not hold"

    for df, label, q, tab in ((t3, "the largest MS", "mean", "Table 3"),
                              (t4, "the largest HV after MOGWO", "mean", "Table 4")):
        if df is None or M not in set(df["algorithm"]):
            claims.append(Claim(f"{tab}: MOMVO has {label}", "cannot be checked",
                                "MOMVO or the table is missing"))
            continue
        best = per_scenario_best(df, q, True)
        scen = sorted(best)
        if tab == "Table 3":
            hits = [s for s in scen if M in best[s] and len(best[s]) < len(
                set(df[df["scenario"] == s]["algorithm"]))]
            ev = "; ".join(f"{s}: top {names(best[s])}" for s in scen)
            claims.append(Claim("Table 3: MOMVO has the largest maximum spread",
                                majority(hits, scen), f"MOMVO on top (ties counted unless "
                                f"every algorithm ties) in {_tally(hits, scen)}. {ev}."))
        else:
            hits = []
            tops = []
            for s in scen:
                v = df[df["scenario"] == s].set_index("algorithm")["mean"].astype(float)
                order = sorted(v.index, key=lambda a: (-v[a], a))
                tops.append(f"{s}: {' > '.join(L.get(a, a) for a in order[:2])}")
                if order[:2] == ["mogwo", M]:
                    hits.append(s)
            claims.append(Claim("Table 4: MOGWO, then MOMVO, have the best HV",
                                majority(hits, scen), f"Order MOGWO > MOMVO on top in "
                                f"{_tally(hits, scen)}. Top two: {'; '.join(tops)}."))
    if t5 is not None and M in set(t5["a"]):
        scen = sorted(t5["scenario"].unique())
        hits, parts = [], []
        for s in scen:
            sub = t5[t5["scenario"] == s].set_index(["a", "b"])["mean"]
            others = [o for o in alg_order(t5["b"]) if o != M and (M, o) in sub.index]
            ok = [o for o in others if (sub[(M, o)] if not pd.isna(sub[(M, o)]) else -1)
                  > (sub[(o, M)] if not pd.isna(sub[(o, M)]) else -1)]
            if others and len(ok) == len(others):
                hits.append(s)
            parts.append(f"{s}: " + ", ".join(
                f"C(MOMVO,{L.get(o, o)}) {fmt(sub[(M, o)])} vs {fmt(sub[(o, M)])}"
                for o in others))
        claims.append(Claim("Table 5: MOMVO surpasses every other algorithm on the C-metric "
                            "(C(MOMVO, X) > C(X, MOMVO))", majority(hits, scen),
                            f"Holds against every X in {_tally(hits, scen)}. "
                            + "; ".join(parts[:2]) + ("; ..." if len(parts) > 2 else "")
                            + " (full pairs in Table 5)."))
    for key, tab, pub in (("path_length", "Table 7", paper.TABLE7_RANK_SUMS),
                          ("elapsed_time", "Table 8", paper.TABLE8_RANK_SUMS)):
        ra = analyses[key]
        if ra.result is None or M not in ra.algorithms:
            claims.append(Claim(f"{tab}: MOMVO has the lowest rank sum ({ra.title})",
                                "cannot be checked", ra.reason or "MOMVO missing"))
            continue
        sums = ra.rank_sums()
        best = ra.best()
        verdict = "holds" if best == [M] else "partly" if M in best else "does not hold"
        claims.append(Claim(
            f"{tab}: MOMVO has the lowest rank sum ({ra.title}; paper: MOMVO {pub[M]})",
            verdict, "Ours: " + ", ".join(f"{L.get(a, a)} {fmt(sums[a])}"
                                          for a in sorted(sums, key=lambda a: sums[a])) + "."))
        r = ra.result
        ff = paper.CRITICAL_VALUES["ff_path_length" if key == "path_length"
                                   else "ff_travel_time"]
        claims.append(Claim(
            f"Section 5: Iman-Davenport rejects equal performance on {ra.title} "
            f"(paper: F_F = {ff} > 3.01)",
            "holds" if r.rejects_null else "does not hold",
            f"Ours: F_F = {r.iman_davenport:.3f}, critical {r.critical_f:.3f}, "
            f"{p_fmt(r.iman_davenport_p)}."))
        others = [a for a in ra.algorithms if a != M]
        beaten = [o for o in others if ra.significant(M, o, "lsd") and sums[M] < sums[o]]
        claims.append(Claim(
            f"{'Table 9' if key == 'path_length' else 'Table 10'}: MOMVO outperforms every "
            f"other algorithm (LSD) on {ra.title}",
            "holds" if len(beaten) == len(others) else "partly" if beaten else "does not hold",
            (f"MOMVO's rank sum is lower by more than the LSD ({r.lsd:.3f}) against "
             f"{names(beaten)}" + (f"; not against {names(set(others) - set(beaten))}"
                                   if len(beaten) < len(others) else "") + "."
             if beaten else f"MOMVO's rank sum is not lower by more than the LSD "
             f"({r.lsd:.3f}) than any other algorithm's.")))
    if missions is not None and not missions.empty:
        n = len(missions)
        nogoal = int((~missions["reached_goal"].astype(bool)).sum())
        coll = missions[missions["collisions_flown"] > 0]
        by_alg = ", ".join(f"{L.get(a, a)} {len(g)}" for a, g in coll.groupby("algorithm"))
        ok = nogoal == 0 and coll.empty
        planned_ok = int((coll["planned_min_clearance_km"] >= 0).sum())
        claims.append(Claim(
            "Section 5: all algorithms complete the mission avoiding all moving obstacles",
            "holds" if ok else "does not hold",
            f"{n - nogoal} of {n} missions reach the goal; {len(coll)} of {n} flown "
            f"trajectories enter an obstacle (radius R, no margin)"
            + (f": {by_alg}" if by_alg else "")
            + (f"; in {planned_ok} of them the planned path itself stays clear, so the flight "
               "(its timing or its deviation from the plan) brings the contact" if len(coll)
               else "") + "."))
    if t3 is not None and "nsga2" in set(t3["algorithm"]):
        best_small = per_scenario_best(t3, "front_size_mean", False)
        scen = sorted(best_small)
        hits = [s for s in scen if "nsga2" in best_small[s]]
        claims.append(Claim(
            "Section 5: NSGA-II finds only a few feasible solutions (first step)",
            majority(hits, scen),
            f"NSGA-II has the smallest mean preprocessed front in {_tally(hits, scen)}; "
            f"mean sizes in {scen[0]}: " + ", ".join(
                f"{paper.LABELS.get(r.algorithm, r.algorithm)} {r.front_size_mean:.1f}"
                for r in t3[t3["scenario"] == scen[0]].itertuples()) + "."))
    if zfl is not None and "mopso" in set(zfl["algorithm"]):
        top = per_scenario_best(zfl, "z_travel_km", True)
        scen = sorted(top)
        hits = [s for s in scen if "mopso" in top[s]]
        claims.append(Claim(
            "Section 5: MOPSO's path fluctuates most along Z", majority(hits, scen),
            f"MOPSO has the largest summed |dz| of the planned path in {_tally(hits, scen)}; "
            + "; ".join(f"{s}: {names(top[s])}" for s in scen) + "."))
    if t6 is not None and M in set(t6["algorithm"]):
        best = per_scenario_best(t6, "pl_mean", False)
        scen = sorted(best)
        hits = [s for s in scen if M in best[s]]
        claims.append(Claim("Section 5: MOMVO gives the most direct (shortest) path",
                            majority(hits, scen),
                            f"MOMVO has the shortest mean path in {_tally(hits, scen)}; "
                            + "; ".join(f"{s}: {names(best[s])}" for s in scen) + "."))
    return claims


# =========================================================================== the paper itself


def paper_checks() -> list[str]:
    """Checks on the paper's own published tables (analysis.paper), computed, not copied."""
    out = []
    for key, scores, ff, lsd in (("path length", paper.TABLE7_SCORES, "ff_path_length",
                                  "lsd_path_length"),
                                 ("travel time", paper.TABLE8_SCORES, "ff_travel_time",
                                  "lsd_travel_time")):
        r = st.friedman(paper.as_matrix(scores), ALPHA)
        sums = dict(zip(paper.ALGORITHMS, r.rank_sums, strict=True))
        printed = paper.TABLE7_RANK_SUMS if key == "path length" else paper.TABLE8_RANK_SUMS
        same = all(sums[a] == printed[a] for a in paper.ALGORITHMS)
        out.append(f"From the paper's own Table {7 if key == 'path length' else 8} means "
                   f"({key}): rank sums {'match' if same else 'DO NOT match'} the printed ones; "
                   f"F_F = {r.iman_davenport:.4f} (printed {paper.CRITICAL_VALUES[ff]}), LSD = "
                   f"{r.lsd:.4f} (printed {paper.CRITICAL_VALUES[lsd]}), critical F = "
                   f"{r.critical_f:.4f} (printed 3.01).")
    bad: dict[str, int] = {}
    total: dict[str, int] = {}

    def check(name: str, cell: Mapping[str, float], higher_better: bool) -> None:
        lo, hi = ((cell["worst"], cell["best"]) if higher_better
                  else (cell["best"], cell["worst"]))
        total[name] = total.get(name, 0) + 1
        if not st.sd_possible(cell["std"], lo, cell["mean"], hi, paper.N_RUNS):
            bad[name] = bad.get(name, 0) + 1

    for alg in paper.ALGORITHMS:
        check("Table 3 MS", paper.TABLE3_MS[alg], True)
        check("Table 4 HV", paper.TABLE4_HV[alg], True)
        for s in paper.SCENARIOS:
            check("Table 6 PL", paper.TABLE6_PL[s][alg], False)
            check("Table 6 ET", paper.TABLE6_ET[s][alg], False)
    for cell in paper.TABLE5_C.values():
        check("Table 5 C", cell, True)
    out.append("Printed STD impossible for 10 runs with the printed best, mean and worst "
               "(range / sqrt(20) <= SD <= Bhatia-Davis bound): "
               + ", ".join(f"{k} {bad.get(k, 0)} of {total[k]}" for k in total) + ".")
    outside = [f"{s} {paper.LABELS[a]} {name}" for s in paper.SCENARIOS
               for a in paper.ALGORITHMS
               for name, t in (("PL", paper.TABLE6_PL), ("ET", paper.TABLE6_ET))
               if not min(t[s][a]["best"], t[s][a]["worst"]) <= t[s][a]["mean"]
               <= max(t[s][a]["best"], t[s][a]["worst"])]
    out.append("Table 6 means outside [best, worst]: " + (", ".join(outside) or "none") + ".")
    below = [f"{s} {paper.LABELS[a]} {stat} {paper.TABLE6_PL[s][a][stat]} < "
             f"{paper.STRAIGHT_LINE_KM[s]:.3f}"
             for s in paper.SCENARIOS for a in paper.ALGORITHMS for stat in ("best", "mean")
             if paper.TABLE6_PL[s][a][stat] < paper.STRAIGHT_LINE_KM[s]]
    out.append("Table 6 path lengths below the straight-line lower bound (km): "
               + (", ".join(below) or "none") + ".")
    contra = [f"C({paper.LABELS[a]}, {paper.LABELS[b]}) mean {c['mean']} while HV best of "
              f"{paper.LABELS[a]} {paper.TABLE4_HV[a]['best']} < HV worst of {paper.LABELS[b]} "
              f"{paper.TABLE4_HV[b]['worst']}"
              for (a, b), c in paper.TABLE5_C.items()
              if c["mean"] >= 0.95 and paper.TABLE4_HV[a]["best"] < paper.TABLE4_HV[b]["worst"]]
    out.append("Tables 4 and 5 against Pareto compliance (A covering almost all of B needs "
               "HV(A) >= HV(B)): " + ("; ".join(contra) or "no contradiction") + ".")
    return out


# =========================================================================== clean study


def clean_comparison(root: Path, here: Mapping[str, RankAnalysis]) -> list[str] | None:
    """Ranking of this study beside the `clean` study next to it (DIR/../clean), if any."""
    clean = root.resolve().parent / "clean"
    if clean == root.resolve() or not (clean / "manifest.json").exists():
        return None
    try:
        con = connect(clean)
    except FileNotFoundError:
        return [f"A clean study exists at `{clean}` but has no catalog; run it to the end."]
    try:
        t7 = run_sql(con, "table7_pl_ranks")
        t8 = run_sql(con, "table8_time_ranks")
    finally:
        con.close()
    manifest = store.read_manifest(clean) or {}
    there = {"path_length": rank_analysis(t7, "score", "rank", "path_length", "path length"),
             "elapsed_time": rank_analysis(t8, "score", "rank", "elapsed_time", "ET"),
             "flight_time": rank_analysis(t8, "flight_score", "flight_rank", "flight_time",
                                          "flight time")}
    lines = [f"Clean study: `{clean}` (variant {manifest.get('config', {}).get('variant')}, "
             f"{'complete' if manifest.get('complete') else 'PARTIAL'}, content_sha256 "
             f"`{manifest.get('content_sha256', '?')[:16]}…`). Mean ranks (lower is better):",
             ""]
    algs = alg_order(set(here["path_length"].algorithms) | set(there["path_length"].algorithms))
    header = ["algorithm"]
    for key in there:
        header += [f"{key.replace('_', ' ')}: this study", "clean"]
    rows = []
    for a in algs:
        row = [paper.LABELS.get(a, a)]
        for key in there:
            row += [f"{v:.2f}" if v is not None else "–" for v in
                    (here[key].mean_ranks().get(a), there[key].mean_ranks().get(a))]
        rows.append(row)
    lines += [md_table(header, rows), ""]
    for key in there:
        h, c = here[key], there[key]
        if h.result is None or c.result is None:
            lines.append(f"- {key.replace('_', ' ')}: cannot compare ({h.reason or c.reason}).")
            continue
        common = [a for a in h.algorithms if a in c.algorithms]
        tau = sps.kendalltau([h.mean_ranks()[a] for a in common],
                             [c.mean_ranks()[a] for a in common]).statistic
        same = h.best() == c.best()
        differ = ("differences significant" if c.result.rejects_null
                  else "no significant difference")
        lines.append(f"- {key.replace('_', ' ')}: best {names(h.best())} here, "
                     f"{names(c.best())} in the clean study "
                     f"({'unchanged' if same else 'changed'}); Kendall tau between the two "
                     f"rankings {tau:.2f}; clean Iman-Davenport "
                     f"{p_fmt(c.result.iman_davenport_p)} ({differ}).")
    return lines


# =========================================================================== build


@dataclass
class Results:
    """Everything the report shows, computed from the store."""

    tables: list[Table] = field(default_factory=list)
    analyses: dict[str, RankAnalysis] = field(default_factory=dict)
    run_levels: dict[str, RunLevel] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)
    figures: list[figures.FigureFile] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    frames: dict[str, pd.DataFrame | None] = field(default_factory=dict)


def _negated(df: pd.DataFrame | None, column: str) -> pd.DataFrame | None:
    """Scores where lower is better, for a higher-is-better column (MS, HV)."""
    if df is None:
        return None
    out = df[["scenario", "algorithm", "n"]].copy()
    out["score"] = -df[column].astype(float)
    return out


PAIRS_OF = {"table9_pl_pairs": "table7_pl_ranks", "table10_time_pairs": "table8_time_ranks"}


def compute(con, inv: Inventory, out: Path, gif_frames: int) -> Results:
    res = Results()
    q = {name: try_sql(con, name, res.notes) for name in
         ("table3_ms", "table4_hv", "table5_c", "table6_pl_et", "table7_pl_ranks",
          "table8_time_ranks", "table9_pl_pairs", "table10_time_pairs", "runs", "front_runs",
          "mean_case", "z_fluctuation")}
    res.frames = q
    runs = inv.runs
    an = res.analyses
    an["path_length"] = rank_analysis(q["table7_pl_ranks"], "score", "rank", "path_length",
                                      "Path length")
    an["elapsed_time"] = rank_analysis(q["table8_time_ranks"], "score", "rank", "elapsed_time",
                                       "Elapsed time (ET = flight + planning)")
    an["flight_time"] = rank_analysis(q["table8_time_ranks"], "flight_score", "flight_rank",
                                      "flight_time", "Flight time (simulated, no wall clock)")
    an["hv"] = rank_analysis(_negated(q["table4_hv"], "mean"), "score", None, "hv",
                             "Hypervolume of the first-step front")
    an["ms"] = rank_analysis(_negated(q["table3_ms"], "mean"), "score", None, "ms",
                             "Maximum spread of the first-step front")
    res.run_levels = {"path_length": run_level(q["runs"], PATH_LENGTH),
                      "elapsed_time": run_level(q["runs"], ELAPSED),
                      "flight_time": run_level(q["runs"], FLIGHT),
                      "hv": run_level(q["front_runs"], HV),
                      "ms": run_level(q["front_runs"], MS)}
    builders: list[tuple[str, Callable[[], Table | None]]] = [
        ("table3_ms", lambda: table3(q["table3_ms"], runs)),
        ("table4_hv", lambda: table4(q["table4_hv"], runs)),
        ("table5_c", lambda: table5(q["table5_c"], runs)),
        ("table6_pl_et", lambda: table6(q["table6_pl_et"], runs)),
        ("table7_pl_ranks", lambda: ranks_table(
            q["table7_pl_ranks"], an["path_length"], "table7_pl_ranks",
            "Table 7: rank sums of the mean path length", "score", "rank",
            paper.TABLE7_SCORES, paper.TABLE7_RANKS, paper.TABLE7_RANK_SUMS, runs,
            paper.CRITICAL_VALUES["ff_path_length"], paper.CRITICAL_VALUES["lsd_path_length"],
            "km")),
        ("table8_time_ranks", lambda: ranks_table(
            q["table8_time_ranks"], an["elapsed_time"], "table8_time_ranks",
            "Table 8: rank sums of the mean elapsed time (ET)", "score", "rank",
            paper.TABLE8_SCORES, paper.TABLE8_RANKS, paper.TABLE8_RANK_SUMS, runs,
            paper.CRITICAL_VALUES["ff_travel_time"], paper.CRITICAL_VALUES["lsd_travel_time"],
            "s")),
        ("table9_pl_pairs", lambda: pairs_table(
            q["table9_pl_pairs"], an["path_length"], "table9_pl_pairs",
            "Table 9: paired comparison, path length", paper.TABLE9_DIFFERENCES,
            paper.TABLE9_UNDERLINED)),
        ("table10_time_pairs", lambda: pairs_table(
            q["table10_time_pairs"], an["elapsed_time"], "table10_time_pairs",
            "Table 10: paired comparison, elapsed time (ET)", paper.TABLE10_DIFFERENCES,
            paper.TABLE10_UNDERLINED)),
    ]
    for name, build in builders:
        source = name if name in q else None
        if source and (q[source] is None or q[source].empty):
            res.notes.append(f"{name} not built: its query returned nothing.")
            continue
        table = build()
        if table is not None and name in PAIRS_OF:
            table.notes = run_notes(q[PAIRS_OF[name]], runs)
        if table is not None:
            table.data["runs_expected"] = runs  # the CSV says it too, not only the Markdown
        if table is None:
            res.notes.append(f"{name} not built: no Friedman test ("
                             f"{an['path_length' if '9' in name else 'elapsed_time'].reason}).")
            continue
        res.tables.append(table)
    missions = (con.execute("SELECT scenario, algorithm, run, reached_goal, collisions_flown, "
                            "planned_min_clearance_km FROM missions ORDER BY ALL").df())
    res.claims = paper_claims(q["table3_ms"], q["table4_hv"], q["table5_c"], q["table6_pl_et"],
                              q["z_fluctuation"], an, missions)
    res.figures = _figures(con, inv, q, an, out / "figures", gif_frames, res.notes)
    return res


def _figures(con, inv: Inventory, q, an, out: Path, gif_frames: int,
             notes: list[str]) -> list:
    mc = q["mean_case"]
    mean_case = ({(s, a): int(r) for s, a, r in zip(mc["scenario"], mc["algorithm"], mc["run"],
                                                    strict=True)} if mc is not None else {})
    runs = {}
    if q["runs"] is not None:
        for col in ("path_length_km", "flight_time_s"):
            runs[col] = {s: {a: g.loc[g["algorithm"] == a, col].to_numpy(dtype=float)
                             for a in alg_order(g["algorithm"])}
                         for s, g in q["runs"].groupby("scenario")}
    cd = {key: (an[key].mean_ranks(), an[key].cd) for key in ("path_length", "elapsed_time")
          if an[key].result is not None}
    scenarios = inv.scenarios()
    if not scenarios:  # no manifest: start, goal and obstacles are unknown to the store
        mean_case = {}
        notes.append("No manifest: Figs. 4-9 and the animation need the resolved scenarios "
                     "(start, goal, obstacles), so they are left out.")
    return figures.build_figures(con, scenarios, mean_case, runs, cd, out, gif_frames)


# =========================================================================== report.md


def _status_lines(inv: Inventory) -> list[str]:
    m = inv.manifest
    lines = []
    if m is None:
        lines.append("**PARTIAL STORE: no manifest.json** (the run was interrupted before it "
                     "wrote one): the config is unknown, so the number of runs each table "
                     f"should have cannot be checked; {len(inv.present)} complete missions are "
                     "in the store.")
        grid = inferred_missing(inv.present)
        if grid:
            lines.append(f"Missing from the grid of what is present (its scenarios x "
                         f"algorithms x runs 0..max), {len(grid)} missions: "
                         + "; ".join(compress_missing(grid)) + ".")
        return lines
    n_exp = len(inv.expected)
    if inv.missing:
        tables = (f"every table says which cells have fewer runs than the config's "
                  f"{inv.runs}. " if inv.present else "")
        lines.append(f"**PARTIAL STORE: {len(inv.missing)} of {n_exp} missions are missing**; "
                     f"{tables}Missing: " + "; ".join(compress_missing(inv.missing)) + ".")
    elif not m.get("complete", False):
        lines.append("**The manifest marks the study incomplete** although every mission of "
                     "the config is on disk now; rerun `python -m pipeline run` to refresh it.")
    else:
        lines.append(f"Complete: all {n_exp} missions of the config are in the store.")
    if inv.extra:
        lines.append(f"{len(inv.extra)} missions in the store are not in the config (left in "
                     "the tables): " + "; ".join(compress_missing(inv.extra)) + ".")
    for f in inv.failures:
        lines.append(f"Failed mission `{f.get('mission')}`: {f.get('error')}")
    return lines


def _provenance(inv: Inventory) -> list[str]:
    m = inv.manifest or {}
    cs = m.get("content_sha256")
    now = inv.content_now
    if cs and now:
        check = ("matches the files" if cs == now else
                 f"**does NOT match** the files now (`{now}`); the store changed after the "
                 "manifest was written: `python -m pipeline verify` says how")
    else:
        check = f"recomputed from the files: `{now}`" if now else "no run files"
    lines = [f"- study `{m.get('study', inv.root.name)}`, config file "
             f"`{m.get('config_file', '?')}`, git commit `{m.get('git_commit')}`",
             f"- content_sha256 `{cs}` ({check}); it covers the four run tables' non-wall-clock "
             "columns; the derived `metrics` / `coverage` tables are rebuilt by this report "
             "and not hashed",
             "- versions: " + ", ".join(f"{k} {v}" for k, v in sorted(m.get("versions",
                                                                          {}).items()))]
    if m.get("config"):
        lines += ["", "Config:", "", "```json", json.dumps(m["config"], indent=2,
                                                         sort_keys=True), "```"]
    return lines


def _front_verdict(res: Results) -> list[str]:
    lines = []
    t3, t4, t5 = (res.frames.get(k) for k in ("table3_ms", "table4_hv", "table5_c"))
    for df, label, col, hb in ((t3, "MS (mean, higher is better)", "mean", True),
                               (t4, "HV at (1.1, 1.1) (mean, higher is better)", "mean", True),
                               (t4, "IGD+ (mean, lower is better)", "igd_plus_mean", False)):
        best = per_scenario_best(df, col, hb)
        if best:
            lines.append(f"- {label}: " + "; ".join(f"{s} {names(b)}" for s, b in
                                                    sorted(best.items())) + ".")
    if t5 is not None and not t5.empty:
        bits = []
        for s, sub in t5.groupby("scenario"):
            m = sub.groupby("a")["mean"].mean()
            m = m.dropna()
            if len(m):
                bits.append(f"{s} {names([m.idxmax()])} ({m.max():.2f})")
        lines.append("- C-metric, highest average C(A, ·) over the other algorithms: "
                     + "; ".join(bits) + ".")
    for key in ("ms", "hv"):
        ra = res.analyses[key]
        if ra.result is not None:
            r = ra.result
            lines.append(f"- across scenarios ({ra.title}): best mean rank {names(ra.best())}; "
                         f"Iman-Davenport {p_fmt(r.iman_davenport_p)} "
                         f"({'significant' if r.rejects_null else 'not significant'}); "
                         f"scenarios where every algorithm ties (e.g. all fronts empty) carry "
                         "no information.")
    empty = t3[t3["empty_fronts"] > 0] if t3 is not None else None
    if empty is not None and not empty.empty:
        lines.append("- runs with an empty first-step front (no feasible archive member): "
                     + ", ".join(f"{r.scenario}/{r.algorithm} {int(r.empty_fronts)} of "
                                 f"{int(r.n)}" for r in empty.itertuples()) + ".")
    return lines


def _verdict(res: Results, inv: Inventory) -> list[str]:
    out = ["## 1. What the study finds", ""]
    if inv.partial:
        out += ["> Built from a partial store (section 2): the verdict below covers the "
                "missions present only.", ""]
    t6 = res.frames.get("table6_pl_et")
    collisions: dict[str, list[tuple[str, int]]] = {}
    if t6 is not None:
        for r in t6[t6["n_collided"] > 0].itertuples():
            collisions.setdefault(r.scenario, []).append((r.algorithm, int(r.n_collided)))
    for key, tables in (("path_length", "Tables 6, 7, 9"), ("elapsed_time", "Tables 6, 8, 10"),
                        ("flight_time", "Table 6, flight columns; Table 8, flight_rank")):
        same = res.analyses["path_length"] if key != "path_length" else None
        out += criterion_verdict(res.analyses[key], res.run_levels[key], tables,
                                 collisions if key == "path_length" else None, same) + [""]
    if t6 is not None and not t6.empty:
        share = (t6["planning_mean"] / t6["et_mean"]).median()
        over = (t6["pl_mean"] / t6["straight_line_km"]).median() - 1
        et = paper.TABLE6_ET["s3"]
        if share < 0.01:
            reading = ("so ET is in effect the flight time, which follows the path length; the "
                       f"paper's ET gaps (e.g. NSGA-II {et['nsga2']['mean']} s against MOMVO "
                       f"{et['momvo']['mean']} s in scenario 3) would need planning times our "
                       "implementation does not come near")
        else:
            reading = "so planning time weighs in the ET ranking beside the flight time"
        out += [f"Planning is a median {100 * share:.2g} % of our ET, {reading}. Our mean "
                f"paths are a median {100 * over:.1f} % longer than the straight line.", ""]
    out += ["**Front quality at the first step** (Tables 3-5):", "", *_front_verdict(res), ""]
    out += ["### The paper's claims against our numbers", "",
            md_table(["claim", "verdict", "evidence"],
                     [[c.claim, c.verdict, c.evidence] for c in res.claims]), ""]
    return out


def _statistics(res: Results) -> list[str]:
    out = ["## 4. Statistics", ""]
    for key, title in (("path_length", "Path length"), ("elapsed_time", "Elapsed time (ET)"),
                       ("flight_time", "Flight time"), ("hv", "HV (ref 1.1)"),
                       ("ms", "MS")):
        ra, rl = res.analyses[key], res.run_levels[key]
        pub = {"path_length": ("ff_path_length", "lsd_path_length"),
               "elapsed_time": ("ff_travel_time", "lsd_travel_time")}.get(key)
        ff, lsd = ((paper.CRITICAL_VALUES[pub[0]], paper.CRITICAL_VALUES[pub[1]]) if pub
                   else (None, None))
        out += [f"### {title}", "", *[f"- {line}" for line in friedman_lines(ra, ff, lsd)]]
        if ra.result is not None:
            control = CONTROL if CONTROL in ra.algorithms else ra.algorithms[0]
            h = ra.holm(control)
            out.append(f"- Holm against {paper.LABELS.get(control, control)} (Derrac z-test): "
                       + ", ".join(f"{paper.LABELS.get(a, a)} p_Holm {h.p_holm[i]:.3g}"
                                   f"{' (significant)' if h.significant[i] else ''}"
                                   for i, a in enumerate(ra.algorithms) if a != control) + ".")
        best = ra.best()[0] if ra.best() else None
        out += ["", f"Run level, per scenario: Kruskal-Wallis, then Mann-Whitney of "
                f"{paper.LABELS.get(best, best)} against each other algorithm (Holm over all "
                f"pairs of the scenario); A12 = P({paper.LABELS.get(best, best)} > other), "
                f"{'above' if rl.quantity.higher_better else 'below'} 0.5 favours it; * "
                "significant.", "", run_level_table(rl, best), ""]
        for s, why in rl.skipped.items():
            out.append(f"- {s}: no run-level test ({why}).")
    return out


def compose(inv: Inventory, res: Results | None, clean: list[str] | None) -> str:
    name = (inv.manifest or {}).get("study", inv.root.name)
    out = [f"# Study report: {name}", "",
           f"Built by `python -m pipeline report {inv.root}` from the store alone.", "",
           *[f"> {line}" for line in _status_lines(inv)], ""]
    if res is None:
        out += ["No complete mission in the store: no table or figure could be built.", "",
                "## Provenance", "", *_provenance(inv)]
        return "\n".join(out) + "\n"
    out += _verdict(res, inv)
    out += ["## 2. The store", "", *[f"- {line}" for line in _status_lines(inv)],
            *_provenance(inv), ""]
    out += ["## 3. Tables 3-10 (ours beside the paper's)", "",
            "Each table is also in `tables/<name>.csv` (long form, the paper's value in "
            "`paper_*` columns) and `tables/<name>.md`; the queries are `analysis/sql/"
            "<name>.sql`. Tables 3-5: the paper names no scenario, so scenario 1 is shown as "
            "the paper's table and every scenario in the long table.", ""]
    for note in res.notes:
        out.append(f"> {note}")
    for t in res.tables:
        out += [f"### {t.title}", "", *[f"> {n}" for n in t.notes], *([""] if t.notes else []),
                t.markdown, ""]
    out += _statistics(res)
    out += ["## 5. Figures", ""]
    for f in res.figures:
        out += [f"**{f.caption}**", "", f"![{f.caption}](figures/{f.path.name})", ""]
    if clean is not None:
        out += ["## 6. Paper protocol beside the clean study", "", *clean, ""]
    out += ["## 7. The paper's errata (DESIGN.md section 5)", "",
            *[f"{i}. {e}" for i, e in enumerate(ERRATA, start=1)], "",
            "Computed from the paper's own tables (analysis/paper.py):", "",
            *[f"- {line}" for line in paper_checks()], ""]
    out += ["## 8. Method", "",
            "- Fronts: the final archive at planning step 1, feasible members only, raw "
            "(f1, f2), exact duplicates dropped, non-dominated only (specs/analysis.md).",
            "- HV and IGD+ are normalised with the ideal and nadir of the scenario's pooled "
            "reference front (every algorithm and run in the store), so they shift when "
            "missions are added; MS (Table 3) is in raw units.",
            "- C(A, B) pairs run i of A with run i of B; undefined (NULL) when B is empty.",
            "- STD is the sample standard deviation. Ranks: 1 = best, ties averaged. The "
            "Friedman blocks are the scenarios; the post hoc tests are Fisher's LSD on rank "
            "sums (the paper's), Nemenyi and Holm (Derrac z-test), all at alpha = 0.05.",
            "- ET = mission_time_wall_s = simulated flight time + measured planning time; it "
            "depends on the machine, the flight time does not.", ""]
    return "\n".join(out) + "\n"


def build_report(root: Path, gif_frames: int = 96) -> Path:
    """Build DIR/report/ (report.md, tables/, figures/) from the store; returns report.md.

    Raises ConfigError for a missing folder or one that holds no study at all. The report is
    written to a temporary folder and swapped in, so a failed build leaves the old one.
    """
    root = Path(root)
    inv = inventory(root)
    final = root / REPORT
    tmp = root / f".{REPORT}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    res = clean = None
    derive(root)  # also with no mission: drops derived tables an earlier store left behind
    if inv.present:
        con = connect(root)
        try:
            res = compute(con, inv, tmp, gif_frames)
        finally:
            con.close()
        for t in res.tables:
            t.write(tmp / "tables")
        clean = clean_comparison(root, res.analyses)
    (tmp / "report.md").write_text(compose(inv, res, clean), encoding="utf-8")
    shutil.rmtree(final, ignore_errors=True)
    tmp.rename(final)
    return final / "report.md"
