"""The budget sweep: the same protocol at budgets from 10 x 10 to 100 x 200, to see where (if
anywhere) the algorithms separate as they are given more evaluations.

`mission_values(missions, steps, first_fronts, reference)` reduces one study to a value per
mission and quantity: path length over the straight line, the share of steps without a feasible
member, success, and the hypervolume of the first-step archive against the scenario's
brute-force reference front (planner.reference_front), normalised by that front's ideal and
nadir so that it compares across budgets. `curves(values)` gives each quantity's mean and 95 %
bootstrap interval per budget; `budget_tests(values)` runs, per budget, Friedman /
Iman-Davenport over (scenario, run) blocks and Holm-adjusted Wilcoxon tests of every pair.
Plain data in and out.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis import paper
from analysis import stats as st
from analysis.criteria import by_key, criteria
from analysis.formatting import alg_order
from analysis.metrics import first_step_hv


def mission_values(missions: pd.DataFrame, steps: pd.DataFrame,
                   first_fronts: Mapping[tuple[str, str, int], np.ndarray],
                   reference: Mapping[str, np.ndarray]) -> pd.DataFrame:
    """One row per mission: scenario, algorithm, run and the four quantities.

    ``missions`` and ``steps`` are the run tables' rows (steps with the `forced` column);
    ``first_fronts`` the feasible first-step archive of each mission, raw (f1, f2).
    """
    free = steps[~steps["forced"].astype(bool)]
    share = (free.assign(bad=~free["feasible"].astype(bool))
             .groupby(["scenario", "algorithm", "run"])["bad"].mean())
    out = missions[["scenario", "algorithm", "run"]].copy()
    out["pl_over_line"] = missions["path_length_km"] / missions["straight_line_km"] - 1.0
    keys = list(zip(out["scenario"], out["algorithm"], out["run"], strict=True))
    out["infeasible_share"] = [float(share.get(k, np.nan)) for k in keys]
    out["success"] = missions["success"].astype(float).to_numpy()
    out["hv_first"] = [first_step_hv(first_fronts.get(k, np.empty((0, 2))), reference[k[0]])
                       for k in keys]
    return out.sort_values(["scenario", "algorithm", "run"], ignore_index=True)


def curves(values: Mapping[int, pd.DataFrame]) -> pd.DataFrame:
    """Mean and 95 % bootstrap interval of each quantity per budget (evaluations per step),
    scenario and algorithm: columns evals, scenario, algorithm, quantity, mean, low, high."""
    rows = []
    for evals, df in sorted(values.items()):
        for (s, a), g in df.groupby(["scenario", "algorithm"]):
            for c in criteria("sweep"):
                mean, lo, hi = st.bootstrap_mean_ci(g[c.column].to_numpy(dtype=float))
                rows.append((evals, s, a, c.key, mean, lo, hi))
    return pd.DataFrame(rows, columns=["evals", "scenario", "algorithm", "quantity", "mean",
                                       "low", "high"])


@dataclass(frozen=True, eq=False)
class BudgetTest:
    """Per budget and quantity: Friedman over (scenario, run) blocks, and every pair."""

    evals: int
    quantity: str
    algorithms: tuple[str, ...]
    blocks: int
    friedman: st.FriedmanResult | None  # None when fewer than 2 complete blocks
    p_holm: np.ndarray | None  # k x k Holm-adjusted Wilcoxon p

    def separated(self, alpha: float = paper.ALPHA) -> list[tuple[str, str]]:
        """The pairs the Holm-adjusted tests separate (only when Iman-Davenport rejects)."""
        if self.friedman is None or not self.friedman.iman_davenport_p < alpha:
            return []
        k = len(self.algorithms)
        return [(self.algorithms[i], self.algorithms[j]) for i in range(k)
                for j in range(i + 1, k) if self.p_holm[i, j] < alpha]


def budget_tests(values: Mapping[int, pd.DataFrame], quantity: str) -> list[BudgetTest]:
    """Friedman / Iman-Davenport and Holm-adjusted pairwise Wilcoxon tests per budget on one
    quantity, the blocks being (scenario, run) cells where every algorithm has a value.
    Higher-is-better quantities are negated, so a lower score is always better."""
    c = by_key(quantity)
    sign = -1.0 if c.higher_better else 1.0
    out = []
    for evals, df in sorted(values.items()):
        algs = tuple(alg_order(df["algorithm"].unique()))
        wide = df.pivot_table(index=["scenario", "run"], columns="algorithm", values=c.column)
        X = sign * wide.reindex(columns=list(algs)).dropna().to_numpy(dtype=float)
        if X.shape[0] < 2 or X.shape[1] < 2:
            out.append(BudgetTest(evals, quantity, algs, X.shape[0], None, None))
            continue
        out.append(BudgetTest(evals, quantity, algs, X.shape[0], st.friedman(X),
                              st.wilcoxon_holm(X)[1]))
    return out
