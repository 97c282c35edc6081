"""The statistics: per criterion the tests (worded as in report.md), and the data of the box
plots, the critical-difference diagrams and the convergence curves that assets/stats.js draws."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from analysis import benchmark, paper
from analysis.benchmark import BenchmarkResults
from analysis.convergence import Convergence
from analysis.criteria import by_key
from analysis.formatting import alg_order
from analysis.html import encode
from analysis.html.markup import blocks, esc, row, table, tag
from analysis.markdown.statistics import (
    friedman_lines,
    holm_line,
    run_level_caption,
    run_level_rows,
)
from analysis.results import CdDiagram, Results
from analysis.significance import CriterionTests, paper_ff_lsd

# Box plots: (criterion, axis label); its column and direction come from analysis.criteria.
BOXES = (("path_length", "path length (km)"),
         ("flight_time", "flight time (s)"),
         ("elapsed_time", "elapsed time ET (s)"),
         ("hv", "first-step HV, reference (1.1, 1.1)"),
         ("ms", "first-step MS (diagonal)"))
# the frame of Results holding each view's runs (analysis/sql/runs.sql, front_runs.sql)
RUN_FRAMES = {"missions": "runs", "metrics": "front_runs"}


def criterion_html(ct: CriterionTests) -> str:
    lines = [f"- {x}" for x in friedman_lines(ct.analysis, *paper_ff_lsd(ct.key))]
    holm = holm_line(ct)
    if holm is not None:
        lines.append(f"- {holm}")
    lines += [f"- {s}: no run-level test ({why})." for s, why in ct.run_level.skipped.items()]
    body = blocks(lines)
    if ct.scenarios:
        header, rows = run_level_rows(ct)
        body += table(header, (row(tag("td", esc(c)) for c in r) for r in rows),
                      name=f"runlevel_{ct.key}", caption=run_level_caption(ct))
    else:
        body += tag("p", "No run-level test could be run.")
    return tag("section", tag("h3", esc(by_key(ct.key).section)) + body, class_="criterion")


def tests_html(tests: Sequence[CriterionTests]) -> str:
    return "".join(criterion_html(ct) for ct in tests)


def _boxes(frames: dict[str, pd.DataFrame | None]) -> list[dict]:
    out = []
    for key, label in BOXES:
        c = by_key(key)
        col, lower = c.column, not c.higher_better
        df = frames.get(RUN_FRAMES[c.view])
        if df is None or df.empty or col not in df:
            continue
        series = []
        for a in alg_order(df["algorithm"]):
            sub = df[df["algorithm"] == a]
            series.append({"algorithm": a, "label": paper.label(a),
                           "scenario": sub["scenario"].tolist(),
                           "run": sub["run"].astype(int).tolist(),
                           "value": [encode.number(v) for v in sub[col]]})
        out.append({"column": col, "label": label, "lowerBetter": lower, "series": series})
    return out


def _cd(key: str, d: CdDiagram, title: str | None = None) -> dict:
    order = sorted(d.mean_ranks, key=lambda a: (d.mean_ranks[a], a))  # as cd_groups indexes
    return {"key": key, "title": title or by_key(key).section, "cd": encode.number(d.cd),
            "algorithms": [paper.label(a) for a in order],
            "ranks": [encode.number(d.mean_ranks[a]) for a in order],
            "groups": [list(g) for g in d.groups]}


def _convergence(c: Convergence | None) -> dict | None:
    if c is None:
        return None
    groups = c.curves.groupby(["scenario", "algorithm", "indicator"], sort=True)
    rank = {a: i for i, a in enumerate(alg_order(set(c.curves["algorithm"])))}
    keys = sorted((k for k, _ in groups), key=lambda k: (k[0], k[2], rank[k[1]]))
    curves = []
    for s, a, ind in keys:
        g = groups.get_group((s, a, ind))
        curves.append({"scenario": s, "algorithm": a, "label": paper.label(a),
                       "indicator": ind, "x": [encode.number(v) for v in g["x"]],
                       **{k: [encode.number(v) for v in g[k]] for k in ("median", "q25", "q75")}})
    return {"x": c.x, "curves": curves}


def _benchmark_cd(b: BenchmarkResults | None) -> list[dict]:
    """The benchmark's CD diagrams (instances as blocks) in the shape of :func:`_cd`'s."""
    if b is None:
        return []
    out = []
    for key, t in b.tests.items():
        if t.friedman is None:
            continue
        d = _cd(key, CdDiagram(t.mean_ranks, t.cd, benchmark.cd_groups(t)), t.criterion.label)
        out.append({**d, "key": f"benchmark_{key}", "blocks": f"{len(t.instances)} instances"})
    return out


def payload(res: Results) -> dict:
    return {"boxes": _boxes({"runs": res.runs, "front_runs": res.front_runs}),
            "cd": [_cd(k, d) for k, d in res.cd.items()],
            "benchmarkCd": _benchmark_cd(res.benchmark),
            "convergence": _convergence(res.convergence)}
