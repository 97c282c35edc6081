"""The derived tables `metrics` and `coverage`, computed from the run tables' plain data.

`derived_tables(fronts, missions)` takes every complete mission's `fronts` rows (as read from
its Parquet file) and its `missions` row, applies the preprocessing and the front indicators
of docs/analysis.md section 1 and returns Arrow tables, one per table, scenario and
algorithm; pipeline.derived_writer writes them into the store and rebuilds the catalog. In
`coverage` the algorithm is A, the covering set, and `versus` is B.

The tables are a pure function of the run tables (plus the wall-clock columns copied from
`missions`). Note that the pooled reference front of a scenario, and with it every normalised
HV and IGD+, depends on which missions are given: a partial store gives different
normalisation than the finished one.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import permutations

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from analysis.derived_columns import HV_REFS, MISSION_COLUMNS, SCHEMAS
from analysis.metrics import (
    ReferenceFront,
    coverage,
    hypervolume,
    igd_plus,
    maximum_spread,
    preprocess_front,
    reference_front,
)

FIRST_STEP = 1  # Section 5: "Pareto fronts are considered at the first time-step"
FRONT_COLUMNS = ("step", "f1", "f2", "feasible")  # what `first_step` reads of a `fronts` table

MissionKey = tuple[str, str, int]  # (scenario, algorithm, run)
Groups = dict[tuple[str, str], pa.Table]  # (scenario, algorithm) -> that cell's rows, by run


@dataclass(frozen=True, eq=False)
class FirstStep:
    """One mission's first-step archive: its sizes and its preprocessed front (raw f1, f2)."""

    raw: int  # archive members at step 1
    feasible: int  # of which feasible
    front: np.ndarray  # (k, 2): feasible, unique, non-dominated, sorted by f1


def first_step(fronts: pa.Table) -> FirstStep:
    """The spec's preprocessing of a mission's `fronts` rows at step 1 (docs/analysis.md)."""
    rows = fronts.filter(pc.equal(fronts["step"], FIRST_STEP))
    F = np.column_stack([rows["f1"].to_numpy(), rows["f2"].to_numpy()])
    feasible = rows["feasible"].to_numpy(zero_copy_only=False).astype(bool)
    return FirstStep(rows.num_rows, int(feasible.sum()), preprocess_front(F, feasible))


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


# --------------------------------------------------------------------------- the tables


def derived_tables(fronts: Mapping[MissionKey, pa.Table],
                   missions: Mapping[MissionKey, Mapping]) -> dict[str, Groups]:
    """`metrics` and `coverage` from each mission's `fronts` table and `missions` row.

    Returns {table: {(scenario, algorithm): Arrow table}}; the scenario and algorithm are not
    columns, since the store keeps them in the path.
    """
    steps = {k: first_step(t) for k, t in fronts.items()}
    rows = {"metrics": metrics_rows(steps, missions), "coverage": coverage_rows(steps)}
    return {name: {cell: pa.Table.from_pylist(r, schema=SCHEMAS[name])
                   for cell, r in sorted(groups.items())}
            for name, groups in rows.items()}
