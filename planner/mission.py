"""Plan one mission waypoint by waypoint (docs/design.md section 2, "step").

At step i the drone is at ``w_i`` at time ``t_i``; the optimizer solves the per-waypoint problem,
TOPSIS picks ``w_{i+1}`` among the feasible members of the final archive, and the drone moves on.
When no member is feasible, the world's ``fallback`` strategies are tried in order (docs/design.md
section 6):

* ``wait``: hover at ``w_i`` for ``k * wait_step_s`` (k = 1 ... ``wait_max``) and solve again at
  the later time, since the obstacles move on; a hover that an obstacle would reach ends the
  waits;
* ``resolve``: solve again at the same time from a fresh stream with double the iterations, up
  to ``resolve_max`` times;

and when none finds a feasible member (or the list is just ``least_violation``, the paper's
protocol) the step takes the least-violating member seen and is marked infeasible.  Every
evaluation of every attempt is counted.  The last segment to the goal is forced; the last free
step also constrains that forced leg, so the planned polyline is checked end to end.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner import fpmath
from planner.collision import closest_approach, polyline_clearance
from planner.optimizers import minimize
from planner.problem import KM_PER_M, Evaluation, SpeedEnvelope, WaypointProblem, step_problem
from planner.topsis import topsis
from planner.world import Scenario

StepRng = Callable[[int, int], np.random.Generator]  # (step, attempt) -> generator


@dataclass(frozen=True, eq=False)
class Step:
    """One planning step: the problem at ``t_s``, its final archive and the chosen waypoint."""

    step: int  # 1-based: step k places waypoint k + 1 (the start is waypoint 1)
    t_s: float  # arrival time at the chosen waypoint
    point_km: np.ndarray  # (3,) chosen waypoint
    f: np.ndarray  # (2,) raw f1, f2 of the choice
    max_g: float
    closeness: float  # TOPSIS closeness of the choice (NaN when forced or infeasible)
    feasible: bool
    forced: bool
    archive_km: np.ndarray  # (k, 3) final archive of the chosen attempt, as waypoints
    archive_f: np.ndarray  # (k, 2) raw objectives
    archive_max_g: np.ndarray  # (k,)
    chosen: int  # row of the archive (-1 when forced)
    n_evals: int  # every attempt's evaluations (the fallbacks' included)
    solve_wall_s: float  # every attempt's wall time
    hold_s: float = 0.0  # hover at the previous waypoint before this leg (the wait fallback)
    fallback: str = "none"  # none | wait | resolve | least_violation
    attempts: int = 1  # solves made for this step
    speed_mps: float = 0.0  # planned speed along the leg to the waypoint
    fallback_evals: int = 0  # evaluations of the attempts after the first
    trace: tuple[Snapshot, ...] = ()  # the first solve's archive as it grew (step 1 only)

    @property
    def archive_feasible(self) -> np.ndarray:
        return self.archive_max_g <= 0.0


@dataclass(frozen=True, eq=False)
class Snapshot:
    """The archive of a solve after some of its iterations (an anytime trace)."""

    n_evals: int  # evaluations spent so far
    size: int  # archive members
    feasible_f: np.ndarray  # (k, 2) raw (f1, f2) of the feasible members


TRACE_POINTS = 10  # snapshots per traced solve, evenly spaced over its iterations


@dataclass(frozen=True, eq=False)
class MissionPlan:
    """A planned mission: the polyline, its schedule, every step and the planned clearance."""

    scenario: Scenario
    algorithm: str
    variant: str
    waypoints_km: np.ndarray  # (n, 3), start ... goal
    times_s: np.ndarray  # (n,) arrival at each waypoint
    holds_s: np.ndarray  # (n,) hover at each waypoint before leaving it (0 at the goal)
    steps: tuple[Step, ...]
    clearance_km: np.ndarray  # (k, m) swept clearance to radius R (no margin) per timed segment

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


def timed_polyline(waypoints_km: np.ndarray, arrivals_s: np.ndarray,
                   holds_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The schedule as points and times, a hover being a segment that stays at its waypoint.

    Waypoint i is reached at ``arrivals_s[i]`` and left at ``arrivals_s[i] + holds_s[i]``; the
    result lists each held waypoint twice (arrival, departure), so a swept clearance over it
    covers the hovers as well as the legs.
    """
    points, times = [], []
    for w, a, h in zip(waypoints_km, arrivals_s, holds_s, strict=True):
        points.append(w)
        times.append(a)
        if h > 0.0:
            points.append(w)
            times.append(a + h)
    return np.array(points), np.array(times)


