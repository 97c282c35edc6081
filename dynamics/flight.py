"""``fly``: the checked entry point that flies a planned path and verifies it against obstacles."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from configmodel import ConfigError, Validated, like, param, values

from .params import T_MAX_CAP_S, Gains, QuadParams, RefConfig, SimConfig
from .reference import prepare_waypoints, segment_speed_limits
from .sim import N_OBST_COLS, simulate


@dataclass(frozen=True)
class FlightOptions(Validated):
    """The keyword options of :func:`fly`, declared once (their domains come from the vehicle,
    controller, reference and simulation configurations they set)."""

    cruise_speed_mps: float = like(RefConfig, "cruise_mps")
    tilt_max_deg: float = like(Gains, "tilt_max_deg")
    omega_max_radps: float = like(QuadParams, "omega_max_radps")
    paper_literal: bool = param(False, doc="the pure cascade PID of Eq. 27-31: no feed-forward, "
                                "no rate clip")
    reference: str = like(RefConfig, "mode")
    dt_s: float = like(SimConfig, "dt_s")
    integrator: str = like(SimConfig, "integrator")
    pos_period_s: float = like(SimConfig, "pos_period_s")
    t_max_s: float | None = param(None, positive=True, range=(0.0, T_MAX_CAP_S), unit="s",
                                  doc="time-out; default 3 x nominal + 120 s + holds")
    hold_s: float | tuple[float, ...] = param(
        0.0, range=(0.0, 1e6), unit="s",
        doc="delay at each waypoint but the goal: one value, or n - 1 or n values")
    schedule_s: tuple[float, ...] | None = param(
        None, range=(0.0, 1e7), unit="s",
        doc="planned arrival at each of the n waypoints, which the schedule reference keeps "
            "(default: cruise speed along every leg, holds included)")
    kinematics: str = like(QuadParams, "kinematics")
    log_hz: float = like(SimConfig, "log_hz")
    min_altitude_m: float = like(RefConfig, "min_altitude_m")
    quad: QuadParams | None = param(None, doc="base vehicle (advanced; named options win)")
    gains: Gains | None = param(None, doc="base controller (advanced; named options win)")

    def check(self) -> str | None:
        self.configs(self.t_max_s or SimConfig.t_max_s)  # every derived configuration is valid
        return None

    def configs(self, t_max_s: float, given: frozenset[str] = frozenset()
                ) -> tuple[QuadParams, Gains, RefConfig, SimConfig]:
        """The vehicle, controller, reference and simulation these options describe.

        Named options win over a passed ``quad`` or ``gains`` only where the caller named them
        (``given``), or when no dataclass was passed.
        """
        quad = self.quad or QuadParams()
        gains = self.gains or Gains()
        if self.quad is None or "omega_max_radps" in given:
            quad = replace(quad, omega_max_radps=self.omega_max_radps)
        if self.quad is None or "kinematics" in given:
            quad = replace(quad, kinematics=self.kinematics)
        if self.gains is None or "tilt_max_deg" in given:
            gains = replace(gains, tilt_max_deg=self.tilt_max_deg)
        if self.paper_literal:
            gains = replace(gains, feedforward=False, rate_limited=False)
        ref = RefConfig(mode=self.reference, cruise_mps=self.cruise_speed_mps,
                        min_altitude_m=self.min_altitude_m)
        # thrust the reference may plan with: hover must fit inside the margins
        usable = ref.feas_margin * gains.thrust_frac * 4.0 * quad.b * quad.omega_max_radps**2
        if usable <= quad.mass_kg * quad.g_mps2:
            need = quad.hover_omega_radps / math.sqrt(ref.feas_margin * gains.thrust_frac)
            raise ConfigError(f"omega_max_radps: {quad.omega_max_radps} is too low to fly "
                              f"(hover within the thrust margins needs more than {need:.1f})")
        sim = SimConfig(dt_s=self.dt_s, log_hz=self.log_hz, t_max_s=t_max_s,
                        integrator=self.integrator, pos_period_s=self.pos_period_s)
        return quad, gains, ref, sim


ENVELOPE_SINES = np.linspace(-1.0, 1.0, 81)  # vertical component of a leg's unit direction



def speed_envelope(**options: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(sine, speed_mps)``: the speed a planner should time a leg with, by how steeply its
    unit direction climbs (``sine``): the cruise speed, or ``plan_reserve`` of the fastest
    steady speed the reference allows along it (the segment limits ``fly`` flies with: tilt,
    thrust and the descent floor, with their margins), whichever is lower.

    The reserve leaves the schedule-keeping carrot room to regain the time a corner costs, so a
    schedule timed with these speeds is one the vehicle keeps.  Takes the options of
    :func:`fly`.
    """
    unknown = sorted(set(options) - {f.name for f in fields(FlightOptions)})
    if unknown:
        raise TypeError(f"speed_envelope() got unexpected keyword argument(s): "
                        f"{', '.join(unknown)}")
    quad, gains, ref, _ = FlightOptions(**options).configs(T_MAX_CAP_S, frozenset(options))
    level = np.sqrt(1.0 - ENVELOPE_SINES**2)
    dirs = np.column_stack([level, np.zeros_like(level), ENVELOPE_SINES])
    fastest = segment_speed_limits(dirs, quad, gains, replace(ref, cruise_mps=ref.cruise_mps
                                                              * ref.catch_up))
    return ENVELOPE_SINES.copy(), np.minimum(ref.cruise_mps, ref.plan_reserve * fastest)


