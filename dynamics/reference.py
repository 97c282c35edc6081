"""The position reference between waypoints (the paper leaves it open; docs/dynamics.md 4.5).

Two modes:

* ``carrot`` (default): a point moves along the planned polyline.  Its speed is limited by
  the cruise speed, by each segment's steady-flight feasibility (drag dominates this vehicle: it
  cannot descend faster than about 10-13 m/s because rotors cannot push down, and the tilt limit
  caps level speed), and at each vertex so the velocity jumps by at most ``corner_dv``.  It looks
  ahead and brakes at ``accel`` for the next limits, and it waits for a lagging drone (the leash:
  slower beyond ``leash`` m of lag, stopped at twice that).  A hold at a waypoint stops the
  carrot there for that long after it arrives (stop-and-plan).
* ``waypoint_step`` (ablation): the setpoint jumps to the next waypoint once the drone is within
  ``accept_radius``; the speed cap is the position loop's velocity clip.

The geometry and the speed limits are computed once in numpy; the per-tick updates are jitted.
Both updates write the reference position, velocity and acceleration into ``out[0:9]``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from planner import fpmath  # CPU-independent sin, cos, atan2... (libm's are per CPU)

from .jit import maybe_njit
from .params import (
    R_ACCEL,
    R_ACCEPT,
    R_CRUISE,
    R_LEASH,
    R_SCHEDULE_TAU,
    Gains,
    QuadParams,
    RefConfig,
)

# layout of the reference state vector carried by the kernel (ST_LEG: the schedule's leg)
ST_IDX, ST_S, ST_VC, ST_HOLD, ST_DONE, ST_LEG = range(6)
ST_SIZE = 6


class Prepared(NamedTuple):
    """The polyline the kernel flies: raised, without zero-length segments."""

    wp: np.ndarray  # (k, 3) m
    holds: np.ndarray  # (k,) s
    arrive: np.ndarray | None  # (k,) s, planned arrivals when a schedule was given
    keep: np.ndarray  # (k,) index of each kept point among the given waypoints


def prepare_waypoints(
    waypoints_m: np.ndarray, hold_s: np.ndarray, min_altitude_m: float,
    arrive_s: np.ndarray | None = None,
) -> Prepared:
    """Raise every waypoint to ``min_altitude_m`` and merge consecutive duplicates.

    A zero-length segment has no direction: the point that remains keeps the first arrival
    and the departure of the last duplicate (so its hold spans both).
    """
    wp = np.array(waypoints_m, dtype=np.float64, copy=True)
    wp[:, 2] = np.maximum(wp[:, 2], min_altitude_m)
    depart = None if arrive_s is None else np.asarray(arrive_s, dtype=np.float64) + hold_s
    keep = [0]
    holds = [float(hold_s[0])]
    for i in range(1, wp.shape[0]):
        step = wp[i] - wp[keep[-1]]
        if math.sqrt(float(np.sum(step * step))) > 1e-9:
            keep.append(i)
            holds.append(float(hold_s[i]))
        elif depart is None:
            holds[-1] += float(hold_s[i])
        else:
            holds[-1] = float(depart[i] - arrive_s[keep[-1]])
    arrive = None if arrive_s is None else np.ascontiguousarray(np.asarray(arrive_s)[keep],
                                                                 dtype=np.float64)
    return Prepared(np.ascontiguousarray(wp[keep]), np.asarray(holds, dtype=np.float64), arrive,
                    np.asarray(keep))


def segment_geometry(wp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lengths (n-1,) and unit directions (n-1, 3) of the polyline's segments."""
    delta = np.diff(wp, axis=0)
    length = np.linalg.norm(delta, axis=1)
    return length, np.ascontiguousarray(delta / length[:, None])


