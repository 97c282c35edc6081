"""The world: scenarios of Table 1, obstacle motion and the values the paper leaves open.

A scenario file (``scenarios/s1.toml`` ...) holds Table 1 verbatim plus a ``[world]`` table with
the defaults of DESIGN.md section 2.  :func:`load_scenario` validates everything and returns an
immutable :class:`Scenario` in km and s; a bad file raises :class:`ConfigError` naming the file
and the field.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

CONSTRAINT_MODES = ("swept", "segment", "paper")
VELOCITY_UNITS = {"m/s": 1e-3, "km/s": 1.0}  # factor to km/s


class ConfigError(ValueError):
    """A user's file or value is wrong; the message names the file and the field."""


@dataclass(frozen=True)
class World:
    """The open values of the paper (DESIGN.md section 2), all configurable per scenario."""

    radius_km: float = 1.25
    velocity_unit: str = "m/s"
    n_waypoints: int = 20
    box_margin_km: float = 3.0
    z_range_km: tuple[float, float] = (0.0, 6.0)
    initial_heading: tuple[float, float, float] | str = (1.0, 0.0, 0.0)  # or "goal"
    cruise_speed_mps: float = 20.0
    margin_km: float = 0.1
    constraint: str = "swept"
    penalty_mu: float = 1e3
    topsis_normalization: str = "sum"  # Eq. 21; "minmax" is the flagged alternative


WORLD_FIELDS = {f.name: f for f in fields(World)}


