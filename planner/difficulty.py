"""Difficulty features of a scenario, measured on its straight start-goal line (docs/suite.md).

The straight line S -> G flown at the world's cruise speed v is the path a planner that ignored
the obstacles would take: the drone is at ``p(t) = S + (G - S) t / T`` for ``t`` in ``[0, T]``,
``T = |G - S| / v``.  Every feature below is a plain number measured against that flight and the
spheres' true motion ``c(t) = c0 + v_j t + a_j t^2 / 2`` (docs/design.md section 2):

* ``line_hits``: spheres the line meets in space-time, i.e. whose swept closest approach
  (:func:`planner.collision.closest_approach`) is below ``R_j + margin``;
* ``blocked_share``: the share of ``[0, T]`` during which the drone on the line is inside some
  sphere inflated by the margin (centre distance ``<= R_j + margin``);
* ``corridor_share``: the same with the corridor half-width ``corridor_km`` in place of the
  margin: the share of the flight during which some sphere's surface is within ``corridor_km``
  of the drone;
* ``corridor_load``: the time-averaged number of spheres whose surface is within ``corridor_km``
  of the drone (the sum of the per-sphere shares; the swept-volume density of the corridor);
* ``first_block_s``: the first time the drone on the line enters an inflated sphere (NaN when it
  never does); ``first_block_frac`` is that time over ``T``;
* ``min_clearance_km``: the line's smallest swept clearance (centre distance minus R; negative
  inside: the depth of the deepest crossing);
* ``speed_ratio_mean``, ``speed_ratio_max``: each sphere's largest speed during ``[0, T]`` over
  the drone's cruise speed, averaged and maximised over the spheres;
* ``accel_max_mps2``: the largest obstacle acceleration, m/s^2;
* ``start_clearance_km``, ``goal_clearance_km``: the smallest clearance (centre distance minus R)
  of the start point during ``[0, start_window_s]`` and of the goal during
  ``[T - goal_window_s, goal_late * T]`` (:func:`endpoint_clearance`); the generator refuses an
  instance where either is below the margin.

The shares are exact to root precision: the squared centre distance is a quartic in ``t`` (a
quadratic without acceleration) and the times where it crosses the threshold are its real roots.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from planner.collision import closest_approach
from planner.problem import KM_PER_M
from planner.world import Scenario

CORRIDOR_KM = 1.0  # corridor half-width beyond a sphere's surface (about one planning leg)
START_WINDOW_S = 20.0  # the start must stay clear this long: the drone needs it to get away
GOAL_WINDOW_S = 20.0  # the goal must be clear this long before the straight-line arrival
GOAL_LATE = 1.5  # ... and until this multiple of T: planned paths arrive 5-40 % later


@dataclass(frozen=True)
class Features:
    """Difficulty features of one scenario (module docstring); plain numbers only."""

    n_obstacles: int
    line_km: float
    line_time_s: float
    line_hits: int
    blocked_share: float
    corridor_share: float
    corridor_load: float
    first_block_s: float
    first_block_frac: float
    min_clearance_km: float
    speed_ratio_mean: float
    speed_ratio_max: float
    accel_max_mps2: float
    start_clearance_km: float
    goal_clearance_km: float

    def as_dict(self) -> dict[str, float | int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def line_time_s(sc: Scenario) -> float:
    """T: the straight-line flight time at the world's cruise speed."""
    return sc.straight_line_km() / (sc.world.cruise_speed_mps * KM_PER_M)


def endpoint_clearance(sc: Scenario, start_window_s: float = START_WINDOW_S,
                       goal_window_s: float = GOAL_WINDOW_S,
                       goal_late: float = GOAL_LATE) -> tuple[float, float]:
    """Smallest clearance (km, centre distance minus R) of the start during
    ``[0, start_window_s]`` and of the goal during ``[T - goal_window_s, goal_late T]``.

    A point standing still is a zero-length segment, so the swept closest approach of
    :mod:`planner.collision` gives the exact minimum over the window.
    """
    T = line_time_s(sc)
    out = []
    for p, t0, t1 in ((sc.start_km, 0.0, start_window_s),
                      (sc.goal_km, max(T - goal_window_s, 0.0), goal_late * T)):
        d = closest_approach(p, p[None], t0, t1, sc.center_km, sc.velocity_kmps,
                             sc.accel_kmps2)[0]
        out.append(float(np.min(d - sc.radius_km)))
    return out[0], out[1]


