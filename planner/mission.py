"""Plan one mission waypoint by waypoint (docs/design.md section 2, "step").

At step i the drone is at ``w_i`` at time ``t_i``; the optimizer solves the per-waypoint problem,
TOPSIS picks ``w_{i+1}`` among the feasible members of the final archive (or the least-violating
member, and the step is marked infeasible), and the drone moves on.  The last segment to the goal
is forced; the last free step also constrains that forced leg, so the planned polyline is checked
end to end.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.collision import polyline_clearance
from planner.optimizers import minimize
from planner.problem import KM_PER_M, WaypointProblem
from planner.topsis import topsis
from planner.world import Scenario


@dataclass(frozen=True, eq=False)
class Step:
    """One planning step: the problem at ``t_s``, its final archive and the chosen waypoint."""

    step: int  # 1-based: step k places waypoint k + 1 (the start is waypoint 1)
    t_s: float  # time at the chosen waypoint
    point_km: np.ndarray  # (3,) chosen waypoint
    f: np.ndarray  # (2,) raw f1, f2 of the choice
    max_g: float
    closeness: float  # TOPSIS closeness of the choice (NaN when forced or infeasible)
    feasible: bool
    forced: bool
    archive_km: np.ndarray  # (k, 3) final archive as waypoints
    archive_f: np.ndarray  # (k, 2) raw objectives
    archive_max_g: np.ndarray  # (k,)
    chosen: int  # row of the archive (-1 when forced)
    n_evals: int
    solve_wall_s: float

    @property
    def archive_feasible(self) -> np.ndarray:
        return self.archive_max_g <= 0.0


@dataclass(frozen=True, eq=False)
class MissionPlan:
    """A planned mission: the polyline, its timing, every step and the planned clearance."""

    scenario: Scenario
    algorithm: str
    variant: str
    waypoints_km: np.ndarray  # (n, 3), start ... goal
    times_s: np.ndarray  # (n,)
    steps: tuple[Step, ...]
    clearance_km: np.ndarray  # (n - 1, m) swept clearance to radius R (no margin) per segment

    @property
    def path_length_km(self) -> float:
        return float(np.linalg.norm(np.diff(self.waypoints_km, axis=0), axis=1).sum())

    @property
    def n_evals(self) -> int:
        return sum(s.n_evals for s in self.steps)

    @property
    def planning_wall_s(self) -> float:
        return sum(s.solve_wall_s for s in self.steps)

    @property
    def infeasible_steps(self) -> int:
        return sum(not s.feasible for s in self.steps)

    @property
    def planned_min_clearance_km(self) -> float:
        return float(self.clearance_km.min())

    @property
    def reached_goal(self) -> bool:
        return bool(np.allclose(self.waypoints_km[-1], self.scenario.goal_km))


def choose(f: np.ndarray, max_g: np.ndarray,
           normalization: str = "sum") -> tuple[int, float, bool]:
    """TOPSIS over the feasible rows; else the least-violating row (ties: smallest f1)."""
    feasible = np.flatnonzero(max_g <= 0.0)
    if feasible.size:
        k, closeness = topsis(f[feasible], normalization=normalization)
        return int(feasible[k]), float(closeness[k]), True
    order = np.lexsort((f[:, 0], max_g))
    return int(order[0]), float("nan"), False


def plan_mission(scenario: Scenario, algorithm: str, *,
                 step_rng: Callable[[int], np.random.Generator],
                 pop_size: int = 50, iterations: int = 100, variant: str = "reference",
                 params: dict | None = None,
                 progress: Callable[[int, int], None] | None = None) -> MissionPlan:
    """Plan a mission with ``algorithm``; ``step_rng(k)`` gives step k's own generator."""
    w = scenario.world
    xs = scenario.waypoint_x()
    n = len(xs)
    speed_kmps = w.cruise_speed_mps * KM_PER_M
    points = [np.array(scenario.start_km)]
    times = [0.0]
    heading = scenario.initial_heading()
    steps: list[Step] = []
    for i in range(n - 2):
        problem = WaypointProblem(scenario, points[-1], heading, float(xs[i + 1]), times[-1],
                                  check_goal_leg=(i == n - 3))
        t0 = time.perf_counter()
        res = minimize(algorithm, problem, problem.lower, problem.upper, pop_size=pop_size,
                       iterations=iterations, rng=step_rng(i + 1), variant=variant,
                       **(params or {}))
        solve_wall = time.perf_counter() - t0
        ev = problem.evaluate(res.X)
        k, closeness, feasible = choose(ev.f, ev.max_g, w.topsis_normalization)
        steps.append(Step(i + 1, float(ev.t_next_s[k]), ev.points_km[k], ev.f[k],
                          float(ev.max_g[k]), closeness, feasible, False, ev.points_km, ev.f,
                          ev.max_g, k, res.n_evals, solve_wall))
        heading = ev.points_km[k] - points[-1]
        points.append(ev.points_km[k])
        times.append(float(ev.t_next_s[k]))
        if progress:
            progress(i + 1, n - 1)
    # The forced last segment to the goal.
    leg = scenario.goal_km - points[-1]
    length = float(np.linalg.norm(leg))
    cos = float(leg @ heading / (length * np.linalg.norm(heading))) if length > 0 else 1.0
    points.append(np.array(scenario.goal_km))
    times.append(times[-1] + length / speed_kmps)
    waypoints = np.array(points)
    t = np.array(times)
    clearance = polyline_clearance(waypoints, t, scenario.center_km, scenario.velocity_kmps,
                                   scenario.accel_kmps2, scenario.radius_km)
    safe = scenario.radius_km + w.margin_km
    last_d = clearance[-1] + scenario.radius_km
    last_g = float(np.max((safe**2 - last_d**2) / safe**2))
    f_last = np.array([length, np.arccos(np.clip(cos, -1.0, 1.0))])
    steps.append(Step(n - 1, times[-1], waypoints[-1], f_last, last_g, float("nan"),
                      last_g <= 0.0, True, np.empty((0, 3)), np.empty((0, 2)), np.empty(0),
                      -1, 0, 0.0))
    if progress:
        progress(n - 1, n - 1)
    return MissionPlan(scenario, algorithm, variant, waypoints, t, tuple(steps), clearance)