def choose(f: np.ndarray, max_g: np.ndarray,
           normalization: str = "sum") -> tuple[int, float, bool]:
    """TOPSIS over the feasible rows; else the least-violating row (ties: smallest f1)."""
    feasible = np.flatnonzero(max_g <= 0.0)
    if feasible.size:
        k, closeness = topsis(f[feasible], normalization=normalization)
        return int(feasible[k]), float(closeness[k]), True
    order = np.lexsort((f[:, 0], max_g))
    return int(order[0]), float("nan"), False


@dataclass(frozen=True, eq=False)
class _Attempt:
    """One solve of a step: its archive evaluated, the choice, and what it cost."""

    ev: Evaluation
    k: int
    closeness: float
    feasible: bool
    hold_s: float
    n_evals: int
    wall_s: float
    trace: tuple[Snapshot, ...] = ()

    @property
    def max_g(self) -> float:
        return float(self.ev.max_g[self.k])


def hover_is_safe(scenario: Scenario, point_km: np.ndarray, t0_s: float, t1_s: float) -> bool:
    """No sphere (with the safety margin) reaches a drone hovering at ``point_km`` over
    ``[t0_s, t1_s]``."""
    sc = scenario
    d = closest_approach(point_km, point_km[None], t0_s, t1_s, sc.center_km, sc.velocity_kmps,
                         sc.accel_kmps2)[0]
    return bool(np.all(d >= sc.radius_km + sc.world.margin_km))


@dataclass(frozen=True, eq=False)
class _StepContext:
    """What every solve of one step shares; ``solve`` makes the next attempt."""

    scenario: Scenario
    algorithm: str
    index: int  # 0-based: the step places waypoint index + 1
    point: np.ndarray  # w_i
    heading: np.ndarray
    t_arrive: float
    pop_size: int
    variant: str
    params: dict
    step_rng: StepRng
    counter: itertools.count  # attempt numbers: 0 for the first solve, then 1, 2, ...
    envelope: SpeedEnvelope

    def solve(self, hold: float, iterations: int) -> _Attempt:
        sc, w = self.scenario, self.scenario.world
        problem = step_problem(sc, self.index, self.point, self.heading, self.t_arrive + hold,
                               self.envelope)
        attempt = next(self.counter)
        rng = self.step_rng(self.index + 1, attempt)
        trace: list[Snapshot] = []
        # the first step's first solve is the same problem in every mission of a scenario:
        # its anytime trace compares the algorithms (the `convergence` table)
        observe = _tracer(problem, trace) if self.index == 0 and attempt == 0 else None
        t0 = time.perf_counter()
        res = minimize(self.algorithm, problem, problem.lower, problem.upper,
                       pop_size=self.pop_size, iterations=iterations, rng=rng,
                       variant=self.variant, observe=observe, **self.params)
        wall = time.perf_counter() - t0
        ev = problem.evaluate(res.X)
        k, closeness, feasible = choose(ev.f, ev.max_g, w.topsis_normalization)
        return _Attempt(ev, k, closeness, feasible, hold, res.n_evals, wall, tuple(trace))


def _tracer(problem: WaypointProblem, trace: list[Snapshot]):
    """An observer that keeps TRACE_POINTS snapshots, evenly spaced over the solve's steps
    (it says which steps it wants, so a compiled solve runs on between them)."""

    def wants(t: int, steps: int) -> bool:
        return t == steps or (t * TRACE_POINTS) // steps != ((t - 1) * TRACE_POINTS) // steps

    def observe(t: int, steps: int, n_evals: int, X: np.ndarray, F: np.ndarray) -> None:
        if wants(t, steps):
            ev = problem.evaluate(X)
            trace.append(Snapshot(n_evals, len(X), ev.f[ev.feasible]))

    observe.wants = wants
    return observe


def _fallbacks(ctx: _StepContext, iterations: int
               ) -> tuple[_Attempt | None, str, list[_Attempt]]:
    """The world's fallback strategies for a step whose first solve found nothing feasible.

    Returns the feasible attempt (None when no strategy found one), the strategy that produced
    it, and every attempt made.
    """
    w = ctx.scenario.world
    made: list[_Attempt] = []
    for strategy in w.fallback:
        if strategy == "wait":
            for k in range(1, w.wait_max + 1):
                hold = k * w.wait_step_s
                if not hover_is_safe(ctx.scenario, ctx.point, ctx.t_arrive,
                                     ctx.t_arrive + hold):
                    break  # every longer hover contains this one
                made.append(ctx.solve(hold, iterations))
                if made[-1].feasible:
                    return made[-1], "wait", made
        elif strategy == "resolve":
            for _ in range(w.resolve_max):
                made.append(ctx.solve(0.0, 2 * iterations))
                if made[-1].feasible:
                    return made[-1], "resolve", made
    return None, "least_violation", made


