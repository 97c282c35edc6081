"""ZDT1, ZDT2 and ZDT3 (Zitzler, Deb and Thiele 2000) with their analytic Pareto fronts.

Validation problems for the optimizers (docs/analysis.md section 1.4): two minimised objectives
over ``[0, 1]^d`` for any ``d >= 1``, and a dense sample of the true front to measure IGD / IGD+
against.  Written from the published definitions:

* ``f1 = x_1``, ``g = 1 + 9 / (d - 1) * sum_{i >= 2} x_i`` (``g = 1`` when ``d = 1``),
* ZDT1: ``f2 = g (1 - sqrt(f1 / g))``, front ``f2 = 1 - sqrt(f1)``, ``f1 in [0, 1]``;
* ZDT2: ``f2 = g (1 - (f1 / g)^2)``, front ``f2 = 1 - f1^2``;
* ZDT3: ``f2 = g (1 - sqrt(f1 / g) - (f1 / g) sin(10 pi f1))``, front: the non-dominated part of
  ``f2 = 1 - sqrt(f1) - f1 sin(10 pi f1)`` on ``f1 in [0, 0.852]``, five disjoint pieces.

Every front is reached at ``x_2 = ... = x_d = 0`` (``g = 1``).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq, minimize_scalar

ZDT_NAMES = ("zdt1", "zdt2", "zdt3")
ZDT3_F1_MAX = 0.852  # the front's f1 never reaches further (the last piece ends at 0.8518)


def _g(X: np.ndarray) -> np.ndarray:
    d = X.shape[1]
    if d == 1:
        return np.ones(len(X))
    return 1.0 + 9.0 / (d - 1) * X[:, 1:].sum(axis=1)


def _check(X: np.ndarray) -> np.ndarray:
    """X as an (n, d) float array, projected onto the box ``[0, 1]^d``.

    ZDT is defined on the box only: outside it f1 < 0 makes ``sqrt`` NaN and x_i < 0 gives
    g < 1, i.e. points *beyond* the true front.  An optimizer that leaves the box (the
    reference NSGA-II's unclamped mutants, a [quirk]) is therefore scored at the projection of
    its point, which can never beat a point inside the box.
    """
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    if X.ndim != 2 or X.shape[1] < 1:
        raise ValueError(f"expected an (n, d) array with d >= 1, got shape {X.shape}")
    return np.clip(X, 0.0, 1.0)


def zdt1(X: np.ndarray) -> np.ndarray:
    """ZDT1 on an (n, d) array in ``[0, 1]^d``: convex front ``f2 = 1 - sqrt(f1)``."""
    X = _check(X)
    f1 = X[:, 0]
    g = _g(X)
    return np.column_stack([f1, g * (1.0 - np.sqrt(f1 / g))])


def zdt2(X: np.ndarray) -> np.ndarray:
    """ZDT2: concave front ``f2 = 1 - f1^2``."""
    X = _check(X)
    f1 = X[:, 0]
    g = _g(X)
    return np.column_stack([f1, g * (1.0 - (f1 / g) ** 2)])


def zdt3(X: np.ndarray) -> np.ndarray:
    """ZDT3: disconnected front, five pieces of ``1 - sqrt(f1) - f1 sin(10 pi f1)``."""
    X = _check(X)
    f1 = X[:, 0]
    g = _g(X)
    h = 1.0 - np.sqrt(f1 / g) - (f1 / g) * np.sin(10.0 * np.pi * f1)
    return np.column_stack([f1, g * h])


ZDT: dict[str, Callable[[np.ndarray], np.ndarray]] = {"zdt1": zdt1, "zdt2": zdt2, "zdt3": zdt3}


def _zdt3_curve(f1):
    return 1.0 - np.sqrt(f1) - f1 * np.sin(10.0 * np.pi * f1)


@lru_cache(maxsize=1)
def zdt3_pieces() -> tuple[tuple[float, float], ...]:
    """The five f1 intervals of ZDT3's front, located on a fine grid and refined.

    Along f1 the curve oscillates; a point is non-dominated iff its f2 lies below every f2 to
    its left.  Each piece therefore ends at a local minimum of the curve and the next starts
    where the curve comes back down to that minimum's level.  The grid finds the pieces, then
    ``minimize_scalar`` polishes each right end and ``brentq`` each left end.
    """
    f1 = np.linspace(0.0, ZDT3_F1_MAX, 200_001)
    f2 = _zdt3_curve(f1)
    prev_min = np.minimum.accumulate(np.concatenate(([np.inf], f2[:-1])))
    keep = f2 < prev_min
    edges = np.flatnonzero(np.diff(keep.astype(np.int8)))
    starts = np.concatenate(([0], edges[1::2] + 1))
    ends = edges[0::2]
    if len(ends) < len(starts):
        ends = np.concatenate((ends, [len(f1) - 1]))
    h = f1[1] - f1[0]
    pieces: list[tuple[float, float]] = []
    level = np.inf
    for s, e in zip(starts, ends, strict=True):
        left = 0.0 if s == 0 else brentq(lambda x, lv=level: _zdt3_curve(x) - lv,
                                          f1[s] - h, f1[s], xtol=1e-15)
        if e == len(f1) - 1:
            right = float(f1[e])
        else:
            res = minimize_scalar(_zdt3_curve, bounds=(f1[e] - h, f1[e] + h), method="bounded",
                                  options={"xatol": 1e-13})
            right = float(res.x)
        level = float(_zdt3_curve(right))
        # the left end itself ties with the previous piece's minimum in f2 and loses on f1:
        # step just inside so every sampled point is strictly non-dominated
        pieces.append((float(left) + (1e-12 if s else 0.0), right))
    return tuple(pieces)


def zdt_front(name: str, n_points: int = 1000) -> np.ndarray:
    """A dense sample of the true Pareto front, ``(n_points, 2)`` sorted by f1.

    ZDT1 and ZDT2: f1 evenly spaced on [0, 1].  ZDT3: f1 evenly spaced over the union of the
    five pieces (each piece gets points in proportion to its f1 length, ends included), so the
    sample is the non-dominated part of the curve and nothing else.
    """
    name = name.lower()
    if name not in ZDT:
        raise ValueError(f"unknown problem {name!r} (known: {', '.join(ZDT_NAMES)})")
    if n_points < 2:
        raise ValueError("n_points must be >= 2")
    if name == "zdt1":
        f1 = np.linspace(0.0, 1.0, n_points)
        return np.column_stack([f1, 1.0 - np.sqrt(f1)])
    if name == "zdt2":
        f1 = np.linspace(0.0, 1.0, n_points)
        return np.column_stack([f1, 1.0 - f1**2])
    pieces = np.array(zdt3_pieces())
    if n_points < 2 * len(pieces):
        raise ValueError(f"ZDT3's front needs n_points >= {2 * len(pieces)}")
    lengths = pieces[:, 1] - pieces[:, 0]
    # two ends per piece, the rest shared out by length (largest remainders first)
    share = (n_points - 2 * len(pieces)) * lengths / lengths.sum()
    extra = np.floor(share).astype(int)
    short = n_points - 2 * len(pieces) - extra.sum()
    extra[np.argsort(extra - share, kind="stable")[:short]] += 1
    f1 = np.concatenate([np.linspace(a, b, 2 + k) for (a, b), k in zip(pieces, extra,
                                                                         strict=True)])
    return np.column_stack([f1, _zdt3_curve(f1)])