def segment_speed_limits(
    segdir: np.ndarray, quad: QuadParams, gains: Gains, ref: RefConfig
) -> np.ndarray:
    """Largest steady speed along each segment direction t, capped at the cruise speed.

    Steady flight along t at speed v needs the thrust T = m g e_z + kappa v t (drag balanced).
    With the margin ``feas_margin`` on the limits:  T_z >= tz_min m g (this caps descent),
    tilt(T) <= margin * tilt_max, |T| <= margin * thrust_frac 4 b w_max^2.
    """
    mg = quad.mass_kg * quad.g_mps2
    kap = np.asarray(quad.kappa_trans, dtype=np.float64)
    tan_b = fpmath.tan(ref.feas_margin * math.radians(gains.tilt_max_deg))
    t_max = ref.feas_margin * gains.thrust_frac * 4.0 * quad.b * (quad.omega_max_radps
                                                                  * quad.omega_max_radps)
    out = np.empty(segdir.shape[0])
    for i, t in enumerate(segdir):
        k = kap * t  # T(v) = (0, 0, mg) + v k
        v = ref.cruise_mps
        if k[2] < 0.0:  # descending: vertical thrust would fall below the floor
            v = min(v, (1.0 - ref.tz_min_frac) * mg / -k[2])
        h = math.sqrt(k[0] * k[0] + k[1] * k[1])
        den = h - tan_b * k[2]
        if den > 0.0:  # tilt
            v = min(v, tan_b * mg / den)
        a, b, c = float(np.sum(k * k)), mg * k[2], mg * mg - t_max * t_max  # (no BLAS dot)
        disc = b * b - a * c
        if c >= 0.0 or disc < 0.0:
            v = 0.0  # cannot even hover within the margin
        elif a > 0.0:
            v = min(v, (-b + math.sqrt(disc)) / a)
        out[i] = max(v, 0.0)
    return out


def vertex_speed_limits(
    segdir: np.ndarray, vseg: np.ndarray, hold: np.ndarray, ref: RefConfig
) -> np.ndarray:
    """Carrot speed allowed at each vertex (n,): the corner rule |dv| <= corner_dv, i.e.
    v <= corner_dv / (2 sin(alpha/2)) for a turn of alpha, the neighbouring segments' limits,
    0 where the carrot holds and at the goal.  Entry 0 (the start) is unused."""
    n = segdir.shape[0] + 1
    out = np.zeros(n)
    for j in range(1, n - 1):
        c = min(max(float(np.sum(segdir[j - 1] * segdir[j])), -1.0), 1.0)
        half = fpmath.sin(0.5 * fpmath.acos(c))
        v = ref.cruise_mps if half <= 1e-12 else min(ref.cruise_mps, ref.corner_dv_mps / (2 * half))
        out[j] = 0.0 if hold[j] > 0.0 else min(v, vseg[j - 1], vseg[j])
    return out


@maybe_njit(inline="always")
def schedule_speed(t, st, cum, seglen, vvert, arrive, depart, R, dt):
    """The carrot speed that steers it to the planned position at ``t + dt`` (schedule mode);
    the carrot is at arc length ``st[ST_S]`` of segment ``st[ST_IDX]``.

    The plan has the drone at ``cum[j]`` from ``arrive[j]`` to ``depart[j]`` and moving
    uniformly along segment j from ``depart[j]`` to ``arrive[j + 1]``, at constant speed: it
    never slows down.  The carrot must slow to ``vvert`` at the next vertex, which costs
    ``(v - v_vert)^2 / (2 a v)`` seconds; it earns them back beforehand by aiming ahead of the
    plan, by that much at the vertex and proportionally less before, so it reaches each
    waypoint at its planned time as far as the speed limits allow.  The gap to the aim point
    is closed with the time constant ``schedule_tau_s``; when behind, at least a crawl, so a
    resting point is reached in finite time; once the schedule has ended, no limit but the
    carrot's own.
    """
    n = arrive.shape[0]
    i = int(st[ST_IDX])
    s = st[ST_S]
    tau = t + dt
    if tau >= arrive[n - 1]:
        return math.inf  # the schedule is over: finish as fast as the limits allow
    planned = cum[n - 1]
    v_plan = 0.0
    # the planned leg: the first j with tau before its end; tau only grows, so the search
    # starts at the last call's leg
    for j in range(int(st[ST_LEG]), n - 1):
        st[ST_LEG] = j
        if tau < depart[j]:
            planned = cum[j]
            break
        if tau < arrive[j + 1]:
            span = arrive[j + 1] - depart[j]
            planned = cum[j] + seglen[j] * (tau - depart[j]) / span
            v_plan = seglen[j] / span
            break
    if v_plan > vvert[i + 1]:  # the time the slow-down at the next vertex will cost
        lead = (v_plan - vvert[i + 1]) ** 2 / (2.0 * R[R_ACCEL] * v_plan)
        planned += v_plan * lead * min(s / seglen[i], 1.0)
    gap = planned - (cum[i] + s)
    v = v_plan + gap / R[R_SCHEDULE_TAU]
    if gap > 0.0:  # a crawl at least: a proportional approach would never arrive
        v = max(v, 0.5)
    return max(v, 0.0)