def plan_mission(scenario: Scenario, algorithm: str, *, step_rng: StepRng,
                 pop_size: int = 50, iterations: int = 100, variant: str = "reference",
                 params: dict | None = None, envelope: SpeedEnvelope | None = None,
                 progress: Callable[[int, int], None] | None = None) -> MissionPlan:
    """Plan a mission with ``algorithm``; ``step_rng(k, attempt)`` gives step k's generators
    (attempt 0 for its first solve, 1, 2, ... for the fallbacks' re-solves).  ``envelope``
    times each leg at the speed the vehicle holds along it (default: the cruise speed)."""
    envelope = envelope or SpeedEnvelope.constant(scenario.world.cruise_speed_mps)
    n = scenario.world.n_waypoints
    points = [np.array(scenario.start_km)]
    times = [0.0]
    holds: list[float] = []
    heading = scenario.initial_heading()
    steps: list[Step] = []
    for i in range(n - 2):
        ctx = _StepContext(scenario, algorithm, i, points[-1], heading, times[-1], pop_size,
                           variant, params or {}, step_rng, itertools.count(), envelope)
        first = ctx.solve(0.0, iterations)
        made = [first]
        chosen, used = first, "none"
        if not first.feasible:
            chosen, used, more = _fallbacks(ctx, iterations)
            made += more
            if chosen is None:  # the least-violating member seen (ties: the earliest attempt)
                chosen = min(made, key=lambda a: a.max_g)
        ev, k = chosen.ev, chosen.k
        speed = float(envelope.leg_speed_kmps(ev.points_km[k] - points[-1])[0]) / KM_PER_M
        steps.append(Step(i + 1, float(ev.t_next_s[k]), ev.points_km[k], ev.f[k],
                          chosen.max_g, chosen.closeness, chosen.feasible, False, ev.points_km,
                          ev.f, ev.max_g, k, sum(a.n_evals for a in made),
                          sum(a.wall_s for a in made), chosen.hold_s, used, len(made), speed,
                          sum(a.n_evals for a in made[1:]), first.trace))
        heading = ev.points_km[k] - points[-1]
        holds.append(chosen.hold_s)
        points.append(ev.points_km[k])
        times.append(float(ev.t_next_s[k]))
        if progress:
            progress(i + 1, n - 1)
    steps.append(_forced_leg(scenario, points[-1], heading, times[-1], envelope))
    points.append(np.array(scenario.goal_km))
    times.append(steps[-1].t_s)
    holds += [0.0, 0.0]  # none at the last free waypoint (its leg is forced) nor at the goal
    waypoints, t, h = np.array(points), np.array(times), np.array(holds)
    clearance = polyline_clearance(*timed_polyline(waypoints, t, h), scenario.center_km,
                                   scenario.velocity_kmps, scenario.accel_kmps2,
                                   scenario.radius_km)
    if progress:
        progress(n - 1, n - 1)
    return MissionPlan(scenario, algorithm, variant, waypoints, t, h, tuple(steps), clearance)


def _forced_leg(scenario: Scenario, point: np.ndarray, heading: np.ndarray,
                t_depart: float, envelope: SpeedEnvelope) -> Step:
    """The last segment, from the last free waypoint to the goal (no optimizer chooses it)."""
    w = scenario.world
    leg = scenario.goal_km - point
    # sums of products in numpy, not BLAS's dot (its kernels differ by CPU in the last bit)
    length = math.sqrt(float(np.sum(leg * leg)))
    cos = (float(np.sum(leg * heading)) / (length * math.sqrt(float(np.sum(heading * heading))))
           if length > 0 else 1.0)
    speed_kmps = float(envelope.leg_speed_kmps(leg)[0])
    t_goal = t_depart + length / speed_kmps
    d = closest_approach(point, scenario.goal_km[None], t_depart, t_goal, scenario.center_km,
                         scenario.velocity_kmps, scenario.accel_kmps2)[0]
    safe = scenario.radius_km + w.margin_km
    g = float(np.max((safe**2 - d**2) / safe**2))
    f = np.array([length, fpmath.acos(min(max(cos, -1.0), 1.0))])  # the kernel's turning angle
    return Step(w.n_waypoints - 1, t_goal, np.array(scenario.goal_km), f, g, float("nan"),
                g <= 0.0, True, np.empty((0, 3)), np.empty((0, 2)), np.empty(0), -1, 0, 0.0,
                speed_mps=speed_kmps / KM_PER_M)
