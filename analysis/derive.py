"""Derived tables `metrics` and `coverage` from a study's run tables (DESIGN.md section 3.2).

`derive(root)` reads the first-step archives (`fronts`, step = 1) and the `missions` rows of every
complete mission straight from the Parquet files, computes the front indicators of
specs/analysis.md section 1 and writes

    DIR/tables/metrics/scenario=<id>/algorithm=<id>/part.parquet    one row per run
    DIR/tables/coverage/scenario=<id>/algorithm=<id>/part.parquet   C(algorithm, versus) per run

then rebuilds the DuckDB catalog so both are views. The files sit one per scenario x algorithm
because the catalog reads every table with the same two hive partitions (pipeline.catalog.HIVE);
in `coverage` the path's algorithm is A, the covering set, and `versus` is B.

The tables are a pure function of the run tables (plus the wall-clock columns copied from
`missions`), so they are rebuilt on every call and never hashed. Note that the pooled reference
front of a scenario, and with it every normalised HV and IGD+, depends on which missions are in
the store: a partial store gives different normalisation than the finished one.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from itertools import permutations
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from analysis.metrics import (
    ReferenceFront,
    coverage,
    hypervolume,
    igd_plus,
    maximum_spread,
    preprocess_front,
    reference_front,
)
from pipeline import store
from pipeline.catalog import build_catalog

DERIVED_TABLES = ("metrics", "coverage")
FIRST_STEP = 1  # Section 5: "Pareto fronts are considered at the first time-step"
HV_REFS = {"hv_ref_1_1": (1.1, 1.1), "hv_ref_1_0": (1.0, 1.0)}  # spec 1.2: default, paper scale
PART = "part.parquet"
# What the metrics table copies from the mission row, so SQL reaches indicators and outcomes
# in one place. The wall-clock columns keep their `_wall_s` suffix (DESIGN 3.2).
MISSION_COLUMNS = ("status", "reached_goal", "collisions_flown", "flown_min_clearance_km",
                   "path_length_km", "flight_time_s", "planning_wall_s", "mission_time_wall_s")
_RUN_FILE = re.compile(r"scenario=([^/]+)/algorithm=([^/]+)/run=(\d+)\.parquet$")

MissionKey = tuple[str, str, int]  # (scenario, algorithm, run)


# --------------------------------------------------------------------------- the store


def complete_missions(root: Path) -> list[MissionKey]:
    """Every mission whose four run tables are all on disk, sorted by key.

    The `missions` file is written last, so it alone marks completion; the other three are
    checked too because a repaired or hand-edited store may lack one of them.
    """
    folder = Path(root) / "tables" / "missions"
    keys = []
    for path in folder.rglob("*.parquet") if folder.exists() else []:
        m = _RUN_FILE.search(path.relative_to(folder).as_posix())
        if m and store.TMP_MARK not in path.name:
            key = (m.group(1), m.group(2), int(m.group(3)))
            if store.is_complete(root, key):
                keys.append(key)
    return sorted(keys)


@dataclass(frozen=True, eq=False)
class FirstStep:
    """One mission's first-step archive: its sizes and its preprocessed front (raw f1, f2)."""

    raw: int  # archive members at step 1
    feasible: int  # of which feasible
    front: np.ndarray  # (k, 2): feasible, unique, non-dominated, sorted by f1


def first_step(fronts: pa.Table) -> FirstStep:
    """The spec's preprocessing of a mission's `fronts` rows at step 1 (specs/analysis.md)."""
    rows = fronts.filter(pc.equal(fronts["step"], FIRST_STEP))
    F = np.column_stack([rows["f1"].to_numpy(), rows["f2"].to_numpy()])
    feasible = rows["feasible"].to_numpy(zero_copy_only=False).astype(bool)
    return FirstStep(rows.num_rows, int(feasible.sum()), preprocess_front(F, feasible))


def read_first_steps(root: Path, keys: Iterable[MissionKey]) -> dict[MissionKey, FirstStep]:
    cols = ["step", "f1", "f2", "feasible"]
    return {k: first_step(pq.read_table(store.mission_path(root, "fronts", *k), columns=cols))
            for k in keys}


def read_missions(root: Path, keys: Iterable[MissionKey]) -> dict[MissionKey, dict]:
    """The single `missions` row of each mission, as a dict."""
    return {k: pq.read_table(store.mission_path(root, "missions", *k)).to_pylist()[0]
            for k in keys}


# --------------------------------------------------------------------------- indicators


def front_metrics(fs: FirstStep, ref: ReferenceFront) -> dict[str, float | int]:
    """The indicators of one preprocessed front against its scenario's pooled reference."""
    F = fs.front
    row: dict[str, float | int] = {
        "front_size_raw": fs.raw,
        "front_size_feasible": fs.feasible,
        "front_size": int(F.shape[0]),
        "ms_diagonal": maximum_spread(F, "diagonal"),
        "ms_zitzler": maximum_spread(F, "zitzler"),
        "ms_normalized": maximum_spread(F, "normalized", R=ref.points),
    }
    has_ref = ref.points.shape[0] > 0
    normalized = ref.normalize(F) if has_ref else F
    for name, r in HV_REFS.items():
        row[name] = hypervolume(normalized, r) if has_ref else 0.0
    # IGD+ in the normalised space (spec 1.4: "use the normalized R_s as Z"); an empty front
    # approximates nothing, so it is inf; with an empty reference it is undefined (NaN).
    row["igd_plus"] = igd_plus(normalized, ref.normalize(ref.points)) if has_ref else np.nan
    row["reference_size"] = int(ref.points.shape[0])
    for j, name in enumerate(("f1", "f2")):
        row[f"ideal_{name}"] = float(ref.ideal[j])
        row[f"nadir_{name}"] = float(ref.nadir[j])
    return row


