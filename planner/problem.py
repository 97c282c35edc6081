"""The per-waypoint problem (Eq. 1, 2, 13-15): choose ``w_{i+1} = (x_{i+1}, y, z)`` from ``w_i``.

Optimizers search the unit box ``[0, 1]^2``; :meth:`WaypointProblem.to_physical` maps it to the
physical (y, z) box.  :meth:`WaypointProblem.evaluate` returns raw f, raw g and the penalised
objectives; calling the problem returns what an optimizer sees: the penalised objectives (Eq. 15)
and the total violation, which only the clean variants' constraint domination reads
(docs/optimizers.md section 2.5).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from planner.collision import closest_approach, paper_discriminant
from planner.kernel import MODES, evaluate_waypoints, objectives
from planner.world import Scenario

KM_PER_M = 1e-3


@dataclass(frozen=True, eq=False)
class SpeedEnvelope:
    """How fast the drone flies a leg, by how steeply it climbs (docs/design.md section 2).

    ``speed_mps[k]`` is the steady speed along a unit direction whose vertical component is
    ``sine[k]`` (ascending from -1 to 1), linear in between.  A quadrotor whose rotors cannot
    push down descends slower than it cruises, so the schedule a planner gives the flight must
    come from the vehicle; :meth:`constant` is the paper's model, every leg at the cruise speed.
    """

    sine: np.ndarray
    speed_mps: np.ndarray

    @classmethod
    def constant(cls, speed_mps: float) -> SpeedEnvelope:
        return cls(np.array([-1.0, 1.0]), np.array([speed_mps, speed_mps]))

    def leg_speed_kmps(self, delta_km: np.ndarray) -> np.ndarray:
        """Speed (km/s) along legs ``delta_km`` (n, 3); a zero-length leg gets the level
        speed."""
        delta = np.atleast_2d(delta_km)
        length = np.linalg.norm(delta, axis=1)
        sine = np.divide(delta[:, 2], length, out=np.zeros_like(length), where=length > 0)
        return np.interp(sine, self.sine, self.speed_mps) * KM_PER_M


@dataclass(frozen=True)
class Evaluation:
    """Raw and penalised values of a population, in the population's order."""

    points_km: np.ndarray  # (n, 3) candidate waypoints
    t_next_s: np.ndarray  # (n,) arrival time at the candidate
    f: np.ndarray  # (n, 2) raw f1 (km), f2 (rad)
    g: np.ndarray  # (n, c) normalised constraints, feasible iff all <= 0
    phi: np.ndarray  # (n, 2) penalised objectives, Eq. 15

    @property
    def max_g(self) -> np.ndarray:
        return self.g.max(axis=1)

    @property
    def feasible(self) -> np.ndarray:
        return self.max_g <= 0.0

    @property
    def violation(self) -> np.ndarray:
        """Total violation ``sum_j max(0, g_j)`` (n,): 0 exactly where the point is feasible."""
        return np.maximum(self.g, 0.0).sum(axis=1)


