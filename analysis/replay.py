"""Every mission of the store as the mission viewer replays it: `replay(con, scenarios)`.

Per mission: the planned polyline (start plus every step's waypoint, with its planned time),
the flown trajectory resampled to REPLAY_HZ (the store logs at a higher rate: 2 Hz, 10 Hz in
stores before issue 27; a page holding every mission of a 250-mission study must be smaller), the
first-step archive with the member TOPSIS (or the fallback) chose, and each obstacle's closest
approach measured on the full log, so the minimum the viewer marks is the log's, not the
resampled curve's. The log's rate is read from the data (`Replay.log_hz`), never assumed.
Obstacles move as analysis.plot_flight has them: c0 + v t + a t^2 / 2 on the mission's axis.

Columns are read by name and the ones a store lacks are left out (newer stores add some, e.g.
`missions.success`), so the viewer shows what there is.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import duckdb
import numpy as np
import pandas as pd
from numba import njit

from analysis.derived_tables import FIRST_STEP, MissionKey

REPLAY_HZ = 1.0  # samples per second of the replayed trajectories
# The mission row the viewer lists, in this order, those the store has.
MISSION_COLUMNS = ("scenario", "algorithm", "run", "status", "success", "reached_goal",
                   "path_length_km", "straight_line_km", "flight_time_s", "mission_time_wall_s",
                   "planned_min_clearance_km", "flown_min_clearance_km", "collisions_flown",
                   "infeasible_steps", "fallback_steps", "hold_total_s", "schedule_lag_max_s",
                   "xtrack_max_m")
STEP_COLUMNS = ("t_s", "x_km", "y_km", "z_km", "feasible")
FRONT_COLUMNS = ("f1", "f2", "feasible", "chosen")


@dataclass(frozen=True, eq=False)
class Track:
    """A flown trajectory resampled at `hz` from t = 0, plus the final state as the last row."""

    hz: float
    pos_m: np.ndarray  # (n, 3) at t = i / hz for i < n - 1; the last row at `end_s`
    end_s: float


@dataclass(frozen=True, eq=False)
class MissionReplay:
    steps: pd.DataFrame  # the planned waypoints after the start, by step (STEP_COLUMNS present)
    track: Track | None  # None: no trajectory rows (e.g. a plan-only store)
    front: pd.DataFrame  # the first-step archive (FRONT_COLUMNS), in member order
    closest: np.ndarray  # (m, 2): per obstacle the smallest clearance (km) and its time (s)


@dataclass(frozen=True, eq=False)
class Replay:
    hz: float
    log_hz: float | None  # the store's trajectory log rate (median sample interval); None: none
    missions: pd.DataFrame  # one row per mission, MISSION_COLUMNS present in the store
    scenarios: dict[str, dict]  # the manifest's resolved scenarios the missions fly
    by_mission: dict[MissionKey, MissionReplay]


def _columns(con: duckdb.DuckDBPyConnection, view: str) -> set[str]:
    return {r[0] for r in con.execute(f"DESCRIBE {view}").fetchall()}


def _select(con: duckdb.DuckDBPyConnection, view: str, wanted, where: str = "",
            order: str = "") -> pd.DataFrame:
    have = _columns(con, view)
    cols = ["scenario", "algorithm", "run", *[c for c in wanted if c in have
                                              and c not in ("scenario", "algorithm", "run")]]
    sql = f"SELECT {', '.join(cols)} FROM {view} {where} ORDER BY scenario, algorithm, run"
    return con.execute(sql + (f", {order}" if order else "")).df()


def _groups(df: pd.DataFrame) -> dict[MissionKey, pd.DataFrame]:
    """The rows of each mission (`df` sorted by mission), as slices: no group-by per mission."""
    keys = list(zip(df["scenario"], df["algorithm"], df["run"], strict=True))
    cuts = [i for i in range(1, len(keys)) if keys[i] != keys[i - 1]]
    rows = df.drop(columns=["scenario", "algorithm", "run"])
    return {(keys[a][0], keys[a][1], int(keys[a][2])): rows.iloc[a:b].reset_index(drop=True)
            for a, b in zip([0, *cuts], [*cuts, len(keys)], strict=True) if b > a}


def resample(t_s: np.ndarray, pos_m: np.ndarray, hz: float) -> Track:
    """Positions at t = 0, 1/hz, ... up to the last log time, then the final state."""
    end = float(t_s[-1])
    grid = np.arange(0.0, end, 1.0 / hz)
    pts = np.column_stack([np.interp(grid, t_s, pos_m[:, k]) for k in range(3)])
    return Track(hz, np.vstack([pts, pos_m[-1:]]), end)


def closest_approach(t_s: np.ndarray, pos_km: np.ndarray, scenario: Mapping) -> np.ndarray:
    """(m, 2): each obstacle's smallest clearance (km) over the log and the time it occurs.

    The radius is constant per obstacle, so the closest approach is the smallest squared
    centre distance, and one square root per obstacle is taken, not one per sample.
    """
    c0, v, a = (np.asarray(scenario[k], dtype=float)
                for k in ("center_km", "velocity_kmps", "accel_kmps2"))
    t = np.ascontiguousarray(t_s, dtype=float)
    d2, at = _closest_squared(t, np.ascontiguousarray(pos_km, dtype=float), c0, v, a)
    gap = np.sqrt(d2) - np.asarray(scenario["radius_km"], dtype=float)
    return np.column_stack([gap, t[at]])


@njit(cache=True)
def _closest_squared(t: np.ndarray, pos: np.ndarray, c0: np.ndarray, v: np.ndarray,
                     a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per obstacle the smallest squared distance from the drone to its centre
    c0 + v t + a t^2 / 2, and the first sample where it occurs: one pass over the log, no
    (samples x obstacles) arrays (the paper study's replay spent a second in those)."""
    best = np.full(c0.shape[0], np.inf)
    at = np.zeros(c0.shape[0], dtype=np.int64)
    for i in range(t.shape[0]):
        half_t2 = 0.5 * t[i] * t[i]
        for j in range(c0.shape[0]):
            d2 = 0.0
            for k in range(3):
                d = pos[i, k] - (c0[j, k] + t[i] * v[j, k] + half_t2 * a[j, k])
                d2 += d * d
            if d2 < best[j]:
                best[j] = d2
                at[j] = i
    return best, at


