"""New algorithms beside reference stores run under the same protocol (docs/plugins.md
section 4): ``python -m pipeline compare MINE REFERENCE...``.

Computed from the ``missions`` rows of every store, pooled (pipeline.compare checks first that
the stores ran the same scenarios at the same budget, seed and settings).  The *new*
algorithms are those of MINE; the *reference* algorithms those of the other stores.

Per mission: success (reached the goal, no flown collision), path length over the straight
line, flown minimum clearance, planning wall time.  Per scenario (or suite instance: the
blocks) and algorithm, a criterion's block value is the mean over the runs; path length is
averaged over the *successful* runs only, and a cell without any is ranked last on its block
(the rule of the benchmark section, docs/suite.md section 9).

Over the blocks: Friedman / Iman-Davenport over every algorithm, the Nemenyi critical
difference and its diagram, and for each new algorithm against each reference algorithm a
Wilcoxon signed-rank test, Holm-adjusted over the new x reference pairs of the criterion,
with Vargha-Delaney's A12 over the block values.  "better" or "worse" only when the adjusted
test rejects at alpha and A12 shows at least a small effect in the same direction as the
count of blocks won; otherwise "no difference shown".

Planning time is wall clock on the machine that ran each store: compare it across stores
only when they ran on the same hardware (the report says which machine-independent criteria
there are).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import paper
from analysis import stats as st
from analysis.benchmark import (  # one definition of the cells and the verdict rule
    block_values,
    magnitude,
    mission_columns,
    outcome,
    outcome_row,
    tested_blocks,
    with_ratio,
)
from analysis.criteria import Criterion, criteria
from analysis.painter import FigureFile
from analysis.plots import plot_cd

COLUMNS = mission_columns(criteria("compare"))  # what pipeline.compare reads of every store


@dataclass(frozen=True)
class Versus:
    """A new algorithm against one reference algorithm on one criterion, over the blocks."""

    new: str
    reference: str
    p: float  # Wilcoxon signed-rank, two-sided
    p_holm: float  # Holm over the criterion's new x reference pairs
    a12: float  # P(new better than reference) over the block values, ties 1/2
    better: int  # blocks where new is better
    worse: int
    outcome: str  # better | worse | no difference shown
    note: str

    @property
    def effect(self) -> str:
        return magnitude(self.a12)


@dataclass(frozen=True, eq=False)
class CriterionComparison:
    criterion: Criterion
    table: pd.DataFrame  # the block values, every block
    blocks: tuple[str, ...]  # those tested (every algorithm flew there)
    dropped: tuple[str, ...]
    ranked_last: int
    friedman: st.FriedmanResult | None
    mean_ranks: dict[str, float]
    cd: float
    versus: tuple[Versus, ...]
    reason: str = ""


def compare_criterion(c: Criterion, table: pd.DataFrame, new: list[str], reference: list[str],
                      alpha: float = paper.ALPHA, flown: pd.DataFrame | None = None
                      ) -> CriterionComparison:
    """Friedman, Nemenyi CD and the Holm-adjusted Wilcoxon tests of new against reference;
    ``flown`` (default: every cell) says which block x algorithm cells hold a mission."""
    algs = list(table.columns)
    if flown is None:
        flown = pd.DataFrame(True, index=table.index, columns=table.columns)
    sub, dropped, Y, n_last = tested_blocks(c, table, flown)
    if len(sub) < 2 or len(algs) < 2:
        return CriterionComparison(c, table, tuple(sub.index), dropped, 0, None, {},
                                   float("nan"), (), f"too few to test: {len(sub)} blocks and "
                                   f"{len(algs)} algorithms")
    fr = st.friedman(Y, alpha)
    pairs = [(a, b) for a in new for b in reference]
    raw = []
    for a, b in pairs:
        d = Y[:, algs.index(a)] - Y[:, algs.index(b)]
        raw.append(st.wilcoxon_p(d))
    adjusted = st.holm(np.array(raw)) if raw else np.array([])
    versus = []
    for (a, b), p, ph in zip(pairs, raw, adjusted, strict=True):
        ya, yb = Y[:, algs.index(a)], Y[:, algs.index(b)]
        a12 = st.vargha_delaney_a12(yb, ya)  # P(a lower than b): a better
        better, worse = int(np.sum(ya < yb)), int(np.sum(ya > yb))
        result, note = outcome(float(ph), a12, better, worse, alpha)
        versus.append(Versus(a, b, float(p), float(ph), a12, better, worse, result, note))
    ranks = dict(zip(algs, map(float, fr.mean_ranks), strict=True))
    return CriterionComparison(c, table, tuple(sub.index), dropped, n_last, fr, ranks,
                               st.nemenyi_cd(len(algs), len(sub), alpha), tuple(versus))


def summary(missions: pd.DataFrame, algorithms: list[str]) -> pd.DataFrame:
    """Per algorithm over every block: analysis.benchmark.outcome_row."""
    m = with_ratio(missions)
    return pd.DataFrame([{"algorithm": a, **outcome_row(m[m["algorithm"] == a])}
                         for a in algorithms])


@dataclass(frozen=True, eq=False)
class Comparison:
    """Everything the comparison report shows."""

    new: tuple[str, ...]  # MINE's algorithms
    reference: tuple[str, ...]  # the reference stores' algorithms (paper order)
    source: dict[str, str]  # algorithm -> the store it comes from
    blocks: tuple[str, ...]  # scenario ids
    runs: int
    summary: pd.DataFrame
    per_block: pd.DataFrame  # summary's columns per scenario (long)
    criteria: dict[str, CriterionComparison]
    figures: list[FigureFile]
    alpha: float


def compute(missions: pd.DataFrame, new: list[str], reference: list[str],
            source: dict[str, str], figures_dir: Path | None,
            alpha: float = paper.ALPHA) -> Comparison:
    """The comparison of ``new`` against ``reference`` from the pooled missions rows."""
    tested = criteria("compare")
    m = missions.loc[:, list(mission_columns(tested))].copy()
    m["success"] = m["success"].astype(bool)
    m["reached_goal"] = m["reached_goal"].astype(bool)
    reference = [a for a in paper.ordered(reference) if a not in new]
    algorithms = [*new, *reference]
    tables, flown = block_values(m, tested, algorithms)
    by_criterion = {c.key: compare_criterion(c, tables[c.key], list(new), reference, alpha,
                                             flown) for c in tested}
    per_block = pd.concat([summary(g, algorithms).assign(scenario=s)
                           for s, g in m.groupby("scenario")], ignore_index=True)
    figs = _cd_figures(by_criterion, figures_dir) if figures_dir is not None else []
    runs = int(m.groupby(["scenario", "algorithm"]).size().max()) if len(m) else 0
    return Comparison(tuple(new), tuple(reference), dict(source),
                      tuple(sorted(m["scenario"].unique())), runs, summary(m, algorithms),
                      per_block, by_criterion, figs, alpha)


def _cd_figures(criteria: dict[str, CriterionComparison],
                out: Path) -> list[FigureFile]:
    out.mkdir(parents=True, exist_ok=True)
    figs = []
    for key, t in criteria.items():
        if t.friedman is None:
            continue
        path = plot_cd(t.mean_ranks, t.cd, out / f"compare_cd_{key}.png",
                               f"{t.criterion.label}: mean rank over {len(t.blocks)} blocks "
                               "(Nemenyi CD)")
        figs.append(FigureFile(path, f"Critical-difference diagram, "
                                       f"{t.criterion.label} ({len(t.blocks)} blocks, rank 1 "
                                       "best; a bar joins algorithms the Nemenyi test does "
                                       "not separate)"))
    return figs