def scenario_reference(fronts: Mapping[MissionKey, FirstStep], scenario: str) -> ReferenceFront:
    """R_s: the non-dominated union of every preprocessed first-step front of the scenario."""
    return reference_front(fs.front for k, fs in sorted(fronts.items()) if k[0] == scenario)


def metrics_rows(fronts: Mapping[MissionKey, FirstStep],
                 missions: Mapping[MissionKey, dict]) -> dict[tuple[str, str], list[dict]]:
    """Rows of the `metrics` table grouped by (scenario, algorithm), each sorted by run."""
    out: dict[tuple[str, str], list[dict]] = {}
    refs = {s: scenario_reference(fronts, s) for s in sorted({k[0] for k in fronts})}
    for key in sorted(fronts):
        s, a, r = key
        row = {"run": r, **front_metrics(fronts[key], refs[s])}
        mission = missions.get(key, {})
        for col in MISSION_COLUMNS:
            row[col] = mission.get(col)
        out.setdefault((s, a), []).append(row)
    return out


def coverage_rows(fronts: Mapping[MissionKey, FirstStep]) -> dict[tuple[str, str], list[dict]]:
    """C(A, B) for every scenario, run and ordered pair A != B, runs paired by run index.

    C is NULL when B's front is empty (nothing to cover; spec 1.3 says NaN, and NULL is what
    SQL aggregates skip); 0 when only A's is empty. A run that one side lacks is left out.
    """
    out: dict[tuple[str, str], list[dict]] = {}
    scenarios = sorted({k[0] for k in fronts})
    for s in scenarios:
        algs = sorted({k[1] for k in fronts if k[0] == s})
        for a, b in permutations(algs, 2):
            runs = sorted({k[2] for k in fronts if k[:2] == (s, a)}
                          & {k[2] for k in fronts if k[:2] == (s, b)})
            for r in runs:
                A, B = fronts[(s, a, r)].front, fronts[(s, b, r)].front
                c = coverage(A, B)
                out.setdefault((s, a), []).append({
                    "run": r, "versus": b, "c": None if np.isnan(c) else c,
                    "size": int(A.shape[0]), "versus_size": int(B.shape[0]),
                })
    for rows in out.values():
        rows.sort(key=lambda row: (row["run"], row["versus"]))
    return out


# --------------------------------------------------------------------------- writing

_METRICS_SCHEMA = pa.schema(
    [("run", pa.int32()), ("front_size_raw", pa.int32()), ("front_size_feasible", pa.int32()),
     ("front_size", pa.int32())]
    + [(c, pa.float64()) for c in ("ms_diagonal", "ms_zitzler", "ms_normalized", *HV_REFS,
                                   "igd_plus")]
    + [("reference_size", pa.int32())]
    + [(c, pa.float64()) for c in ("ideal_f1", "ideal_f2", "nadir_f1", "nadir_f2")]
    + [("status", pa.string()), ("reached_goal", pa.bool_()), ("collisions_flown", pa.int64())]
    + [(c, pa.float64()) for c in ("flown_min_clearance_km", "path_length_km", "flight_time_s",
                                   "planning_wall_s", "mission_time_wall_s")]
)
_COVERAGE_SCHEMA = pa.schema([("run", pa.int32()), ("versus", pa.string()), ("c", pa.float64()),
                              ("size", pa.int32()), ("versus_size", pa.int32())])
SCHEMAS = {"metrics": _METRICS_SCHEMA, "coverage": _COVERAGE_SCHEMA}


def derived_path(root: Path, table: str, scenario: str, algorithm: str) -> Path:
    return (Path(root) / "tables" / table / f"scenario={scenario}" / f"algorithm={algorithm}"
            / PART)


def _write(root: Path, table: str, groups: dict[tuple[str, str], list[dict]]) -> set[Path]:
    written = set()
    for (s, a), rows in sorted(groups.items()):
        path = derived_path(root, table, s, a)
        store.write_table(pa.Table.from_pylist(rows, schema=SCHEMAS[table]), path)
        written.add(path)
    return written


def _prune(root: Path, table: str, keep: set[Path]) -> None:
    """Drop files of an earlier derivation that this one did not rewrite, and empty folders."""
    folder = Path(root) / "tables" / table
    if not folder.exists():
        return
    for path in folder.rglob("*"):
        if path.is_file() and path not in keep:
            path.unlink()
    for d in sorted((p for p in folder.rglob("*") if p.is_dir()), key=lambda p: -len(p.parts)):
        if not any(d.iterdir()):
            d.rmdir()
    if not any(folder.iterdir()):
        folder.rmdir()


@dataclass(frozen=True)
class DeriveSummary:
    missions: int  # complete missions the tables were derived from
    metrics_rows: int
    coverage_rows: int


def derive(root: Path) -> DeriveSummary:
    """(Re)build `metrics` and `coverage` for every complete mission, then the catalog."""
    root = Path(root)
    keys = complete_missions(root)
    fronts = read_first_steps(root, keys)
    groups = {"metrics": metrics_rows(fronts, read_missions(root, keys)),
              "coverage": coverage_rows(fronts)}
    for table, rows in groups.items():
        _prune(root, table, _write(root, table, rows))
    build_catalog(root)
    return DeriveSummary(len(keys), *(sum(map(len, groups[t].values())) for t in DERIVED_TABLES))
