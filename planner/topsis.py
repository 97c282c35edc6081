"""The modified TOPSIS of Section 3.2 (Eq. 20-24), as docs/analysis.md section 3 fixes it."""

from __future__ import annotations

import numpy as np

NORMALIZATIONS = ("sum", "minmax")


def topsis(F: np.ndarray, weights=None, *, cost=None, normalization: str = "sum",
           tie_tol: float = 1e-12) -> tuple[int, np.ndarray]:
    """Choose the best compromise row of the decision matrix ``F`` (v alternatives x w criteria).

    Sum normalisation (Eq. 21), ideal and anti-ideal per column (Eq. 22; all criteria are costs
    unless ``cost`` says otherwise), distances with the weights linearly inside the root
    (Eq. 23), closeness ``C = delta- / (delta+ + delta-)`` (Eq. 24) and argmax (step 6).

    ``normalization="minmax"`` scales each column to [0, 1] instead of Eq. 21: sum
    normalisation ignores scale but not offset, so f1 (12-30 km with a small relative spread)
    is squashed and the turning angle decides alone (docs/analysis.md section 3).

    Returns ``(index, closeness)``: the chosen row and the closeness of every row, both in F's
    order.  Ties within ``tie_tol`` go to the smallest (f1, f2) row.
    """
    F = np.asarray(F, dtype=np.float64)
    if F.ndim != 2 or F.shape[0] == 0:
        raise ValueError("topsis needs a non-empty (v, w) decision matrix")
    if not np.all(np.isfinite(F)):
        raise ValueError("topsis: the decision matrix holds NaN or infinity")
    if np.any(F < 0):
        raise ValueError("topsis: negative entries make the sum normalisation (Eq. 21) "
                         "meaningless")
    v, w = F.shape
    chi = np.full(w, 1.0 / w) if weights is None else np.asarray(weights, dtype=np.float64)
    if chi.shape != (w,) or np.any(chi < 0) or not chi.sum() > 0:
        raise ValueError(f"topsis: weights must be {w} non-negative numbers with a positive sum")
    chi = chi / chi.sum()
    is_cost = np.ones(w, dtype=bool) if cost is None else np.asarray(cost, dtype=bool)
    if v == 1:
        return 0, np.ones(1)
    order = np.lexsort(F.T[::-1])  # rows sorted by (f1, f2, ...) so ties do not depend on storage
    D = F[order]  # Eq. 20
    if normalization == "sum":
        sums = D.sum(axis=0)
        S = np.divide(D, sums, out=np.zeros_like(D), where=sums != 0)  # Eq. 21; zero column -> 0
    elif normalization == "minmax":
        span = D.max(axis=0) - D.min(axis=0)
        S = np.divide(D - D.min(axis=0), span, out=np.zeros_like(D), where=span > 0)
    else:
        raise ValueError(f"topsis: unknown normalization {normalization!r} "
                         f"(known: {', '.join(NORMALIZATIONS)})")
    best = np.where(is_cost, S.min(axis=0), S.max(axis=0))  # Eq. 22
    worst = np.where(is_cost, S.max(axis=0), S.min(axis=0))
    d_plus = np.sqrt(((best - S) ** 2 * chi).sum(axis=1))  # Eq. 23
    d_minus = np.sqrt(((worst - S) ** 2 * chi).sum(axis=1))
    total = d_plus + d_minus
    C_sorted = np.divide(d_minus, total, out=np.ones_like(total), where=total > 0)  # Eq. 24
    k = int(np.flatnonzero(C_sorted >= C_sorted.max() - tie_tol)[0])  # first = smallest f1
    closeness = np.empty(v)
    closeness[order] = C_sorted
    return int(order[k]), closeness
