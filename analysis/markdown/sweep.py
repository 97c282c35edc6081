"""The budget sweep's README.md, rendered from analysis.sweep's data."""

from __future__ import annotations

import math
from collections.abc import Mapping

import pandas as pd

from analysis.criteria import by_key, criteria
from analysis.markdown.cells import md_table
from analysis.painter import FigureFile
from analysis.paper import label
from analysis.sweep import BudgetTest, budget_tests


def _p(p: float) -> str:
    return "–" if math.isnan(p) else (f"{p:.1e}" if p < 1e-3 else f"{p:.3f}")


def _best(t: BudgetTest) -> str:
    if t.friedman is None:
        return "–"
    ranks = t.friedman.mean_ranks
    low = ranks.min()
    return ", ".join(label(a) for a, r in zip(t.algorithms, ranks, strict=True) if r == low)


def _where(reading: str, q: str, tests: list[BudgetTest]) -> str:
    """One sentence: at which budgets the algorithms separate on quantity q."""
    title = by_key(q).phrase
    rejecting = [t for t in tests if t.friedman is not None and t.friedman.rejects_null]
    if not rejecting:
        return (f"`{reading}`, {title}: no budget separates the algorithms (Iman-Davenport "
                f"p >= 0.05 at every budget from {tests[0].evals} to {tests[-1].evals} "
                "evaluations per step).")
    first = rejecting[0]
    pairs = {t.evals: len(t.separated()) for t in rejecting}
    k = len(first.algorithms)
    return (f"`{reading}`, {title}: the algorithms differ at "
            f"{len(rejecting)} of {len(tests)} budgets, from {first.evals} evaluations per step "
            f"on ({'every' if len(rejecting) == len(tests) - tests.index(first) else 'not every'}"
            f" larger budget); best by mean rank at the largest budget: {_best(tests[-1])}; "
            "pairs the Holm-adjusted Wilcoxon tests separate, of "
            f"{k * (k - 1) // 2}: " + ", ".join(f"{e}: {n}" for e, n in pairs.items()) + ".")


def sweep_md(values: Mapping[str, Mapping[int, pd.DataFrame]],
             figures: Mapping[str, list[FigureFile]],
             studies: Mapping[str, list[str]]) -> str:
    readings = list(values)
    budgets = sorted({e for v in values.values() for e in v})
    runs = {int(df["run"].nunique()) for v in values.values() for df in v.values()}
    out = ["# The budget sweep: where do the algorithms separate?", "",
           f"Readings {', '.join(f'`{r}`' for r in readings)} at {len(budgets)} budgets "
           f"({', '.join(str(b) for b in budgets)} evaluations per waypoint solve), "
           f"{'/'.join(map(str, sorted(runs)))} runs per scenario and algorithm. Built by "
           "`python -m pipeline sweep` from the stores alone; every budget is an ordinary "
           "study: " + "; ".join(f"[{n}]({n}/)" for r in readings for n in studies[r]) + ".",
           "", "## 1. Where the algorithms separate", ""]
    quantities = [c.key for c in criteria("sweep")]
    tests = {(r, q): budget_tests(values[r], q) for r in readings for q in quantities}
    out += [f"- {_where(r, q, tests[(r, q)])}" for r in readings for q in quantities]
    out += ["", "Tests per budget: Friedman with the Iman-Davenport F over the (scenario, run) "
            "blocks where every algorithm has a value, and two-sided Wilcoxon signed-rank tests "
            "of every pair over the same blocks, Holm-adjusted; a pair counts as separated when "
            "Iman-Davenport rejects and its adjusted p < 0.05. Higher-is-better quantities are "
            "ranked negated.", "", "## 2. Curves", ""]
    for r in readings:
        for f in figures.get(r, []):
            out += [f"**{f.caption}**", "", f"![{f.caption}](figures/{f.path.name})", ""]
    out += ["## 3. Tests per budget", ""]
    rows = []
    for r in readings:
        for q in quantities:
            for t in tests[(r, q)]:
                f = t.friedman
                rows.append([r, by_key(q).phrase, str(t.evals), str(t.blocks),
                             "–" if f is None else f"{f.iman_davenport:.2f}",
                             "–" if f is None else _p(f.iman_davenport_p), _best(t),
                             "; ".join(f"{label(a)}-{label(b)}" for a, b in t.separated())
                             or "none"])
    out += [md_table(["reading", "quantity", "evaluations", "blocks", "F_F", "p",
                      "best mean rank", "pairs separated (Holm)"], rows), ""]
    return "\n".join(out) + "\n"
