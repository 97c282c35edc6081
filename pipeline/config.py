"""Study configs (``configs/*.toml``): validated up front, before any work starts.

A config names the missions (scenarios x algorithms x runs), the optimizers' budget and variant,
and three sub-tables that reuse the models of the layers they configure: ``[world]`` (planner's
:class:`~planner.world.World`, applied over every scenario's own), ``[algorithm.<id>]`` (the
optimizer's parameters) and ``[flight]`` (:class:`~dynamics.flight.FlightOptions`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from configmodel import ConfigError, Validated, build, param, values
from dynamics.flight import FlightOptions, speed_envelope
from dynamics.params import RefConfig
from planner.optimizers import REGISTRY, VARIANTS, parameters, plugins
from planner.plugin_ids import algorithm_id
from planner.world import SCENARIO_DIR, Scenario, check_id, find_scenario, read_toml, scenario_files


def _ids(items: tuple[str, ...]) -> str | None:
    if not items:
        return "must not be empty"
    if len(set(items)) != len(items):
        return f"duplicate ids {sorted({x for x in items if items.count(x) > 1})!r}"
    return None


@dataclass(frozen=True)
class StudyConfig(Validated):
    """A resolved study: which missions, with which budgets, world and parameters."""

    name: str = param(doc="the study's name (its default folder is results/<name>)",
                      check=check_id)
    seed: int = param(range=(0, 2**63 - 1), doc="study seed; every stream is keyed by it and "
                      "by names (docs/design.md section 4)")
    scenarios: tuple[str, ...] = param(doc="scenario ids (files scenarios/<id>.toml, "
                                       "scenarios/<suite>/<id>.toml; '<suite>/*' or "
                                       "'<suite>/<tier>' name a suite)", check=_ids)
    algorithms: tuple[str, ...] = param(doc="algorithm ids, or plugins: 'package.module:function'"
                                        " or an entry point of quadmvo.optimizers", check=_ids)
    runs: int = param(range=(1, 10_000), doc="runs per scenario and algorithm")
    pop_size: int = param(range=(2, 10_000), doc="population (or swarm, or pack) size N")
    iterations: int = param(range=(1, 100_000), doc="iterations T per waypoint solve")
    variant: str = param("reference", choices=VARIANTS, doc="optimizer variant")
    world: dict = param(factory=dict, doc="[world] overrides applied over every scenario's own")
    algorithm: dict = param(factory=dict, doc="[algorithm.<id>] parameter overrides")
    flight: dict = param(factory=dict, doc="[flight] options of dynamics.fly")
    source: str = ""  # the file it came from (not a config key)

    def scenario(self, sid: str) -> Scenario:
        return find_scenario(sid, self.world or None)

    def params(self, algorithm: str) -> dict:
        """The ``[algorithm.<name>]`` table of a store id; a plugin's table may be keyed by
        its spec as written in ``algorithms`` or by its id."""
        for key, table in self.algorithm.items():
            if algorithm_id(key) == algorithm:
                return dict(table)
        return {}

    def flight_options(self, scenario: Scenario) -> dict[str, Any]:
        """The options ``dynamics.fly`` takes for a mission of ``scenario``: the config's
        ``[flight]`` table with the world's cruise speed, the one speed plan and flight share."""
        return {**self.flight, "cruise_speed_mps": scenario.world.cruise_speed_mps}

    def to_dict(self) -> dict[str, Any]:
        d = values(self)
        d.pop("source")
        return d


def _check_algorithms(cfg: StudyConfig, where: str) -> None:
    for item in cfg.algorithms:
        if problem := plugins.check_name(item, REGISTRY):  # a plugin's form only, no import
            raise ConfigError(f"{where}: algorithms: {problem}")
    ids = [algorithm_id(a) for a in cfg.algorithms]
    for aid, params in cfg.algorithm.items():
        if aid not in REGISTRY and algorithm_id(aid) not in ids:
            raise ConfigError(f"{where}: algorithm.{aid}: unknown algorithm "
                              f"(known: {', '.join(REGISTRY)}, and the plugins of algorithms)")
        if not isinstance(params, dict):
            raise ConfigError(f"{where}: algorithm.{aid}: expected a table, got {params!r}")
        if aid in REGISTRY:
            parameters(aid, cfg.variant, params, where)  # names, types and domains, one line


