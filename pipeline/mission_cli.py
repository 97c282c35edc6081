"""``python -m pipeline mission SCENARIO ALGORITHM``: plan one mission (and fly it) outside any
study, and print a summary of the plan and the flight (docs/design.md section 3.1).

Exit code 0 when the flight is done and nothing enters an obstacle, 1 otherwise; bad input is
one ``error: ...`` line and exit code 2 (pipeline/cli.py).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from configmodel import Validated
from pipeline.cli_args import arg
from planner.world import ConfigError

DEFAULT_CONFIG = "configs/paper.toml"


@dataclass(frozen=True)
class MissionOptions(Validated):
    """plan one mission and print a summary"""

    scenario: str = arg(doc="scenario id, e.g. s5", positional=True)
    algorithm: str = arg(doc="momvo, mssa, mogwo, mopso, nsga2, or a plugin "
                         "('package.module:function' or an entry point of quadmvo.optimizers)",
                         positional=True)
    run: int = arg(0, range=(0, 1_000_000), doc="run number (seeds are keyed by it)")
    config: str = arg(DEFAULT_CONFIG, doc="study config for the protocol")
    paper_literal: bool = arg(False, doc="fly with the pure cascade PID of Eq. 27-31 (no "
                              "feed-forward)")
    waypoint_step: bool = arg(False, doc="step the position setpoint from waypoint to waypoint "
                              "(ablation)")
    no_flight: bool = arg(False, doc="plan only")
    force: bool = arg(False, doc="plan a mission larger than the stated bounds "
                      "(pipeline/budget.py)")


def mission(o: MissionOptions) -> int:
    """Plan (and fly) the mission; print its summary."""
    from pipeline import budget
    from pipeline.config import load_config
    from pipeline.environment import check_kernel_cache
    from pipeline.tasks import MissionSpec, plan_for
    from planner.optimizers import REGISTRY, plugins
    from planner.plugin_ids import algorithm_id

    cfg = load_config(o.config)
    check_kernel_cache()  # else numba silently caches beside the sources instead
    from planner.world import check_id

    problem = check_id(o.scenario)  # an id, never a path to some other file
    if problem:
        raise ConfigError(f"scenario: {problem}")
    if problem := plugins.check_name(o.algorithm, REGISTRY):
        raise ConfigError(f"algorithm: {problem}")
    if o.algorithm not in REGISTRY:  # a plugin: load it now, one line if it cannot be
        try:
            plugins.resolve(o.algorithm)
        except plugins.PluginError as e:
            raise ConfigError(f"algorithm: {e}") from None
    algorithm = algorithm_id(o.algorithm)
    scenario = cfg.scenario(o.scenario)
    e, steps, gib = budget.mission_size(cfg, scenario, algorithm)
    too_big = budget.check(budget.Size(1, e, e, steps, gib))
    if too_big and not o.force:
        raise ConfigError(f"mission: {too_big}")

    def progress(done: int, total: int) -> None:
        if sys.stderr.isatty():
            print(f"\rplanning {done}/{total} steps", end="", file=sys.stderr, flush=True)

    plan = plan_for(MissionSpec(cfg, scenario, algorithm, o.run), progress)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    lower = scenario.straight_line_km()
    print(f"mission {scenario.id} {algorithm} run {o.run} "
          f"({cfg.name}: {cfg.variant}, N={cfg.pop_size}, T={cfg.iterations}, "
          f"constraint={scenario.world.constraint})")
    print(f"  reached goal          {'yes' if plan.reached_goal else 'no'}")
    print(f"  path length           {plan.path_length_km:.3f} km "
          f"(straight line {lower:.3f} km, +{100 * (plan.path_length_km / lower - 1):.1f} %)")
    print(f"  planned min clearance {plan.planned_min_clearance_km:.3f} km "
          f"(swept, radius R = {scenario.world.radius_km} km, no margin)")
    print(f"  infeasible steps      {plan.infeasible_steps} of {len(plan.steps)} "
          f"(margin {scenario.world.margin_km} km)")
    print(f"  evaluations           {plan.n_evals}")
    print(f"  planning time         {plan.planning_wall_s:.2f} s "
          f"({1e3 * plan.planning_wall_s / max(len(plan.steps) - 1, 1):.1f} ms per step)")
    print(f"  planned arrival       {plan.times_s[-1]:.1f} s at "
          f"{scenario.world.cruise_speed_mps} m/s")
    if np.any(plan.clearance_km < 0):
        print("  WARNING: the planned path enters an obstacle")
    if o.no_flight:
        return 0
    from pipeline.tasks import fly_plan

    options = {**cfg.flight}
    if o.paper_literal:
        options["paper_literal"] = True
    if o.waypoint_step:
        options["reference"] = "waypoint_step"
    flight = fly_plan(cfg, plan, **options)
    m = flight.metrics
    mode = ("paper-literal PID" if options.get("paper_literal") else "PID + feed-forward") + \
        f", {flight.options['reference']} reference"
    print(f"flight ({mode})")
    print(f"  status                {m['status']}")
    print(f"  flight time           {m['flight_time_s']:.1f} s "
          f"(planned arrival {plan.times_s[-1]:.1f} s, largest schedule lag "
          f"{m['schedule_lag_max_s']:.1f} s)")
    print(f"  path length flown     {m['path_length_flown_km']:.3f} km")
    print(f"  tracking RMS x/y/z    {m['rms_x_m']:.2f} / {m['rms_y_m']:.2f} / "
          f"{m['rms_z_m']:.2f} m (max {m['max_err_x_m']:.2f} / {m['max_err_y_m']:.2f} / "
          f"{m['max_err_z_m']:.2f} m)")
    print(f"  cross-track RMS / max {m['xtrack_rms_m']:.2f} / {m['xtrack_max_m']:.2f} m")
    print(f"  flown min clearance   {m['flown_min_clearance_km']:.3f} km "
          f"({m['collisions_flown']} obstacles entered)")
    print(f"  energy, peak tilt     {m['energy_J'] / 1e3:.1f} kJ, {m['tilt_max_deg']:.1f} deg")
    print(f"  mission time (ET)     {m['flight_time_s'] + plan.planning_wall_s:.1f} s "
          "(flight + planning)")
    entered = m["collisions_flown"] > 0 or plan.planned_min_clearance_km < 0
    if entered:
        print("  COLLISION: the planned path or the flight enters an obstacle")
    return 0 if m["status"] == "done" and not entered else 1
