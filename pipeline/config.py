"""Study configs (``configs/*.toml``): validated up front, before any work starts."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dynamics.flight import resolve_options
from planner.optimizers import REGISTRY, VARIANTS
from planner.world import SCENARIO_DIR, ConfigError, Scenario, find_scenario, read_toml

FIELDS = {
    "name": str, "seed": int, "scenarios": list, "algorithms": list, "runs": int,
    "pop_size": int, "iterations": int, "variant": str, "world": dict, "algorithm": dict,
    "flight": dict,
}
REQUIRED = ("name", "seed", "scenarios", "algorithms", "runs", "pop_size", "iterations")


@dataclass(frozen=True)
class StudyConfig:
    """A resolved study: which missions, with which budgets, world and parameters."""

    name: str
    seed: int
    scenarios: tuple[str, ...]
    algorithms: tuple[str, ...]
    runs: int
    pop_size: int
    iterations: int
    variant: str = "reference"
    world: dict = field(default_factory=dict)
    algorithm: dict = field(default_factory=dict)
    flight: dict = field(default_factory=dict)
    source: str = ""

    def scenario(self, sid: str) -> Scenario:
        return find_scenario(sid, self.world or None)

    def params(self, algorithm: str) -> dict:
        return dict(self.algorithm.get(algorithm, {}))

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name, "seed": self.seed, "scenarios": list(self.scenarios),
            "algorithms": list(self.algorithms), "runs": self.runs, "pop_size": self.pop_size,
            "iterations": self.iterations, "variant": self.variant, "world": self.world,
            "algorithm": self.algorithm, "flight": self.flight,
        }


def _check_type(where: str, key: str, value: Any, kind: type) -> None:
    ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
    if not ok:
        raise ConfigError(f"{where}: {key}: expected {kind.__name__}, got {value!r}")


def config_from_dict(data: dict[str, Any], where: str) -> StudyConfig:
    unknown = sorted(set(data) - set(FIELDS))
    if unknown:
        raise ConfigError(f"{where}: {unknown[0]}: unknown key (known: {', '.join(FIELDS)})")
    for key in REQUIRED:
        if key not in data:
            raise ConfigError(f"{where}: {key}: missing")
    for key, value in data.items():
        _check_type(where, key, value, FIELDS[key])
    name = data["name"]
    if not name or not all(c.isalnum() or c in "_-" for c in name):
        raise ConfigError(f"{where}: name: expected a path-safe name, got {name!r}")
    for key in ("runs", "pop_size", "iterations"):
        low = 2 if key == "pop_size" else 1
        if data[key] < low:
            raise ConfigError(f"{where}: {key}: must be >= {low}, got {data[key]}")
    variant = data.get("variant", "reference")
    if variant not in VARIANTS:
        raise ConfigError(f"{where}: variant: unknown {variant!r} (known: {', '.join(VARIANTS)})")
    known = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    for key, universe in (("scenarios", known), ("algorithms", list(REGISTRY))):
        items = data[key]
        if not items:
            raise ConfigError(f"{where}: {key}: must not be empty")
        for item in items:
            if item not in universe:
                raise ConfigError(f"{where}: {key}: unknown id {item!r} "
                                  f"(known: {', '.join(universe)})")
        if len(set(items)) != len(items):
            raise ConfigError(f"{where}: {key}: duplicate ids in {items!r}")
    algo = data.get("algorithm", {})
    for aid, params in algo.items():
        if aid not in REGISTRY:
            raise ConfigError(f"{where}: algorithm.{aid}: unknown algorithm "
                              f"(known: {', '.join(REGISTRY)})")
        _check_type(where, f"algorithm.{aid}", params, dict)
        try:
            defaults = importlib.import_module(REGISTRY[aid]).DEFAULTS
        except ModuleNotFoundError:
            continue
        for pname in params:
            if pname not in defaults:
                raise ConfigError(f"{where}: algorithm.{aid}.{pname}: unknown parameter "
                                  f"(known: {', '.join(sorted(defaults))})")
    flight = data.get("flight", {})
    try:
        resolve_options(20, 1e4, flight)  # the same checks fly() makes, before any work
    except ValueError as e:
        raise ConfigError(f"{where}: flight: {e}") from None
    cfg = StudyConfig(
        name=name, seed=data["seed"], scenarios=tuple(data["scenarios"]),
        algorithms=tuple(data["algorithms"]), runs=data["runs"], pop_size=data["pop_size"],
        iterations=data["iterations"], variant=variant, world=data.get("world", {}),
        algorithm=algo, flight=data.get("flight", {}), source=where,
    )
    for sid in cfg.scenarios:  # validates every scenario and the world overrides now
        cfg.scenario(sid)
    return cfg


def load_config(path: str | Path) -> StudyConfig:
    return config_from_dict(read_toml(path, "config"), str(path))
