"""Compact, deterministic encodings of arrays for the page (decoded by assets/base.js).

Trajectories are the bulk of the page: a 250-mission study flies about 250,000 s, so even at
1 Hz they are 750,000 numbers. They are quantised to RES_M and delta-encoded per axis, which
at 20 m/s and 1 Hz fits one signed byte per number, then base64 encoded. Everything else is
small and stays float32 or plain JSON numbers.
"""

from __future__ import annotations

import base64
import math

import numpy as np

RES_M = 0.5  # trajectory quantum: far below what a km-scale view or a clearance curve shows
_INTS = (("i1", np.int8), ("i2", np.int16), ("i4", np.int32))


def b64(a: np.ndarray) -> str:
    """Little-endian bytes of `a`, base64 (typed arrays in the browser are little-endian)."""
    return base64.b64encode(np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<"))
                            .tobytes()).decode("ascii")


def floats(a, decimals: int | None = None) -> str:
    """A float32 array in base64; `decimals` rounds first so the bytes do not carry noise."""
    a = np.asarray(a, dtype=float)
    if decimals is not None:
        a = np.round(a, decimals)
    return b64(a.astype(np.float32).ravel())


def track(pos_m: np.ndarray) -> dict:
    """(n, 3) positions in m: quantised to RES_M, first row plus per-row deltas, interleaved
    x, y, z, in the narrowest integer type that holds every delta."""
    q = np.rint(np.asarray(pos_m, dtype=float) / RES_M).astype(np.int64)
    d = np.diff(q, axis=0).ravel()
    span = max(int(np.abs(d).max()) if d.size else 0, 0)
    kind, dtype = next((k, t) for k, t in _INTS if span <= np.iinfo(t).max)
    return {"res": RES_M, "first": [int(v) for v in q[0]], "type": kind,
            "deltas": b64(d.astype(dtype))}


def number(v, digits: int = 6):
    """A JSON-safe number: `digits` significant digits; NaN as None, inf as a string."""
    if v is None:
        return None
    v = float(v)
    if math.isnan(v):
        return None
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return float(f"{v:.{digits}g}")
