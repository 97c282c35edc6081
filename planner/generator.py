"""A seeded generator of dynamic 3-D instances: start, goal and moving spheres (docs/suite.md).

Instances are in the units and world model of the scenario files (docs/design.md section 2):
positions in km, obstacle speeds in m/s (``velocity_unit = "m/s"``), accelerations in m/s^2,
radius in km, motion ``c(t) = c0 + v t + a t^2 / 2`` with t = 0 at the start.

Obstacles are placed in space and time so that they matter.  For sphere j the generator picks a
fraction ``u_j`` of the start-goal line, the time ``t_j = u_j T`` at which a drone flying the
line at the cruise speed passes that point, and puts the sphere's centre beside the point at
that time: at a perpendicular offset smaller than R for a *threat* (the straight line then runs
through the sphere) or between about 1.2 R and 2.4 R for a *flanker* (beside the corridor, where
a detour goes).  It draws the sphere's velocity (and, in some instances, a constant
acceleration) and runs the motion back to t = 0 for the centre the file stores.

A candidate is refused (:func:`rejection`) when the start is within ``R + margin`` of a sphere
during the first seconds, when the goal is during the span of plausible arrival times, or when a
sphere is far outside the search box at t = 0 or at the straight-line arrival (rule below).

Every random number comes from one ``numpy.random.Generator`` per candidate, seeded by the
SHA-256 of names: (generator seed, suite name, candidate index), as pipeline/seeds.py does for
missions (docs/design.md section 4).  Candidate k is therefore the same whatever else is drawn.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from configmodel import Validated, param
from planner.difficulty import (
    GOAL_LATE,
    GOAL_WINDOW_S,
    START_WINDOW_S,
    Features,
    endpoint_clearance,
    features,
    line_time_s,
)
from planner.world import ConfigError, Scenario, scenario_from_dict

# The [world] table of every generated file: geometry only.  The protocol (constraint, penalty,
# TOPSIS normalisation, fallback, first heading) comes from the study config.  z starts at 5 m,
# the flight's minimum altitude, so no planned waypoint has to be raised before it is flown.
SUITE_WORLD: dict[str, Any] = {
    "radius_km": 1.25,
    "velocity_unit": "m/s",
    "n_waypoints": 20,
    "box_margin_km": 3.0,
    "z_range_km": [0.005, 6.0],
    "cruise_speed_mps": 20.0,
    "margin_km": 0.1,
}
DECIMALS = {"km": 4, "mps": 4, "mps2": 6}  # written precision: 0.1 m, 0.1 mm/s, 1 um/s^2


def _pair_check(p: tuple) -> str | None:
    return None if p[0] <= p[1] else f"lower bound exceeds upper, got {list(p)!r}"


@dataclass(frozen=True)
class Ranges(Validated):
    """The ranges the generator draws from (docs/suite.md section 2 gives the reasons)."""

    n_obstacles: tuple[int, int] = param((5, 15), range=(1, 100), check=_pair_check,
                                         doc="spheres per instance (the paper: 5-15)")
    line_km: tuple[float, float] = param((16.0, 20.0), range=(1.0, 1000.0), unit="km",
                                         check=_pair_check,
                                         doc="start-goal distance (the paper's s3-s5: 16-19.4)")
    azimuth_deg: tuple[float, float] = param((0.0, 45.0), range=(-80.0, 80.0), unit="deg",
                                             check=_pair_check,
                                             doc="start-goal heading from the x axis")
    altitude_km: tuple[float, float] = param((1.5, 4.5), range=(0.0, 100.0), unit="km",
                                             check=_pair_check,
                                             doc="start and goal altitude: room to pass a sphere "
                                             "on the line below (>= R + m) and above")
    speed_mps: tuple[float, float] = param((1.0, 5.0), range=(0.0, 1000.0), unit="m/s",
                                           check=_pair_check, doc="obstacle speed at t = 0")
    elevation_max_deg: float = param(30.0, range=(0.0, 90.0), unit="deg",
                                     doc="largest climb or descent angle of a velocity or "
                                     "acceleration")
    accel_share: float = param(0.5, range=(0.0, 1.0),
                               doc="probability that an instance's spheres accelerate")
    accel_mps2: tuple[float, float] = param((0.0, 0.004), range=(0.0, 10.0), unit="m/s^2",
                                            check=_pair_check,
                                            doc="acceleration magnitude of an accelerating sphere")
    threat_share: tuple[float, float] = param((0.1, 1.0), range=(0.0, 1.0), check=_pair_check,
                                              doc="per instance, the probability that a sphere "
                                              "is a threat (else a flanker)")
    crossing_frac: tuple[float, float] = param((0.1, 0.9), range=(0.0, 1.0), check=_pair_check,
                                               doc="fraction u of the line where a sphere is "
                                               "placed")
    threat_offset: tuple[float, float] = param((0.0, 1.0), range=(0.0, 10.0), check=_pair_check,
                                               doc="a threat's perpendicular offset, in R")
    flank_offset: tuple[float, float] = param((1.2, 2.4), range=(0.0, 10.0), check=_pair_check,
                                              doc="a flanker's perpendicular offset, in R")
    box_slack_km: float = param(5.0, range=(0.0, 1000.0), unit="km",
                                doc="how far outside the search box (x, y) a centre may be at "
                                "t = 0 and at T")


def words(text: str, n: int = 4) -> list[int]:
    """Four 32-bit words of the SHA-256 of ``text`` (as pipeline/seeds.py; planner cannot
    import pipeline)."""
    digest = hashlib.sha256(text.encode("utf-8")).digest()
    return [int.from_bytes(digest[4 * i:4 * i + 4], "little") for i in range(n)]


def candidate_rng(seed: int, suite: str, index: int) -> np.random.Generator:
    """The one generator of candidate ``index``: entropy (seed, SHA-256 of the suite, index)."""
    entropy = [int(seed), *words("suite:" + suite), int(index)]
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy)))


@dataclass(frozen=True, eq=False)
class Candidate:
    """One generated instance: its scenario document (what a file holds), the scenario loaded
    from it, and its features; ``reason`` says why it was refused (None when accepted)."""

    index: int
    document: dict[str, Any]
    scenario: Scenario | None  # None when the loader itself refused the document
    reason: str | None
    features: Features | None  # None when refused

    @property
    def accepted(self) -> bool:
        return self.reason is None


def _rounded(a: np.ndarray, unit: str) -> list:
    # + 0.0 turns -0.0 into 0.0, so the written text has no negative zeros
    return (np.round(np.asarray(a, dtype=np.float64), DECIMALS[unit]) + 0.0).tolist()


def _directions(rng: np.random.Generator, n: int, elevation_max_deg: float) -> np.ndarray:
    """n unit vectors, uniform on the band of the sphere within the elevation limit."""
    azimuth = rng.uniform(0.0, 2.0 * math.pi, n)
    s = math.sin(math.radians(elevation_max_deg))
    sin_el = rng.uniform(-s, s, n)
    cos_el = np.sqrt(1.0 - sin_el**2)
    return np.stack([cos_el * np.cos(azimuth), cos_el * np.sin(azimuth), sin_el], axis=1)


def _normal_basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to the unit vector ``d`` and to each other."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(d, e1)


def draw_document(rng: np.random.Generator, ranges: Ranges, world: dict[str, Any],
                  sid: str) -> dict[str, Any]:
    """Draw one instance as a scenario document (the dict a scenario file parses to).

    The draws happen in a fixed order and every per-sphere array is drawn for all m spheres,
    so the stream never depends on a value drawn before it.
    """
    r = ranges
    m = int(rng.integers(r.n_obstacles[0], r.n_obstacles[1] + 1))
    line = rng.uniform(*r.line_km)
    azimuth = math.radians(rng.uniform(*r.azimuth_deg))
    z_start, z_goal = rng.uniform(*r.altitude_km, size=2)
    threat_share = rng.uniform(*r.threat_share)
    accelerating = rng.random() < r.accel_share
    u = rng.uniform(*r.crossing_frac, m)
    threat = rng.random(m) < threat_share
    offset = np.where(threat, rng.uniform(*r.threat_offset, m), rng.uniform(*r.flank_offset, m))
    around = rng.uniform(0.0, 2.0 * math.pi, m)
    speed = rng.uniform(*r.speed_mps, m)
    heading = _directions(rng, m, r.elevation_max_deg)
    accel_size = rng.uniform(*r.accel_mps2, m)
    accel_dir = _directions(rng, m, r.elevation_max_deg)

    horizontal = math.sqrt(max(line**2 - (z_goal - z_start) ** 2, 1.0))
    start = np.array(_rounded([0.0, 0.0, z_start], "km"))
    goal = np.array(_rounded([horizontal * math.cos(azimuth), horizontal * math.sin(azimuth),
                              z_goal], "km"))
    vel_mps = np.array(_rounded(speed[:, None] * heading, "mps"))
    acc_mps2 = np.array(_rounded((accel_size[:, None] * accel_dir) if accelerating
                                 else np.zeros((m, 3)), "mps2"))
    radius = float(world["radius_km"])
    cruise_kmps = float(world["cruise_speed_mps"]) * 1e-3
    d = (goal - start) / np.linalg.norm(goal - start)
    e1, e2 = _normal_basis(d)
    t_cross = u * np.linalg.norm(goal - start) / cruise_kmps
    normal = np.cos(around)[:, None] * e1 + np.sin(around)[:, None] * e2
    at_cross = start + u[:, None] * (goal - start) + (offset * radius)[:, None] * normal
    v_kmps, a_kmps2 = vel_mps * 1e-3, acc_mps2 * 1e-3
    tc = t_cross[:, None]
    center0 = at_cross - v_kmps * tc - 0.5 * a_kmps2 * tc**2  # the motion run back to t = 0
    obstacles = {"center_km": _rounded(center0, "km"), "speed": vel_mps.tolist(),
                 "accel": acc_mps2.tolist(), "radius_km": [radius] * m}
    return {"id": sid, "start_km": start.tolist(), "goal_km": goal.tolist(),
            "world": dict(world), "obstacles": obstacles}


def rejection(sc: Scenario, ranges: Ranges) -> str | None:
    """Why ``sc`` is refused, or None.

    * start: within ``R + margin`` of a sphere during ``[0, START_WINDOW_S]``;
    * goal: within ``R + margin`` of a sphere during ``[T - GOAL_WINDOW_S, GOAL_LATE T]`` (T the
      straight-line arrival; planned paths are longer, so the goal must stay clear for the span
      of plausible arrival times);
    * box: at t = 0 or at T a centre lies more than ``box_slack_km`` outside the search box in x
      (the start-goal x range) or y (the planner's y box), or the sphere does not reach into the
      z range of the box (centre more than R below its floor or above its ceiling: buried in the
      ground or floating above the airspace).
    """
    w = sc.world
    start_c, goal_c = endpoint_clearance(sc, START_WINDOW_S, GOAL_WINDOW_S, GOAL_LATE)
    if start_c <= w.margin_km:
        return "start"
    if goal_c <= w.margin_km:
        return "goal"
    lo, hi = sc.box_km()
    xs = sorted((sc.start_km[0], sc.goal_km[0]))
    slack = ranges.box_slack_km
    box_lo = np.array([xs[0] - slack, lo[0] - slack])
    box_hi = np.array([xs[1] + slack, hi[0] + slack])
    for t in (0.0, line_time_s(sc)):
        c = sc.centers_at(t)
        horizontal = np.any((c[:, :2] < box_lo) | (c[:, :2] > box_hi), axis=1)
        vertical = (c[:, 2] < lo[1] - sc.radius_km) | (c[:, 2] > hi[1] + sc.radius_km)
        if np.any(horizontal | vertical):
            return "box"
    return None


def generate(seed: int, suite: str, index: int, ranges: Ranges | None = None,
             world: dict[str, Any] | None = None) -> Candidate:
    """Candidate ``index`` of ``suite`` under ``seed``: drawn, loaded, checked and measured.

    The document goes through planner.world's loader, so the features are those of exactly
    what a file with this content loads to.
    """
    ranges = ranges or Ranges()
    sid = f"{suite}-c{index:05d}"
    doc = draw_document(candidate_rng(seed, suite, index), ranges, world or SUITE_WORLD, sid)
    try:
        sc = scenario_from_dict(doc, f"candidate {index}")
    except ConfigError:  # the loader refuses a start inside a sphere at t = 0
        return Candidate(index, doc, None, "start", None)
    reason = rejection(sc, ranges)
    return Candidate(index, doc, sc, reason, None if reason else features(sc))