def check_plugins(cfg: StudyConfig, where: str) -> None:
    """Import every plugin the config names and check its parameters against its signature
    (``load_config``: a study about to run; a manifest is read without this)."""
    for item in cfg.algorithms:
        if item not in REGISTRY:
            try:
                parameters(item, cfg.variant, cfg.params(algorithm_id(item)), where)
            except plugins.PluginError as e:
                text = str(e)
                raise ConfigError(text if text.startswith(where) else
                                  f"{where}: algorithms: {text}") from None


def expand_suites(items: Any, where: str) -> Any:
    """``"<suite>/*"``: every id of ``scenarios/<suite>/``; ``"<suite>/<tier>"``: its ids
    ``<suite>-<tier>-NN``; each sorted, in place (docs/suite.md).  Other items stay as given."""
    if not isinstance(items, list):
        return items
    files, out = scenario_files(), []
    for item in items:
        suite, _, tier = item.partition("/") if isinstance(item, str) else (item, "", "")
        if not tier:
            out.append(item)
            continue
        ids = sorted(k for k, p in files.items() if p.parent.name == suite and
                     p.parent != SCENARIO_DIR and (tier == "*" or k.startswith(f"{suite}-{tier}-")))
        if not ids:
            raise ConfigError(f"{where}: scenarios: {item!r} names no scenario of a suite "
                              "folder scenarios/<suite>/ ('<suite>/*' or '<suite>/<tier>')")
        out.extend(ids)
    return out


def _check_scenarios(cfg: StudyConfig, where: str) -> list[Scenario]:
    known = sorted(scenario_files())
    for item in cfg.scenarios:
        if item not in known:
            raise ConfigError(f"{where}: scenarios: unknown id {item!r} "
                              f"(known: {', '.join(known)})")
    return [cfg.scenario(sid) for sid in cfg.scenarios]  # validates the world overrides too


def _check_flight(cfg: StudyConfig, scenarios: list[Scenario], where: str) -> None:
    build(FlightOptions, cfg.flight, where, prefix="flight.", kind="option")
    for name in ("hold_s", "schedule_s"):
        if name in cfg.flight:
            raise ConfigError(f"{where}: flight.{name}: set by the planner (the flight keeps "
                              "the planned schedule and its holds)")
    speed = cfg.flight.get("cruise_speed_mps")
    for sc in scenarios:
        if speed is not None and speed != sc.world.cruise_speed_mps:
            raise ConfigError(
                f"{where}: flight.cruise_speed_mps: {speed} differs from the world's "
                f"{sc.world.cruise_speed_mps} m/s (scenario {sc.id}); the drone flies at the "
                "speed the planner times, so set world.cruise_speed_mps only")
    _check_envelope(cfg, scenarios, where)


def _check_envelope(cfg: StudyConfig, scenarios: list[Scenario], where: str) -> None:
    """Every mission times its legs with dynamics.speed_envelope, which derives a reference
    running ``catch_up`` times the cruise speed: a cruise speed inside its own domain can
    give one outside the reference's (1000 m/s x 1.25), and every mission would fail on it.
    Computed here once per distinct speed (milliseconds, no kernel), so it is refused at load."""
    seen = set()
    for sc in scenarios:
        if sc.world.cruise_speed_mps in seen:
            continue
        seen.add(sc.world.cruise_speed_mps)
        try:
            speed_envelope(**cfg.flight_options(sc))
        except ConfigError as e:
            raise ConfigError(
                f"{where}: world.cruise_speed_mps: {sc.world.cruise_speed_mps} m/s (scenario "
                f"{sc.id}) is more than the flight can be timed with: the schedule reference "
                f"may run {RefConfig().catch_up} times the cruise speed, and then {e}") from None


def config_from_dict(data: dict[str, Any], where: str) -> StudyConfig:
    """Validate a parsed config file; every mistake is one ConfigError naming the key."""
    if "scenarios" in data:  # a suite expands to sorted ids before anything else sees them
        data = {**data, "scenarios": expand_suites(data["scenarios"], where)}
    cfg = replace(build(StudyConfig, data, where, kind="key"), source=where)
    _check_algorithms(cfg, where)
    scenarios = _check_scenarios(cfg, where)
    _check_flight(cfg, scenarios, where)
    return cfg


def load_config(path: str | Path) -> StudyConfig:
    """The study config at ``path``: read through the bounded reader (a regular file of at most
    ``MAX_TOML_BYTES``; a folder, device or FIFO is refused before it is opened), validated,
    and its plugins imported and checked."""
    path = Path(path)
    cfg = config_from_dict(read_toml(path, "config"), str(path))
    check_plugins(cfg, str(path))
    return cfg