@dataclass(frozen=True, eq=False)
class FlightResult:
    """What ``fly`` returns.

    ``log``: 1-D arrays at ``log_hz`` (default 2 Hz; t_s = 0 at the mission start), positions
    in metres in the frame of ``waypoints_km * 1000``; the last row is the final state even when
    it falls between two log rows; ``saturated`` is True if the mixer saturated at any step
    since the previous row.  ``metrics``: floats, ints and the status string.  ``waypoints_m``
    is the polyline
    actually flown (raised to the minimum altitude), ``clearance_km`` the minimum clearance per
    obstacle, ``passed_s`` the time the drone passed each given waypoint (NaN if it never did)
    and ``options`` the resolved options.
    """

    log: dict[str, np.ndarray]
    metrics: dict[str, float | int | str]
    waypoints_m: np.ndarray
    clearance_km: np.ndarray
    passed_s: np.ndarray = field(default_factory=lambda: np.empty(0))
    options: dict[str, Any] = field(default_factory=dict)


def _waypoints(waypoints_km: Any) -> np.ndarray:
    try:
        wp = np.array(waypoints_km, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("waypoints_km must be an (n, 3) array of numbers") from None
    if wp.ndim != 2 or wp.shape[1] != 3:
        raise ValueError(f"waypoints_km must have shape (n, 3), got {wp.shape}")
    if wp.shape[0] < 2:
        raise ValueError(f"waypoints_km needs at least two points, got {wp.shape[0]}")
    if not np.all(np.isfinite(wp)):
        raise ValueError("waypoints_km contains NaN or infinite values")
    if float(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum()) <= 0.0:
        raise ValueError("waypoints_km describes a zero-length path")
    return wp


def _holds(hold_s: float | tuple[float, ...], n: int) -> np.ndarray:
    """Per-waypoint holds (n,) from one value or n - 1 or n values; none at the goal."""
    h = np.atleast_1d(np.asarray(hold_s, dtype=np.float64))
    if h.size == 1:
        h = np.full(n, float(h[0]))
    elif h.shape == (n - 1,):
        h = np.append(h, 0.0)
    elif h.shape != (n,):
        raise ConfigError(f"hold_s: expected one value or {n - 1} or {n}, got {h.size}")
    h[-1] = 0.0  # nothing to wait for at the goal
    return h


def _obstacles(obstacles: Any) -> np.ndarray | None:
    """Obstacle dict in km (and km/s, km/s^2) -> (m, 10) rows in metres."""
    if obstacles is None:
        return None
    if not isinstance(obstacles, dict) or "center_km" not in obstacles:
        raise ValueError("obstacles must be a dict with at least 'center_km' and 'radius_km'")
    c = np.array(obstacles["center_km"], dtype=np.float64).reshape(-1, 3)
    m = c.shape[0]
    zeros = np.zeros((m, 3))
    try:
        v = np.broadcast_to(np.asarray(obstacles.get("velocity_kmps", zeros), float), (m, 3))
        a = np.broadcast_to(np.asarray(obstacles.get("accel_kmps2", zeros), float), (m, 3))
        r = np.broadcast_to(np.asarray(obstacles["radius_km"], float), (m,))
    except KeyError:
        raise ValueError("obstacles needs 'radius_km'") from None
    except ValueError as exc:
        raise ValueError(f"obstacles: arrays do not match {m} centres ({exc})") from None
    rows = np.concatenate([c, v, a, r[:, None]], axis=1) * 1000.0
    if not np.all(np.isfinite(rows)) or np.any(r < 0.0):
        raise ValueError("obstacles must be finite with radius_km >= 0")
    assert rows.shape[1] == N_OBST_COLS
    return np.ascontiguousarray(rows)


def fly(waypoints_km: Any, obstacles: dict[str, Any] | None = None, **options: Any) -> FlightResult:
    """Fly the planned polyline with the paper's quadrotor (Eq. 25-26) and cascade PID (27-31).

    ``waypoints_km``: (n >= 2, 3) in km, z up, as the planner gives them.  Converted to metres
    once here.  The drone starts at rest hovering at the first waypoint at t = 0 (the mission's
    start, the obstacles' time origin) and the flight is done when the reference rests at the
    goal and the drone is within 1 m of it at under 0.5 m/s.

    Ground: there is no ground-contact model.  Start and goal have z = 0 (and interior
    waypoints may sit on the z = 0 bound), so every waypoint is raised to at least
    ``min_altitude_m`` (default 5 m) before flying: the drone starts and ends hovering 5 m above
    the pads and its metre-level tracking errors never take it below the ground.  The log and
    the clearance use the true simulated position in the planner's frame; tracking errors are
    against the raised reference (``FlightResult.waypoints_m``); the metrics
    ``waypoints_raised`` and ``max_raise_m`` say how much the plan was moved (a plan below
    z = 0 shows up there, and its flown clearance is that of the raised path).

    Options (keyword only, validated; a bad value raises ValueError naming it):
      cruise_speed_mps=20, tilt_max_deg=70 (< 90), omega_max_radps=600,
      paper_literal=False (True: pure cascade PID, no feed-forward, no rate clip),
      reference="schedule" | "carrot" | "waypoint_step", dt_s=0.01, integrator="rk2" |
      "rk4" | "euler", pos_period_s=0.01, t_max_s=None (3 x nominal + 120 s +
      holds), hold_s=0 (delay at each waypoint but the goal: scalar, n-1 or n values),
      kinematics="zyx" | "small_angle", log_hz=2, min_altitude_m=5,
      quad=QuadParams, gains=Gains (advanced: base configurations; named options override).

    ``obstacles``: dict with ``center_km`` (m, 3), ``velocity_kmps`` (m, 3), ``accel_kmps2``
    (m, 3) and ``radius_km`` (m,); centre at t s is c0 + v t + a t^2 / 2.  The clearance
    (distance to the centre minus the radius, negative inside) is evaluated at every step:
    ``flown_min_clearance_km`` (minimum over obstacles and time) and ``collisions_flown`` (how
    many distinct spheres the drone entered).  Without obstacles they are NaN and 0.

    A flight that diverges or times out returns its status and the partial log.
    """
    unknown = sorted(set(options) - {f.name for f in fields(FlightOptions)})
    if unknown:  # as Python does for any unknown keyword
        raise TypeError(f"fly() got unexpected keyword argument(s): {', '.join(unknown)}")
    wp_km = _waypoints(waypoints_km)
    wp_m = wp_km * 1000.0
    opts = FlightOptions(**options)
    hold = _holds(opts.hold_s, wp_m.shape[0])
    t_max = opts.t_max_s
    if t_max is None:
        # generous: three times the nominal time, slow descents and holds included
        path_m = float(np.linalg.norm(np.diff(wp_m, axis=0), axis=1).sum())
        t_max = min(3.0 * path_m / opts.cruise_speed_mps + 120.0 + float(hold.sum()),
                    T_MAX_CAP_S)
    quad, gains, ref, sim = opts.configs(t_max, frozenset(options))
    schedule = None
    if opts.schedule_s is not None:
        schedule = np.asarray(opts.schedule_s, dtype=np.float64)
        if schedule.shape != (wp_m.shape[0],):
            raise ConfigError(f"schedule_s: expected {wp_m.shape[0]} arrival times, got "
                              f"{schedule.size}")
        if np.any(np.diff(schedule) < hold[:-1]):
            raise ConfigError("schedule_s: each arrival must follow the previous one and its "
                              "hold")
    prepared = prepare_waypoints(wp_m, hold, ref.min_altitude_m, schedule)
    flown = prepared.wp  # what the kernel flies
    if flown.shape[0] < 2:
        raise ValueError(f"waypoints_km describes a zero-length path once raised to "
                         f"min_altitude_m={ref.min_altitude_m}")
    obst = _obstacles(obstacles)
    log, metrics, clear_m, passed = simulate(wp_m, hold_s=hold, arrive_s=schedule,
                                             obstacles_m=obst, quad=quad, gains=gains, ref=ref,
                                             sim=sim)
    # each given waypoint takes the passage of the kept point it was merged into
    owner = np.searchsorted(prepared.keep, np.arange(wp_m.shape[0]), side="right") - 1
    passed_s = np.where(passed < 0.0, np.nan, passed)[owner]
    clear_km = clear_m / 1000.0
    if obst is None or clear_km.size == 0:
        metrics["flown_min_clearance_km"] = math.nan
        metrics["collisions_flown"] = 0
    else:
        metrics["flown_min_clearance_km"] = float(clear_km.min())
        metrics["collisions_flown"] = int(np.count_nonzero(clear_km < 0.0))
    metrics["hold_total_s"] = float(hold.sum())
    # how far the ground rule moved the plan (large values flag a plan below the ground)
    raise_m = np.maximum(ref.min_altitude_m - wp_m[:, 2], 0.0)
    metrics["waypoints_raised"] = int(np.count_nonzero(raise_m > 0.0))
    metrics["max_raise_m"] = float(raise_m.max())
    resolved = {**values(opts), "t_max_s": t_max, "hold_s": hold.tolist()}
    resolved.pop("quad")
    resolved.pop("gains")
    resolved["schedule_s"] = None if schedule is None else schedule.tolist()
    return FlightResult(log=log, metrics=metrics, waypoints_m=flown, clearance_km=clear_km,
                        passed_s=passed_s, options=resolved)
