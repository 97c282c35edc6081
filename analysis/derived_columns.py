"""The derived tables' columns, declared once: `metrics` and `coverage` (docs/analysis.md 1).

analysis.derived_tables builds its Arrow tables from these declarations, pipeline.schema puts
them in the data dictionary (the catalog's column comments, ``python -m pipeline schema`` and
docs/data-dictionary.md).  Plain declarations only, so that the store's schema does not import
the indicators.
"""

from __future__ import annotations

from analysis.columns import BOOL, F64, I32, I64, RUN, STR, Column, arrow_schema
from analysis.columns import column as _c

HV_REFS = {"hv_ref_1_1": (1.1, 1.1), "hv_ref_1_0": (1.0, 1.0)}  # spec 1.2: default, paper scale

_FRONT = "the first-step archive's front (feasible, unique, non-dominated; docs/analysis.md 1)"
# What the metrics table copies from the mission row, so SQL reaches indicators and outcomes
# in one place. The wall-clock columns keep their `_wall_s` suffix (docs/design.md section 3.2);
# the types are the missions table's (tests/test_schema.py checks).
COPIED = (
    _c("status", STR, "", "copied from missions"),
    _c("reached_goal", BOOL, "", "copied from missions"),
    _c("collisions_flown", I64, "", "copied from missions"),
    _c("flown_min_clearance_km", F64, "km", "copied from missions"),
    _c("path_length_km", F64, "km", "copied from missions"),
    _c("flight_time_s", F64, "s", "copied from missions"),
    _c("planning_wall_s", F64, "s", "copied from missions (measured)"),
    _c("mission_time_wall_s", F64, "s", "copied from missions (measured)"),
)
MISSION_COLUMNS = tuple(c.name for c in COPIED)

METRICS: tuple[Column, ...] = (
    RUN,
    _c("front_size_raw", I32, "", "members of the first-step archive"),
    _c("front_size_feasible", I32, "", "of which feasible"),
    _c("front_size", I32, "", f"points of {_FRONT}"),
    _c("ms_diagonal", F64, "", "maximum spread: the front's bounding-box diagonal, raw units "
       "(Table 3)"),
    _c("ms_zitzler", F64, "", "maximum spread as Zitzler defines it"),
    _c("ms_normalized", F64, "", "maximum spread normalised by the scenario's reference front"),
    _c("hv_ref_1_1", F64, "", "hypervolume of the normalised front, reference point (1.1, 1.1) "
       "(Table 4)"),
    _c("hv_ref_1_0", F64, "", "the same with reference point (1, 1)"),
    _c("igd_plus", F64, "", "IGD+ to the scenario's pooled reference front, normalised; inf for "
       "an empty front"),
    _c("reference_size", I32, "", "points of the scenario's pooled reference front"),
    _c("ideal_f1", F64, "km", "ideal point of the reference front, f1"),
    _c("ideal_f2", F64, "rad", "ideal point of the reference front, f2"),
    _c("nadir_f1", F64, "km", "nadir point of the reference front, f1"),
    _c("nadir_f2", F64, "rad", "nadir point of the reference front, f2"),
    *COPIED,
)
COVERAGE: tuple[Column, ...] = (
    RUN,
    _c("versus", STR, "", "algorithm B: the front covered; the path's algorithm is A"),
    _c("c", F64, "", "C(A, B): the share of B's first-step front weakly dominated by A's "
       "(Table 5); NULL when B's front is empty"),
    _c("size", I32, "", "points of A's front"),
    _c("versus_size", I32, "", "points of B's front"),
)
DERIVED: dict[str, tuple[Column, ...]] = {"metrics": METRICS, "coverage": COVERAGE}
SCHEMAS = {name: arrow_schema(cols) for name, cols in DERIVED.items()}
