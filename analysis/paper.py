"""The paper's published Tables 3-10, typed in once from its text, keyed by the project's ids.

Values are exactly as printed (errata included; docs/design.md section 5 and
docs/analysis.md 2.1 list them), so the report can print the paper's value beside ours.
Printed leading zeros ("06.5371") are dropped and trailing zeros are not kept: these are
numbers, not strings.
Only plain Python: importing this module costs nothing.

Layout, all plain dicts:
  TABLE3_MS[alg][stat], TABLE4_HV[alg][stat]          stat in STATS (Tables 3, 4)
  TABLE5_C[(a, b)][stat]                              C(a, b) as printed (Table 5)
  TABLE6_PL[scn][alg][stat], TABLE6_ET[scn][alg][stat] path length km, "elapsed time" s (Table 6)
  TABLE7_SCORES / TABLE7_RANKS [scn][alg], TABLE7_RANK_SUMS[alg]   path length (Table 7)
  TABLE8_SCORES / TABLE8_RANKS [scn][alg], TABLE8_RANK_SUMS[alg]   travel time (Table 8)
  TABLE9_DIFFERENCES[(row, col)], TABLE9_UNDERLINED  (and TABLE10_...)  |R_i - R_j| (Tables 9, 10)
"""

from __future__ import annotations

import math

SCENARIOS: tuple[str, ...] = ("s1", "s2", "s3", "s4", "s5")
# The paper's column order in Tables 3, 4 and 6 (and its row order in Tables 7 and 8).
ALGORITHMS: tuple[str, ...] = ("mssa", "momvo", "mogwo", "nsga2", "mopso")
LABELS: dict[str, str] = {
    "mssa": "MSSA",
    "momvo": "MOMVO",
    "mogwo": "MOGWO",
    "nsga2": "NSGA-II",  # printed "NSGAI" in Tables 2-6
    "mopso": "MOPSO",
}
PROPOSED = "momvo"  # the paper's proposed method: its claims are about it, Holm's control
STATS: tuple[str, ...] = ("best", "mean", "worst", "std")
N_RUNS = 10  # Section 5: "all algorithms are independently executed 10 times"
ALPHA = 0.05


def _by_algorithm(rows: dict[str, tuple[float, ...]]) -> dict[str, dict[str, float]]:
    """{stat: one value per algorithm in ALGORITHMS order} -> {alg: {stat: value}}."""
    return {alg: {stat: rows[stat][j] for stat in STATS} for j, alg in enumerate(ALGORITHMS)}


# --------------------------------------------------------------------------- Table 3: MS
# Scenario not named by the paper (ambiguity A1); the report compares it with scenario 1.
TABLE3_MS: dict[str, dict[str, float]] = _by_algorithm(
    {
        "best": (18.4022, 20.8615, 11.8244, 17.9264, 20.1983),
        "mean": (18.3603, 20.4966, 11.0232, 6.5371, 20.0943),
        "worst": (18.3295, 19.9721, 10.0944, 2.4744, 19.9385),
        "std": (0.0227, 0.2899, 0.5777, 6.0948, 0.0910),
    }
)

# --------------------------------------------------------------------------- Table 4: HV
TABLE4_HV: dict[str, dict[str, float]] = _by_algorithm(
    {
        "best": (0.000247, 0.1074, 0.8655, 2.52e-09, 0.0917),
        "mean": (0.00020, 0.1017, 0.7521, 5.18e-10, 0.0883),
        "worst": (0.00011, 0.0820, 0.5420, 0.0000, 0.0811),
        "std": (4.003e-05, 0.0079, 0.1177, 2.52e-09, 0.0031),
    }
)

