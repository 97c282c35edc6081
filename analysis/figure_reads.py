"""What the report's figures read from a study's views, as plain arrays (the plots take them)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from analysis.derived_tables import FIRST_STEP
from analysis.metrics import preprocess_front
from analysis.paper import ordered
from analysis.plot_flight import Flight

TRAJECTORY_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "x_ref_m", "y_ref_m", "z_ref_m")


def fetch_arrays(con, sql: str, params: Sequence = ()) -> dict[str, np.ndarray]:
    """One query's result as {column: array}."""
    cur = con.execute(sql, list(params))
    names = [d[0] for d in cur.description]
    rows = cur.fetchall()
    return {n: np.array([r[i] for r in rows]) for i, n in enumerate(names)}


def first_step_fronts(con) -> dict[str, dict[str, dict[int, np.ndarray]]]:
    """Preprocessed first-step fronts [scenario][alg][run] of the missions in `metrics`."""
    d = fetch_arrays(con, "SELECT f.scenario, f.algorithm, f.run, f.f1, f.f2, f.feasible "
                          "FROM fronts AS f JOIN metrics AS m USING (scenario, algorithm, run) "
                          "WHERE f.step = ? ORDER BY f.scenario, f.algorithm, f.run, f.member",
                     [FIRST_STEP])
    rows: dict[tuple, list[int]] = {}
    for i, key in enumerate(zip(d["scenario"].tolist(), d["algorithm"].tolist(),
                                d["run"].tolist(), strict=True)):
        rows.setdefault(key, []).append(i)
    m = fetch_arrays(con, "SELECT scenario, algorithm, run FROM metrics ORDER BY ALL")
    out: dict[str, dict[str, dict[int, np.ndarray]]] = {}
    for key in zip(m["scenario"].tolist(), m["algorithm"].tolist(), m["run"].tolist(),
                   strict=True):
        idx = rows.get(key, [])  # a mission may have no archive rows at step 1 at all
        F = np.column_stack([d["f1"][idx], d["f2"][idx]]) if idx else np.empty((0, 2))
        feasible = d["feasible"][idx].astype(bool) if idx else np.zeros(0, dtype=bool)
        out.setdefault(key[0], {}).setdefault(key[1], {})[int(key[2])] = preprocess_front(
            F, feasible)
    return out


def read_flight(con, scenario: str, algorithm: str, run: int) -> Flight:
    cols = ", ".join(TRAJECTORY_COLUMNS)
    d = fetch_arrays(con, f"SELECT {cols} FROM trajectories WHERE scenario = ? AND "
                          "algorithm = ? AND run = ? ORDER BY t_s", [scenario, algorithm, run])
    return Flight.from_columns(d)


def read_waypoints(con, scenario: Mapping, algorithm: str, run: int) -> np.ndarray:
    d = fetch_arrays(con, "SELECT x_km, y_km, z_km FROM steps WHERE scenario = ? AND "
                          "algorithm = ? AND run = ? ORDER BY step",
                     [scenario["id"], algorithm, run])
    return np.vstack([scenario["start_km"], np.column_stack([d["x_km"], d["y_km"], d["z_km"]])])


CONVERGENCE = """
SELECT scenario, algorithm, run, n_evals, hv FROM convergence ORDER BY ALL
"""


def convergence_traces(con) -> dict[str, dict[str, np.ndarray]]:
    """{scenario: {algorithm: (runs, points, 2) array of (n_evals, hv)}}; empty when the store
    has no convergence table (stores of the first version)."""
    try:
        d = fetch_arrays(con, CONVERGENCE)
    except Exception:  # noqa: BLE001 - no such view: nothing to draw
        return {}
    out: dict[str, dict[str, np.ndarray]] = {}
    for s in sorted(set(d["scenario"])):
        for a in ordered(set(d["algorithm"][d["scenario"] == s])):
            sel = (d["scenario"] == s) & (d["algorithm"] == a)
            runs = sorted(set(d["run"][sel]))
            per = [np.column_stack([d["n_evals"][sel & (d["run"] == r)],
                                    d["hv"][sel & (d["run"] == r)]]) for r in runs]
            n = min(len(p) for p in per)
            out.setdefault(s, {})[a] = np.stack([p[:n] for p in per]).astype(float)
    return out