def replay(con: duckdb.DuckDBPyConnection, scenarios: Mapping[str, Mapping],
           hz: float = REPLAY_HZ) -> Replay:
    """Every mission of the store, ready for the viewer; `scenarios` from the manifest."""
    missions = _select(con, "missions", MISSION_COLUMNS)
    steps = _groups(_select(con, "steps", STEP_COLUMNS, order="step"))
    fronts = _groups(_select(con, "fronts", FRONT_COLUMNS, f"WHERE step = {FIRST_STEP}",
                             "member"))
    # Numbers only, in mission order; the per-mission row counts cut them into missions.
    counts = con.execute("SELECT scenario, algorithm, run, count(*) FROM trajectories "
                         "GROUP BY ALL ORDER BY scenario, algorithm, run").fetchall()
    traj = con.execute("SELECT t_s, x_m, y_m, z_m FROM trajectories "
                       "ORDER BY scenario, algorithm, run, t_s").fetchnumpy()
    ends = np.cumsum([c[3] for c in counts])
    spans = {(s, a, int(r)): (int(e - n), int(e)) for (s, a, r, n), e in zip(counts, ends,
                                                                          strict=True)}
    xyz = np.column_stack([traj[k] for k in ("x_m", "y_m", "z_m")]).astype(float)
    xyz_km = xyz * 1e-3
    t_all = np.asarray(traj["t_s"], dtype=float)
    out: dict[MissionKey, MissionReplay] = {}
    empty_front = pd.DataFrame({c: [] for c in FRONT_COLUMNS})
    for s, a, r in zip(missions["scenario"], missions["algorithm"], missions["run"],
                       strict=True):
        key = (s, a, int(r))
        track, closest = None, np.empty((0, 2))
        if key in spans:
            lo, hi = spans[key]
            track = resample(t_all[lo:hi], xyz[lo:hi], hz)
            if s in scenarios:
                closest = closest_approach(t_all[lo:hi], xyz_km[lo:hi], scenarios[s])
        out[key] = MissionReplay(steps.get(key, pd.DataFrame()), track,
                                 fronts.get(key, empty_front), closest)
    used = {s: dict(scenarios[s]) for s in sorted(set(missions["scenario"])) if s in scenarios}
    return Replay(hz, log_rate(t_all, ends), missions, used, out)


def log_rate(t_s: np.ndarray, ends: np.ndarray) -> float | None:
    """Samples per second of the trajectory log: one over the median interval between
    samples of a mission (``ends``: where each mission's rows end in ``t_s``)."""
    dt = np.diff(t_s)
    if ends.size:
        dt[ends[:-1] - 1] = np.nan  # the step from one mission's last row to the next's first
    dt = dt[np.isfinite(dt) & (dt > 0)]
    return round(float(1.0 / np.median(dt)), 6) if dt.size else None
