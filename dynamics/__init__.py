"""Quadrotor flight of a planned path: the paper's Newton-Euler model (Eq. 25), mixer (Eq. 26)
and cascade PID (Eqs. 27-31), a reference between waypoints, a fixed-step simulation
compiled by numba (or run as plain Python from the same source), and flight verification
against moving spherical obstacles.

Entry point: ``fly(waypoints_km, obstacles=None, **options) -> FlightResult``.
"""

import planner.kernel_cache  # noqa: F401  (first: the kernel cache before any kernel)

from .flight import FlightResult, fly, speed_envelope
from .jit import JIT_ENABLED
from .params import Gains, QuadParams, RefConfig, SimConfig
from .sim import LOG_COLUMNS, simulate

__all__ = [
    "JIT_ENABLED",
    "LOG_COLUMNS",
    "FlightResult",
    "Gains",
    "QuadParams",
    "RefConfig",
    "SimConfig",
    "fly",
    "speed_envelope",
    "simulate",
]
