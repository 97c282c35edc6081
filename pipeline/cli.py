"""The command line: ``python -m pipeline COMMAND ...`` (DESIGN.md section 3.1)."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from planner.world import ConfigError

DEFAULT_CONFIG = "configs/paper.toml"


def _mission(args: argparse.Namespace) -> int:
    from pipeline.config import load_config
    from pipeline.seeds import mission_entropy, step_rng
    from planner.mission import plan_mission
    from planner.optimizers import REGISTRY

    cfg = load_config(args.config)
    if args.algorithm not in REGISTRY:
        raise ConfigError(f"algorithm: unknown id {args.algorithm!r} "
                          f"(known: {', '.join(REGISTRY)})")
    if args.run < 0:
        raise ConfigError(f"--run: must be >= 0, got {args.run}")
    scenario = cfg.scenario(args.scenario)
    entropy = mission_entropy(cfg.seed, scenario.id, args.algorithm, args.run)

    def progress(done: int, total: int) -> None:
        if sys.stderr.isatty():
            print(f"\rplanning {done}/{total} steps", end="", file=sys.stderr, flush=True)

    plan = plan_mission(scenario, args.algorithm, step_rng=lambda k: step_rng(entropy, k),
                        pop_size=cfg.pop_size, iterations=cfg.iterations, variant=cfg.variant,
                        params=cfg.params(args.algorithm), progress=progress)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    lower = scenario.straight_line_km()
    print(f"mission {scenario.id} {args.algorithm} run {args.run} "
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
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m pipeline", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    m = sub.add_parser("mission", help="plan one mission and print a summary")
    m.add_argument("scenario", help="scenario id, e.g. s5")
    m.add_argument("algorithm", help="momvo, mssa, mogwo, mopso or nsga2")
    m.add_argument("--run", type=int, default=0, help="run number (seeds are keyed by it)")
    m.add_argument("--config", default=DEFAULT_CONFIG, help="study config for the protocol")
    m.set_defaults(func=_mission)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
