"""The store's data dictionary: every column of every table, with its Arrow type, unit and meaning.

The run tables are built from these declarations (:func:`table`), never from types inferred
from Python values, so a column cannot change type or appear unannounced; the DuckDB catalog
carries the meanings as column comments, and ``python -m pipeline schema`` prints them.

Units are in the column names (``_km``, ``_m``, ``_s``, ``_rad``, ...); every column measured
from the wall clock ends in ``_wall_s`` and stays out of ``content_sha256``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc

from analysis import derived_columns
from analysis.columns import BOOL, F32, F64, I32, I64, RUN, STR, Column
from analysis.columns import column as _c

# The partition columns every table has: they come from the file's path, not its content.
PARTITIONS = (
    _c("scenario", STR, "", "scenario id (scenarios/<id>.toml), from the file's path"),
    _c("algorithm", STR, "", "algorithm id, from the file's path"),
)

STEPS = (
    RUN,
    _c("step", I32, "", "planning step from 1; step k places waypoint k + 1 (the start is "
       "waypoint 1); the last step is the forced leg to the goal"),
    _c("t_s", F64, "s", "planned arrival time at the waypoint (t = 0 at the start)"),
    _c("x_km", F64, "km", "waypoint x"),
    _c("y_km", F64, "km", "waypoint y"),
    _c("z_km", F64, "km", "waypoint z (up)"),
    _c("f1", F64, "km", "Eq. 1: leg to the waypoint plus the straight line from it to the goal"),
    _c("f2", F64, "rad", "turning angle between the previous leg and the leg to the waypoint"),
    _c("max_g", F64, "", "largest normalised constraint value of the waypoint's leg(s); "
       "feasible iff <= 0"),
    _c("closeness", F64, "", "TOPSIS closeness of the choice in [0, 1]; NaN when forced or when "
       "no archive member was feasible"),
    _c("feasible", BOOL, "", "the chosen waypoint satisfies every constraint (max_g <= 0)"),
    _c("forced", BOOL, "", "the last leg, to the goal, which no optimizer chooses"),
    _c("front_size", I32, "", "members of the step's final archive"),
    _c("front_feasible", I32, "", "feasible members of the step's final archive"),
    _c("n_evals", I64, "", "objective evaluations spent on the step, every attempt counted"),
    _c("speed_mps", F64, "m/s", "planned speed along the leg: the cruise speed, or less where "
       "the vehicle cannot hold it (steep descents)"),
    _c("hold_s", F64, "s", "hover at the previous waypoint before this leg (wait fallback)"),
    _c("fallback", STR, "", "none (the first solve had a feasible member), wait, resolve, or "
       "least_violation (nothing feasible was found: the least-violating member was taken)"),
    _c("attempts", I32, "", "solves made for the step (1 without a fallback)"),
    _c("fallback_evals", I64, "", "evaluations spent by the fallbacks' solves (in n_evals)"),
    _c("passed_s", F64, "s", "when the flown drone passed the waypoint (crossed the plane normal "
       "to its leg, or came within the done radius); NaN if it never did"),
    _c("solve_wall_s", F64, "s", "wall time of the step's solves (measured; not hashed)"),
)

FRONTS = (
    RUN,
    _c("step", I32, "", "planning step (as in steps)"),
    _c("member", I32, "", "row of the member in the step's final archive"),
    _c("y_km", F64, "km", "candidate waypoint y"),
    _c("z_km", F64, "km", "candidate waypoint z"),
    _c("f1", F64, "km", "raw Eq. 1 of the candidate (not penalised)"),
    _c("f2", F64, "rad", "raw turning angle of the candidate (not penalised)"),
    _c("max_g", F64, "", "largest normalised constraint value; feasible iff <= 0"),
    _c("feasible", BOOL, "", "max_g <= 0"),
    _c("chosen", BOOL, "", "the member TOPSIS (or the fallback) chose as the next waypoint"),
)

CONVERGENCE = (
    RUN,
    _c("step", I32, "", "the traced planning step: 1 (the same problem in every mission of a "
       "scenario)"),
    _c("n_evals", I64, "", "evaluations the solve had spent when the archive was taken"),
    _c("archive_size", I32, "", "archive members then"),
    _c("feasible_size", I32, "", "feasible archive members then"),
    _c("hv", F64, "", "hypervolume of the feasible members' raw (f1, f2), normalised by the "
       "ideal and nadir of the scenario's brute-force reference front, reference point "
       "(1.1, 1.1); 0 while nothing is feasible"),
    _c("igd_plus", F64, "", "IGD+ of the same to the reference front, same normalisation; "
       "NaN while nothing is feasible"),
    _c("reference_size", I32, "", "points of the reference front (planner/reference_front.py)"),
)

_XYZ = ("x", "y", "z")
TRAJECTORIES = (
    RUN,
    _c("t_s", F64, "s", "simulated time on the mission's axis (t = 0 at the start), 2 Hz rows "
       "(dynamics.SimConfig.log_hz); the last row is the final state"),
    *(_c(f"{a}_m", F32, "m", f"position {a} in the planner's frame (x 1000)") for a in _XYZ),
    *(_c(f"v{a}_mps", F32, "m/s", f"velocity {a}") for a in _XYZ),
    _c("phi_rad", F32, "rad", "roll (ZYX Euler angles)"),
    _c("theta_rad", F32, "rad", "pitch"),
    _c("psi_rad", F32, "rad", "yaw"),
    *(_c(f"{a}_radps", F32, "rad/s", f"body rate {a}") for a in ("p", "q", "r")),
    *(_c(f"{a}_ref_m", F32, "m", f"reference position {a}") for a in _XYZ),
    *(_c(f"w{k}_radps", F32, "rad/s", f"rotor {k} speed") for k in range(1, 5)),
    _c("saturated", BOOL, "", "the mixer saturated at some step since the previous row"),
)

MISSIONS = (
    RUN,
    _c("status", STR, "", "collision when the planned path or the flown trajectory enters a "
       "sphere (radius R, no margin); else done, or the flight's status (timeout, diverged)"),
    _c("reached_goal", BOOL, "", "the plan ends at the goal and the flight is done"),
    _c("success", BOOL, "", "reached the goal and the flown trajectory entered no sphere"),
    _c("path_length_km", F64, "km", "planned polyline length from start to goal (Table 6 PL)"),
    _c("straight_line_km", F64, "km", "start-goal distance: a lower bound on any path"),
    _c("planned_arrival_s", F64, "s", "planned arrival time at the goal"),
    _c("n_evals", I64, "", "objective evaluations spent on the whole mission"),
    _c("infeasible_steps", I32, "", "steps whose chosen waypoint violates a constraint"),
    _c("fallback_steps", I32, "", "steps whose feasible waypoint came from a fallback (wait or "
       "resolve)"),
    _c("planned_min_clearance_km", F64, "km", "smallest swept distance from the planned path to "
       "a sphere's surface (radius R, no margin; negative inside)"),
    _c("collisions_flown", I64, "", "distinct spheres the flown trajectory entered"),
    _c("energy_J", F64, "J", "rotor shaft energy (drag torque x rotor speed, integrated)"),
    _c("flight_time_s", F64, "s", "simulated time until done (or time-out / divergence)"),
    _c("flown_min_clearance_km", F64, "km", "smallest distance from the flown trajectory to a "
       "sphere's surface at the simulation rate (negative inside)"),
    _c("hold_total_s", F64, "s", "time the reference held at waypoints"),
    _c("int_omega2_rad2ps", F64, "rad^2/s", "integral of the sum of squared rotor speeds"),
    *(_c(f"max_err_{a}_m", F64, "m", f"largest tracking error in {a}") for a in _XYZ),
    _c("max_raise_m", F64, "m", "largest lift of a waypoint to the minimum flight altitude"),
    _c("mean_power_W", F64, "W", "energy_J / flight_time_s"),
    _c("min_z_m", F64, "m", "lowest flown altitude"),
    _c("n_steps", I64, "", "simulation steps"),
    _c("omega_peak_radps", F64, "rad/s", "highest rotor speed"),
    _c("path_length_flown_km", F64, "km", "length of the flown trajectory"),
    _c("path_length_planned_km", F64, "km", "length of the polyline flown (after the raise)"),
    *(_c(f"rms_{a}_m", F64, "m", f"RMS tracking error in {a}") for a in _XYZ),
    _c("saturated_fraction", F64, "", "share of simulation steps with a saturated mixer"),
    _c("schedule_lag_max_s", F64, "s", "largest gap between a waypoint's planned arrival and "
       "the flown passage (passed_s in steps), over the waypoints between start and goal"),
    _c("goal_lag_s", F64, "s", "the same gap at the goal, where the drone brakes to a stop that "
       "the constant-speed plan does not model"),
    _c("tilt_max_deg", F64, "deg", "largest tilt of the body"),
    _c("waypoints_raised", I64, "", "waypoints lifted to the minimum flight altitude"),
    _c("xtrack_max_m", F64, "m", "largest distance from the planned polyline"),
    _c("xtrack_rms_m", F64, "m", "RMS distance from the planned polyline"),
    _c("flight_status", STR, "", "the flight's own status: done, timeout or diverged"),
    _c("planning_wall_s", F64, "s", "wall time of all waypoint solves (measured; not hashed)"),
    _c("flight_wall_s", F64, "s", "wall time of the simulation (measured; not hashed)"),
    _c("mission_time_wall_s", F64, "s", "the paper's ET: flight_time_s + planning_wall_s"),
)

RUN_TABLES: dict[str, tuple[Column, ...]] = {
    "steps": STEPS, "fronts": FRONTS, "convergence": CONVERGENCE, "trajectories": TRAJECTORIES,
    "missions": MISSIONS,
}
# The derived tables `report` writes, declared beside the code that computes them
# (analysis/derived_columns.py; analysis/derived_tables.py builds its Arrow tables from the
# same declarations). One file per scenario and algorithm, rebuilt from the run tables, never
# hashed.
METRICS = derived_columns.METRICS
COVERAGE = derived_columns.COVERAGE
DERIVED_TABLES: dict[str, tuple[Column, ...]] = derived_columns.DERIVED

# Where and when each mission ran (pipeline.worker): one file per mission beside its run tables,
# written after them, never hashed (every time column is wall clock).  The epoch times of
# different nodes compare as well as the nodes' clocks agree.
PROVENANCE = (
    RUN,
    _c("executor", STR, "", "serial, ray-worker-writes (a worker wrote the mission's files) or "
       "ray-driver-writes (the driver did, --ray-address without --shared-store)"),
    _c("node", STR, "", "the Ray node id the mission ran on (the host name when serial)"),
    _c("host", STR, "", "the host name of the process that ran the mission"),
    _c("worker_pid", I32, "", "the process id of the worker that ran the mission"),
    _c("attempt", I32, "", "Ray's attempt number: 0 for the first try, 1 after one retry "
       "(a worker or node that died)"),
    _c("queued_wall_s", F64, "s", "when the driver submitted the mission (Unix epoch)"),
    _c("start_wall_s", F64, "s", "when the worker started it (Unix epoch)"),
    _c("end_wall_s", F64, "s", "when its run-table files were on disk (Unix epoch)"),
    _c("plan_wall_s", F64, "s", "planning, seconds (0: the mission flew a plan made for a "
       "mission of another study of the same run, pipeline.landing.PlanShare)"),
    _c("fly_wall_s", F64, "s", "flight and the tables built from it, seconds"),
    _c("write_wall_s", F64, "s", "writing the run-table files, seconds"),
)
RECORD_TABLES: dict[str, tuple[Column, ...]] = {"provenance": PROVENANCE}

# The one view the catalog makes from code rather than files (analysis/paper.py and the
# algorithms the study's files name).
ALGORITHMS = (
    _c("algorithm", STR, "", "algorithm id, as in every table's algorithm column"),
    _c("position", I32, "", "the order queries sort algorithms by (JOIN algorithms USING "
       "(algorithm) ... ORDER BY position): 1-5, the paper's column order in Tables 3-6, then "
       "the study's other algorithms by id"),
    _c("label", STR, "", "the paper's name of the algorithm"),
)
TABLE_DOCS = {
    "missions": "one row per mission: outcome, path, clearance, tracking, times",
    "steps": "one row per waypoint after the start, the goal included (forced)",
    "fronts": "every member of every step's final archive",
    "trajectories": "the flown state at 2 Hz on the mission's time axis (the flown clearance "
                    "and the flight metrics are computed at the simulation rate)",
    "convergence": "the first step's anytime trace: the archive's HV and IGD+ after every "
                   "tenth of the solve",
    "algorithms": "the paper's five algorithms in its column order, from analysis/paper.py, "
                  "then the study's other algorithms by id (no files, no partitions)",
    "metrics": "one row per mission: the first-step front's indicators (Tables 3 and 4) and "
               "the mission's outcome; written by report",
    "coverage": "one row per mission and rival algorithm: the C-metric of the first-step "
                "fronts (Table 5); written by report",
    "provenance": "one row per mission: the node, worker, attempt and wall-clock phases it "
                  "ran with (never hashed; a rerun of the mission rewrites it)",
}


def table(name: str, columns: Mapping[str, Any]) -> pa.Table:
    """Run table ``name`` from its columns, typed and ordered by the declaration.

    Columns the declaration lacks, or declared columns not given, are a programming error: a
    new column must be declared (with its unit and meaning) before it can be stored.
    """
    declared = {**RUN_TABLES, **RECORD_TABLES}[name]
    names = [c.name for c in declared]
    if set(columns) != set(names):
        extra = sorted(set(columns) - set(names))
        missing = sorted(set(names) - set(columns))
        raise AssertionError(f"{name}: undeclared columns {extra}, missing columns {missing}")
    return pa.table({c.name: pa.array(columns[c.name], type=c.type) for c in declared})


# The float columns whose NaN has a meaning (said in their doc); in every other float column of a
# run table a NaN or an infinity is a failed computation: pipeline.tasks fails the mission
# rather than store it, and verify reports it.
MAY_BE_NAN = {"steps": frozenset({"closeness", "passed_s"}),
              "convergence": frozenset({"igd_plus"})}


def nonfinite(name: str, table: pa.Table) -> list[str]:
    """``"<column> (<k> of <n>)"`` for each float column of run table ``name`` holding a value
    it may not: NaN outside :data:`MAY_BE_NAN`, or an infinity anywhere."""
    out = []
    for column in table.column_names:
        if not pa.types.is_floating(table.schema.field(column).type):
            continue
        values = table[column]
        if pc.all(pc.is_finite(values)).as_py() is not False:  # the common case: one pass
            continue
        nan = pc.sum(pc.is_nan(values)).as_py() or 0
        bad = (nan if column not in MAY_BE_NAN.get(name, ()) else 0) + \
            (pc.sum(pc.is_inf(values)).as_py() or 0)
        if bad:
            out.append(f"{column} ({bad} of {len(values)})")
    return out


def dictionary() -> dict[str, tuple[Column, ...]]:
    """Every view's columns, partition columns first (what a SQL user sees in a view)."""
    tables = {**RUN_TABLES, **RECORD_TABLES, **DERIVED_TABLES}
    return {**{name: PARTITIONS + cols for name, cols in tables.items()},
            "algorithms": ALGORITHMS}


def markdown() -> str:
    """The declared data dictionary as Markdown (docs/data-dictionary.md is this text)."""
    out = ["# Data dictionary", "",
           "Generated by `python -m pipeline schema --markdown` from `pipeline/schema.py`; "
           "`tests/test_schema.py` keeps the two equal.", "",
           "Every table is a DuckDB view over `tables/<table>/scenario=<id>/algorithm=<id>/"
           "run=<NNN>.parquet`; `scenario` and `algorithm` come from the path. Columns ending "
           "in `_wall_s` are measured from the wall clock and are not covered by "
           "`content_sha256`.", ""]
    for name, cols in dictionary().items():
        out += [f"## `{name}`", "", TABLE_DOCS[name][0].upper() + TABLE_DOCS[name][1:] + ".", "",
                "| column | type | unit | meaning |", "| --- | --- | --- | --- |"]
        out += [f"| `{c.name}` | {c.type} | {c.unit} | {c.doc} |" for c in cols]
        out.append("")
    return "\n".join(out)
