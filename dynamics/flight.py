"""``fly``: the checked entry point that flies a planned path and verifies it against obstacles."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .params import Gains, QuadParams, RefConfig, SimConfig
from .reference import prepare_waypoints
from .sim import N_OBST_COLS, simulate

_DEFAULTS: dict[str, Any] = {
    "cruise_speed_mps": 20.0,
    "tilt_max_deg": 70.0,
    "omega_max_radps": 600.0,
    "paper_literal": False,
    "reference": "carrot",
    "dt_s": 0.005,
    "t_max_s": None,
    "hold_s": 0.0,
    "kinematics": "zyx",
    "log_hz": 10.0,
    "min_altitude_m": 5.0,
    "quad": None,
    "gains": None,
}


@dataclass(frozen=True, eq=False)
class FlightResult:
    """What ``fly`` returns.

    ``log``: 1-D arrays at 10 Hz (t_s = 0 at the mission start), positions in metres in the frame
    of ``waypoints_km * 1000``; the last row is the final state even when it falls between two
    10 Hz rows; ``saturated`` is True if the mixer saturated at any step since the previous row.
    ``metrics``: floats, ints and the status string.  ``waypoints_m`` is the polyline
    actually flown (raised to the minimum altitude), ``clearance_km`` the minimum clearance per
    obstacle, ``options`` the resolved options.
    """

    log: dict[str, np.ndarray]
    metrics: dict[str, float | int | str]
    waypoints_m: np.ndarray
    clearance_km: np.ndarray
    options: dict[str, Any] = field(default_factory=dict)


def _positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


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


def _holds(hold_s: Any, n: int) -> np.ndarray:
    h = np.atleast_1d(np.asarray(hold_s, dtype=np.float64))
    if h.size == 1:
        h = np.full(n, float(h[0]))
    elif h.shape == (n - 1,):
        h = np.append(h, 0.0)
    elif h.shape != (n,):
        raise ValueError(f"hold_s must be a scalar or have {n - 1} or {n} values, got {h.shape}")
    if not np.all(np.isfinite(h)) or np.any(h < 0.0):
        raise ValueError("hold_s must be finite and >= 0")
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


def resolve_options(n_waypoints: int, path_m: float, options: dict[str, Any]) -> dict[str, Any]:
    """Validate the options of ``fly`` and fill in the defaults."""
    unknown = set(options) - set(_DEFAULTS)
    if unknown:
        raise TypeError(f"fly() got unexpected keyword argument(s): {', '.join(sorted(unknown))}")
    o = {**_DEFAULTS, **options}
    o["cruise_speed_mps"] = _positive("cruise_speed_mps", o["cruise_speed_mps"])
    tilt = _positive("tilt_max_deg", o["tilt_max_deg"])
    if tilt >= 90.0:
        raise ValueError(f"tilt_max_deg must be below 90, got {tilt}")
    o["tilt_max_deg"] = tilt
    o["omega_max_radps"] = _positive("omega_max_radps", o["omega_max_radps"])
    o["dt_s"] = _positive("dt_s", o["dt_s"])
    if o["dt_s"] > 0.05:
        raise ValueError(f"dt_s must be at most 0.05 s (the attitude loop runs at 1/dt), "
                         f"got {o['dt_s']}")
    o["log_hz"] = _positive("log_hz", o["log_hz"])
    if not isinstance(o["paper_literal"], bool | np.bool_):
        raise ValueError(f"paper_literal must be True or False, got {o['paper_literal']!r}")
    if o["reference"] not in ("carrot", "waypoint_step"):
        raise ValueError(f"reference must be 'carrot' or 'waypoint_step', got {o['reference']!r}")
    if o["kinematics"] not in ("zyx", "small_angle"):
        raise ValueError(f"kinematics must be 'zyx' or 'small_angle', got {o['kinematics']!r}")
    alt = float(o["min_altitude_m"])
    if not (math.isfinite(alt) and alt >= 0.0):
        raise ValueError(f"min_altitude_m must be >= 0, got {o['min_altitude_m']!r}")
    o["min_altitude_m"] = alt
    o["hold_s"] = _holds(o["hold_s"], n_waypoints)
    if o["t_max_s"] is None:
        # generous: three times the nominal time, slow descents and holds included
        o["t_max_s"] = 3.0 * path_m / o["cruise_speed_mps"] + 120.0 + float(o["hold_s"].sum())
    else:
        o["t_max_s"] = _positive("t_max_s", o["t_max_s"])
    for name, cls in (("quad", QuadParams), ("gains", Gains)):
        if o[name] is not None and not isinstance(o[name], cls):
            raise ValueError(f"{name} must be a {cls.__name__}, got {type(o[name]).__name__}")
    return o


def _configs(o: dict[str, Any], given: set[str]) -> tuple[QuadParams, Gains, RefConfig, SimConfig]:
    quad = o["quad"] or QuadParams()
    gains = o["gains"] or Gains()
    # named options win over a passed dataclass only where the caller named them (or no
    # dataclass was passed)
    if o["quad"] is None or "omega_max_radps" in given:
        quad = replace(quad, omega_max_radps=o["omega_max_radps"])
    if o["quad"] is None or "kinematics" in given:
        quad = replace(quad, kinematics=o["kinematics"])
    if o["gains"] is None or "tilt_max_deg" in given:
        gains = replace(gains, tilt_max_deg=o["tilt_max_deg"])
    if o["paper_literal"]:
        gains = replace(gains, feedforward=False, rate_limited=False)
    # thrust the reference may plan with: hover must fit inside the margins
    ref = RefConfig(mode=o["reference"], cruise_mps=o["cruise_speed_mps"],
                    min_altitude_m=o["min_altitude_m"])
    usable = ref.feas_margin * gains.thrust_frac * 4.0 * quad.b * quad.omega_max_radps**2
    if usable <= quad.mass_kg * quad.g_mps2:
        need = quad.hover_omega_radps / math.sqrt(ref.feas_margin * gains.thrust_frac)
        raise ValueError(f"omega_max_radps={quad.omega_max_radps} is too low to fly "
                         f"(hover within the thrust margins needs more than {need:.1f})")
    sim = SimConfig(dt_s=o["dt_s"], log_hz=o["log_hz"], t_max_s=o["t_max_s"])
    return quad, gains, ref, sim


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
      reference="carrot" | "waypoint_step", dt_s=0.005, t_max_s=None (3 x nominal + 120 s +
      holds), hold_s=0 (delay at each waypoint but the goal: scalar, n-1 or n values),
      kinematics="zyx" | "small_angle", log_hz=10, min_altitude_m=5,
      quad=QuadParams, gains=Gains (advanced: base configurations; named options override).

    ``obstacles``: dict with ``center_km`` (m, 3), ``velocity_kmps`` (m, 3), ``accel_kmps2``
    (m, 3) and ``radius_km`` (m,); centre at t s is c0 + v t + a t^2 / 2.  The clearance
    (distance to the centre minus the radius, negative inside) is evaluated at every RK4 step:
    ``flown_min_clearance_km`` (minimum over obstacles and time) and ``collisions_flown`` (how
    many distinct spheres the drone entered).  Without obstacles they are NaN and 0.

    A flight that diverges or times out returns its status and the partial log.
    """
    wp_km = _waypoints(waypoints_km)
    wp_m = wp_km * 1000.0
    o = resolve_options(wp_m.shape[0], float(np.linalg.norm(np.diff(wp_m, axis=0), axis=1).sum()),
                        options)
    quad, gains, ref, sim = _configs(o, set(options))
    flown, _ = prepare_waypoints(wp_m, o["hold_s"], ref.min_altitude_m)  # what the kernel flies
    if flown.shape[0] < 2:
        raise ValueError(f"waypoints_km describes a zero-length path once raised to "
                         f"min_altitude_m={ref.min_altitude_m}")
    obst = _obstacles(obstacles)
    log, metrics, clear_m = simulate(wp_m, hold_s=o["hold_s"], obstacles_m=obst, quad=quad,
                                     gains=gains, ref=ref, sim=sim)
    clear_km = clear_m / 1000.0
    if obst is None or clear_km.size == 0:
        metrics["flown_min_clearance_km"] = math.nan
        metrics["collisions_flown"] = 0
    else:
        metrics["flown_min_clearance_km"] = float(clear_km.min())
        metrics["collisions_flown"] = int(np.count_nonzero(clear_km < 0.0))
    metrics["hold_total_s"] = float(o["hold_s"].sum())
    # how far the ground rule moved the plan (large values flag a plan below the ground)
    raise_m = np.maximum(ref.min_altitude_m - wp_m[:, 2], 0.0)
    metrics["waypoints_raised"] = int(np.count_nonzero(raise_m > 0.0))
    metrics["max_raise_m"] = float(raise_m.max())
    resolved = {k: v for k, v in o.items() if k not in ("quad", "gains")}
    resolved["hold_s"] = o["hold_s"].tolist()
    return FlightResult(log=log, metrics=metrics, waypoints_m=flown, clearance_km=clear_km,
                        options=resolved)