@dataclass(frozen=True, eq=False)
class Scenario:
    """One scenario: start, goal and moving spheres ``c(t) = c0 + v t + a t^2 / 2`` (km, s)."""

    id: str
    start_km: np.ndarray  # (3,)
    goal_km: np.ndarray  # (3,)
    center_km: np.ndarray  # (m, 3) at t = 0
    velocity_kmps: np.ndarray  # (m, 3)
    accel_kmps2: np.ndarray  # (m, 3)
    radius_km: np.ndarray  # (m,)
    world: World
    source: str = ""

    @property
    def n_obstacles(self) -> int:
        return int(self.radius_km.shape[0])

    def centers_at(self, t_s: float) -> np.ndarray:
        """Obstacle centres at time ``t_s`` (exact kinematics; DESIGN.md erratum 2)."""
        return self.center_km + self.velocity_kmps * t_s + 0.5 * self.accel_kmps2 * t_s**2

    def waypoint_x(self) -> np.ndarray:
        """x of the n waypoints: start to goal in n - 1 equal steps (Section 2)."""
        return np.linspace(self.start_km[0], self.goal_km[0], self.world.n_waypoints)

    def box_km(self) -> tuple[np.ndarray, np.ndarray]:
        """Physical bounds of the decision variables (y, z)."""
        w = self.world
        ys = (self.start_km[1], self.goal_km[1])
        lo = np.array([min(ys) - w.box_margin_km, w.z_range_km[0]])
        hi = np.array([max(ys) + w.box_margin_km, w.z_range_km[1]])
        return lo, hi

    def initial_heading(self) -> np.ndarray:
        """The previous heading at the first step: the configured vector, or start -> goal."""
        h = self.world.initial_heading
        if h == "goal":
            return np.array(self.goal_km - self.start_km)
        return np.array(h, dtype=np.float64)

    def straight_line_km(self) -> float:
        """The straight start-goal distance: a hard lower bound on any path length."""
        return float(np.linalg.norm(self.goal_km - self.start_km))

    def obstacles(self) -> dict[str, np.ndarray]:
        """Obstacle states as plain arrays (what ``dynamics.fly`` and the manifest take)."""
        return {
            "center_km": self.center_km,
            "velocity_kmps": self.velocity_kmps,
            "accel_kmps2": self.accel_kmps2,
            "radius_km": self.radius_km,
        }

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (the manifest's resolved scenario)."""
        d = {k: v.tolist() for k, v in self.obstacles().items()}
        d.update(id=self.id, start_km=self.start_km.tolist(), goal_km=self.goal_km.tolist())
        d["world"] = {f: _plain(getattr(self.world, f)) for f in WORLD_FIELDS}
        return d


def scenario_from_resolved(d: dict[str, Any]) -> Scenario:
    """The inverse of :meth:`Scenario.to_dict` (a manifest's resolved scenario)."""
    world = {k: tuple(v) if isinstance(v, list) else v for k, v in d["world"].items()}
    return Scenario(
        id=d["id"], start_km=_frozen(d["start_km"]), goal_km=_frozen(d["goal_km"]),
        center_km=_frozen(d["center_km"]), velocity_kmps=_frozen(d["velocity_kmps"]),
        accel_kmps2=_frozen(d["accel_kmps2"]), radius_km=_frozen(d["radius_km"]),
        world=World(**world), source="manifest")


def _plain(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


# ---------------------------------------------------------------------------------------------
# validation helpers: every one raises ConfigError("<where>: <field>: <what is wrong>")


def _vector(where: str, name: str, value: Any, n: int) -> np.ndarray:
    if not isinstance(value, list | tuple) or isinstance(value, str):
        raise ConfigError(f"{where}: {name}: expected a list of {n} numbers, got {value!r}")
    if len(value) != n:
        raise ConfigError(f"{where}: {name}: expected {n} components, got {len(value)} ({value!r})")
    out = []
    for x in value:
        if isinstance(x, bool) or not isinstance(x, int | float):
            raise ConfigError(f"{where}: {name}: {x!r} is not a number")
        if not math.isfinite(x):
            raise ConfigError(f"{where}: {name}: {x!r} is not finite")
        out.append(float(x))
    return np.array(out)


def _matrix(where: str, name: str, value: Any, cols: int) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{where}: {name}: expected a non-empty list of [x, y, z] rows")
    return np.array([_vector(where, f"{name}[{i}]", row, cols) for i, row in enumerate(value)])


def _number(where: str, name: str, value: Any, *, positive: bool = False,
            nonneg: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: {name}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{where}: {name}: {value!r} is not finite")
    if positive and value <= 0:
        raise ConfigError(f"{where}: {name}: must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise ConfigError(f"{where}: {name}: must be >= 0, got {value!r}")
    return float(value)


def resolve_world(where: str, table: dict[str, Any], base: World | None = None) -> World:
    """Validate a ``[world]`` table and apply it on top of ``base`` (defaults if None)."""
    base = base or World()
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: world: expected a table")
    unknown = sorted(set(table) - set(WORLD_FIELDS))
    if unknown:
        raise ConfigError(f"{where}: world.{unknown[0]}: unknown field "
                          f"(known: {', '.join(WORLD_FIELDS)})")
    values: dict[str, Any] = {}
    for key, v in table.items():
        name = f"world.{key}"
        if key in ("radius_km", "cruise_speed_mps"):
            values[key] = _number(where, name, v, positive=True)
        elif key in ("box_margin_km", "margin_km", "penalty_mu"):
            values[key] = _number(where, name, v, nonneg=True)
        elif key == "n_waypoints":
            if isinstance(v, bool) or not isinstance(v, int) or v < 3:
                raise ConfigError(f"{where}: {name}: expected an integer >= 3, got {v!r}")
            values[key] = v
        elif key == "z_range_km":
            z = _vector(where, name, v, 2)
            if z[1] <= z[0]:
                raise ConfigError(f"{where}: {name}: upper bound must exceed lower, got {v!r}")
            values[key] = (float(z[0]), float(z[1]))
        elif key == "initial_heading" and v == "goal":
            values[key] = v
        elif key == "initial_heading":
            h = _vector(where, name, v, 3)
            if not np.any(h):
                raise ConfigError(f"{where}: {name}: must not be the zero vector")
            values[key] = tuple(float(x) for x in h)
        elif key == "velocity_unit":
            if v not in VELOCITY_UNITS:
                raise ConfigError(f"{where}: {name}: unknown unit {v!r} "
                                  f"(known: {', '.join(VELOCITY_UNITS)})")
            values[key] = v
        elif key == "topsis_normalization":
            if v not in ("sum", "minmax"):
                raise ConfigError(f"{where}: {name}: unknown normalization {v!r} "
                                  "(known: sum, minmax)")
            values[key] = v
        elif key == "constraint":
            if v not in CONSTRAINT_MODES:
                raise ConfigError(f"{where}: {name}: unknown constraint mode {v!r} "
                                  f"(known: {', '.join(CONSTRAINT_MODES)})")
            values[key] = v
    return replace(base, **values)


def scenario_from_dict(data: dict[str, Any], where: str,
                       overrides: dict[str, Any] | None = None) -> Scenario:
    """Build and validate a scenario from a parsed TOML document.

    ``overrides`` is a study config's ``[world]`` table, applied after the scenario's own.
    """
    for key in ("id", "start_km", "goal_km", "obstacles"):
        if key not in data:
            raise ConfigError(f"{where}: {key}: missing field")
    unknown = sorted(set(data) - {"id", "start_km", "goal_km", "obstacles", "world"})
    if unknown:
        raise ConfigError(f"{where}: {unknown[0]}: unknown field")
    sid = data["id"]
    if not isinstance(sid, str) or not sid or not all(c.isalnum() or c in "_-" for c in sid):
        raise ConfigError(f"{where}: id: expected a path-safe name like 's1', got {sid!r}")
    world = resolve_world(where, data.get("world", {}))
    if overrides:
        world = resolve_world(f"{where} (with config overrides)", overrides, world)
    start = _vector(where, "start_km", data["start_km"], 3)
    goal = _vector(where, "goal_km", data["goal_km"], 3)
    if goal[0] == start[0]:
        raise ConfigError(f"{where}: goal_km: start and goal have the same x ({start[0]}); "
                          "waypoints are spaced along x")
    obs = data["obstacles"]
    if not isinstance(obs, dict):
        raise ConfigError(f"{where}: obstacles: expected a table")
    unknown = sorted(set(obs) - {"center_km", "speed", "accel", "radius_km"})
    if unknown:
        raise ConfigError(f"{where}: obstacles.{unknown[0]}: unknown field")
    for key in ("center_km", "speed"):
        if key not in obs:
            raise ConfigError(f"{where}: obstacles.{key}: missing field")
    centers = _matrix(where, "obstacles.center_km", obs["center_km"], 3)
    m = len(centers)
    unit = VELOCITY_UNITS[world.velocity_unit]
    speed = _matrix(where, "obstacles.speed", obs["speed"], 3)
    if len(speed) != m:
        raise ConfigError(f"{where}: obstacles.speed: {len(speed)} rows for {m} obstacles")
    accel = np.zeros((m, 3))
    if "accel" in obs:
        accel = _matrix(where, "obstacles.accel", obs["accel"], 3)
        if len(accel) != m:
            raise ConfigError(f"{where}: obstacles.accel: {len(accel)} rows for {m} obstacles")
    radius = np.full(m, world.radius_km)
    if "radius_km" in obs:
        radius = _vector(where, "obstacles.radius_km", obs["radius_km"], m)
        bad = np.flatnonzero(radius <= 0)
        if bad.size:
            raise ConfigError(f"{where}: obstacles.radius_km[{bad[0]}]: must be > 0, "
                              f"got {radius[bad[0]]}")
    inside = np.linalg.norm(centers - start, axis=1) <= radius
    if inside.any():
        j = int(np.flatnonzero(inside)[0])
        raise ConfigError(f"{where}: start_km: the start lies inside obstacle {j} "
                          f"(center {centers[j].tolist()}, radius {radius[j]} km)")
    return Scenario(
        id=sid, start_km=_frozen(start), goal_km=_frozen(goal), center_km=_frozen(centers),
        velocity_kmps=_frozen(speed * unit), accel_kmps2=_frozen(accel * unit),
        radius_km=_frozen(radius), world=world, source=where,
    )


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Parse a TOML file; a missing or malformed ``what`` file is one ConfigError line."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what} file") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML ({e})") from None


def load_scenario(path: str | Path, overrides: dict[str, Any] | None = None) -> Scenario:
    """Read and validate one scenario file."""
    return scenario_from_dict(read_toml(path, "scenario"), str(path), overrides)


SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"


def find_scenario(sid: str, overrides: dict[str, Any] | None = None,
                  directory: str | Path | None = None) -> Scenario:
    """Load scenario ``sid`` (e.g. ``"s5"``) from the project's ``scenarios/`` folder."""
    directory = Path(directory) if directory else SCENARIO_DIR
    path = directory / f"{sid}.toml"
    if not path.exists():
        known = sorted(p.stem for p in directory.glob("*.toml"))
        raise ConfigError(f"{path}: unknown scenario {sid!r} (known: {', '.join(known)})")
    return load_scenario(path, overrides)
