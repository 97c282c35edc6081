"""compare and archives (docs/pipeline.md sections 7 and 8): a plugin's study beside a
reference store, the same from the reference's archive; mismatched protocols refused in one
line; archives round-trip through verify, sql and report, and a damaged one is named."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis.compare import Criterion, compare_criterion


def test_the_tests_match_scipy_and_holm_by_hand():
    rng = np.random.default_rng(4)
    blocks = [f"b{i:02d}" for i in range(12)]
    table = pd.DataFrame(rng.random((12, 4)), index=blocks, columns=["new", "r1", "r2", "r3"])
    table["new"] -= 0.4  # the new one is better (lower) on most blocks
    c = Criterion("path_ratio", "path", False, "ratio")
    t = compare_criterion(c, table, ["new"], ["r1", "r2", "r3"])
    raw = [stats.wilcoxon(table["new"] - table[r]).pvalue for r in ("r1", "r2", "r3")]
    order = np.argsort(raw)
    holm = np.empty(3)
    running = 0.0
    for i, j in enumerate(order):  # step-down, by hand
        running = max(running, min(1.0, (3 - i) * raw[j]))
        holm[j] = running
    np.testing.assert_allclose([v.p for v in t.versus], raw)
    np.testing.assert_allclose([v.p_holm for v in t.versus], holm)
    chi2 = stats.friedmanchisquare(*table.to_numpy().T).statistic
    assert t.friedman.chi2 == pytest.approx(chi2)
    for v in t.versus:
        d = table["new"] - table[v.reference]
        assert (v.better, v.worse) == (int((d < 0).sum()), int((d > 0).sum()))
        brute = np.mean([(x < y) + 0.5 * (x == y) for x in table["new"]
                         for y in table[v.reference]])
        assert v.a12 == pytest.approx(brute)
        assert v.outcome == ("better" if v.p_holm < 0.05 and v.a12 >= 0.56 else
                             "no difference shown")


def test_a_path_ratio_without_success_ranks_last():
    table = pd.DataFrame({"new": [np.nan, 1.2, 1.3], "r": [1.5, 1.4, 1.6]},
                         index=["a", "b", "c"])
    t = compare_criterion(Criterion("path_ratio", "path", False, "ratio"), table, ["new"], ["r"])
    assert t.ranked_last == 1 and (t.versus[0].better, t.versus[0].worse) == (2, 1)
