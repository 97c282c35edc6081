"""How a value is written as plain text: numbers, p-values and algorithm names.

Algorithms appear in the paper's order (analysis.paper.ALGORITHMS) under the paper's labels;
an algorithm the paper does not know sorts last, by name. No markup here: the claims' evidence
and every renderer share these.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pandas as pd

from analysis import paper


def fmt(v) -> str:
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
        if v == int(v) and abs(v) < 1e6:
            return f"{v:.0f}" if abs(v) >= 1000 else f"{v:g}"
        a = abs(v)
        if a >= 1000:
            return f"{v:.1f}"
        if a >= 1:
            return f"{v:.3f}"
        if a >= 1e-3:
            return f"{v:.4f}"
        return f"{v:.3g}"
    return str(v)


def p_fmt(p: float) -> str:
    return "p < 1e-12" if p < 1e-12 else f"p = {p:.3g}"


alg_order = paper.ordered


def names(algs: Iterable[str]) -> str:
    """'MOMVO', 'MOMVO and MSSA', 'MOMVO, MSSA and MOGWO' (paper order), or 'none'."""
    items = [paper.label(a) for a in alg_order(algs)]
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]
