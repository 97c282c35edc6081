"""The mission viewer: its data (every mission of the store, encoded) and its list of missions.

The page replays what analysis.replay computed; assets/viewer.js draws it. Each mission is
reachable from the page itself, by the three selectors or by a row of the missions table.
"""

from __future__ import annotations

import numpy as np

from analysis import paper
from analysis.html import encode
from analysis.html.markup import cell, esc, row, table, tag
from analysis.replay import Replay

# Headings of the missions table, by column; the others keep their names.
LABELS = {"path_length_km": "path (km)", "straight_line_km": "straight line (km)",
          "flight_time_s": "flight (s)", "mission_time_wall_s": "ET (s)",
          "planned_min_clearance_km": "planned min clearance (km)",
          "flown_min_clearance_km": "flown min clearance (km)",
          "collisions_flown": "spheres entered", "infeasible_steps": "infeasible steps",
          "fallback_steps": "fallback steps", "hold_total_s": "hold (s)",
          "schedule_lag_max_s": "max schedule lag (s)", "xtrack_max_m": "max cross-track (m)",
          "reached_goal": "reached goal"}


def key(s: str, a: str, r: int) -> str:
    return f"{s}/{a}/{int(r)}"


def _flags(*columns) -> str:
    """One digit per row: bit 0 the first column, bit 1 the second."""
    bits = sum(np.asarray(c, dtype=bool).astype(int) << i for i, c in enumerate(columns))
    return "".join(str(int(b)) for b in np.atleast_1d(bits))


def _scenario(sc: dict) -> dict:
    world = sc.get("world", {})
    return {"start": sc["start_km"], "goal": sc["goal_km"], "c0": sc["center_km"],
            "v": sc["velocity_kmps"], "a": sc["accel_kmps2"], "r": sc["radius_km"],
            "z": list(world.get("z_range_km", (0.0, 6.0)))}


def _ordered(rp: Replay) -> list[tuple[str, str, int]]:
    """Missions in the paper's order: scenario, then the paper's algorithm order, then run."""
    m = rp.missions
    keys = list(zip(m["scenario"], m["algorithm"], m["run"].astype(int), strict=True))
    rank = {a: i for i, a in enumerate(paper.ordered(set(m["algorithm"])))}
    return sorted(keys, key=lambda k: (k[0], rank[k[1]], k[2]))


def payload(rp: Replay) -> dict:
    """The JSON the viewer reads: scenarios, then one entry per mission in the paper's order."""
    rows = {key(s, a, r): i for i, (s, a, r) in enumerate(
        zip(rp.missions["scenario"], rp.missions["algorithm"], rp.missions["run"],
            strict=True))}
    fields = [c for c in rp.missions.columns if c not in ("scenario", "algorithm", "run")]
    missions = []
    for s, a, r in _ordered(rp):
        mr = rp.by_mission[(s, a, r)]
        rec = rp.missions.iloc[rows[key(s, a, r)]]
        entry = {"s": s, "a": a, "r": r,
                 "info": {c: (rec[c] if isinstance(rec[c], str) else
                              bool(rec[c]) if isinstance(rec[c], bool | np.bool_) else
                              encode.number(rec[c])) for c in fields},
                 "closest": [[encode.number(g, 5), encode.number(t, 6)] for g, t in mr.closest]}
        st = mr.steps
        if len(st):
            entry["wp"] = encode.floats(np.column_stack([st[c] for c in
                                                         ("t_s", "x_km", "y_km", "z_km")]), 5)
            entry["wpFeasible"] = _flags(st["feasible"]) if "feasible" in st else ""
        if mr.track is not None:
            entry["track"] = {**encode.track(mr.track.pos_m),
                              "end": encode.number(mr.track.end_s, 7)}
        fr = mr.front
        if len(fr):
            entry["front"] = encode.floats(np.column_stack([fr["f1"], fr["f2"]]), 6)
            entry["frontFlags"] = _flags(fr["feasible"], fr["chosen"])
        missions.append(entry)
    s_ids = sorted({m["s"] for m in missions})
    default = next((m for m in missions if m["s"] == s_ids[-1] and m["a"] == paper.PROPOSED),
                   missions[0] if missions else None)
    return {"hz": rp.hz, "logHz": rp.log_hz,
            "labels": {a: paper.label(a) for a in set(rp.missions["algorithm"])},
            "scenarios": {s: _scenario(sc) for s, sc in rp.scenarios.items()},
            "missions": missions,
            "default": key(default["s"], default["a"], default["r"]) if default else None}


def missions_table(rp: Replay) -> str:
    """Every mission as a row; a click on one opens it in the viewer (data-key)."""
    m = rp.missions
    cols = [c for c in m.columns if c not in ("scenario", "algorithm", "run")]
    index = {key(s, a, r): i for i, (s, a, r) in enumerate(
        zip(m["scenario"], m["algorithm"], m["run"], strict=True))}
    rows = []
    for s, a, r in _ordered(rp):
        rec = m.iloc[index[key(s, a, r)]]
        cells = [tag("td", esc(s)), tag("td", esc(paper.label(a))), cell(int(r))]
        cells += [cell(rec[c]) for c in cols]
        rows.append(row(cells, data_key=key(s, a, r), tabindex="0"))
    header = ["scenario", "algorithm", "run", *[LABELS.get(c, c) for c in cols]]
    return table(header, rows, name="missions")