# --------------------------------------------------------------------------- Table 5: C-metric
# Keyed (A, B) for C(A, B), in the printed row order. "Best" is always the row maximum.
TABLE5_C: dict[tuple[str, str], dict[str, float]] = {
    pair: dict(zip(STATS, row, strict=True))
    for pair, row in {
        ("momvo", "mssa"): (0.1000, 0.0200, 0.0100, 0.0521),
        ("mssa", "momvo"): (0.4221, 0.3233, 0.2400, 0.0752),
        ("momvo", "mogwo"): (1.0000, 0.9900, 0.9800, 0.0012),
        ("mogwo", "momvo"): (0.0600, 0.0400, 0.0000, 0.0314),
        ("momvo", "nsga2"): (0.2100, 0.1500, 0.0100, 0.0546),
        ("nsga2", "momvo"): (1.0000, 0.9700, 0.8400, 0.0642),
        ("momvo", "mopso"): (0.0800, 0.0400, 0.0000, 0.0253),
        ("mopso", "momvo"): (0.0200, 0.0067, 0.0000, 0.0103),
    }.items()
}

# --------------------------------------------------------------------------- Table 6: PL / ET
# Each printed row: (PL, ET) for MSSA, MOMVO, MOGWO, NSGAI, MOPSO. PL in km; ET is called
# "Elapsed Time (s)" in the notes and "flight time" in the caption.
_TABLE6_ROWS: dict[str, dict[str, tuple[float, ...]]] = {
    "s1": {
        "best": (13.054, 482.27, 12.301, 480.22, 14.243, 789.4, 12.192, 1110.2, 17.191, 757.1),
        "mean": (13.066, 496.08, 12.427, 493.66, 14.861, 854.5, 12.326, 1265.4, 19.857, 821.5),
        "worst": (13.306, 516.63, 13.251, 506.63, 15.251, 958.8, 13.241, 1421.5, 22.502, 886.7),
        "std": (0.1083, 5.5645, 0.2544, 4.0314, 0.3514, 5.142, 0.641, 5.874, 0.554, 4.544),
    },
    "s2": {
        "best": (12.621, 520.12, 12.451, 501.24, 14.892, 834.5, 12.351, 1187.2, 18.524, 798.4),
        "mean": (12.462, 556.23, 12.384, 524.24, 15.214, 863.2, 12.841, 1354.2, 20.241, 854.2),
        "worst": (13.762, 620.63, 13.484, 589.92, 15.458, 987.1, 13.541, 1465.5, 22.741, 932.1),
        "std": (0.2145, 5.741, 0.2014, 4.1345, 0.3741, 5.142, 0.667, 5.984, 0.574, 4.651),
    },
    "s3": {
        "best": (16.201, 825.12, 16.121, 817.21, 17.451, 1115.7, 15.942, 7545.3, 25.874, 2624.8),
        "mean": (17.149, 855.41, 16.443, 848.05, 18.899, 1570.6, 16.512, 7646.5, 27.317, 2909.3),
        "worst": (17.354, 945.12, 17.207, 895.45, 19.542, 1618.2, 16.774, 8068.5, 28.651, 3187.4),
        "std": (0.2451, 5.781, 0.2214, 4.245, 0.392, 5.413, 0.6754, 6.2654, 0.6224, 4.988),
    },
    "s4": {
        "best": (16.673, 923.5, 16.654, 891.2, 19.214, 1704.7, 16.741, 7998.5, 27.874, 3478.1),
        "mean": (16.715, 1064.5, 16.682, 917.64, 20.415, 1845.8, 16.784, 8142.2, 28.145, 3584.2),
        "worst": (20.854, 1123.5, 19.177, 1013.2, 21.214, 1991.4, 17.514, 8534.6, 29.941, 3782.1),
        "std": (0.3641, 5.804, 0.3146, 5.5243, 0.4201, 5.6103, 0.6774, 6.4541, 0.6412, 5.2341),
    },
    "s5": {
        "best": (20.121, 1105.4, 19.471, 1089.6, 21.754, 2154.2, 19.104, 9120.1, 30.987, 4212.2),
        "mean": (21.286, 1188.19, 20.275, 1129.07, 22.730, 2263.7, 19.115, 9293.3, 33.281, 4422.4),
        "worst": (21.764, 1272.3, 20.941, 1262.4, 23.147, 2549.7, 20.321, 9752.2, 35.102, 4949.7),
        "std": (0.4587, 5.8715, 0.4031, 5.6441, 0.5342, 5.4924, 0.6871, 6.6934, 0.6733, 5.441),
    },
}


