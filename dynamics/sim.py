"""The fixed-step simulation: one jitted loop over integration steps (docs/dynamics.md 4.3).

Per step of ``dt`` (default 10 ms): every ``pos_decimation`` steps the reference and the
position loop run (100 Hz), every step the attitude loop and the mixer (100 Hz at the default
step), then the flight metrics are accumulated at the current state (tracking error and
cross-track distance where the reference is set, clearance to every moving obstacle, energy,
...), a log row is written every ``log_decimation`` steps (2 Hz by default), the termination
tests run, and the integrator (default the explicit midpoint rule, ``SimConfig.integrator``)
advances the state with the rotor speeds held.

The kernel takes only float64 arrays and returns ints; ``simulate`` wraps it for Python.
Distances are metres inside; obstacles come in metres too (``fly`` converts from km).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from planner import fpmath  # CPU-independent sin, cos, atan2... (libm's are per CPU)

from .control import (
    FF_NONE,
    FF_REFERENCE,
    FF_SETPOINT,
    attitude_loop,
    desired_attitude_sc,
    position_loop,
    thrust_vector,
)
from .jit import cycle_counter, maybe_njit
from .mixer import omega_from_forces
from .model import N_STATE, attitude_trig, integrate
from .params import (
    G_FF,
    G_VCLIP_CARROT,
    G_VCLIP_STEP,
    MODE_CARROT,
    MODE_SCHEDULE,
    Q_B,
    Q_D,
    Q_G,
    Q_M,
    R_CRUISE,
    R_DIVERGE,
    R_DONE_POS,
    R_DONE_VEL,
    R_MODE,
    S_DT,
    S_INTEGRATOR,
    S_LOG_DECIM,
    S_MAX_STEPS,
    S_POS_DECIM,
    Gains,
    QuadParams,
    RefConfig,
    SimConfig,
)
from .reference import (
    ST_HOLD,
    ST_IDX,
    ST_SIZE,
    carrot_update,
    prepare_waypoints,
    schedule_speed,
    segment_geometry,
    segment_speed_limits,
    vertex_speed_limits,
    waypoint_step_update,
)

# log columns, in the order of the kernel's log buffer
LOG_COLUMNS = (
    "t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps",
    "phi_rad", "theta_rad", "psi_rad", "p_radps", "q_radps", "r_radps",
    "x_ref_m", "y_ref_m", "z_ref_m", "w1_radps", "w2_radps", "w3_radps", "w4_radps", "saturated",
)  # fmt: skip
N_LOG = len(LOG_COLUMNS)

# kernel accumulators
(M_T, M_SAMPLES, M_SSE_X, M_SSE_Y, M_SSE_Z, M_MAX_X, M_MAX_Y, M_MAX_Z, M_SSE_XT, M_MAX_XT,
 M_ENERGY, M_PATH, M_TILT, M_WPEAK, M_SAT_STEPS, M_STEPS, M_MIN_Z,
 M_INT_W2) = range(18)  # fmt: skip
N_MET = 18
NOT_PASSED = -1.0  # passage time of a waypoint the drone has not reached

STATUS_RUNNING, STATUS_DONE, STATUS_TIMEOUT, STATUS_DIVERGED = 0, 1, 2, 3
STATUS_NAMES = {STATUS_DONE: "done", STATUS_TIMEOUT: "timeout", STATUS_DIVERGED: "diverged"}

# obstacle rows: centre (3), velocity (3), acceleration (3), radius, all in metres and seconds
N_OBST_COLS = 10

# phases of a step that the profiling build of the kernel times (profile_flight)
PROFILE_PHASES = ("dynamics", "controller", "reference", "metrics", "logging")
PR_DYNAMICS, PR_CONTROLLER, PR_REFERENCE, PR_METRICS, PR_LOGGING = range(5)


def _source_fingerprint() -> int:
    """Hash of every dynamics source file.

    numba's on-disk cache is keyed by the kernel's own file only, so an edit to model.py or
    control.py (or to planner/fpmath.py, whose functions the kernel calls) would otherwise
    reload a stale compiled kernel.  The index key does include the
    values a function closes over, so the kernel is built in a closure that captures this hash.
    """
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")) + [Path(fpmath.__file__)]:
        h.update(path.read_bytes())
    return int.from_bytes(h.digest()[:7], "little")


@maybe_njit(inline="always")
def _segment_distance2(wp, segdir, seglen, i, x, y, z):
    """Squared distance from (x, y, z) to segment i of the polyline."""
    dx, dy, dz = x - wp[i, 0], y - wp[i, 1], z - wp[i, 2]
    s = dx * segdir[i, 0] + dy * segdir[i, 1] + dz * segdir[i, 2]
    s = min(max(s, 0.0), seglen[i])
    ex, ey, ez = dx - s * segdir[i, 0], dy - s * segdir[i, 1], dz - s * segdir[i, 2]
    return ex * ex + ey * ey + ez * ez


# the cross-track distance's anchor: how far the drone may move from it before the bounds
# measured there are measured again
ANCHOR_M = 10.0


@maybe_njit(inline="always")
def polyline_distance(wp, seglen, segdir, mid, half, first, x, y, z, anchor, lb):
    """Distance from (x, y, z) to the polyline (the cross-track error).

    Segment ``first`` (the carrot's, usually the nearest) is measured first; another is
    measured only if the ball around it (centre ``mid``, radius ``half``, half its length)
    reaches closer than the best so far.  The factor 1 + 1e-9 covers the rounding of that
    test, so a segment it skips is farther than the best in exact arithmetic and in floating
    point: the minimum is the one of measuring every segment.

    Most balls are far: ``lb[i]`` is the distance from the point ``anchor[0:3]`` to ball i,
    measured when the anchor was set, so the segment is at least ``lb[i] - |p - anchor|``
    from p (triangle inequality; ``moved``, an upper bound of |p - anchor|, stands for it):
    one subtraction per segment instead of the ball test, and
    none while even the nearest of them, ``anchor[3]`` (of the segments but ``anchor[4]``, the
    first one when the anchor was set), is farther than the best.  A segment is skipped by
    this bound only if it exceeds the best so far by 1e-9 of it plus 1e-6 m, far more than the
    rounding of the bound (about 1e-15 of the coordinates), so this too skips only segments
    the ball test would skip and the result is the same.  The caller keeps ``anchor`` (5) and
    ``lb`` (n - 1) between calls; both are set again here once p is more than ANCHOR_M from
    the anchor or ``first`` changes (set the anchor to inf before the first call).
    """
    # |dx| + |dy| + |dz| >= |p - anchor|: a bound the tests below may use as well as the
    # distance itself (they only skip less), without a square root
    moved = abs(x - anchor[0]) + abs(y - anchor[1]) + abs(z - anchor[2])
    if not moved <= ANCHOR_M or first != anchor[4]:
        anchor[0], anchor[1], anchor[2], anchor[4] = x, y, z, first
        moved = 0.0
        nearest = math.inf
        for i in range(seglen.shape[0]):
            mx, my, mz = x - mid[i, 0], y - mid[i, 1], z - mid[i, 2]
            lb[i] = math.sqrt(mx * mx + my * my + mz * mz) - half[i]
            if i != first:
                nearest = min(nearest, lb[i])
        anchor[3] = nearest
    best = math.inf
    d2 = _segment_distance2(wp, segdir, seglen, first, x, y, z)
    if d2 < best:
        best = d2
    reach = math.sqrt(best)
    if anchor[3] - moved > reach * (1.0 + 1e-9) + 1e-6:
        return reach  # every other segment is farther
    for i in range(seglen.shape[0]):
        if i == first:
            continue
        if lb[i] - moved > reach * (1.0 + 1e-9) + 1e-6:
            continue
        mx, my, mz = x - mid[i, 0], y - mid[i, 1], z - mid[i, 2]
        r = reach + half[i]
        if mx * mx + my * my + mz * mz > r * r * (1.0 + 1e-9):
            continue
        d2 = _segment_distance2(wp, segdir, seglen, i, x, y, z)
        if d2 < best:
            best = d2
            reach = math.sqrt(best)
    return math.sqrt(best)


@maybe_njit(inline="always")
def _lap(prof, phase, start):
    """Profiling build: charge the cycles since ``start`` to ``phase``; returns the time."""
    now = cycle_counter()
    prof[0, phase] += now - start
    prof[1, phase] += 1.0
    return now


def _make_kernel(fingerprint: int, profile: bool = False):
    """The simulation kernel; ``profile=True`` builds the same source with the cycle counter
    read between its phases, accumulated into ``prof`` (cycles, laps) by PROFILE_PHASES.  The
    normal build has no counter: ``profile`` is a constant and its branches compile away.

    The kernel is compiled without numba's reference counting (``_nrt=False``): with it, every
    array handed to a helper costs an atomic increment and decrement of its count, which was a
    third of the flight's time.  Such a function cannot allocate, so its working arrays come
    from :func:`_kernel_scratch`; the helpers it calls every step are ``inline="always"``, so
    they are compiled into it, without counting too (none of them allocates).
    """

    @maybe_njit(_nrt=False)
    def kernel(wp, seglen, segdir, vseg, vvert, hold, arrive, obst, P, G, R, S, X, log, met,
               clear, passed, small, work, per_wp, mid, ob_skip, prof):
        """Fly until done, timeout or divergence; returns (log rows written, status).

        ``arrive`` holds the planned arrival at each waypoint (departure = arrival + hold);
        ``passed`` receives the time the drone passed each waypoint: it crossed the plane
        through the waypoint normal to the leg that ends there, or came within the done
        radius of it.  ``obst`` holds the obstacles by column (N_OBST_COLS, m).  ``small``,
        ``work``, ``per_wp``, ``mid`` and ``ob_skip`` are the working arrays of
        :func:`_kernel_scratch`, overwritten.
        """
        n = wp.shape[0]
        n_obst = obst.shape[1]
        dt = S[S_DT]
        npos = int(S[S_POS_DECIM])
        nlog = int(S[S_LOG_DECIM])
        kmax = int(S[S_MAX_STEPS])
        scheme = int(S[S_INTEGRATOR])
        mode = int(R[R_MODE])
        scheduled = mode == MODE_SCHEDULE
        carrot = mode == MODE_CARROT or scheduled
        m, g = P[Q_M], P[Q_G]
        vclip = R[R_CRUISE] * (G[G_VCLIP_CARROT] if carrot else G[G_VCLIP_STEP])
        ff_mode = FF_NONE
        if G[G_FF] > 0.5:
            ff_mode = FF_REFERENCE if carrot else FF_SETPOINT
        dpos = npos * dt
        diverge = R[R_DIVERGE]
        # a lag whose square is below this is below ``diverge`` (with 5e-10 of it to spare,
        # far above the roundings): the root is taken only near the limit
        diverge2_low = diverge * diverge * (1.0 - 1e-9)

        for j in range(small.shape[0]):
            small[j] = 0.0
        W = small[_SM_W:_SM_W + 4]
        ref = small[_SM_REF:_SM_REF + 9]
        st = small[_SM_ST:_SM_ST + ST_SIZE]
        integ = small[_SM_INTEG:_SM_INTEG + 3]
        aint = small[_SM_AINT:_SM_AINT + 3]
        anchor = small[_SM_ANCHOR:_SM_ANCHOR + 5]  # polyline_distance's
        for j in range(3):
            anchor[j] = math.inf
        w_hover = math.sqrt(m * g / (4.0 * P[Q_B]))
        for j in range(4):
            W[j] = w_hover
        for j in range(3):
            ref[j] = wp[0, j]
        depart, cum, half, timer, lb = per_wp[0], per_wp[1], per_wp[2], per_wp[3], per_wp[4]
        cum[0] = 0.0
        for j in range(n):
            depart[j] = arrive[j] + hold[j]
        # each segment's midpoint (mid) and half length (cross-track)
        for j in range(n - 1):
            cum[j + 1] = cum[j] + seglen[j]
            half[j] = 0.5 * seglen[j]
            for c in range(3):
                mid[j, c] = wp[j, c] + half[j] * segdir[j, c]
        # the schedule holds the carrot by time; the carrot mode by each hold's duration
        for j in range(n):
            timer[j] = 0.0 if scheduled else hold[j]
        if carrot:
            st[ST_HOLD] = timer[0]
        for j in range(n):
            passed[j] = NOT_PASSED
        passed[0] = 0.0
        next_wp = 1
        # the clearance's skip test (see the clearance below): per obstacle the bound K on
        # odo + |v| t + |a| t^2/2 below which it cannot reach its minimum so far, and |v|, |a|
        odo = 0.0  # an upper bound on the path flown: the sum of each step's |dx|+|dy|+|dz|
        for j in range(n_obst):
            clear[j] = math.inf
            ob_skip[0, j] = -math.inf  # measured at the first step
            ob_skip[1, j] = math.sqrt(obst[3, j] ** 2 + obst[4, j] ** 2 + obst[5, j] ** 2)
            ob_skip[2, j] = math.sqrt(obst[6, j] ** 2 + obst[7, j] ** 2 + obst[8, j] ** 2)
        for j in range(met.shape[0]):
            met[j] = 0.0
        met[M_MIN_Z] = math.inf
        tilt_cos = 1.0  # the cosine of the largest tilt so far (met[M_TILT] = acos of it)

        u1 = m * g
        ex = ey = ez = xt = 0.0  # the errors at the last reference update
        phi_d = 0.0
        theta_d = 0.0
        freeze = False
        ref_done = False
        sat_since_log = 0
        status = STATUS_RUNNING
        row = 0
        k = 0
        pos_wait = 0  # steps to the next reference and position update
        log_wait = 0  # steps to the next log row
        if fingerprint < 0:  # never true: keeps the source hash in the cache key (see above)
            status = STATUS_DIVERGED
        # |v| at the step's start: the previous step's end speed (the same expression of the
        # same state), so each step takes one square root of it, not two
        speed = math.sqrt(X[3] * X[3] + X[4] * X[4] + X[5] * X[5])
        clock = cycle_counter() if profile else 0
        while status == STATUS_RUNNING:
            t = k * dt
            finite = True
            for j in range(X.shape[0]):
                if not math.isfinite(X[j]):
                    finite = False
            if not finite:
                status = STATUS_DIVERGED
                met[M_T] = t
                break
            x, y, z = X[0], X[1], X[2]
            # sin and cos of the attitude at t, computed once: the controller needs psi's,
            # the tilt metric phi's and theta's cosines, the integrator's first stage all
            trig = attitude_trig(X)
            if profile:
                clock = _lap(prof, PR_METRICS, clock)
            # ---- outer loop and reference (100 Hz) --------------------------------------
            pos_due = pos_wait == 0  # k % npos == 0, without an integer division per step
            log_due = log_wait == 0  # k % nlog == 0
            if pos_due:
                if carrot:
                    v_target = math.inf
                    if scheduled:
                        v_target = schedule_speed(t, st, cum, seglen, vvert, arrive, depart,
                                                  R, dpos)
                    ref_done = carrot_update(st, wp, seglen, segdir, vseg, vvert, timer, R, x,
                                             y, z, dpos, ref, v_target)
                else:
                    ref_done = waypoint_step_update(st, wp, hold, R, x, y, z, dpos, ref)
                if profile:
                    clock = _lap(prof, PR_REFERENCE, clock)
                ax, ay, az, _clip = position_loop(X, ref, integ, G, P, vclip, ff_mode, freeze,
                                                  dpos)
                fx, fy, fz, u1, freeze = thrust_vector(ax, ay, az, G, P)
                phi_d, theta_d = desired_attitude_sc(fx, fy, fz, trig[4], trig[5])  # measured yaw
            # ---- inner loop and mixer (every step) ---------------------------------------
            u2, u3, u4 = attitude_loop(phi_d, theta_d, 0.0, X, aint, G, P, dt)
            sat = omega_from_forces(u1, u2, u3, u4, P, W)
            if profile:
                clock = _lap(prof, PR_CONTROLLER, clock)
            # ---- metrics at the state of time t ----------------------------------------
            if pos_due:
                # the tracking and cross-track errors are sampled where the reference is set:
                # between two updates the error would grow by the reference's age, a
                # property of the step size rather than of the flight
                ex, ey, ez = x - ref[0], y - ref[1], z - ref[2]
                met[M_SAMPLES] += 1.0
                met[M_SSE_X] += ex * ex
                met[M_SSE_Y] += ey * ey
                met[M_SSE_Z] += ez * ez
                met[M_MAX_X] = max(met[M_MAX_X], abs(ex))
                met[M_MAX_Y] = max(met[M_MAX_Y], abs(ey))
                met[M_MAX_Z] = max(met[M_MAX_Z], abs(ez))
                xt = polyline_distance(wp, seglen, segdir, mid, half,
                                       min(int(st[ST_IDX]), n - 2), x, y, z, anchor, lb)
                met[M_SSE_XT] += xt * xt
                met[M_MAX_XT] = max(met[M_MAX_XT], xt)
            met[M_MIN_Z] = min(met[M_MIN_Z], z)
            while next_wp < n:
                dx, dy, dz = x - wp[next_wp, 0], y - wp[next_wp, 1], z - wp[next_wp, 2]
                along = (dx * segdir[next_wp - 1, 0] + dy * segdir[next_wp - 1, 1]
                         + dz * segdir[next_wp - 1, 2])
                if along < 0.0 and dx * dx + dy * dy + dz * dz >= R[R_DONE_POS] ** 2:
                    break
                passed[next_wp] = t
                next_wp += 1
            ctilt = trig[1] * trig[3]  # cos(phi) cos(theta)
            ctilt_c = min(max(ctilt, -1.0), 1.0)
            # acos falls at a slope of at least 1, so a cosine above the largest tilt's by
            # 1e-9 has an angle smaller by 1e-9, millions of times libm's rounding (within an
            # ulp, 4e-16 rad): a step that cannot raise the maximum skips the acos
            if ctilt_c < tilt_cos + 1e-9:
                tilt = fpmath.acos(ctilt_c)
                if tilt > met[M_TILT]:
                    met[M_TILT] = tilt
                    tilt_cos = ctilt_c
            # clearance: the closest squared centre distance so far (the root and the
            # radius, both monotone, are applied once at the end: the same minimum).
            # Most obstacles are far from their minimum so far, and a distance cannot fall
            # faster than the drone and the obstacle move: between two steps by at most the
            # drone's |dx|+|dy|+|dz| plus |v| dt + |a| d(t^2/2).  So an obstacle measured at
            # distance d, slack = d - (its minimum (1 + 1e-9) + 1 mm) above it, is measured
            # again only once odo + |v| t + |a| t^2/2 has grown by that slack since: until then
            # its distance exceeds the minimum by far more than any rounding (about 1e-12 m of
            # the km coordinates, 1e-6 m summed over a flight) and the minimum would not move.
            h = 0.5 * t * t
            for j in range(n_obst):
                reach = odo + ob_skip[1, j] * t + ob_skip[2, j] * h
                if reach < ob_skip[0, j]:
                    continue
                cx = obst[0, j] + obst[3, j] * t + obst[6, j] * h
                cy = obst[1, j] + obst[4, j] * t + obst[7, j] * h
                cz = obst[2, j] + obst[5, j] * t + obst[8, j] * h
                d2 = (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2
                clear[j] = min(clear[j], d2)
                if clear[j] == d2:  # a new minimum: no slack, measured again next step
                    ob_skip[0, j] = reach
                else:
                    slack = math.sqrt(d2) - (math.sqrt(clear[j]) * (1.0 + 1e-9) + 1e-3)
                    ob_skip[0, j] = reach + slack
            if profile:
                clock = _lap(prof, PR_METRICS, clock)
            # ---- log (log_hz) -----------------------------------------------------------
            if sat:
                sat_since_log = 1
            if log_due:
                _log_row(log, row, t, X, ref, W, sat_since_log)
                row += 1
                sat_since_log = 0
            if profile:
                clock = _lap(prof, PR_LOGGING, clock)
            # ---- termination --------------------------------------------------------------
            lag2 = ex * ex + ey * ey + ez * ez
            dgx, dgy, dgz = x - wp[n - 1, 0], y - wp[n - 1, 1], z - wp[n - 1, 2]
            if (ref_done and math.sqrt(dgx * dgx + dgy * dgy + dgz * dgz) < R[R_DONE_POS]
                    and speed < R[R_DONE_VEL]):
                status = STATUS_DONE
            elif ctilt <= 0.0 or xt > diverge or (
                    carrot and lag2 > diverge2_low and math.sqrt(lag2) > diverge):
                status = STATUS_DIVERGED  # upside down, or far off the path
            elif k >= kmax:
                status = STATUS_TIMEOUT
            if status != STATUS_RUNNING:
                if not log_due:  # the final state is always the last row
                    _log_row(log, row, t, X, ref, W, sat_since_log)
                    row += 1
                met[M_T] = t
                break
            # ---- integrate [t, t + dt] with W held ----------------------------------------
            w3 = 0.0
            w2 = 0.0
            for j in range(4):
                w2 += W[j] * W[j]
                w3 += W[j] * W[j] * W[j]
                met[M_WPEAK] = max(met[M_WPEAK], W[j])
            met[M_ENERGY] += P[Q_D] * w3 * dt  # rotor shaft power = drag torque * omega
            met[M_INT_W2] += w2 * dt
            met[M_SAT_STEPS] += sat
            met[M_STEPS] += 1.0
            if profile:
                clock = _lap(prof, PR_METRICS, clock)
            integrate(scheme, X, W, P, dt, work, trig)
            speed1 = math.sqrt(X[3] * X[3] + X[4] * X[4] + X[5] * X[5])
            met[M_PATH] += 0.5 * (speed + speed1) * dt  # trapezoid of |v|
            speed = speed1
            odo += abs(X[0] - x) + abs(X[1] - y) + abs(X[2] - z)  # >= the step's |dx|
            k += 1
            pos_wait = npos - 1 if pos_due else pos_wait - 1
            log_wait = nlog - 1 if log_due else log_wait - 1
            if profile:
                clock = _lap(prof, PR_DYNAMICS, clock)
        for j in range(n_obst):
            clear[j] = math.sqrt(clear[j]) - obst[9, j]
        return row, status

    return kernel


@maybe_njit
def _log_row(log, row, t, X, ref, W, sat):
    """Row ``row`` of the log, which is stored by column (N_LOG, capacity)."""
    log[0, row] = t
    for j in range(12):
        log[1 + j, row] = X[j]
    for j in range(3):
        log[13 + j, row] = ref[j]
    for j in range(4):
        log[16 + j, row] = W[j]
    log[20, row] = sat


# the layout of the kernel's small working vector: rotor speeds, reference (position,
# velocity, acceleration), reference state, position and attitude integrators, the
# cross-track distance's anchor
_SM_W, _SM_REF, _SM_ST = 0, 4, 13
_SM_INTEG, _SM_AINT, _SM_ANCHOR = 13 + ST_SIZE, 16 + ST_SIZE, 19 + ST_SIZE
_SM_SIZE = 24 + ST_SIZE


def _kernel_scratch(n: int, n_obst: int) -> tuple[np.ndarray, ...]:
    """The kernel's working arrays for a polyline of ``n`` points and ``n_obst`` obstacles:
    the small vector (_SM_*), the integrator's stages (5, N_STATE), per waypoint the
    departure, cumulative length and hold timer, and per segment the half length and
    cross-track bound (5, n; a segment's rows use n - 1), the segments' midpoints (n - 1, 3),
    and per obstacle the clearance's skip bound, |v| and |a| (3, n_obst)."""
    return (np.empty(_SM_SIZE), np.empty((5, N_STATE)), np.empty((5, n)),
            np.empty((n - 1, 3)), np.empty((3, n_obst)))


_kernel = _make_kernel(_source_fingerprint())
_NO_PROFILE = np.zeros((2, len(PROFILE_PHASES)))  # the normal build never touches it
_profiled_kernel = None  # the profiling build, made on first use


def profile_flight(fly_once) -> np.ndarray:
    """Cycles spent in each of PROFILE_PHASES while ``fly_once()`` flies, by the profiling
    build of the kernel, less the counter's own cost per lap."""
    global _kernel, _profiled_kernel
    if _profiled_kernel is None:
        _profiled_kernel = _make_kernel(_source_fingerprint(), profile=True)
    profiled = _profiled_kernel
    prof = np.zeros((2, len(PROFILE_PHASES)))
    normal = _kernel
    _kernel = lambda *args: profiled(*args[:-1], prof)  # noqa: E731
    try:
        fly_once()
    finally:
        _kernel = normal
    return np.maximum(prof[0] - _lap_cost() * prof[1], 0.0)


@maybe_njit(inline="always")
def _empty_laps(n):
    prof = np.zeros((2, 1))
    clock = cycle_counter()
    for _ in range(n):
        clock = _lap(prof, 0, clock)
    return prof[0, 0] / n


def _lap_cost() -> float:
    """Cycles a lap of the profiling build costs by itself (the median of a few trials)."""
    return float(np.median([_empty_laps(100_000) for _ in range(5)]))


def _obstacle_array(obstacles_m: np.ndarray | None) -> np.ndarray:
    if obstacles_m is None:
        return np.zeros((0, N_OBST_COLS))
    a = np.ascontiguousarray(obstacles_m, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != N_OBST_COLS:
        raise ValueError(f"obstacles_m must be (m, {N_OBST_COLS}), got shape {a.shape}")
    return a


def simulate(
    waypoints_m: np.ndarray,
    *,
    hold_s: np.ndarray | float = 0.0,
    arrive_s: np.ndarray | None = None,
    obstacles_m: np.ndarray | None = None,
    quad: QuadParams | None = None,
    gains: Gains | None = None,
    ref: RefConfig | None = None,
    sim: SimConfig | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, float], np.ndarray, np.ndarray]:
    """Fly ``waypoints_m`` ((n, 3), metres, z up): (log, raw metrics, clearance, passages).

    ``hold_s`` is a delay per waypoint (scalar, or one value for each of the n waypoints; the
    goal's is ignored), served when the reference reaches that waypoint.  ``arrive_s`` is the
    planned arrival at each waypoint, which the ``schedule`` reference keeps (default: the
    nominal schedule, cruise speed along each leg plus the holds).  ``obstacles_m`` has
    rows (c0, v, a, radius) in m, m/s, m/s^2, m with t = 0 at the start.  The waypoints are
    raised to ``ref.min_altitude_m`` first.  Returns the log (arrays at ``sim.log_hz`` keyed by
    LOG_COLUMNS), the kernel's metrics in SI, the per-obstacle minimum clearance in metres and
    the time the drone passed each (merged) waypoint (``NOT_PASSED`` if it never did); the
    metric ``schedule_lag_max_s`` is the largest gap between a passage and its planned arrival
    over the waypoints between start and goal, ``goal_lag_s`` the gap at the goal.
    No validation beyond shapes: ``dynamics.fly`` is the checked entry point.
    """
    quad = quad or QuadParams()
    gains = gains or Gains()
    ref = ref or RefConfig()
    sim = sim or SimConfig()
    wp0 = np.asarray(waypoints_m, dtype=np.float64)
    holds = np.broadcast_to(np.asarray(hold_s, dtype=np.float64), (wp0.shape[0],)).copy()
    holds[-1] = 0.0
    wp, holds, arrive, _ = prepare_waypoints(wp0, holds, ref.min_altitude_m, arrive_s)
    if wp.shape[0] < 2:
        raise ValueError("waypoints: the path has zero length")
    seglen, segdir = segment_geometry(wp)
    if arrive is None:
        arrive = nominal_schedule(seglen, holds, ref.cruise_mps)
    # the schedule's carrot may run faster than cruise to regain time lost at corners
    limits = replace(ref, cruise_mps=ref.cruise_mps * ref.catch_up) if ref.mode == "schedule" \
        else ref
    vseg = segment_speed_limits(segdir, quad, gains, limits)
    vvert = vertex_speed_limits(segdir, vseg, holds, limits)
    obst = _obstacle_array(obstacles_m)
    X = np.zeros(N_STATE)
    X[0:3] = wp[0]
    S = sim.as_array()
    log = _log_buffer(sim.max_steps // sim.log_decimation + 2)
    met = np.zeros(N_MET)
    clear = np.zeros(obst.shape[0])
    passed = np.zeros(wp.shape[0])
    rows, status = _kernel(wp, seglen, segdir, vseg, vvert, holds, arrive,
                           np.ascontiguousarray(obst.T),
                           quad.as_array(), gains.as_array(), limits.as_array(), S, X, log, met,
                           clear, passed, *_kernel_scratch(wp.shape[0], obst.shape[0]),
                           _NO_PROFILE)
    logd = {name: log[j, :rows].copy() for j, name in enumerate(LOG_COLUMNS)}
    logd["saturated"] = logd["saturated"] > 0.5
    metrics = _summarise(met, int(status), wp, seglen)
    late = np.where(passed == NOT_PASSED, np.maximum(metrics["flight_time_s"] - arrive, 0.0),
                    np.abs(passed - arrive))
    # The plan flies every leg at constant speed and the drone must stop at the goal, so the
    # goal's lag includes the final braking; it is kept apart from the waypoints' lag.
    metrics["schedule_lag_max_s"] = float(late[1:-1].max()) if late.size > 2 else 0.0
    metrics["goal_lag_s"] = float(late[-1])
    return logd, metrics, clear, passed


_LOG_BUFFER = np.empty((N_LOG, 0))


def _log_buffer(rows: int) -> np.ndarray:
    """The log buffer for up to ``rows`` rows, by column: one per process, grown when a
    flight needs more, so a mission does not pay for fresh pages each time.  ``simulate``
    copies out the rows a flight wrote before it returns."""
    global _LOG_BUFFER
    if _LOG_BUFFER.shape[1] < rows:
        _LOG_BUFFER = np.zeros((N_LOG, rows))
    return _LOG_BUFFER


def nominal_schedule(seglen: np.ndarray, holds: np.ndarray, cruise_mps: float) -> np.ndarray:
    """Arrival at each waypoint at the cruise speed along every leg, holds included."""
    arrive = np.zeros(seglen.shape[0] + 1)
    for j in range(seglen.shape[0]):
        arrive[j + 1] = arrive[j] + holds[j] + seglen[j] / cruise_mps
    return arrive


def _summarise(met: np.ndarray, status: int, wp: np.ndarray, seglen: np.ndarray) -> dict:
    samples = max(float(met[M_SAMPLES]), 1.0)
    steps = max(float(met[M_STEPS]), 1.0)
    t = float(met[M_T])
    return {
        "status": STATUS_NAMES.get(status, "diverged"),
        "flight_time_s": t,
        "path_length_flown_km": float(met[M_PATH]) / 1000.0,
        "path_length_planned_km": float(seglen.sum()) / 1000.0,
        "rms_x_m": math.sqrt(met[M_SSE_X] / samples),
        "rms_y_m": math.sqrt(met[M_SSE_Y] / samples),
        "rms_z_m": math.sqrt(met[M_SSE_Z] / samples),
        "max_err_x_m": float(met[M_MAX_X]),
        "max_err_y_m": float(met[M_MAX_Y]),
        "max_err_z_m": float(met[M_MAX_Z]),
        "xtrack_rms_m": math.sqrt(met[M_SSE_XT] / samples),
        "xtrack_max_m": float(met[M_MAX_XT]),
        "energy_J": float(met[M_ENERGY]),
        "mean_power_W": float(met[M_ENERGY]) / t if t > 0 else math.nan,
        "int_omega2_rad2ps": float(met[M_INT_W2]),
        "tilt_max_deg": math.degrees(met[M_TILT]),
        "omega_peak_radps": float(met[M_WPEAK]),
        "saturated_fraction": float(met[M_SAT_STEPS]) / steps,
        "min_z_m": float(met[M_MIN_Z]),
        "n_steps": int(met[M_STEPS]),
    }