def inside_intervals(sc: Scenario, reach_km: np.ndarray) -> list[np.ndarray]:
    """Per sphere j, the time intervals (k, 2) of ``[0, T]`` during which the drone on the
    straight line is within ``reach_km[j]`` of sphere j's centre (exact, from polynomial roots).
    """
    T = line_time_s(sc)
    # Relative position drone - sphere as r0 + r1 s + r2 s^2 in the scaled time s = t / T, which
    # keeps the polynomial well conditioned (t^4 would span 12 orders of magnitude).
    r0 = sc.start_km[None] - sc.center_km
    r1 = (sc.goal_km - sc.start_km)[None] - sc.velocity_kmps * T
    r2 = -0.5 * sc.accel_kmps2 * T**2
    # |r|^2 - reach^2, highest power first
    coeffs = np.stack([_dot(r2, r2), 2 * _dot(r1, r2), _dot(r1, r1) + 2 * _dot(r0, r2),
                       2 * _dot(r0, r1), _dot(r0, r0) - np.asarray(reach_km) ** 2], axis=1)
    out = []
    for c in coeffs:
        roots = np.roots(c)  # leading zeros are stripped: a quadratic when a = 0
        real = roots[np.abs(roots.imag) <= 1e-9 * (1.0 + np.abs(roots.real))].real
        cuts = np.unique(np.concatenate([[0.0, 1.0], real[(real > 0.0) & (real < 1.0)]]))
        mid = 0.5 * (cuts[:-1] + cuts[1:])
        inside = np.polyval(c, mid) <= 0.0  # the sign between two roots is constant
        iv = np.stack([cuts[:-1][inside], cuts[1:][inside]], axis=1) * T
        out.append(_merge(iv))
    return out


def _dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("mk,mk->m", x, y)


def _merge(iv: np.ndarray) -> np.ndarray:
    """Union of intervals (k, 2) as sorted disjoint intervals."""
    if len(iv) == 0:
        return iv.reshape(0, 2)
    iv = iv[np.argsort(iv[:, 0], kind="stable")]
    merged = [list(iv[0])]
    for a, b in iv[1:]:
        if a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return np.array(merged)


def _length(iv: np.ndarray) -> float:
    return float(np.sum(iv[:, 1] - iv[:, 0])) if len(iv) else 0.0


def features(sc: Scenario, corridor_km: float = CORRIDOR_KM) -> Features:
    """The difficulty features of ``sc`` (module docstring)."""
    w = sc.world
    T = line_time_s(sc)
    reach = sc.radius_km + w.margin_km
    d_min = closest_approach(sc.start_km, sc.goal_km[None], 0.0, T, sc.center_km,
                             sc.velocity_kmps, sc.accel_kmps2)[0]
    blocked = inside_intervals(sc, reach)
    corridor = inside_intervals(sc, sc.radius_km + corridor_km)
    blocked_union = _merge(np.concatenate(blocked))
    first = float(blocked_union[0, 0]) if len(blocked_union) else float("nan")
    # |v + a t| is convex in t: its largest value over [0, T] is at an end
    speed = np.maximum(np.linalg.norm(sc.velocity_kmps, axis=1),
                       np.linalg.norm(sc.velocity_kmps + sc.accel_kmps2 * T, axis=1))
    ratio = speed / (w.cruise_speed_mps * KM_PER_M)
    start_c, goal_c = endpoint_clearance(sc)
    return Features(
        n_obstacles=sc.n_obstacles,
        line_km=sc.straight_line_km(),
        line_time_s=T,
        line_hits=int(np.sum(d_min < reach)),
        blocked_share=_length(blocked_union) / T,
        corridor_share=_length(_merge(np.concatenate(corridor))) / T,
        corridor_load=sum(_length(iv) for iv in corridor) / T,
        first_block_s=first,
        first_block_frac=first / T,
        min_clearance_km=float(np.min(d_min - sc.radius_km)),
        speed_ratio_mean=float(np.mean(ratio)),
        speed_ratio_max=float(np.max(ratio)),
        accel_max_mps2=float(np.max(np.linalg.norm(sc.accel_kmps2, axis=1)) / KM_PER_M),
        start_clearance_km=start_c,
        goal_clearance_km=goal_c,
    )
