"""This study's ranking beside the `clean` study next to it (DIR/../clean), if there is one.

The clean study (configs/clean.toml: the `clean` variant, with fixes and equal budgets) shows
whether the best algorithm and the ranking found under the paper's protocol survive without it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from scipy import stats as sps

from analysis import paper
from analysis.formatting import alg_order, md_table, names, p_fmt
from analysis.queries import run_sql
from analysis.significance import RankAnalysis, mission_analyses
from pipeline import store
from pipeline.catalog import connect


def clean_comparison(root: Path, here: Mapping[str, RankAnalysis]) -> list[str] | None:
    """Ranking of this study beside the `clean` study next to it (DIR/../clean), if any."""
    clean = root.resolve().parent / "clean"
    if clean == root.resolve() or not (clean / "manifest.json").exists():
        return None
    try:
        con = connect(clean)
    except FileNotFoundError:
        return ["A clean study exists beside this one (`../clean`) but has no catalog; "
                "run it to the end."]
    try:
        t7 = run_sql(con, "table7_pl_ranks")
        t8 = run_sql(con, "table8_time_ranks")
    finally:
        con.close()
    manifest = store.read_manifest(clean) or {}
    there = mission_analyses(t7, t8)
    variant = manifest.get("config", {}).get("variant")
    lines = [f"Clean study: `../clean`, beside this one (variant {variant}, "
             f"{'complete' if manifest.get('complete') else 'PARTIAL'}, content_sha256 "
             f"`{manifest.get('content_sha256', '?')[:16]}…`). Mean ranks (lower is better):",
             ""]
    algs = alg_order(set(here["path_length"].algorithms) | set(there["path_length"].algorithms))
    header = ["algorithm"]
    for key in there:
        header += [f"{key.replace('_', ' ')}: this study", "clean"]
    rows = []
    for a in algs:
        row = [paper.label(a)]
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