@dataclass(frozen=True, eq=False)
class WaypointProblem:
    """Step i of a mission: the drone is at ``current_km`` at ``t_s`` with ``heading``."""

    scenario: Scenario
    current_km: np.ndarray  # w_i
    heading: np.ndarray  # w_i - w_{i-1} (or the initial heading at the first step)
    x_next_km: float
    t_s: float
    check_goal_leg: bool = False  # last free step: the forced leg to the goal is constrained too
    envelope: SpeedEnvelope | None = None  # None: every leg at the world's cruise speed

    @cached_property
    def speeds(self) -> SpeedEnvelope:
        return self.envelope or SpeedEnvelope.constant(self.scenario.world.cruise_speed_mps)

    @property
    def lower(self) -> np.ndarray:
        return np.zeros(2)

    @property
    def upper(self) -> np.ndarray:
        return np.ones(2)

    def to_physical(self, U: np.ndarray) -> np.ndarray:
        """Unit-box decision variables (n, 2) to candidate waypoints (n, 3) in km.

        Points outside the unit box (NSGA-II's unclamped mutants, a [quirk]) are clamped onto
        it: the search space F of Eq. 14 is the box, and below z = 0 is the ground.
        """
        lo, hi = self.scenario.box_km()
        U = np.clip(np.atleast_2d(np.asarray(U, dtype=np.float64)), 0.0, 1.0)
        yz = lo + U * (hi - lo)
        return np.column_stack([np.full(len(U), self.x_next_km), yz])

    def to_unit(self, points_km: np.ndarray) -> np.ndarray:
        lo, hi = self.scenario.box_km()
        return (np.atleast_2d(points_km)[:, 1:] - lo) / (hi - lo)

    def _constraints(self, p0: np.ndarray, p1: np.ndarray, t0: np.ndarray | float,
                     t1: np.ndarray) -> np.ndarray:
        """Normalised g_j (swept, segment) or the printed discriminant D_j (paper), (n, m)."""
        sc, w = self.scenario, self.scenario.world
        safe = sc.radius_km + w.margin_km  # R_j + m
        if w.constraint == "paper":
            t0 = np.asarray(t0, dtype=np.float64)
            centers = sc.centers_at(t0[:, None, None]) if t0.ndim else sc.centers_at(float(t0))
            return paper_discriminant(p0, p1, centers, safe)
        d = closest_approach(p0, p1, t0, t1, sc.center_km, sc.velocity_kmps, sc.accel_kmps2,
                             frozen=w.constraint == "segment")
        return (safe**2 - d**2) / safe**2

    def evaluate(self, U: np.ndarray) -> Evaluation:
        """Raw f (Eq. 1, turning angle), normalised g and penalised phi (Eq. 15) of ``U``.

        The compiled kernel; :meth:`evaluate_numpy` computes the same in numpy, and the two
        agree to rounding (tests/test_problem.py).
        """
        U = np.ascontiguousarray(np.atleast_2d(U), dtype=np.float64)
        return Evaluation(*evaluate_waypoints(U, *self._kernel_args))

    @property
    def compiled_args(self) -> tuple:
        """The arguments of :func:`planner.kernel.objectives` that make it this problem's
        optimizer view: an optimizer then runs its whole solve compiled
        (planner.optimizers.compiled)."""
        return self._kernel_args

    @cached_property
    def _kernel_args(self) -> tuple:
        sc, w = self.scenario, self.scenario.world
        lo, hi = sc.box_km()
        # None when no sphere accelerates: the kernel's build without the quartic, whose
        # uniform loop stays as fast as before (planner.kernel._leg_constraints)
        accel = np.asarray(sc.accel_kmps2, dtype=np.float64) if np.any(sc.accel_kmps2) else None
        return (lo, hi, float(self.x_next_km), np.asarray(self.current_km, dtype=np.float64),
                np.asarray(self.heading, dtype=np.float64), float(self.t_s), sc.goal_km,
                sc.center_km, sc.velocity_kmps, accel, sc.radius_km + w.margin_km,
                self.speeds.sine, self.speeds.speed_mps * KM_PER_M, w.penalty_mu,
                MODES[w.constraint], self.check_goal_leg)

    def evaluate_numpy(self, U: np.ndarray) -> Evaluation:
        """The same as :meth:`evaluate` in plain numpy, for every mode."""
        sc, w = self.scenario, self.scenario.world
        P = self.to_physical(U)
        step = P - self.current_km
        leg1 = np.linalg.norm(step, axis=1)
        to_goal = sc.goal_km - P
        leg2 = np.linalg.norm(to_goal, axis=1)
        f1 = leg1 + leg2  # Eq. 1
        h = self.heading
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = step @ h / (leg1 * np.linalg.norm(h))
        f2 = np.arccos(np.clip(np.nan_to_num(cos, nan=1.0), -1.0, 1.0))  # turning angle
        t_next = self.t_s + leg1 / self.speeds.leg_speed_kmps(step)
        g = self._constraints(self.current_km, P, self.t_s, t_next)
        if self.check_goal_leg:
            t_goal = t_next + leg2 / self.speeds.leg_speed_kmps(to_goal)
            goal = np.broadcast_to(sc.goal_km, P.shape)
            g = np.hstack([g, self._constraints(P, goal, t_next, t_goal)])
        f = np.column_stack([f1, f2])
        penalty = w.penalty_mu * np.sum(np.maximum(0.0, g) ** 2, axis=1)  # Eq. 15
        return Evaluation(P, t_next, f, g, f + penalty[:, None])

    def __call__(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The optimizer's view of ``U``: penalised objectives phi (n, 2) and total violation
        (n,), the objective protocol of planner.optimizers.minimize.  With the kernel, only
        these two are computed (the same bits as :meth:`evaluate`'s ``phi`` and
        ``violation``): an optimizer calls this a hundred times a solve."""
        if U.ndim != 2 or U.dtype != np.float64 or not U.flags.c_contiguous:
            U = np.ascontiguousarray(np.atleast_2d(U), dtype=np.float64)
        phi, violation, finite = objectives(U, *self._kernel_args)
        # A NaN or infinite objective or constraint would reach the optimizers' compiled
        # kernels (grid indices, niche counts), which cannot handle it: fail the mission here.
        if not finite:
            bad = int(np.count_nonzero(~(np.isfinite(phi).all(axis=-1)
                                         & np.isfinite(violation))))
            raise FloatingPointError(f"{bad} of {len(phi)} candidates have a NaN or infinite "
                                     f"objective or constraint at t = {self.t_s:.6g} s")
        return phi, violation


def step_problem(scenario: Scenario, index: int, current_km: np.ndarray, heading: np.ndarray,
                 t_s: float, envelope: SpeedEnvelope | None = None) -> WaypointProblem:
    """Step ``index + 1`` of a mission (0-based ``index``): from ``w_i`` at ``t_s`` to the next
    waypoint's x, every world setting read from ``scenario.world``.

    The last free step (``index == n_waypoints - 3``) also constrains the forced leg to the
    goal, so the planned polyline is checked end to end (planner.mission).
    """
    x = scenario.waypoint_x()
    return WaypointProblem(scenario, current_km, heading, float(x[index + 1]), t_s,
                           check_goal_leg=index == scenario.world.n_waypoints - 3,
                           envelope=envelope)


def first_step_problem(scenario: Scenario,
                       envelope: SpeedEnvelope | None = None) -> WaypointProblem:
    """Step 1 of every mission of ``scenario``: from the start at t = 0 with the world's
    initial heading (a vector, or ``"goal"``: start -> goal) to x_2; the same problem a
    mission's first solve builds (tests/test_first_step_builder.py).  ``envelope``: the
    vehicle's speed along a leg (pipeline.tasks.envelope_for); None flies every leg at the
    world's cruise speed."""
    return step_problem(scenario, 0, np.array(scenario.start_km), scenario.initial_heading(),
                        0.0, envelope)