@maybe_njit(inline="always")
def carrot_update(st, wp, seglen, segdir, vseg, vvert, hold, R, px, py, pz, dt, out,
                  v_target):
    """Advance the carrot by one reference tick ``dt`` at up to ``v_target`` (inf in carrot
    mode, the schedule's speed in schedule mode); returns True once it rests at the goal."""
    n = wp.shape[0]
    i = int(st[ST_IDX])
    s = st[ST_S]
    vc = st[ST_VC]
    acc = 0.0
    amax = R[R_ACCEL]
    if st[ST_DONE] > 0.5:
        vc = 0.0
    elif st[ST_HOLD] > 0.0:
        st[ST_HOLD] = max(st[ST_HOLD] - dt, 0.0)
        vc = 0.0
    else:
        vmax = vseg[i]
        # braking look-ahead: the speed from which the vertex limits ahead are reachable at amax
        reach = R[R_CRUISE] * R[R_CRUISE] / (2.0 * amax)
        dist = seglen[i] - s
        j = i + 1
        while j < n:
            rad = vvert[j] * vvert[j] + 2.0 * amax * max(dist, 0.0)
            # the root only if it may be below vmax: a square 1e-9 above vmax^2 has a root
            # above vmax whatever the rounding
            if rad < vmax * vmax * (1.0 + 1e-9):
                cand = math.sqrt(rad)
                if cand < vmax:
                    vmax = cand
            if j == n - 1 or dist > reach:
                break
            dist += seglen[j]
            j += 1
        # leash: the carrot waits for a drone that lags behind
        cx = wp[i, 0] + s * segdir[i, 0]
        cy = wp[i, 1] + s * segdir[i, 1]
        cz = wp[i, 2] + s * segdir[i, 2]
        lag = math.sqrt((cx - px) ** 2 + (cy - py) ** 2 + (cz - pz) ** 2)
        leash = R[R_LEASH]
        if lag > leash:
            vmax = min(vmax, max(0.0, (2.0 * leash - lag) / leash) * vseg[i])
        vmax = min(vmax, v_target)
        vnew = max(min(vc + amax * dt, vmax), 0.0)
        # along-track acceleration for the feed-forward; a leash cut can be abrupt, the
        # feed-forward need not follow it
        acc = min(max((vnew - vc) / dt, -amax), amax)
        vc = vnew
        s += vc * dt
        while s >= seglen[i]:
            if i == n - 2:  # at the goal
                s = seglen[i]
                vc = 0.0
                acc = 0.0
                st[ST_DONE] = 1.0
                break
            if hold[i + 1] > 0.0:  # stop exactly at the waypoint and wait there
                i += 1
                s = 0.0
                vc = 0.0
                acc = 0.0
                st[ST_HOLD] = hold[i]
                break
            s -= seglen[i]
            i += 1
    st[ST_IDX] = i
    st[ST_S] = s
    st[ST_VC] = vc
    for k in range(3):
        out[k] = wp[i, k] + s * segdir[i, k]
        out[3 + k] = vc * segdir[i, k]
        out[6 + k] = acc * segdir[i, k]
    return st[ST_DONE] > 0.5


@maybe_njit(inline="always")
def waypoint_step_update(st, wp, hold, R, px, py, pz, dt, out):
    """Setpoint = current target waypoint; next one within the acceptance radius (after the
    target's hold).  Returns True once the target is the goal."""
    n = wp.shape[0]
    k = int(st[ST_IDX])
    if st[ST_HOLD] > 0.0:
        st[ST_HOLD] -= dt
        if st[ST_HOLD] <= 0.0:
            st[ST_HOLD] = 0.0
            k += 1
    elif k < n - 1:
        d = math.sqrt((wp[k, 0] - px) ** 2 + (wp[k, 1] - py) ** 2 + (wp[k, 2] - pz) ** 2)
        if d < R[R_ACCEPT]:
            if hold[k] > 0.0:
                st[ST_HOLD] = hold[k]
            else:
                k += 1
    st[ST_IDX] = k
    done = k == n - 1
    st[ST_DONE] = 1.0 if done else 0.0
    for j in range(3):
        out[j] = wp[k, j]
        out[3 + j] = 0.0
        out[6 + j] = 0.0
    return done
