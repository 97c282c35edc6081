"""The world: scenarios of Table 1, obstacle motion and the values the paper leaves open.

A scenario file (``scenarios/s1.toml`` ...) holds Table 1 verbatim plus a ``[world]`` table with
the defaults of docs/design.md section 2.  :func:`load_scenario` validates everything and returns an
immutable :class:`Scenario` in km and s; a bad file raises :class:`ConfigError` naming the file
and the field.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from configmodel import ConfigError, Validated, build, param, values
from configmodel.readfile import read_text

__all__ = ["ConfigError", "ObstacleTable", "Scenario", "ScenarioFile", "World", "check_id",
           "find_scenario", "load_scenario", "read_toml", "resolve_world", "scenario_files",
           "scenario_from_dict", "scenario_from_resolved"]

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
        return self.center_km + self.velocity_kmps * t_s + 0.5 * self.accel_kmps2 * (t_s * t_s)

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
        d = self.goal_km - self.start_km
        return float(np.sqrt(np.sum(d * d)))  # not BLAS's dot: the same bits on every CPU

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
# scenario files: declared with configmodel like the world, so every number has a finite domain
# and every mistake is one ConfigError line "<file>: <field>: <what is wrong>"

COORD_KM = (-1e4, 1e4)  # start, goal and centres: a map of at most 20,000 km across
MAX_OBSTACLES = 1000  # every evaluation loops over them; Table 1 has 5
MIN_X_STEP_KM = 1e-3  # waypoints are spaced along x; a leg shorter than 1 m is degenerate
MAX_TOML_BYTES = 4 * 2**20  # a scenario or config file is a few KB; refuse a runaway one


def check_id(name: str) -> str | None:
    """None for a path-safe id (ASCII letters, digits, _ and -; at most 64), else why not: ids
    name files and folders of the store (scenario=<id>/), so they can never be a path."""
    if name and len(name) <= 64 and all(c.isascii() and (c.isalnum() or c in "_-") for c in name):
        return None
    return f"expected a path-safe name (letters, digits, _ and -), got {name!r:.70}"


def _rows(name: str, rows: tuple | None, m: int) -> str | None:
    if rows is not None and len(rows) != m:
        return f"{name}: {len(rows)} rows for {m} obstacles"
    return None


@dataclass(frozen=True)
class ObstacleTable(Validated):
    """A scenario file's ``[obstacles]``: Table 1's spheres."""

    center_km: tuple[tuple[float, float, float], ...] = param(
        range=COORD_KM, max_length=MAX_OBSTACLES, unit="km", doc="centres at t = 0",
        check=lambda rows: None if rows else "expected a non-empty list of [x, y, z] rows")
    speed: tuple[tuple[float, float, float], ...] = param(
        range=(-1e3, 1e3), max_length=MAX_OBSTACLES, doc="velocities, in world.velocity_unit")
    accel: tuple[tuple[float, float, float], ...] | None = param(
        None, range=(-1e2, 1e2), max_length=MAX_OBSTACLES,
        doc="accelerations, in world.velocity_unit per second (default 0)")
    radius_km: tuple[float, ...] | None = param(
        None, positive=True, range=(0.0, 100.0), max_length=MAX_OBSTACLES, unit="km",
        doc="radius per obstacle (default world.radius_km)")

    def check(self) -> str | None:
        m = len(self.center_km)
        return (_rows("speed", self.speed, m) or _rows("accel", self.accel, m)
                or _rows("radius_km", self.radius_km, m))


@dataclass(frozen=True)
class ScenarioFile(Validated):
    """The top level of a scenario file (``scenarios/<id>.toml``)."""

    id: str = param(check=check_id, doc="the scenario's id; equal to the file's name")
    start_km: tuple[float, float, float] = param(range=COORD_KM, unit="km", doc="start pad")
    goal_km: tuple[float, float, float] = param(range=COORD_KM, unit="km", doc="goal pad")
    obstacles: dict = param(doc="[obstacles]: center_km, speed, optional accel and radius_km")
    world: dict = param(factory=dict, doc="[world]: this scenario's values of World")


def resolve_world(where: str, table: dict[str, Any], base: World | None = None) -> World:
    """Validate a ``[world]`` table and apply it on top of ``base`` (defaults if None)."""
    return build(World, table, where, base=base or World(), prefix="world.")


def scenario_from_dict(data: dict[str, Any], where: str,
                       overrides: dict[str, Any] | None = None) -> Scenario:
    """Build and validate a scenario from a parsed TOML document.

    ``overrides`` is a study config's ``[world]`` table, applied after the scenario's own.
    """
    top = build(ScenarioFile, data, where)
    world = resolve_world(where, top.world)
    if overrides:
        world = resolve_world(f"{where} (with config overrides)", overrides, world)
    obs = build(ObstacleTable, top.obstacles, where, prefix="obstacles.")
    start, goal = np.array(top.start_km), np.array(top.goal_km)
    if goal[0] == start[0]:
        raise ConfigError(f"{where}: goal_km: start and goal have the same x ({start[0]}); "
                          "waypoints are spaced along x")
    if abs(goal[0] - start[0]) / (world.n_waypoints - 1) < MIN_X_STEP_KM:
        raise ConfigError(f"{where}: goal_km: legs of {abs(goal[0] - start[0]):g} km / "
                          f"{world.n_waypoints - 1} along x are shorter than "
                          f"{MIN_X_STEP_KM * 1e3:g} m (fewer world.n_waypoints, or a longer map)")
    centers = np.array(obs.center_km)
    m = len(centers)
    unit = VELOCITY_UNITS[world.velocity_unit]
    speed = np.array(obs.speed)
    accel = np.array(obs.accel) if obs.accel is not None else np.zeros((m, 3))
    radius = np.array(obs.radius_km) if obs.radius_km is not None else np.full(m, world.radius_km)
    inside = np.linalg.norm(centers - start, axis=1) <= radius
    if inside.any():
        j = int(np.flatnonzero(inside)[0])
        raise ConfigError(f"{where}: start_km: the start lies inside obstacle {j} "
                          f"(center {centers[j].tolist()}, radius {radius[j]} km)")
    return Scenario(
        id=top.id, start_km=_frozen(start), goal_km=_frozen(goal), center_km=_frozen(centers),
        velocity_kmps=_frozen(speed * unit), accel_kmps2=_frozen(accel * unit),
        radius_km=_frozen(radius), world=world, source=where,
    )


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Parse a TOML file; a missing, unreadable, non-regular (a device, a FIFO), oversized or
    malformed ``what`` file is one ConfigError line naming the path (configmodel.readfile)."""
    path = Path(path)
    text = read_text(path, what, MAX_TOML_BYTES)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML ({e})") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a {what} file") from None


def load_scenario(path: str | Path, overrides: dict[str, Any] | None = None) -> Scenario:
    """Read and validate one scenario file; its ``id`` must be its file name, so a copied file
    cannot pass for the scenario it was copied from (two missions would share one path)."""
    path = Path(path)
    scenario = scenario_from_dict(read_toml(path, "scenario"), str(path), overrides)
    if scenario.id != path.stem:
        raise ConfigError(f"{path}: id: {scenario.id!r} must equal the file's name "
                          f"{path.stem!r}")
    return scenario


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
