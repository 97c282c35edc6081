"""The world: scenarios of Table 1, obstacle motion and the values the paper leaves open.

A scenario file (``scenarios/s1.toml`` ...) holds Table 1 verbatim plus a ``[world]`` table with
the defaults of docs/design.md section 2.  :func:`load_scenario` validates everything and returns an
immutable :class:`Scenario` in km and s; a bad file raises :class:`ConfigError` naming the file
and the field.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from configmodel import ConfigError, Validated, build, param, values

__all__ = ["ConfigError", "Scenario", "World", "find_scenario", "load_scenario", "read_toml",
           "resolve_world", "scenario_files", "scenario_from_dict", "scenario_from_resolved"]

CONSTRAINT_MODES = ("swept", "segment", "paper")
VELOCITY_UNITS = {"m/s": 1e-3, "km/s": 1.0}  # factor to km/s
TOPSIS_NORMALIZATIONS = ("sum", "minmax")
FALLBACKS = ("least_violation", "wait", "resolve")


def _fallback_check(order: tuple[str, ...]) -> str | None:
    if not order:
        return "must name at least one strategy"
    if len(set(order)) != len(order):
        return f"names a strategy twice: {list(order)!r}"
    if "least_violation" in order[:-1]:
        return "least_violation ends the list (it always finds a member)"
    return None


def _heading_check(h: tuple[float, float, float] | str) -> str | None:
    if not isinstance(h, str) and not any(h):
        return "must not be the zero vector"
    return None


def _z_range_check(z: tuple[float, float]) -> str | None:
    return None if z[1] > z[0] else f"upper bound must exceed lower, got {list(z)!r}"


@dataclass(frozen=True)
class World(Validated):
    """The open values of the paper (docs/design.md section 2), all configurable per scenario."""

    radius_km: float = param(1.25, positive=True, range=(0.0, 100.0), unit="km",
                             doc="obstacle radius R where a scenario gives none")
    velocity_unit: str = param("m/s", choices=tuple(VELOCITY_UNITS),
                               doc="unit of Table 1's obstacle speeds and accelerations")
    n_waypoints: int = param(20, range=(3, 1000), doc="waypoints from start to goal, x equally "
                             "spaced (Section 2)")
    box_margin_km: float = param(3.0, range=(0.0, 1000.0), unit="km",
                                 doc="search box in y: the start-goal y range widened by this")
    z_range_km: tuple[float, float] = param(
        (0.005, 6.0), range=(-100.0, 100.0), unit="km", check=_z_range_check,
        doc="search box in z, from the flight's 5 m minimum altitude (the flight raises lower "
            "waypoints, which would then pass closer to the spheres than planned)")
    initial_heading: tuple[float, float, float] | str = param(
        (1.0, 0.0, 0.0), choices=("goal",), range=(-1e6, 1e6), check=_heading_check,
        doc="previous heading at the first step: a vector, or \"goal\" (start to goal)")
    cruise_speed_mps: float = param(20.0, range=(0.1, 1000.0), unit="m/s",
                                    doc="the drone's cruise speed: planned times and flight")
    margin_km: float = param(0.1, range=(0.0, 100.0), unit="km",
                             doc="safety margin m added to R in the constraint")
    constraint: str = param("swept", choices=CONSTRAINT_MODES,
                            doc="collision constraint: swept (exact), segment, paper (Eq. 13)")
    penalty_mu: float = param(3e3, range=(0.0, 1e15),
                              doc="static penalty factor of Eq. 15 (the largest the penalty "
                                  "sweep supports without a collision: README)")
    topsis_normalization: str = param("sum", choices=TOPSIS_NORMALIZATIONS,
                                      doc="TOPSIS normalisation: sum (Eq. 21) or minmax")
    fallback: tuple[str, ...] = param(
        ("least_violation",), choices=FALLBACKS, check=_fallback_check,
        doc="what a step with no feasible archive member tries, in order, before it takes the "
            "least-violating member: wait (hover, solve later), resolve (solve again, double "
            "budget)")
    wait_step_s: float = param(30.0, range=(0.1, 3600.0), unit="s",
                               doc="wait fallback: hover k * wait_step_s, k = 1 ... wait_max")
    wait_max: int = param(8, range=(1, 100), doc="wait fallback: the most waits tried")
    resolve_max: int = param(2, range=(1, 10),
                             doc="resolve fallback: re-solves, each with double the iterations")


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
        """Obstacle centres at time ``t_s`` (exact kinematics; docs/design.md 5, erratum 2)."""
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
        d["world"] = values(self.world)
        return d


def scenario_from_resolved(d: dict[str, Any]) -> Scenario:
    """The inverse of :meth:`Scenario.to_dict` (a manifest's resolved scenario)."""
    return Scenario(
        id=d["id"], start_km=_frozen(d["start_km"]), goal_km=_frozen(d["goal_km"]),
        center_km=_frozen(d["center_km"]), velocity_kmps=_frozen(d["velocity_kmps"]),
        accel_kmps2=_frozen(d["accel_kmps2"]), radius_km=_frozen(d["radius_km"]),
        world=build(World, d["world"], "manifest", prefix="world."),
        source="manifest")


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


def resolve_world(where: str, table: dict[str, Any], base: World | None = None) -> World:
    """Validate a ``[world]`` table and apply it on top of ``base`` (defaults if None)."""
    return build(World, table, where, base=base or World(), prefix="world.")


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


def scenario_files(directory: str | Path | None = None) -> dict[str, Path]:
    """Every scenario file by id: ``scenarios/<id>.toml`` and, for a generated suite,
    ``scenarios/<suite>/<id>.toml`` (docs/suite.md); an id found twice is refused."""
    directory = Path(directory) if directory else SCENARIO_DIR
    found: dict[str, Path] = {}
    for path in sorted(directory.glob("*.toml")) + sorted(directory.glob("*/*.toml")):
        if path.stem in found:
            raise ConfigError(f"{path}: scenario id {path.stem!r} is also {found[path.stem]}; "
                              f"ids must be unique under {directory}")
        found[path.stem] = path
    return found


def find_scenario(sid: str, overrides: dict[str, Any] | None = None,
                  directory: str | Path | None = None) -> Scenario:
    """Load scenario ``sid`` (e.g. ``"s5"``, ``"dyn3d-easy-01"``) from ``scenarios/``."""
    directory = Path(directory) if directory else SCENARIO_DIR
    files = scenario_files(directory)
    if sid not in files:
        suites = sorted({p.parent.name for p in files.values() if p.parent != directory})
        known = [k for k, p in files.items() if p.parent == directory] + [f"{d}/*" for d in suites]
        raise ConfigError(f"{directory / (sid + '.toml')}: unknown scenario {sid!r} "
                          f"(known: {', '.join(known)})")
    return load_scenario(files[sid], overrides)
