"""One mission as a pure function: plan, fly, verify, and return small Arrow tables.

``run_mission(spec)`` writes nothing; the driver writes what it returns (docs/design.md section 4).
Its result depends only on (config, scenario, algorithm, run, code): the seeds are keyed by name.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa

from analysis.metrics import first_step_hv, igd_plus, normalize
from pipeline import schema
from pipeline.config import StudyConfig
from pipeline.seeds import mission_entropy, step_rng
from planner.mission import MissionPlan, plan_mission
from planner.plugin_ids import algorithm_id  # a plugin's spec -> its path-safe store id
from planner.problem import SpeedEnvelope
from planner.reference_front import first_step_front

if TYPE_CHECKING:
    from dynamics import FlightResult
from planner.world import Scenario

# missions last: its file marks a mission complete
RUN_TABLES = ("steps", "fronts", "convergence", "trajectories", "missions")
FAULT_ENV = "QUADMVO_FAULT_DIE_ONCE"  # test hook: path of a marker; a Ray worker's first task dies


@dataclass(frozen=True)
class MissionSpec:
    """What a worker needs: the resolved config and scenario, the algorithm and the run."""

    config: StudyConfig
    scenario: Scenario
    algorithm: str
    run: int

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.scenario.id, self.algorithm, self.run)

    @property
    def label(self) -> str:
        return f"{self.scenario.id}/{self.algorithm}/run={self.run:03d}"


def mission_specs(cfg: StudyConfig,
                  scenarios: dict[str, Scenario] | None = None) -> list[MissionSpec]:
    """Every mission of a study, sorted by key (scenario, algorithm, run).

    ``scenarios`` gives already resolved scenarios (a manifest's); else they are loaded.
    """
    scenarios = scenarios or {sid: cfg.scenario(sid) for sid in cfg.scenarios}
    return [MissionSpec(cfg, scenarios[s], a, r) for s in sorted(cfg.scenarios)
            for a in sorted(map(algorithm_id, cfg.algorithms)) for r in range(cfg.runs)]


def maybe_die() -> None:
    """The test hook of FAULT_ENV; called by the Ray task only (pipeline.worker.execute_many),
    never in the driver, whose warm-up flies missions too."""
    marker = os.environ.get(FAULT_ENV)
    if marker and not os.path.exists(marker):
        with open(marker, "w") as fh:
            fh.write(str(os.getpid()))
        os._exit(1)  # a hard worker death, as a crash or the OOM killer would cause


_ENVELOPES: dict[str, SpeedEnvelope] = {}  # per worker process: flight options -> envelope


def envelope_for(cfg: StudyConfig, scenario: Scenario) -> SpeedEnvelope:
    """The configured vehicle's speed along a leg, by its climb (dynamics.speed_envelope),
    computed once per worker for each set of flight options (it costs milliseconds, a
    mission asks twice)."""
    from dynamics import speed_envelope

    options = cfg.flight_options(scenario)
    key = json.dumps(options, sort_keys=True, default=repr)
    if key not in _ENVELOPES:
        _ENVELOPES[key] = SpeedEnvelope(*speed_envelope(**options))
    return _ENVELOPES[key]


_REFERENCES: dict[str, np.ndarray] = {}  # per worker process: scenario + world -> front


def reference_front(cfg: StudyConfig, scenario: Scenario) -> np.ndarray:
    """The scenario's brute-force first-step front (planner.reference_front), computed once
    per worker for each scenario and world: the yardstick of the convergence table."""
    envelope = envelope_for(cfg, scenario)
    key = hashlib.sha256(json.dumps(scenario.to_dict(), sort_keys=True).encode()
                         + envelope.speed_mps.tobytes()).hexdigest()
    if key not in _REFERENCES:
        _REFERENCES[key] = first_step_front(scenario, envelope)
    return _REFERENCES[key]


def _planning_inputs(spec: MissionSpec) -> tuple[list[int], dict]:
    """Everything a mission's plan depends on: its seed entropy and the planner's arguments
    (the config's protocol, the scenario, the vehicle's speed along a leg)."""
    cfg = spec.config
    entropy = mission_entropy(cfg.seed, spec.scenario.id, spec.algorithm, spec.run)
    return entropy, {"scenario": spec.scenario, "algorithm": spec.algorithm,
                     "pop_size": cfg.pop_size, "iterations": cfg.iterations,
                     "variant": cfg.variant, "params": cfg.params(spec.algorithm),
                     "envelope": envelope_for(cfg, spec.scenario)}


def plan_for(spec: MissionSpec, progress=None) -> MissionPlan:
    """Plan one mission under its config's protocol, with its name-keyed seeds, timing each
    leg at the speed the configured vehicle holds along it."""
    entropy, args = _planning_inputs(spec)
    return plan_mission(**args, step_rng=lambda k, attempt: step_rng(entropy, k, attempt),
                        progress=progress)


def plan_key(spec: MissionSpec) -> str:
    """A digest of everything :func:`plan_for` hands the planner: two missions with the same
    key get the same plan, bit for bit, whatever study they belong to (the reading family's
    flight-pid study plans exactly as the paper study does).  The pickle holds every value
    (the scenario's arrays byte for byte); missions that differ in any input differ here."""
    return hashlib.sha256(pickle.dumps(_planning_inputs(spec), protocol=5)).hexdigest()


def fly_plan(cfg: StudyConfig, plan: MissionPlan, **options) -> FlightResult:
    """Fly a plan on its schedule: the config's flight options, the world's cruise speed, and
    the planned arrivals and holds (one timing model for plan and flight)."""
    from dynamics import fly  # imported here so planning-only tools do not pay for numba

    sc = plan.scenario
    return fly(plan.waypoints_km, sc.obstacles(), **{
        **cfg.flight_options(sc), "schedule_s": plan.times_s, "hold_s": plan.holds_s,
        **options})


class NonFiniteError(FloatingPointError):
    """A run table holds a NaN or an infinity where the schema allows none."""


def run_mission(spec: MissionSpec, plan: MissionPlan | None = None) -> dict[str, pa.Table]:
    """Plan, fly and verify one mission; return its four run tables.  ``plan``: the mission's
    plan when it is already made (:func:`plan_key`), which is then flown as it is.

    A NaN or infinite objective, constraint or flown state fails the mission (NonFiniteError
    naming the columns) instead of being stored as a result.
    """
    plan = plan_for(spec) if plan is None else plan
    t0 = time.perf_counter()
    flight = fly_plan(spec.config, plan)
    flight_wall = time.perf_counter() - t0
    tables = tables_for(spec.run, plan, flight, reference_front(spec.config, spec.scenario),
                        flight_wall)
    bad = [f"{name}.{col}" for name, t in tables.items() for col in schema.nonfinite(name, t)]
    if bad:
        raise NonFiniteError(f"NaN or infinite values in {', '.join(bad[:4])}"
                             + (f" and {len(bad) - 4} more columns" if len(bad) > 4 else ""))
    return tables


def tables_for(run: int, plan: MissionPlan, flight: FlightResult, reference: np.ndarray,
               flight_wall_s: float) -> dict[str, pa.Table]:
    """The run tables of a planned and flown mission (``reference``: the scenario's
    first-step front)."""
    return {
        "steps": steps_table(run, plan, flight.passed_s),
        "fronts": fronts_table(run, plan),
        "convergence": convergence_table(run, plan, reference),
        "trajectories": trajectory_table(run, flight.log),
        "missions": missions_table(run, plan, flight.metrics, flight_wall_s),
    }


def steps_table(run: int, plan: MissionPlan, passed_s: np.ndarray) -> pa.Table:
    """One row per planned waypoint after the start; ``passed_s`` (n,) is when the flown
    drone passed each waypoint."""
    s = plan.steps
    return schema.table("steps", {
        "run": np.full(len(s), run, dtype=np.int32),
        "step": np.array([x.step for x in s], dtype=np.int32),
        "t_s": np.array([x.t_s for x in s]),
        "x_km": np.array([x.point_km[0] for x in s]),
        "y_km": np.array([x.point_km[1] for x in s]),
        "z_km": np.array([x.point_km[2] for x in s]),
        "f1": np.array([x.f[0] for x in s]),
        "f2": np.array([x.f[1] for x in s]),
        "max_g": np.array([x.max_g for x in s]),
        "closeness": np.array([x.closeness for x in s]),
        "feasible": np.array([x.feasible for x in s]),
        "forced": np.array([x.forced for x in s]),
        "front_size": np.array([len(x.archive_f) for x in s], dtype=np.int32),
        "front_feasible": np.array([int(x.archive_feasible.sum()) for x in s], dtype=np.int32),
        "n_evals": np.array([x.n_evals for x in s], dtype=np.int64),
        "speed_mps": np.array([x.speed_mps for x in s]),
        "hold_s": np.array([x.hold_s for x in s]),
        "fallback": [x.fallback for x in s],
        "attempts": np.array([x.attempts for x in s], dtype=np.int32),
        "fallback_evals": np.array([x.fallback_evals for x in s], dtype=np.int64),
        "passed_s": np.asarray(passed_s[1:], dtype=np.float64),
        "solve_wall_s": np.array([x.solve_wall_s for x in s]),
    })


def fronts_table(run: int, plan: MissionPlan) -> pa.Table:
    rows = [x for x in plan.steps if not x.forced]
    sizes = [len(x.archive_f) for x in rows]
    chosen = np.concatenate([np.arange(k) == x.chosen for k, x in zip(sizes, rows, strict=True)])
    cat = np.concatenate
    return schema.table("fronts", {
        "run": np.full(sum(sizes), run, dtype=np.int32),
        "step": np.repeat([x.step for x in rows], sizes).astype(np.int32),
        "member": cat([np.arange(k) for k in sizes]).astype(np.int32),
        "y_km": cat([x.archive_km[:, 1] for x in rows]),
        "z_km": cat([x.archive_km[:, 2] for x in rows]),
        "f1": cat([x.archive_f[:, 0] for x in rows]),
        "f2": cat([x.archive_f[:, 1] for x in rows]),
        "max_g": cat([x.archive_max_g for x in rows]),
        "feasible": cat([x.archive_feasible for x in rows]),
        "chosen": chosen,
    })


def convergence_table(run: int, plan: MissionPlan, reference: np.ndarray) -> pa.Table:
    """The first step's anytime trace: HV and IGD+ of the archive's feasible members after
    every tenth of the solve, against the scenario's reference front (its ideal and nadir
    normalise both; HV reference point 1.1, 1.1; IGD+ NaN while nothing is feasible)."""
    trace = plan.steps[0].trace
    hv, igd = [], []
    if reference.shape[0]:  # the same box and normalised reference for every snapshot
        lo, hi = reference.min(axis=0), reference.max(axis=0)
        normalized_reference = normalize(reference, lo, hi)
    for snap in trace:
        hv.append(first_step_hv(snap.feasible_f, reference))
        if snap.feasible_f.shape[0] and reference.shape[0]:
            igd.append(igd_plus(normalize(snap.feasible_f, lo, hi), normalized_reference))
        else:
            igd.append(float("nan"))
    return schema.table("convergence", {
        "run": np.full(len(trace), run, dtype=np.int32),
        "step": np.full(len(trace), plan.steps[0].step, dtype=np.int32),
        "n_evals": np.array([x.n_evals for x in trace], dtype=np.int64),
        "archive_size": np.array([x.size for x in trace], dtype=np.int32),
        "feasible_size": np.array([x.feasible_f.shape[0] for x in trace], dtype=np.int32),
        "hv": np.array(hv, dtype=np.float64),
        "igd_plus": np.array(igd, dtype=np.float64),
        "reference_size": np.full(len(trace), reference.shape[0], dtype=np.int32),
    })


def trajectory_table(run: int, log: dict[str, np.ndarray]) -> pa.Table:
    """The flight log (``SimConfig.log_hz``, 2 Hz); float32 keeps 250 missions small
    (centimetre precision at 20 km)."""
    n = len(log["t_s"])
    cols: dict[str, np.ndarray] = {"run": np.full(n, run, dtype=np.int32)}
    for k, v in log.items():
        v = np.asarray(v)
        if k == "t_s":
            cols[k] = v.astype(np.float64)
        elif v.dtype == bool or k == "saturated":
            cols[k] = v.astype(bool)
        else:
            cols[k] = v.astype(np.float32)
    return schema.table("trajectories", cols)


def missions_table(run: int, plan: MissionPlan, metrics: dict, flight_wall_s: float) -> pa.Table:
    sc = plan.scenario
    flown = metrics.get("status", "unknown")
    reached = bool(plan.reached_goal and flown == "done")
    collided = plan.planned_min_clearance_km < 0.0 or metrics["collisions_flown"] > 0
    status = "collision" if collided else ("done" if reached else str(flown))
    row = {
        "run": np.array([run], dtype=np.int32),
        "status": [status],
        "reached_goal": [reached],
        "success": [reached and metrics["collisions_flown"] == 0],
        "path_length_km": [plan.path_length_km],
        "straight_line_km": [sc.straight_line_km()],
        "planned_arrival_s": [float(plan.times_s[-1])],
        "n_evals": np.array([plan.n_evals], dtype=np.int64),
        "infeasible_steps": np.array([plan.infeasible_steps], dtype=np.int32),
        "fallback_steps": np.array([sum(x.fallback in ("wait", "resolve") for x in plan.steps)],
                                   dtype=np.int32),
        "planned_min_clearance_km": [plan.planned_min_clearance_km],
    }
    row.update({k: [v] for k, v in metrics.items() if k != "status"})
    row["flight_status"] = [str(flown)]
    row["planning_wall_s"] = [plan.planning_wall_s]
    row["flight_wall_s"] = [flight_wall_s]
    ft = metrics.get("flight_time_s", float("nan"))
    row["mission_time_wall_s"] = [float(ft) + plan.planning_wall_s]  # the paper's ET
    return schema.table("missions", row)
