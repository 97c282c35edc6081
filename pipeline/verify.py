"""``python -m pipeline verify DIR``: re-check a finished study from its files alone.

Every mission of the manifest's config present, every file readable and matching its digest,
no stray files, the planned clearance recomputed from the steps, the flown clearance recomputed
from the 10 Hz trajectory against the true obstacle motion, and ``content_sha256`` recomputed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from pipeline import store
from pipeline.config import config_from_dict
from pipeline.tasks import RUN_TABLES, mission_specs
from planner.collision import polyline_clearance
from planner.mission import timed_polyline
from planner.world import scenario_from_resolved

# At 10 Hz the drone moves at most ~3 m between log rows, so the minimum over the log can exceed
# the simulation-rate minimum by up to about half of that; it can never be smaller.
FLOWN_TOLERANCE_KM = 0.005
# a NaN here would make every comparison below pass silently
MUST_BE_FINITE = ("path_length_km", "planned_min_clearance_km", "flown_min_clearance_km",
                  "flight_time_s", "planned_arrival_s")


def _flown_clearance(traj, scenario) -> float:
    t = traj["t_s"].to_numpy()
    p = np.column_stack([traj[k].to_numpy().astype(np.float64) for k in ("x_m", "y_m", "z_m")])
    p = p * 1e-3
    best = np.inf
    for j in range(scenario.n_obstacles):
        c = (scenario.center_km[j] + np.outer(t, scenario.velocity_kmps[j])
             + 0.5 * np.outer(t**2, scenario.accel_kmps2[j]))
        best = min(best, float(np.min(np.linalg.norm(p - c, axis=1)) - scenario.radius_km[j]))
    return best


def verify(root: Path) -> list[str]:
    """All problems found, one line each (empty when the study is sound)."""
    root = Path(root)
    manifest = store.read_manifest(root)
    if manifest is None:
        return [f"{root / 'manifest.json'}: missing or unreadable"]
    problems: list[str] = []
    cfg = config_from_dict(manifest["config"], f"{root / 'manifest.json'}: config")
    resolved = {sid: scenario_from_resolved(d) for sid, d in manifest["scenarios"].items()}
    specs = mission_specs(cfg, resolved)
    known = manifest.get("files", {})
    expected = set()
    for spec in specs:
        paths = {t: store.mission_path(root, t, *spec.key) for t in RUN_TABLES}
        expected |= {p.relative_to(root).as_posix() for p in paths.values()}
        tables = {}
        for t, path in paths.items():
            rel = path.relative_to(root).as_posix()
            if not path.exists():
                problems.append(f"{rel}: missing")
                continue
            try:
                digest = store.file_digest(path)
                tables[t] = pq.read_table(path)
            except Exception as e:
                problems.append(f"{rel}: unreadable ({type(e).__name__}: {e})")
                continue
            if rel not in known:
                problems.append(f"{rel}: not in the manifest")
            elif known[rel] != digest:
                problems.append(f"{rel}: content does not match its digest (altered)")
        if len(tables) != len(RUN_TABLES):
            continue
        m = tables["missions"].to_pylist()[0]
        steps = tables["steps"].sort_by("step")
        w = np.column_stack([np.r_[spec.scenario.start_km[k], steps[c].to_numpy()]
                             for k, c in enumerate(("x_km", "y_km", "z_km"))])
        t = np.r_[0.0, steps["t_s"].to_numpy()]
        holds = np.r_[steps["hold_s"].to_numpy(), 0.0]  # step k's hold is at waypoint k
        sc = spec.scenario
        planned = float(polyline_clearance(*timed_polyline(w, t, holds), sc.center_km,
                                           sc.velocity_kmps, sc.accel_kmps2,
                                           sc.radius_km).min())
        nan = sorted(k for k, v in m.items() if isinstance(v, float) and not np.isfinite(v)
                     and k in MUST_BE_FINITE)
        if nan:
            problems.append(f"{spec.label}: {', '.join(nan)} not finite")
        if not abs(planned - m["planned_min_clearance_km"]) <= 1e-9:
            problems.append(f"{spec.label}: planned clearance {m['planned_min_clearance_km']:.6f}"
                            f" km, recomputed {planned:.6f} km")
        if "flown_min_clearance_km" in m and len(tables["trajectories"]):
            flown = _flown_clearance(tables["trajectories"], sc)
            stored = m["flown_min_clearance_km"]
            if not stored - 1e-6 <= flown <= stored + FLOWN_TOLERANCE_KM:
                problems.append(f"{spec.label}: flown clearance {stored:.6f} km, recomputed "
                                f"{flown:.6f} km from the trajectory")
    on_disk = {p.relative_to(root).as_posix() for p in store.run_files(root)}
    for rel in sorted(on_disk - expected):
        problems.append(f"{rel}: not a mission of the config")
    if not problems:
        content = store.combine(store.content_digests(root))
        if content != manifest.get("content_sha256"):
            problems.append(f"content_sha256 {content} does not match the manifest's "
                            f"{manifest.get('content_sha256')}")
    return problems


def outcomes(root: Path) -> list[str]:
    """Successes and collisions per scenario and algorithm, one line each."""
    from pipeline.catalog import query

    cols, rows = query(root, "SELECT scenario, algorithm, count(*), count(*) FILTER (success), "
                             "count(*) FILTER (status = 'collision') FROM missions "
                             "GROUP BY ALL ORDER BY ALL")
    return [f"{s}/{a}: {ok} of {n} succeeded, {hit} collision(s)" for s, a, n, ok, hit in rows]
