"""How the study ran, from its provenance table: a timeline of missions per worker, utilisation.

Each mission is a bar from its start to its end on the lane of the worker process that ran it
(node and pid); utilisation is the busy time over (workers x span), with *workers* the most
missions that ever ran at once, so a study resumed later (a gap in the span) reads low and says
so by its span.  Everything here is wall clock: it describes one execution, never the results.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.painter import Job

PROVENANCE_SQL = ("SELECT scenario, algorithm, run, node, worker_pid, attempt, start_wall_s, "
                  "end_wall_s, queued_wall_s, plan_wall_s, fly_wall_s, write_wall_s, executor "
                  "FROM provenance ORDER BY start_wall_s, scenario, algorithm, run")


@dataclass(frozen=True)
class Execution:
    missions: int
    lanes: list[tuple[str, int]]  # (node, pid), in order of first start
    nodes: dict[str, int]  # node -> missions
    span_s: float  # first start to last end
    busy_s: float  # summed mission durations
    concurrency: int  # most missions running at once
    retried: int  # missions that needed more than one attempt
    phases_s: dict[str, float]  # plan / fly / write, summed
    executors: list[str]

    @property
    def utilisation(self) -> float:
        return self.busy_s / (self.concurrency * self.span_s) if self.span_s > 0 else 0.0


def peak_concurrency(start: np.ndarray, end: np.ndarray) -> int:
    """The most intervals [start, end) open at once (a sweep over the sorted events)."""
    events = np.concatenate([np.stack([start, np.ones_like(start)], 1),
                             np.stack([end, -np.ones_like(end)], 1)])
    events = events[np.lexsort((events[:, 1], events[:, 0]))]  # an end before a start at a tie
    return int(np.cumsum(events[:, 1]).max()) if len(events) else 0


def read(con) -> dict[str, np.ndarray] | None:
    """The provenance columns, or None when the store has no provenance view (older stores)."""
    views = {r[0] for r in con.execute("SELECT view_name FROM duckdb_views()").fetchall()}
    if "provenance" not in views:
        return None
    cur = con.execute(PROVENANCE_SQL)
    names = [d[0] for d in cur.description]
    rows = cur.fetchall()
    return {n: np.array([r[i] for r in rows]) for i, n in enumerate(names)} if rows else None


def summarize(p: dict[str, np.ndarray]) -> Execution:
    start, end = p["start_wall_s"].astype(float), p["end_wall_s"].astype(float)
    lanes: list[tuple[str, int]] = []
    for node, pid in zip(p["node"], p["worker_pid"], strict=True):
        if (str(node), int(pid)) not in lanes:
            lanes.append((str(node), int(pid)))
    nodes: dict[str, int] = {}
    for node in p["node"]:
        nodes[str(node)] = nodes.get(str(node), 0) + 1
    return Execution(
        missions=len(start), lanes=lanes, nodes=nodes,
        span_s=float(end.max() - start.min()), busy_s=float((end - start).sum()),
        concurrency=peak_concurrency(start, end), retried=int((p["attempt"] > 0).sum()),
        phases_s={k: float(p[f"{k}_wall_s"].sum()) for k in ("plan", "fly", "write")},
        executors=sorted({str(e) for e in p["executor"]}))


def timeline_job(p: dict[str, np.ndarray], ex: Execution, path: Path) -> Job:
    """:func:`plot_timeline` as a job for analysis.painter (drawn beside the other figures)."""
    return Job(plot_timeline, (p, ex, path), "Execution timeline")


def plot_timeline(p: dict[str, np.ndarray], ex: Execution, path: Path) -> Path:
    """Missions as bars per worker over wall time, coloured by algorithm."""
    from analysis.plotting import color, margins, plt, save_figure

    t0 = float(p["start_wall_s"].min())
    lane = {k: i for i, k in enumerate(ex.lanes)}
    fig, ax = plt.subplots(figsize=(9, 0.9 + 0.32 * len(ex.lanes)))
    bars: dict[tuple[int, str], list[tuple[float, float]]] = {}  # one collection per colour
    for i in range(ex.missions):  # and lane, not one per mission (250 of them)
        y = lane[(str(p["node"][i]), int(p["worker_pid"][i]))]
        s = float(p["start_wall_s"][i]) - t0
        bars.setdefault((y, str(p["algorithm"][i])), []).append(
            (s, float(p["end_wall_s"][i]) - t0 - s))
    for (y, alg), spans in bars.items():
        ax.broken_barh(spans, (y - 0.4, 0.8), facecolors=color(alg), edgecolor="none")
    short = {n: f"node {k + 1}" for k, n in enumerate(ex.nodes)}
    ax.set_yticks(range(len(ex.lanes)),
                  [f"{short[n]} pid {pid}" for n, pid in ex.lanes], fontsize=7)
    ax.set_xlabel("wall time since the first mission started (s)")
    ax.set_title(f"{ex.missions} missions on {len(ex.lanes)} worker processes, "
                 f"{len(ex.nodes)} node(s); utilisation {100 * ex.utilisation:.0f} %",
                 fontsize=9)
    ax.invert_yaxis()
    margins(fig, left=1.2, right=0.15, bottom=0.6, top=0.36)
    return save_figure(fig, path)


def execution_lines(ex: Execution) -> list[str]:
    """The execution section's words (Markdown lines, without heading or figure), which
    report.md and report.html both show."""
    phases = sum(ex.phases_s.values()) or 1.0
    return [f"From the `provenance` table (wall clock, never hashed): {ex.missions} missions "
            f"on {len(ex.lanes)} worker processes across {len(ex.nodes)} node(s) "
            f"({', '.join(ex.executors)}); at most {ex.concurrency} ran at once.", "",
            f"- span {ex.span_s:.1f} s (first start to last end), busy {ex.busy_s:.1f} "
            f"worker-seconds: **utilisation {100 * ex.utilisation:.1f} %** of "
            f"{ex.concurrency} workers",
            "- phases: " + ", ".join(f"{k} {100 * v / phases:.1f} %"
                                     for k, v in ex.phases_s.items()),
            f"- missions per node: {', '.join(str(v) for v in ex.nodes.values())}; "
            f"{ex.retried} mission(s) needed a retry (a worker or node died)", ""]


def execution_md(ex: Execution, figure: str | None) -> list[str]:
    """The report's execution section (Markdown lines)."""
    out = ["## Execution", "", *execution_lines(ex)]
    if figure:
        out += ["**Execution timeline: each bar one mission on its worker**", "",
                f"![Execution timeline](figures/{figure})", ""]
    return out