def _table6(offset: int) -> dict[str, dict[str, dict[str, float]]]:
    return {
        scn: {
            alg: {stat: _TABLE6_ROWS[scn][stat][2 * j + offset] for stat in STATS}
            for j, alg in enumerate(ALGORITHMS)
        }
        for scn in SCENARIOS
    }


TABLE6_PL: dict[str, dict[str, dict[str, float]]] = _table6(0)
TABLE6_ET: dict[str, dict[str, dict[str, float]]] = _table6(1)


# --------------------------------------------------------------------------- Tables 7 and 8
def _scores_ranks(
    rows: dict[str, tuple[tuple[float, int], ...]],
) -> tuple[dict[str, dict[str, float]], dict[str, dict[str, int]]]:
    """{alg: ((score, rank) per scenario)} as printed -> (scores, ranks) keyed [scn][alg]."""
    scores = {scn: {alg: rows[alg][i][0] for alg in ALGORITHMS} for i, scn in enumerate(SCENARIOS)}
    ranks = {scn: {alg: rows[alg][i][1] for alg in ALGORITHMS} for i, scn in enumerate(SCENARIOS)}
    return scores, ranks


# Table 7, path length criterion: (score, rank) for scenarios 1-5, as printed.
TABLE7_SCORES, TABLE7_RANKS = _scores_ranks(
    {
        "mssa": ((13.066, 3), (12.462, 2), (17.149, 3), (16.715, 2), (21.286, 3)),
        "momvo": ((12.427, 2), (12.384, 1), (16.443, 1), (16.682, 1), (20.275, 2)),
        "mogwo": ((14.861, 4), (15.214, 4), (18.899, 4), (20.415, 4), (22.730, 4)),
        "nsga2": ((12.326, 1), (12.841, 3), (16.512, 2), (16.784, 3), (19.115, 1)),
        "mopso": ((19.857, 5), (20.241, 5), (27.317, 5), (28.145, 5), (33.281, 5)),
    }
)
TABLE7_RANK_SUMS: dict[str, int] = {"mssa": 13, "momvo": 7, "mogwo": 20, "nsga2": 10, "mopso": 25}

# Table 8, path travel time criterion. Scenario 5 prints 1188.1 and 1129.0 where Table 6 has
# 1188.19 and 1129.07 (truncated, not rounded; erratum 3); kept as printed.
TABLE8_SCORES, TABLE8_RANKS = _scores_ranks(
    {
        "mssa": ((496.08, 2), (556.23, 2), (855.41, 2), (1064.5, 2), (1188.1, 2)),
        "momvo": ((493.66, 1), (524.24, 1), (848.05, 1), (917.64, 1), (1129.0, 1)),
        "mogwo": ((854.5, 4), (863.2, 4), (1570.6, 3), (1845.8, 3), (2263.7, 3)),
        "nsga2": ((1265.4, 5), (1354.2, 5), (7646.5, 5), (8142.2, 5), (9293.3, 5)),
        "mopso": ((821.5, 3), (854.2, 3), (2909.3, 4), (3584.2, 4), (4422.4, 4)),
    }
)
TABLE8_RANK_SUMS: dict[str, int] = {"mssa": 10, "momvo": 5, "mogwo": 17, "nsga2": 25, "mopso": 18}

