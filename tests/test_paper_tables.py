"""The typed-in paper tables (analysis.paper): self-consistency, and the paper's own statistics.

Where the paper is inconsistent, the tests pin the inconsistency exactly as docs/analysis.md
2.1 lists it, which doubles as a check against typing mistakes: a mistyped cell would add or
remove an erratum.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import rankdata

from analysis import paper
from analysis.stats import friedman, sd_possible

SCN, ALG, STATS = paper.SCENARIOS, paper.ALGORITHMS, paper.STATS


# --------------------------------------------------------------------------- completeness


def test_tables_are_complete_and_keyed_by_project_ids():
    assert ALG == ("mssa", "momvo", "mogwo", "nsga2", "mopso")
    assert set(paper.LABELS) == set(ALG)
    for table in (paper.TABLE3_MS, paper.TABLE4_HV):
        assert set(table) == set(ALG)
        assert all(tuple(table[a]) == STATS for a in ALG)
    for table in (paper.TABLE6_PL, paper.TABLE6_ET):
        assert set(table) == set(SCN)
        assert all(
            set(table[s]) == set(ALG) and tuple(table[s][a]) == STATS for s in SCN for a in ALG
        )
    for table in (paper.TABLE7_SCORES, paper.TABLE7_RANKS, paper.TABLE8_SCORES, paper.TABLE8_RANKS):
        assert set(table) == set(SCN) and all(set(table[s]) == set(ALG) for s in SCN)
    pairs = {(a, b) for i, a in enumerate(ALG) for b in ALG[i + 1 :]}
    for table in (paper.TABLE9_DIFFERENCES, paper.TABLE10_DIFFERENCES):
        assert {frozenset(p) for p in table} == {frozenset(p) for p in pairs}
    others = {"mssa", "mogwo", "nsga2", "mopso"}
    assert set(paper.TABLE5_C) == {("momvo", o) for o in others} | {(o, "momvo") for o in others}


def test_spot_values_as_printed():
    assert paper.TABLE3_MS["nsga2"]["mean"] == 6.5371  # printed "06.5371"
    assert paper.TABLE3_MS["momvo"]["best"] == 20.8615
    assert paper.TABLE4_HV["nsga2"] == {
        "best": 2.52e-9,
        "mean": 5.18e-10,
        "worst": 0.0,
        "std": 2.52e-9,
    }
    assert paper.TABLE5_C[("momvo", "mogwo")]["mean"] == 0.99
    assert paper.TABLE6_PL["s3"]["nsga2"]["best"] == 15.942
    assert paper.TABLE6_ET["s5"]["mopso"]["worst"] == 4949.7
    assert paper.TABLE6_ET["s1"]["nsga2"]["std"] == 5.874


# --------------------------------------------------------------------------- Tables 6-8 agree


def test_table7_scores_are_table6_path_length_means():
    for s in SCN:
        for a in ALG:
            assert paper.TABLE7_SCORES[s][a] == paper.TABLE6_PL[s][a]["mean"], (s, a)


def test_table8_scores_are_table6_time_means_except_erratum_3():
    differ = {
        (s, a)
        for s in SCN
        for a in ALG
        if paper.TABLE8_SCORES[s][a] != paper.TABLE6_ET[s][a]["mean"]
    }
    assert differ == {("s5", "mssa"), ("s5", "momvo")}
    for s, a in differ:
        full, printed = paper.TABLE6_ET[s][a]["mean"], paper.TABLE8_SCORES[s][a]
        assert printed == math.floor(full * 10) / 10  # truncated to one decimal...
        assert printed != round(full, 1)  # ...not rounded
    assert paper.TABLE8_SCORES["s5"]["mssa"] == 1188.1
    assert paper.TABLE6_ET["s5"]["mssa"]["mean"] == 1188.19


@pytest.mark.parametrize(
    ("scores", "ranks", "rank_sums"),
    [
        (paper.TABLE7_SCORES, paper.TABLE7_RANKS, paper.TABLE7_RANK_SUMS),
        (paper.TABLE8_SCORES, paper.TABLE8_RANKS, paper.TABLE8_RANK_SUMS),
    ],
    ids=["table7", "table8"],
)
def test_printed_ranks_and_rank_sums_follow_from_scores(scores, ranks, rank_sums):
    X = np.array(paper.as_matrix(scores))
    R = rankdata(X, axis=1)  # rank 1 = smallest (lower is better)
    np.testing.assert_array_equal(R, np.array(paper.as_matrix(ranks)))
    assert dict(zip(ALG, R.sum(axis=0).tolist(), strict=True)) == rank_sums
    assert sum(rank_sums.values()) == 5 * 15


def test_erratum_3_does_not_change_the_ranks():
    full = np.array([[paper.TABLE6_ET[s][a]["mean"] for a in ALG] for s in SCN])
    np.testing.assert_array_equal(
        rankdata(full, axis=1), np.array(paper.as_matrix(paper.TABLE8_RANKS))
    )


# --------------------------------------------------------------------------- Tables 9 and 10


@pytest.mark.parametrize(
    ("diffs", "underlined", "rank_sums", "lsd"),
    [
        (
            paper.TABLE9_DIFFERENCES,
            paper.TABLE9_UNDERLINED,
            paper.TABLE7_RANK_SUMS,
            paper.CRITICAL_VALUES["lsd_path_length"],
        ),
        (
            paper.TABLE10_DIFFERENCES,
            paper.TABLE10_UNDERLINED,
            paper.TABLE8_RANK_SUMS,
            paper.CRITICAL_VALUES["lsd_travel_time"],
        ),
    ],
    ids=["table9", "table10"],
)
def test_pairwise_tables_follow_from_rank_sums(diffs, underlined, rank_sums, lsd):
    for (a, b), value in diffs.items():
        assert value == abs(rank_sums[a] - rank_sums[b]), (a, b)
    assert underlined == {p for p, v in diffs.items() if v > lsd}
    assert underlined <= set(diffs)


def test_table9_printed_diagonal_is_erratum_2():
    assert paper.TABLE9_PRINTED_DIAGONAL == {("mogwo", "mogwo"): 0}


def test_not_underlined_pairs():
    assert set(paper.TABLE9_DIFFERENCES) - paper.TABLE9_UNDERLINED == {
        ("mssa", "nsga2"),
        ("momvo", "nsga2"),
    }
    assert set(paper.TABLE10_DIFFERENCES) - paper.TABLE10_UNDERLINED == {("mogwo", "mopso")}


# --------------------------------------------------------------------------- our statistics


def test_friedman_reproduces_the_printed_path_length_statistics():
    r = friedman(paper.as_matrix(paper.TABLE7_SCORES))
    cv = paper.CRITICAL_VALUES
    assert round(r.iman_davenport, 2) == cv["ff_path_length"]
    assert round(r.lsd, 4) == cv["lsd_path_length"]
    assert round(r.critical_f, 2) == cv["f_crit"]
    assert dict(zip(ALG, r.rank_sums.tolist(), strict=True)) == paper.TABLE7_RANK_SUMS
    sig = r.lsd_significant()
    for a, b in paper.TABLE9_DIFFERENCES:
        assert sig[ALG.index(a), ALG.index(b)] == ((a, b) in paper.TABLE9_UNDERLINED)


def test_friedman_reproduces_the_printed_travel_time_statistics():
    r = friedman(paper.as_matrix(paper.TABLE8_SCORES))
    cv = paper.CRITICAL_VALUES
    assert round(r.iman_davenport, 2) == cv["ff_travel_time"]
    assert round(r.lsd, 4) == cv["lsd_travel_time"]
    assert round(r.critical_f, 2) == cv["f_crit"]
    assert cv["f_crit"] < cv["ff_path_length"] < cv["ff_travel_time"]
    sig = r.lsd_significant()
    for a, b in paper.TABLE10_DIFFERENCES:
        assert sig[ALG.index(a), ALG.index(b)] == ((a, b) in paper.TABLE10_UNDERLINED)


# --------------------------------------------------------------------------- the paper's errata


def test_straight_line_bounds():
    expected = {"s1": 145, "s2": 145, "s3": 260, "s4": 277, "s5": 377}
    for s, sq in expected.items():
        assert paper.STRAIGHT_LINE_KM[s] == pytest.approx(math.sqrt(sq), abs=1e-12)
    assert round(paper.STRAIGHT_LINE_KM["s5"], 4) == 19.4165


def test_erratum_5_path_lengths_below_the_straight_line():
    below = {
        (s, a, stat)
        for s in SCN
        for a in ALG
        for stat in ("best", "mean", "worst")
        if paper.TABLE6_PL[s][a][stat] < paper.STRAIGHT_LINE_KM[s]
    }
    assert below == {
        ("s3", "momvo", "best"),
        ("s3", "nsga2", "best"),
        ("s5", "nsga2", "best"),
        ("s5", "nsga2", "mean"),
    }


def test_erratum_4_best_above_mean():
    for table in (paper.TABLE6_PL, paper.TABLE6_ET):
        bad = {
            (s, a)
            for s in SCN
            for a in ALG
            if not table[s][a]["best"] <= table[s][a]["mean"] <= table[s][a]["worst"]
        }
        assert bad == ({("s2", "mssa"), ("s2", "momvo")} if table is paper.TABLE6_PL else set())


def _impossible(cell: dict[str, float]) -> bool:
    lo, hi = sorted((cell["best"], cell["worst"]))
    return not sd_possible(cell["std"], lo, cell["mean"], hi, paper.N_RUNS)


def test_erratum_6_impossible_standard_deviations():
    et = [(s, a) for s in SCN for a in ALG if _impossible(paper.TABLE6_ET[s][a])]
    pl = [(s, a) for s in SCN for a in ALG if _impossible(paper.TABLE6_PL[s][a])]
    assert len(et) == 25 and len(pl) == 18
    c_bad = {p for p, cell in paper.TABLE5_C.items() if _impossible(cell)}
    assert c_bad == {("momvo", "mssa"), ("mogwo", "momvo"), ("mopso", "momvo"), ("momvo", "mogwo")}
    assert {a for a, cell in paper.TABLE4_HV.items() if _impossible(cell)} == {"nsga2"}
    assert not any(_impossible(cell) for cell in paper.TABLE3_MS.values())


def test_table5_best_is_always_the_maximum():
    for cell in paper.TABLE5_C.values():
        assert cell["best"] >= cell["mean"] >= cell["worst"]
