"""Where our value and the paper's disagree, cell by cell, in Tables 3-10.

Each table's long frame (analysis.tables) carries the paper's value in a `paper_*` column
beside ours. A number agrees when it lies within REL_TOL of the paper's; a rank, a rank sum
and a significance decision agree only when equal. Cells without a paper value are not
compared. The renderers mark the disagreeing cells; nothing here is markup.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.tables import Table

REL_TOL = 0.10  # a reproduction within 10 % of the published value counts as agreeing

# Columns compared exactly (ranks and decisions, not measurements).
EXACT = frozenset({"rank", "rank_sum", "lsd_significant"})
# Where ours is not the paper column's name without `paper_`: Table 4 compares the paper's
# [0, 1] HV scale, reference point (1, 1); Tables 9-10 compare the underlining with the LSD.
OURS: Mapping[str, Mapping[str, str]] = {
    "table4_hv": {f"paper_{s}": f"{s}_ref_1_0" for s in ("best", "mean", "worst", "std")},
    "table9_pl_pairs": {"paper_underlined": "lsd_significant"},
    "table10_time_pairs": {"paper_underlined": "lsd_significant"},
}


@dataclass(frozen=True, eq=False)
class Agreement:
    """One table's comparison: the (ours, paper) column pairs and, per row, the verdicts."""

    pairs: tuple[tuple[str, str], ...]
    disagree: pd.DataFrame  # bool, one column per `ours` column, the table's row index
    compared: int  # cells with a paper value

    @property
    def disagreeing(self) -> int:
        return int(self.disagree.to_numpy().sum())


def _known(v) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v)) and v is not pd.NA


def differs(ours, theirs, exact: bool) -> bool | None:
    """Whether two values disagree; None when either is missing."""
    if not (_known(ours) and _known(theirs)):
        return None
    if isinstance(theirs, bool | np.bool_):
        return bool(ours) != bool(theirs)
    if exact:
        return float(ours) != float(theirs)
    ours, theirs = float(ours), float(theirs)
    if math.isinf(ours) or math.isinf(theirs):
        return ours != theirs
    return abs(ours - theirs) > REL_TOL * abs(theirs)


def agreement(t: Table) -> Agreement:
    df = t.data
    rename = OURS.get(t.name, {})
    pairs = tuple((rename.get(p, p.removeprefix("paper_")), p) for p in df.columns
                  if p.startswith("paper_") and rename.get(p, p.removeprefix("paper_")) in df)
    flags, compared = {}, 0
    for ours, theirs in pairs:
        verdicts = [differs(a, b, ours in EXACT) for a, b in zip(df[ours], df[theirs],
                                                                 strict=True)]
        compared += sum(v is not None for v in verdicts)
        flags[ours] = [bool(v) for v in verdicts]
    return Agreement(pairs, pd.DataFrame(flags, index=df.index, dtype=bool), compared)