# --------------------------------------------------------------------------- Tables 9 and 10
# Printed upper triangle: rows MSSA, MOMVO, MOGWO, NSGA-II; columns MOMVO, MOGWO, NSGA-II,
# MOPSO. Keyed (row, column). Underlined (bold) = |R_i - R_j| above the critical value.
TABLE9_DIFFERENCES: dict[tuple[str, str], int] = {
    ("mssa", "momvo"): 6,
    ("mssa", "mogwo"): 7,
    ("mssa", "nsga2"): 3,
    ("mssa", "mopso"): 12,
    ("momvo", "mogwo"): 13,
    ("momvo", "nsga2"): 3,
    ("momvo", "mopso"): 18,
    ("mogwo", "nsga2"): 10,
    ("mogwo", "mopso"): 5,
    ("nsga2", "mopso"): 15,
}
TABLE9_UNDERLINED: frozenset[tuple[str, str]] = frozenset(
    pair for pair in TABLE9_DIFFERENCES if pair not in {("mssa", "nsga2"), ("momvo", "nsga2")}
)
# Erratum 2: Table 9 prints "0" in the MOGWO/MOGWO diagonal cell where every other is "-".
TABLE9_PRINTED_DIAGONAL: dict[tuple[str, str], int] = {("mogwo", "mogwo"): 0}

TABLE10_DIFFERENCES: dict[tuple[str, str], int] = {
    ("mssa", "momvo"): 5,
    ("mssa", "mogwo"): 7,
    ("mssa", "nsga2"): 15,
    ("mssa", "mopso"): 8,
    ("momvo", "mogwo"): 12,
    ("momvo", "nsga2"): 20,
    ("momvo", "mopso"): 13,
    ("mogwo", "nsga2"): 8,
    ("mogwo", "mopso"): 1,
    ("nsga2", "mopso"): 7,
}
TABLE10_UNDERLINED: frozenset[tuple[str, str]] = frozenset(
    pair for pair in TABLE10_DIFFERENCES if pair != ("mogwo", "mopso")
)

# --------------------------------------------------------------------------- printed criticals
# Section 5 text. Erratum 1: it calls F_F1 = 27.25 the "elapsed time" statistic; numerically
# it is the path-length one (Table 7), and 79.33 the travel-time one (Table 8).
CRITICAL_VALUES: dict[str, float] = {
    "f_crit": 3.01,  # F_{4,16,0.05}
    "ff_path_length": 27.25,
    "ff_travel_time": 79.33,
    "lsd_path_length": 4.2398,  # on rank sums
    "lsd_travel_time": 2.5963,
}

# --------------------------------------------------------------------------- Table 1 bound
# Start and goal (km) from Table 1; the straight-line distance is a hard lower bound on any
# path length (erratum 5: some Table 6 values fall below it).
START_KM: dict[str, tuple[float, float, float]] = {
    "s1": (0.0, 0.0, 0.0),
    "s2": (1.0, 2.0, 0.0),
    "s3": (1.0, 2.0, 0.0),
    "s4": (2.0, 4.0, 0.0),
    "s5": (0.0, 4.0, 0.0),
}
GOAL_KM: dict[str, tuple[float, float, float]] = {
    "s1": (9.0, 8.0, 0.0),
    "s2": (10.0, 10.0, 0.0),
    "s3": (15.0, 10.0, 0.0),
    "s4": (16.0, 13.0, 0.0),
    "s5": (16.0, 15.0, 0.0),
}
STRAIGHT_LINE_KM: dict[str, float] = {s: math.dist(START_KM[s], GOAL_KM[s]) for s in SCENARIOS}


def as_matrix(
    table: dict[str, dict[str, float]],
    rows: tuple[str, ...] = SCENARIOS,
    columns: tuple[str, ...] = ALGORITHMS,
) -> list[list[float]]:
    """A [row][column] table (e.g. TABLE7_SCORES) as a list of rows, for analysis.stats."""
    return [[table[r][c] for c in columns] for r in rows]


def label(alg: str) -> str:
    """The paper's name of an algorithm id (``"nsga2"`` -> ``"NSGA-II"``)."""
    return LABELS.get(alg, alg)


def ordered(algs) -> list[str]:
    """The distinct algorithm ids in the paper's column order (unknown ones last, by name)."""
    return sorted(set(algs), key=lambda a: (ALGORITHMS.index(a) if a in ALGORITHMS else 99, a))
