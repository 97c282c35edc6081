"""The report's figures (PNG, one GIF) as jobs: which figure, from which data, with which
caption.  The data comes from the store (analysis.figure_reads), the drawing from
analysis.plots and analysis.plot_flight, the drawing's processes from analysis.painter.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from analysis.criteria import by_key
from analysis.figure_reads import (
    convergence_traces,
    first_step_fronts,
    read_flight,
    read_waypoints,
)
from analysis.painter import Job
from analysis.paper import ALPHA, PROPOSED, label, ordered
from analysis.plot_flight import animate_mission, plot_path_snapshots, plot_tracking
from analysis.plots import plot_boxes, plot_cd, plot_convergence, plot_fronts

BOXES = ("path_length", "flight_time")  # the criteria drawn as box plots of the runs
# The paper's Figs. 5-9 in order: MOMVO, MSSA, MOGWO, NSGA-II, MOPSO.
TRACKING_FIGURE = {"momvo": 5, "mssa": 6, "mogwo": 7, "nsga2": 8, "mopso": 9}


def figure_jobs(con, scenarios: Mapping[str, Mapping], mean_case: Mapping[tuple[str, str], int],
                runs: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
                cd: Mapping[str, tuple[Mapping[str, float], float]], out: Path,
                gif_frames: int = 96) -> list[Job]:
    """Every figure of the report into `out`, as jobs with their data read from the store.

    mean_case[(scenario, alg)] is the mean-case run; runs[quantity][scenario][alg] the run
    values for the box plots (quantity: the column of a criterion in BOXES);
    cd[criterion] = (mean ranks by algorithm, Nemenyi CD).
    """
    from analysis.metrics import reference_front

    figs: list[Job] = []
    fronts = first_step_fronts(con)
    for s, by_alg in sorted(fronts.items()):
        in_order = {a: by_alg[a] for a in ordered(by_alg)}
        ref = reference_front(F for runs_ in in_order.values() for F in runs_.values()).points
        figs.append(Job(
            plot_fronts, (in_order, ref, s, out / f"fig3_fronts_{s}.png"),
            f"Fig. 3 analogue, scenario {s}: first-step Pareto fronts of every algorithm"))
    present = sorted({s for s, _ in mean_case})
    if present:
        s = "s5" if "s5" in present else present[-1]
        algs = ordered(a for (sc, a) in mean_case if sc == s)
        alg = PROPOSED if PROPOSED in algs else algs[0]
        run = mean_case[(s, alg)]
        flight = read_flight(con, s, alg, run)
        wps = read_waypoints(con, scenarios[s], alg, run)
        if flight.t_s.size:
            name = f"{label(alg)}, scenario {s}, mean-case run {run}"
            figs.append(Job(
                plot_path_snapshots, (flight, scenarios[s], out / f"fig4_path_{s}_{alg}.png",
                                      name, wps),
                f"Fig. 4 analogue: {name} at T/8 ... T (T = {flight.duration_s:.0f} s)"))
            if gif_frames:
                figs.append(Job(
                    animate_mission, (flight, scenarios[s], out / f"animation_{s}_{alg}.gif",
                                      name, gif_frames, 12, 64, wps),
                    f"Animation: {name}, obstacles moving"))
        for a in sorted(algs, key=lambda x: TRACKING_FIGURE.get(x, 99)):
            r = mean_case[(s, a)]
            flight = read_flight(con, s, a, r)
            if not flight.t_s.size:
                continue
            n = TRACKING_FIGURE.get(a, 0)
            figs.append(Job(
                plot_tracking, (flight, out / f"fig{n}_tracking_{s}_{a}.png",
                                f"Position tracking, {label(a)}, scenario {s}, mean-case run {r}"),
                f"Fig. {n} analogue: x / y / z tracking, {label(a)} (scenario {s}, run {r})"))
    for c in map(by_key, BOXES):
        q, ylabel = c.column, f"{c.label} ({c.unit})"
        if runs.get(q):
            bound = {sid: float(np.linalg.norm(np.subtract(sc["goal_km"], sc["start_km"])))
                     for sid, sc in scenarios.items()} if q == "path_length_km" else None
            figs.append(Job(
                plot_boxes, (runs[q], ylabel, out / f"box_{q}.png",
                             f"{ylabel} per scenario and algorithm (points: runs)", bound),
                f"Box plots of {ylabel} per scenario and algorithm"))
    trace = convergence_traces(con)
    if trace:
        figs.append(Job(
            plot_convergence, (trace, out / "convergence_hv.png"),
            "Anytime convergence at the first step: HV of the archive against the scenario's "
            "reference front (median and quartiles over the runs)"))
    for criterion, (ranks, cd_value) in cd.items():
        figs.append(Job(
            plot_cd, (ranks, cd_value, out / f"cd_{criterion}.png",
                      f"Critical difference (Nemenyi, alpha = {ALPHA}): "
                      f"{criterion.replace('_', ' ')}"
                      "; bars join algorithms not significantly different"),
            f"Critical-difference diagram, {criterion.replace('_', ' ')}"))
    return figs

