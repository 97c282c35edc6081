"""How big a study is before it runs, and the stated bounds it must stay under.

Every field of a config has a finite domain (configmodel), but sizes derived from several fields
can still be out of reach: 10,000 runs x 25 pairs, or a population of 10,000 for 100,000
iterations, are each in range and would run for months.  :func:`study_size` estimates the
derived sizes from the resolved config and scenarios; :func:`check` compares them with
:class:`Bounds`, declared like every other configuration (``describe(Bounds)`` lists them), and
returns the one line that refuses the study.  ``run --force`` (and ``mission --force``) skips
the check; the field domains themselves cannot be skipped.

The estimates are upper bounds of what the code allocates and computes: the first solves of
every free step (fallbacks add more), the longest flight the options allow, and per mission
the flight log with the copies the run tables make of it plus the archives of every step.
"""

from __future__ import annotations

from dataclasses import dataclass

from configmodel import Validated, param, values

KM = 1000.0
LOG_BYTES = 8 + 4 + 4 + 4  # per logged value: the float64 log, its float32 table, the IPC
# stream the digest hashes, the copy that travels back from a Ray worker
FRONT_ROW_BYTES = 3 * 68  # ten columns of one archive member, in the same three copies


@dataclass(frozen=True)
class Bounds(Validated):
    """The stated bounds of a study (``--force`` runs a larger one anyway)."""

    missions: int = param(20_000, range=(1, 10**9),
                          doc="missions per study (scenarios x algorithms x runs); the paper's "
                              "has 250")
    evaluations: float = param(2e9, range=(1.0, 1e18),
                               doc="objective evaluations of the study's first solves (the "
                                   "paper's: 2.25e7, about four core-minutes with its flights)")
    mission_evaluations: float = param(2e7, range=(1.0, 1e18),
                                       doc="objective evaluations of one mission's first solves "
                                           "(the paper's: 9e4)")
    sim_steps: float = param(5e7, range=(1.0, 1e12),
                             doc="RK4 steps of a mission's longest possible flight (the "
                                 "paper's: about 1e6)")
    memory_gib: float = param(2.0, range=(0.001, 1e4), unit="GiB",
                              doc="memory of one mission: flight log, run tables and archives")


@dataclass(frozen=True)
class Size:
    missions: int
    evaluations: float
    mission_evaluations: float  # the largest over the study's missions
    sim_steps: float  # likewise
    memory_gib: float  # likewise


def _capacity(cfg, algorithm: str) -> int:
    """The most members a step's final archive can hold: the parameter its registry entry
    names as the capacity (a plugin's ``archive_size`` or ``repository_size``, if it has one),
    else the population."""
    from planner.optimizers import REGISTRY, parameters

    p = values(parameters(algorithm, cfg.variant, cfg.params(algorithm)))
    entry = REGISTRY.get(algorithm)
    names = (entry.capacity,) if entry is not None else ("archive_size", "repository_size")
    return int(next((p[n] for n in names if n and p.get(n)), cfg.pop_size))


def _flight(cfg, scenario) -> tuple[float, float]:
    """(RK4 steps, logged rows) of the longest flight the options allow for ``scenario``."""
    from configmodel import build
    from dynamics.flight import FlightOptions
    from dynamics.params import T_MAX_CAP_S

    opts = build(FlightOptions, cfg.flight_options(scenario), prefix="flight.")
    w = scenario.world
    if opts.t_max_s is not None:
        t_max = opts.t_max_s
    else:  # dynamics.fly's default for a path twice the straight line, every wait served
        holds = (w.n_waypoints - 2) * w.wait_max * w.wait_step_s if "wait" in w.fallback else 0
        path_m = 2.0 * scenario.straight_line_km() * KM
        t_max = min(3.0 * path_m / opts.cruise_speed_mps + 120.0 + holds, T_MAX_CAP_S)
    return t_max / opts.dt_s, t_max * opts.log_hz


def mission_size(cfg, scenario, algorithm: str) -> tuple[float, float, float]:
    """(evaluations, RK4 steps, GiB) of one mission."""
    from dynamics.sim import N_LOG

    free = scenario.world.n_waypoints - 2
    evaluations = float(free) * cfg.pop_size * cfg.iterations
    steps, rows = _flight(cfg, scenario)
    memory = rows * (N_LOG + 3) * LOG_BYTES + free * _capacity(cfg, algorithm) * FRONT_ROW_BYTES
    return evaluations, steps, memory / 2**30


def study_size(cfg, scenarios: list) -> Size:
    missions = len(scenarios) * len(cfg.algorithms) * cfg.runs
    evaluations, most, steps, memory = 0.0, 0.0, 0.0, 0.0
    for sc in scenarios:
        for a in cfg.algorithms:
            e, s, m = mission_size(cfg, sc, a)
            evaluations += e * cfg.runs
            most, steps, memory = max(most, e), max(steps, s), max(memory, m)
    return Size(missions, evaluations, most, steps, memory)


def check(size: Size, bounds: Bounds | None = None) -> str | None:
    """The one line that refuses ``size``, or None when it is within every bound."""
    bounds = bounds or Bounds()
    for name, what in (("missions", "missions"), ("evaluations", "evaluations"),
                       ("mission_evaluations", "evaluations in one mission"),
                       ("sim_steps", "RK4 steps in one flight"),
                       ("memory_gib", "GiB for one mission")):
        value, bound = getattr(size, name), getattr(bounds, name)
        if value > bound:
            return (f"the study is larger than its stated bound: {value:.3g} {what} (bound "
                    f"{bound:.3g}); make it smaller, or pass --force to run it anyway")
    return None
