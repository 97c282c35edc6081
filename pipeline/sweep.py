"""`python -m pipeline sweep`: the budget sweep (docs/design.md section 6).

Every reading (a config of configs/) at every budget (population x iterations) is an ordinary
study under ``OUT/<reading>-<N>x<T>`` (run, skipped where complete, as `run` does); then the
sweep's report ``OUT/README.md`` with its figures is built from those stores alone: the curves
of analysis.sweep against the evaluations per step, per scenario and algorithm with bootstrap
intervals, and per budget the Friedman / Iman-Davenport and Holm-adjusted pairwise tests.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import pandas as pd

from analysis.markdown.sweep import sweep_md
from analysis.sweep import mission_values
from analysis.sweep_figures import sweep_figures
from pipeline import store
from pipeline.atomic import write_text_atomic
from pipeline.catalog import connect
from pipeline.config import StudyConfig, load_config
from pipeline.ray_session import RaySession
from pipeline.runner import run_study
from planner.problem import SpeedEnvelope
from planner.reference_front import first_step_front
from planner.world import ConfigError, scenario_from_resolved

ROOT = Path(__file__).resolve().parent.parent
BUDGETS = ((10, 10), (20, 25), (30, 50), (50, 100), (100, 200))
READINGS = ("paper", "closest")  # the text as written, and the reading closest to its paths
INDEX = "README.md"


def parse_budget(text: str) -> tuple[int, int]:
    """``"50x100"`` -> (50, 100); a bad one is a ConfigError naming it."""
    try:
        n, t = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--budgets: {text!r} is not POPxITERATIONS, e.g. 50x100") from None
    return n, t


def reading_configs(readings: list[str]) -> dict[str, StudyConfig]:
    """The readings' configs, ``configs/<reading>.toml``."""
    return {r: load_config(ROOT / "configs" / f"{r}.toml") for r in readings}


def sweep_configs(bases: dict[str, StudyConfig], budgets: list[tuple[int, int]],
                  runs: int | None) -> dict[tuple[str, int], StudyConfig]:
    """(reading, evaluations per step) -> the study config, named ``<reading>-<N>x<T>``."""
    out = {}
    for reading, base in bases.items():
        for n, t in budgets:
            cfg = replace(base, name=f"{reading}-{n}x{t}", pop_size=n, iterations=t,
                          runs=runs or base.runs)
            out[(reading, n * t)] = cfg
    return out


def _envelope(cfg: StudyConfig, scenario) -> SpeedEnvelope:
    from dynamics import speed_envelope

    return SpeedEnvelope(*speed_envelope(**cfg.flight_options(scenario)))


def study_values(root: Path, cfg: StudyConfig) -> pd.DataFrame:
    """One row per mission of the study at ``root``: analysis.sweep's four quantities."""
    manifest = store.read_manifest(root) or {}
    scenarios = {sid: scenario_from_resolved(d) for sid, d in manifest["scenarios"].items()}
    reference = {sid: first_step_front(sc, _envelope(cfg, sc)) for sid, sc in scenarios.items()}
    con = connect(root)
    try:
        missions = con.execute("SELECT * FROM missions ORDER BY ALL").df()
        steps = con.execute("SELECT scenario, algorithm, run, forced, feasible FROM steps "
                            "ORDER BY ALL").df()
        fronts = con.execute("SELECT scenario, algorithm, run, f1, f2 FROM fronts WHERE step = 1"
                             " AND feasible ORDER BY ALL").df()
    finally:
        con.close()
    first = {k: g[["f1", "f2"]].to_numpy(dtype=float)
             for k, g in fronts.groupby(["scenario", "algorithm", "run"])}
    return mission_values(missions, steps, first, reference)


def run_sweep(out: Path, bases: dict[str, StudyConfig], budgets: list[tuple[int, int]],
              runs: int | None = None, executor: str = "ray", workers: int = 2,
              stream=sys.stderr) -> Path:
    """Run every study of the sweep not yet complete, then write ``out/README.md``."""
    out = Path(out)
    configs = sweep_configs(bases, budgets, runs)
    with RaySession(workers) as session:  # one Ray start for every study of the sweep
        for (_, evals), cfg in configs.items():
            print(f"sweep: {cfg.name} ({evals} evaluations per step)", file=stream)
            summary = run_study(cfg, out / cfg.name, executor=executor, workers=workers,
                                stream=stream, session=session if executor == "ray" else None)
            if summary.failed:
                raise ConfigError(f"{out / cfg.name}: {len(summary.failed)} missions failed "
                                  f"(first: {summary.failed[0][0]}); see its failed/ folder")
    values: dict[str, dict[int, pd.DataFrame]] = {}
    for (reading, evals), cfg in configs.items():
        values.setdefault(reading, {})[evals] = study_values(out / cfg.name, cfg)
    figures = sweep_figures(values, out / "figures")
    path = out / INDEX
    studies = {r: [c.name for (rr, _), c in configs.items() if rr == r] for r in bases}
    write_text_atomic(path, sweep_md(values, figures, studies))
    return path

