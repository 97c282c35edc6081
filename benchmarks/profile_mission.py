"""Where a paper mission's time goes: planning (per optimizer phase), flight, tables, writing.

    .venv/bin/python benchmarks/profile_mission.py [--runs 1] [--config configs/paper.toml]

Runs ``--runs`` missions of every (scenario, algorithm) of the config in this process, warm
(one untimed mission per algorithm first; the scenario's reference front is computed once per
worker and shown apart), and prints medians per mission in CPU milliseconds (``process_time``).

How each figure is measured:

* **mission phases** (planning, flight, tables, digests, write): CPU time of each call of
  ``run_mission``'s pieces, one mission at a time.  "write" is the driver's Parquet write of
  the five tables (``store.write_mission`` into a temporary folder).
* **optimizer phases**: the solves run compiled (one numba call each, planner.optimizers.
  compiled), where nothing can be timed from outside; so the missions are planned a second
  time through the algorithms' Python steps, which call the same kernels, and every kernel
  they call is wrapped by a timer (:data:`PHASES` maps each to a phase; a phase's time is
  exclusive of the phases it calls).  Only the library's own functions are timed, never a copy:
  a kernel that does two phases in one call (MOMVO's move deletes from the archive first, MSSA's
  iteration merges, deletes and moves) is its own phase, "archive + move".  Bookkeeping is
  the compiled solves' time outside their compiled calls (the driver's Python: parameters,
  checks, start, output); the time inside them (the draws included) is split among
  evaluation, archive and selection + move in the proportions of the Python pass (where each
  kernel call also pays its entry from Python, a few microseconds, which blurs the
  proportions a little).
* **flight phases**: the kernel's own cycle counters (``dynamics.sim.profile_kernel``, the same
  source built with a read of the CPU's cycle counter around each phase; the normal build has
  none), scaled to the kernel's CPU time measured without them; "wrapper" is ``fly`` outside
  the kernel (checks, speed limits, log columns).

CPU time is what the figures mean: on a shared machine wall time includes other processes.
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from pipeline.warm import fresh_cache

ROOT = Path(__file__).resolve().parent.parent

# (module, attribute) -> phase, for the kernels the algorithms' Python steps call (a profiled
# solve runs the Python steps: inside a compiled solve nothing can be wrapped).
PHASES = {
    ("planner.optimizers.driver", "Evaluator.__call__"): "evaluation",
    ("planner.optimizers.momvo", "_archive"): "archive",
    ("planner.optimizers.momvo", "_move"): "archive + move",
    ("planner.optimizers.mssa", "_iteration"): "archive + move",
    ("planner.optimizers.mogwo", "_hunt"): "selection + move",
    ("planner.optimizers.mogwo", "update_archive"): "archive",
    ("planner.optimizers.mopso", "_move"): "selection + move",
    ("planner.optimizers.mopso", "_to_evaluate"): "selection + move",
    ("planner.optimizers.mopso", "_after_evaluation"): "archive",
    ("planner.optimizers.archive.grid", "shrink"): "archive",
    ("planner.optimizers.nsga2", "_make_offspring"): "selection + move",
    ("planner.optimizers.nsga2", "_next_population"): "archive",
    ("planner.optimizers.random_search", "merge"): "archive",
}
OPT_PHASES = ("evaluation", "archive", "selection + move", "archive + move", "bookkeeping")
FLIGHT_PHASES = ("dynamics", "controller", "reference", "metrics", "logging")


class PhaseTimer:
    """Exclusive wall time per phase of wrapped calls (a call's time minus its wrapped
    children's)."""

    def __init__(self):
        self.time = defaultdict(float)
        self.stack = [0.0]

    def wrap(self, fn, phase):
        timer = self

        def timed(*args, **kwargs):
            timer.stack.append(0.0)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - t0
                inner = timer.stack.pop()
                timer.stack[-1] += elapsed
                timer.time[phase] += elapsed - inner

        return timed


def _patch(timer: PhaseTimer) -> list:
    undo = []
    for (modname, attr), phase in PHASES.items():
        mod = importlib.import_module(modname)
        owner, name = mod, attr
        if "." in attr:
            cls, name = attr.split(".")
            owner = getattr(mod, cls, None)
        fn = getattr(owner, name, None) if owner is not None else None
        if fn is None:  # the library moved on: time what it calls now, not what it called
            raise SystemExit(f"profile_mission: {modname}.{attr} is gone; update PHASES")
        setattr(owner, name, timer.wrap(fn, phase))
        undo.append((owner, name, fn))
    return undo


def _unpatch(undo: list) -> None:
    for owner, name, fn in reversed(undo):
        setattr(owner, name, fn)


def _cpu(fn, *args, **kwargs):
    t0 = time.process_time()
    out = fn(*args, **kwargs)
    return out, time.process_time() - t0


def _median(xs):
    return statistics.median(xs) if xs else float("nan")


def mission_phases(cfg, specs) -> tuple[dict[str, list[float]], list]:
    """CPU seconds of each piece of ``run_mission`` (and the driver's write), per mission;
    and the (spec, plan) of every mission."""
    from pipeline import store
    from pipeline.tasks import fly_plan, plan_for, reference_front, tables_for

    phases = defaultdict(list)
    plans = []
    with tempfile.TemporaryDirectory(prefix="profile-mission-") as tmp:
        for spec in specs:
            plan, t_plan = _cpu(plan_for, spec)
            flight, t_fly = _cpu(fly_plan, cfg, plan)
            reference = reference_front(cfg, spec.scenario)
            tables, t_tables = _cpu(tables_for, spec.run, plan, flight, reference, 0.0)
            _, t_digest = _cpu(lambda ts=tables: [store.table_digest(t) for t in ts.values()])
            # the stamps' content does not change the write's cost (two short metadata strings)
            _, t_write = _cpu(store.write_mission, Path(tmp), spec.key, tables, "0" * 64, "{}")
            for name, t in (("planning", t_plan), ("flight", t_fly), ("tables", t_tables),
                            ("digests", t_digest), ("write (driver)", t_write)):
                phases[name].append(t)
            plans.append((spec, plan))
    return phases, plans


def optimizer_phases(specs) -> dict[str, tuple[float, dict[str, float]]]:
    """Per algorithm: CPU seconds of its solves per mission (median, compiled as they run), and
    the share of each phase of OPT_PHASES in them.  Bookkeeping is the solves' time outside
    their compiled calls (the driver's Python); the compiled calls' time is split among the
    other phases in the proportions of a second pass through the Python steps (the same
    kernels, each wrapped)."""
    import dataclasses

    from pipeline.tasks import plan_for
    from planner import mission as mission_mod
    from planner.optimizers import REGISTRY

    minimize = mission_mod.minimize
    out = {}
    for algorithm in dict.fromkeys(s.algorithm for s in specs):
        group = [s for s in specs if s.algorithm == algorithm]
        spent = {"solves": 0.0, "compiled": 0.0}
        per_mission = []

        def cpu_minimize(*a, _spent=spent, **kw):
            result, t = _cpu(minimize, *a, **kw)
            _spent["solves"] += t
            return result

        def cpu_compiled(*a, _spent=spent, _fn=REGISTRY[algorithm].compiled):
            result, t = _cpu(_fn, *a)
            _spent["compiled"] += t
            return result

        timer = PhaseTimer()
        original = REGISTRY[algorithm]
        try:
            mission_mod.minimize = cpu_minimize
            REGISTRY[algorithm] = dataclasses.replace(original, compiled=cpu_compiled)
            for spec in group:
                before = spent["solves"]
                plan_for(spec)
                per_mission.append(spent["solves"] - before)
            mission_mod.minimize = minimize
            REGISTRY[algorithm] = dataclasses.replace(original, compiled=None)
            undo = _patch(timer)
            try:
                for spec in group:
                    plan_for(spec)
            finally:
                _unpatch(undo)
        finally:
            mission_mod.minimize = minimize
            REGISTRY[algorithm] = original
        kernels = OPT_PHASES[:-1]
        inside = spent["compiled"] / spent["solves"]
        total = sum(timer.time[p] for p in kernels) or 1.0
        share = {p: inside * timer.time[p] / total for p in kernels}
        share["bookkeeping"] = 1.0 - inside
        out[algorithm] = (_median(per_mission), share)
    return out


def flight_phases(cfg, plans) -> tuple[list[float], np.ndarray]:
    """The kernel's CPU seconds per flight, and the cycles of each of FLIGHT_PHASES summed
    over the flights (the profiling build)."""
    import dynamics.sim as sim
    from pipeline.tasks import fly_plan

    kernel = sim._kernel
    spent = []

    def timed_kernel(*a):
        out, t = _cpu(kernel, *a)
        spent.append(t)
        return out

    cycles = np.zeros(len(FLIGHT_PHASES))
    for _, plan in plans:
        sim._kernel = timed_kernel
        try:
            fly_plan(cfg, plan)
        finally:
            sim._kernel = kernel
        cycles += sim.profile_flight(lambda plan=plan: fly_plan(cfg, plan))
    return spent, cycles


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "paper.toml"))
    ap.add_argument("--runs", type=int, default=1, help="runs per (scenario, algorithm)")
    args = ap.parse_args()
    fresh_cache()  # never time stale kernels (pipeline.warm)

    from pipeline.config import load_config
    from pipeline.tasks import fly_plan, mission_specs, plan_for, reference_front

    cfg = load_config(args.config)
    specs = [s for s in mission_specs(cfg) if s.run < args.runs]
    load0 = os.getloadavg()[0]

    # warm: compile or load every kernel; the reference fronts are computed once per worker
    reference_ms = {}
    for spec in specs:
        if spec.scenario.id not in reference_ms:
            reference_ms[spec.scenario.id] = 1e3 * _cpu(reference_front, cfg, spec.scenario)[1]
    for algorithm in cfg.algorithms:
        fly_plan(cfg, plan_for(next(s for s in specs if s.algorithm == algorithm)))

    phases, plans = mission_phases(cfg, specs)
    optimizers = optimizer_phases(specs)
    kernel_cpu, cycles = flight_phases(cfg, plans)

    def ms(x):
        return f"{1e3 * x:9.2f}"

    print(f"mission profile: {Path(args.config).name}, {len(specs)} missions ({args.runs} "
          f"run(s) of each scenario x algorithm), warm, one process, CPU ms per mission "
          f"(median); load average {load0:.1f} at the start, "
          f"{os.getloadavg()[0]:.1f} at the end")
    print(f"{'phase':<26}{'CPU ms':>9}")
    for name, values in phases.items():
        print(f"{name:<26}{ms(_median(values))}")
    total = [sum(values[i] for values in phases.values()) for i in range(len(specs))]
    print(f"{'mission (sum)':<26}{ms(_median(total))}")
    print("reference front, once per worker and scenario (CPU ms): "
          + ", ".join(f"{k} {v:.0f}" for k, v in reference_ms.items()))

    print("\nplanning per algorithm, CPU ms per mission: the whole planning (median), its 19 "
          "solves, and how the solves split (\"archive + move\": one kernel doing both)")
    print(f"{'algorithm':<10}{'planning':>9}{'solves':>9}"
          + "".join(f"{p:>17}" for p in OPT_PHASES))
    planning = defaultdict(list)
    for (spec, _), t in zip(plans, phases["planning"], strict=True):
        planning[spec.algorithm].append(t)
    for algorithm, (solves, share) in optimizers.items():
        cells = "".join(f"{ms(solves * share[p])} ({100 * share[p]:2.0f}%)" for p in OPT_PHASES)
        print(f"{algorithm:<10}{ms(_median(planning[algorithm]))}{ms(solves)}{cells}")

    share = cycles / cycles.sum()
    kernel = _median(kernel_cpu)
    print("\nflight, CPU ms per mission (median): the kernel's phases by its cycle counters, "
          "scaled to the kernel's CPU time")
    print(f"{'fly() outside the kernel':<26}{ms(_median(phases['flight']) - kernel)}")
    print(f"{'kernel':<26}{ms(kernel)}")
    for p, s in zip(FLIGHT_PHASES, share, strict=True):
        print(f"{'  ' + p:<26}{ms(kernel * s)} ({100 * s:2.0f}%)")


if __name__ == "__main__":
    sys.exit(main())
