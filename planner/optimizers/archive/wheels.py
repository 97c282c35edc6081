"""The two roulette wheels of the reference codes (docs/optimizers.md section 2.4).

They differ in how a spin ``u`` in [0, 1) meets the weights, and the difference shows in
which index a given ``u`` picks, so each algorithm uses the wheel of its reference code.

* Mirjalili's (MOMVO, MSSA): the first index whose running sum exceeds ``u * total``.  It takes
  any weights; when none qualifies (all zero, an infinite or NaN total) it answers -1 and the
  caller takes the first candidate, as the MATLAB code falls back to index 1.
* Yarpiz's (MOPSO, MOGWO): normalise, then the first index with ``u <= cumsum(w / total)``.
  Entries of weight 0 (cells emptied by deletion) are never chosen.  When the weights cannot
  be normalised (no positive finite total) or rounding leaves ``u`` above the last sum, it
  answers the first entry of positive weight (the Yarpiz fallback to the first cell), and -1
  only when no entry has weight.  The two Yarpiz-family codes disagreed on this rule (MOPSO
  fell back to entry 0 even when that cell was empty); no run of the paper or smoke study
  ever reaches it, which is why one rule can serve both.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def total(w):
    """The running sum of ``w`` in index order: the total both wheels spin against."""
    s = 0.0
    for i in range(w.shape[0]):
        s += w[i]
    return s


@njit(cache=True)
def mirjalili(w, w_total, u):
    """Mirjalili's wheel: the first i with ``w[0] + ... + w[i] > u * w_total``, else -1.

    ``w_total`` is :func:`total` of ``w`` (a caller that keeps it up to date while weights
    change, as deletion does, passes its own; with whole-number weights both are exact).
    """
    threshold = u * w_total
    acc = 0.0
    for i in range(w.shape[0]):
        acc += w[i]
        if acc > threshold:
            return i
    return -1


@njit(cache=True)
def yarpiz(w, u):
    """Yarpiz's wheel: the first i of positive weight with ``u <= cumsum(w / total)_i``."""
    first = -1
    w_total = 0.0
    for k in range(w.shape[0]):
        if w[k] > 0:
            if first < 0:
                first = k
            w_total += w[k]
    if not (np.isfinite(w_total) and w_total > 0):
        return first
    acc = 0.0
    for k in range(w.shape[0]):
        if w[k] > 0:
            acc += w[k] / w_total
            if u <= acc:
                return k
    return first
