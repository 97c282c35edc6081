"""Configuration of the quadrotor, its controller, the reference and the simulation.

Four frozen dataclasses.  Each has ``as_array()`` giving the flat float64 vector the numba kernel
reads; the module-level ``Q_*``, ``G_*``, ``R_*`` and ``S_*`` integers are the indices into those
vectors (numba folds module globals into constants at compile time).

Units are SI throughout (m, s, rad, N).  Gains are in acceleration units (s^-2, s^-3, s^-1), so
they are independent of mass and inertia: the controller multiplies by m or I.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from configmodel import Validated, param
from planner import fpmath  # CPU-independent sin, cos, atan2... (libm's are per CPU)

# ---------------------------------------------------------------------------------------------
# QuadParams layout
(Q_M, Q_G, Q_B, Q_D, Q_L, Q_JR, Q_IX, Q_IY, Q_IZ,
 Q_K1, Q_K2, Q_K3, Q_K4, Q_K5, Q_K6, Q_WMIN, Q_WMAX, Q_SMALL_ANGLE, Q_GYRO,
 Q_K1_M, Q_K2_M, Q_K3_M) = range(22)  # fmt: skip
Q_SIZE = 22

KINEMATICS = ("zyx", "small_angle")


@dataclass(frozen=True)
class QuadParams(Validated):
    """The vehicle of the paper's Appendix A plus what the paper leaves open.

    Appendix A labels the kappas backwards: kappa_1..3 ("aerodynamic friction") multiply the
    translational velocities in Eq. 25, kappa_4..6 ("translational drag") the body rates.
    ``omega_max`` = 600 rad/s (thrust/weight 8.8) is the project's decision (docs/dynamics.md
    section 6); ``kinematics`` picks the Euler-rate relation the paper does not give.
    """

    mass_kg: float = param(0.5, positive=True, range=(0.0, 1e3), unit="kg", doc="mass m")
    g_mps2: float = param(9.81, positive=True, range=(0.0, 100.0), unit="m/s^2",
                          doc="gravitational acceleration")
    b: float = param(2.984e-5, positive=True, range=(0.0, 1.0), unit="N s^2/rad^2",
                     doc="lift coefficient")
    d: float = param(3.30e-7, range=(0.0, 1.0), unit="N m s^2/rad^2", doc="rotor drag coefficient")
    arm_m: float = param(0.50, positive=True, range=(0.0, 100.0), unit="m", doc="arm length l")
    jr_kgm2: float = param(2.8385e-5, range=(0.0, 1.0), unit="kg m^2",
                           doc="rotor inertia about z")
    ix_kgm2: float = param(0.005, positive=True, range=(0.0, 1e3), unit="kg m^2", doc="I_x")
    iy_kgm2: float = param(0.005, positive=True, range=(0.0, 1e3), unit="kg m^2", doc="I_y")
    iz_kgm2: float = param(0.010, positive=True, range=(0.0, 1e3), unit="kg m^2", doc="I_z")
    kappa_trans: tuple[float, float, float] = param(
        (0.3729, 0.3729, 0.3729), range=(0.0, 1e3), unit="N s/m",
        doc="translational drag (Appendix A's kappa_1..3)")
    kappa_rot: tuple[float, float, float] = param(
        (5.56e-4, 5.56e-4, 5.56e-4), range=(0.0, 1e3), unit="N m s/rad",
        doc="rotational drag (Appendix A's kappa_4..6)")
    omega_min_radps: float = param(0.0, range=(0.0, 1e5), unit="rad/s", doc="slowest rotor speed")
    omega_max_radps: float = param(600.0, positive=True, range=(0.0, 1e5), unit="rad/s",
                                   doc="fastest rotor speed (thrust/weight 8.8 at 600)")
    kinematics: str = param("zyx", choices=KINEMATICS,
                            doc="Euler-rate relation: zyx (full) or small_angle (eta_dot = pqr)")
    gyro: bool = param(True, doc="keep the rotor gyroscopic term J_r omega_r of Eq. 25")

    def check(self) -> str | None:
        if not self.omega_min_radps < self.omega_max_radps:
            return "omega_min_radps: must be below omega_max_radps"
        return None

    @property
    def hover_omega_radps(self) -> float:
        """Rotor speed at which four rotors carry the weight: sqrt(m g / (4 b))."""
        return math.sqrt(self.mass_kg * self.g_mps2 / (4.0 * self.b))

    def as_array(self) -> np.ndarray:
        a = np.empty(Q_SIZE)
        a[Q_M], a[Q_G], a[Q_B], a[Q_D], a[Q_L] = (
            self.mass_kg, self.g_mps2, self.b, self.d, self.arm_m)  # fmt: skip
        a[Q_JR], a[Q_IX], a[Q_IY], a[Q_IZ] = self.jr_kgm2, self.ix_kgm2, self.iy_kgm2, self.iz_kgm2
        a[Q_K1:Q_K3 + 1] = self.kappa_trans
        a[Q_K4:Q_K6 + 1] = self.kappa_rot
        a[Q_WMIN], a[Q_WMAX] = self.omega_min_radps, self.omega_max_radps
        a[Q_SMALL_ANGLE] = 1.0 if self.kinematics == "small_angle" else 0.0
        a[Q_GYRO] = 1.0 if self.gyro else 0.0
        # quotients the kernel would otherwise divide at every step (the same rounding)
        a[Q_K1_M:Q_K3_M + 1] = a[Q_K1:Q_K3 + 1] / a[Q_M]
        return a


# ---------------------------------------------------------------------------------------------
# Gains layout
(G_KP_XY, G_KI_XY, G_KD_XY, G_KP_Z, G_KI_Z, G_KD_Z, G_INT_CLAMP, G_VCLIP_CARROT, G_VCLIP_STEP,
 G_FZ_MIN, G_TILT_MAX, G_THRUST_FRAC, G_KP_ATT, G_KI_ATT, G_KD_ATT, G_KP_YAW, G_KI_YAW, G_KD_YAW,
 G_ATT_INT_CLAMP, G_RATE_MAX, G_FF, G_RATE_LIMITED,
 G_TAN_TILT_MAX, G_KP_KD_XY, G_KP_KD_Z, G_KP_KD_ATT, G_KP_KD_YAW) = range(27)  # fmt: skip
G_SIZE = 27


def _gain(default: float, unit: str, doc: str) -> float:
    # gains may be negative: a test flies an unstable controller on purpose
    return param(default, range=(-1e6, 1e6), unit=unit, doc=doc)


@dataclass(frozen=True)
class Gains(Validated):
    """Cascade PID of Eq. 27 (docs/dynamics.md section 3.2), in acceleration units.

    Position loop (100 Hz): P -> clipped velocity setpoint -> PI-D, which equals Eq. 27 while
    nothing clips.  Attitude loop (200 Hz): angle P -> rate setpoint clipped to ``rate_max`` ->
    rate P with D on the measured body rates (``rate_limited``), or the plain PD of Eq. 27.
    ``feedforward`` adds the reference acceleration and the drag of the reference velocity.
    """

    kp_xy: float = _gain(1.0, "s^-2", "position P, x and y (omega_n = 1 rad/s, zeta = 0.9)")
    ki_xy: float = _gain(0.1, "s^-3", "position I, x and y")
    kd_xy: float = _gain(1.8, "s^-1", "position D, x and y")
    kp_z: float = _gain(1.5, "s^-2", "position P, z")
    ki_z: float = _gain(0.15, "s^-3", "position I, z")
    kd_z: float = _gain(2.2, "s^-1", "position D, z")
    int_clamp_ms: float = param(50.0, range=(0.0, 1e6), unit="m s",
                                doc="bound on the integral of the position error")
    vel_clip_carrot: float = param(1.5, positive=True, range=(0.0, 100.0),
                                   doc="velocity setpoint bound, multiple of the cruise speed")
    vel_clip_step: float = param(1.0, positive=True, range=(0.0, 100.0),
                                 doc="the same in waypoint_step mode (the speed cap)")
    fz_min_frac: float = param(0.2, range=(0.0, 1.0),
                               doc="vertical thrust >= this * m g (rotors cannot pull down)")
    tilt_max_deg: float = param(70.0, positive=True, range=(0.0, 89.9), unit="deg",
                                doc="tilt limit of the thrust vector")
    thrust_frac: float = param(0.8, positive=True, range=(0.0, 1.0),
                               doc="u1 <= this * 4 b omega_max^2, headroom for the torques")
    kp_att: float = _gain(625.0, "s^-2", "roll/pitch P (omega_n = 25 rad/s)")
    ki_att: float = _gain(0.0, "s^-3", "roll/pitch I")
    kd_att: float = _gain(40.0, "s^-1", "roll/pitch D (zeta = 0.8)")
    kp_yaw: float = _gain(156.0, "s^-2", "yaw P")
    ki_yaw: float = _gain(0.0, "s^-3", "yaw I")
    kd_yaw: float = _gain(20.0, "s^-1", "yaw D")
    att_int_clamp: float = param(0.5, range=(0.0, 1e3), unit="rad s",
                                 doc="bound on the attitude error integral")
    rate_max_radps: float = param(3.0, positive=True, range=(0.0, 1e3), unit="rad/s",
                                  doc="body-rate setpoint bound (rate-limited attitude loop)")
    feedforward: bool = param(True, doc="add the reference acceleration and drag")
    rate_limited: bool = param(True, doc="attitude loop P -> clipped rate -> P (else plain PD)")

    def check(self) -> str | None:
        for name in ("kd_xy", "kd_z", "kd_att", "kd_yaw"):
            # the P->V factorisation divides by the D gain
            if getattr(self, name) == 0.0:
                return f"{name}: must be non-zero"
        return None

    @classmethod
    def paper_literal(cls, **overrides: float) -> Gains:
        """The pure cascade PID of Eqs. 27-31: no feed-forward, no rate clip on attitude."""
        return cls(**{"feedforward": False, "rate_limited": False, **overrides})

    def as_array(self) -> np.ndarray:
        a = np.empty(G_SIZE)
        a[G_KP_XY], a[G_KI_XY], a[G_KD_XY] = self.kp_xy, self.ki_xy, self.kd_xy
        a[G_KP_Z], a[G_KI_Z], a[G_KD_Z] = self.kp_z, self.ki_z, self.kd_z
        a[G_INT_CLAMP] = self.int_clamp_ms
        a[G_VCLIP_CARROT], a[G_VCLIP_STEP] = self.vel_clip_carrot, self.vel_clip_step
        a[G_FZ_MIN], a[G_TILT_MAX] = self.fz_min_frac, math.radians(self.tilt_max_deg)
        a[G_THRUST_FRAC] = self.thrust_frac
        a[G_KP_ATT], a[G_KI_ATT], a[G_KD_ATT] = self.kp_att, self.ki_att, self.kd_att
        a[G_KP_YAW], a[G_KI_YAW], a[G_KD_YAW] = self.kp_yaw, self.ki_yaw, self.kd_yaw
        a[G_ATT_INT_CLAMP], a[G_RATE_MAX] = self.att_int_clamp, self.rate_max_radps
        a[G_FF] = 1.0 if self.feedforward else 0.0
        a[G_RATE_LIMITED] = 1.0 if self.rate_limited else 0.0
        # values the kernel would otherwise compute at every step (the same rounding)
        a[G_TAN_TILT_MAX] = fpmath.tan(a[G_TILT_MAX])
        a[G_KP_KD_XY], a[G_KP_KD_Z] = self.kp_xy / self.kd_xy, self.kp_z / self.kd_z
        a[G_KP_KD_ATT], a[G_KP_KD_YAW] = self.kp_att / self.kd_att, self.kp_yaw / self.kd_yaw
        return a


# ---------------------------------------------------------------------------------------------
# RefConfig layout
(R_MODE, R_CRUISE, R_ACCEL, R_CORNER_DV, R_FEAS_MARGIN, R_TZ_MIN, R_LEASH, R_ACCEPT,
 R_DONE_POS, R_DONE_VEL, R_DIVERGE, R_CATCH_UP, R_SCHEDULE_TAU) = range(13)  # fmt: skip
R_SIZE = 13

REFERENCE_MODES = ("schedule", "carrot", "waypoint_step")
MODE_CARROT, MODE_STEP, MODE_SCHEDULE = 0, 1, 2


@dataclass(frozen=True)
class RefConfig(Validated):
    """How the planned polyline becomes a position reference (docs/dynamics.md section 4.5).

    ``carrot``: a point moving along the polyline at up to ``cruise_mps``, slowed at vertices so
    the velocity jumps by at most ``corner_dv_mps``, held to the steady-flight feasible speed of
    each segment, braking ahead at ``accel_mps2`` and waiting (the leash) for a lagging drone.
    ``schedule`` (default): the same carrot, but its speed steers it to where the planned
    schedule puts the drone at each instant (holds included), up to ``catch_up`` times the
    cruise speed, so the drone is where the planner assumed it when it timed the obstacles.
    ``waypoint_step``: the setpoint is the next waypoint, switched within ``accept_radius_m``.
    ``min_altitude_m`` raises every waypoint to at least that height (ground handling, see fly).
    """

    mode: str = param("schedule", choices=REFERENCE_MODES,
                      doc="schedule (the carrot keeps the planned times), carrot (the carrot "
                          "keeps the cruise speed) or waypoint_step")
    cruise_mps: float = param(20.0, range=(0.1, 1000.0), unit="m/s", doc="carrot cruise speed")
    accel_mps2: float = param(3.0, positive=True, range=(0.0, 100.0), unit="m/s^2",
                              doc="carrot acceleration and braking")
    corner_dv_mps: float = param(3.0, positive=True, range=(0.0, 100.0), unit="m/s",
                                 doc="largest velocity jump at a vertex")
    feas_margin: float = param(0.85, positive=True, range=(0.0, 1.0),
                               doc="fraction of tilt and thrust limits a steady segment may use")
    tz_min_frac: float = param(0.3, range=(0.0, 1.0),
                               doc="steady vertical thrust >= this * m g (caps the descent speed)")
    leash_m: float = param(10.0, positive=True, range=(0.0, 1e5), unit="m",
                           doc="carrot slows beyond this lag and stops at twice it")
    accept_radius_m: float = param(20.0, positive=True, range=(0.0, 1e5), unit="m",
                                   doc="waypoint_step: switch within this distance")
    done_pos_m: float = param(1.0, positive=True, range=(0.0, 1e4), unit="m",
                              doc="done when within this of the goal ...")
    done_vel_mps: float = param(0.5, positive=True, range=(0.0, 1e3), unit="m/s",
                                doc="... at under this speed")
    diverge_m: float = param(1000.0, positive=True, range=(0.0, 1e7), unit="m",
                             doc="lag or cross-track beyond this ends the flight as diverged")
    min_altitude_m: float = param(5.0, range=(0.0, 1e4), unit="m",
                                  doc="every waypoint is raised to at least this height")
    catch_up: float = param(1.25, range=(1.0, 2.0),
                            doc="schedule: the carrot may run this many times the cruise speed "
                                "to regain time lost at corners")
    plan_reserve: float = param(0.9, range=(0.1, 1.0),
                                doc="a planner times a leg with at most this share of the "
                                    "fastest steady speed along it (speed_envelope)")
    schedule_tau_s: float = param(2.0, range=(0.1, 100.0), unit="s",
                                  doc="schedule: a carrot behind (ahead of) the planned "
                                      "position closes the gap with this time constant")
    schedule_accel_mps2: float = param(
        4.5, positive=True, range=(0.0, 100.0), unit="m/s^2",
        doc="schedule: the carrot's acceleration and braking (accel_mps2 is the speed-keeping "
            "carrot's); at 3 m/s^2 the braking into a sharp turn after a short leg put the "
            "drone up to 2.9 s behind the plan, at 4.5 m/s^2 under 1 s")

    def as_array(self) -> np.ndarray:
        a = np.empty(R_SIZE)
        a[R_MODE] = {"carrot": MODE_CARROT, "waypoint_step": MODE_STEP,
                     "schedule": MODE_SCHEDULE}[self.mode]
        a[R_CRUISE] = self.cruise_mps
        a[R_ACCEL] = self.schedule_accel_mps2 if self.mode == "schedule" else self.accel_mps2
        a[R_CORNER_DV] = self.corner_dv_mps
        a[R_FEAS_MARGIN], a[R_TZ_MIN], a[R_LEASH] = self.feas_margin, self.tz_min_frac, self.leash_m
        a[R_ACCEPT], a[R_DONE_POS], a[R_DONE_VEL] = (
            self.accept_radius_m, self.done_pos_m, self.done_vel_mps)  # fmt: skip
        a[R_DIVERGE] = self.diverge_m
        a[R_CATCH_UP], a[R_SCHEDULE_TAU] = self.catch_up, self.schedule_tau_s
        return a


# ---------------------------------------------------------------------------------------------
# SimConfig layout
S_DT, S_POS_DECIM, S_LOG_DECIM, S_MAX_STEPS, S_INTEGRATOR = range(5)
S_SIZE = 5
INTEGRATORS = ("rk4", "rk2", "euler")  # the kernel's codes are the positions (model.py)
T_MAX_CAP_S = 36000.0  # no flight is simulated for longer than ten hours


@dataclass(frozen=True)
class SimConfig(Validated):
    """Fixed steps of ``dt_s`` by ``integrator``; attitude loop and mixer every step, position
    loop and reference every ``pos_period_s``, a log row every 1/``log_hz`` s
    (docs/dynamics.md 4.3)."""

    dt_s: float = param(0.01, range=(1e-4, 0.05), unit="s",
                        doc="integration step, and the period of the attitude loop "
                            "(docs/dynamics.md 3.5)")
    pos_period_s: float = param(0.01, range=(1e-4, 1.0), unit="s",
                                doc="period of the position loop and the reference")
    log_hz: float = param(2.0, positive=True, range=(0.0, 1000.0), unit="Hz", doc="log rate")
    t_max_s: float = param(3600.0, positive=True, range=(0.0, T_MAX_CAP_S), unit="s",
                           doc="the flight times out after this")
    integrator: str = param("rk2", choices=INTEGRATORS,
                            doc="fixed-step scheme: explicit midpoint (rk2), classic RK4 or "
                                "semi-implicit Euler (docs/dynamics.md 3.5)")

    def check(self) -> str | None:
        steps = 1.0 / (self.log_hz * self.dt_s)
        if steps < 1.0 - 1e-9 or abs(steps - round(steps)) > 1e-6:
            return f"log_hz: {self.log_hz} needs a whole number of dt_s={self.dt_s} steps per row"
        return None

    @property
    def pos_decimation(self) -> int:
        return max(1, round(self.pos_period_s / self.dt_s))

    @property
    def log_decimation(self) -> int:
        return max(1, round(1.0 / (self.log_hz * self.dt_s)))

    @property
    def max_steps(self) -> int:
        return math.ceil(self.t_max_s / self.dt_s - 1e-9)

    def as_array(self) -> np.ndarray:
        a = np.empty(S_SIZE)
        a[S_DT] = self.dt_s
        a[S_POS_DECIM] = self.pos_decimation
        a[S_LOG_DECIM] = self.log_decimation
        a[S_MAX_STEPS] = self.max_steps
        a[S_INTEGRATOR] = INTEGRATORS.index(self.integrator)
        return a
