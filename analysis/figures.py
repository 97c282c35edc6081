"""The report's figures (PNG, one GIF), drawn with matplotlib's Agg backend from plain arrays.

Plotting functions take arrays and a path and write one file; `build_figures` fetches what they
need from the study's DuckDB views. Obstacles come from the manifest's resolved scenarios
(`center_km`, `velocity_kmps`, `accel_kmps2`, `radius_km`) and move as c0 + v t + a t^2 / 2 on
the mission's time axis, the same axis as the `trajectories` table.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402

from analysis.paper import ALGORITHMS, ALPHA, PROPOSED, label, ordered  # noqa: E402

DPI = 110
COLORS = {a: plt.get_cmap("tab10")(i) for i, a in enumerate(ALGORITHMS)}
# The paper's Figs. 5-9 in order: MOMVO, MSSA, MOGWO, NSGA-II, MOPSO.
TRACKING_FIGURE = {"momvo": 5, "mssa": 6, "mogwo": 7, "nsga2": 8, "mopso": 9}
Z_EXAGGERATION = 1.0  # true proportions: the obstacles are spheres and must look like them
TRAJECTORY_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "x_ref_m", "y_ref_m", "z_ref_m")


def color(alg: str):
    return COLORS.get(alg, "0.3")


def obstacle_centers(scenario: Mapping, t: float) -> np.ndarray:
    """(m, 3) obstacle centres in km at time t (s), from a manifest's resolved scenario."""
    c = np.asarray(scenario["center_km"], dtype=float)
    v = np.asarray(scenario["velocity_kmps"], dtype=float)
    a = np.asarray(scenario["accel_kmps2"], dtype=float)
    return c + v * t + 0.5 * a * t * t


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- Fig. 3: fronts


def plot_fronts(fronts: Mapping[str, Mapping[int, np.ndarray]], reference: np.ndarray,
                scenario: str, path: Path) -> Path:
    """First-step preprocessed fronts of every algorithm (f1 km, f2 rad); run 0 drawn bold.

    `fronts[alg][run]` is the (k, 2) preprocessed front. Empty fronts are counted in the legend.
    """
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    if reference.shape[0]:
        ax.step(reference[:, 0], reference[:, 1], where="post", color="0.2", ls="--", lw=1,
                label=f"pooled reference front ({reference.shape[0]} points)", zorder=1)
    for alg, runs in fronts.items():
        c = color(alg)
        empty = sum(1 for F in runs.values() if F.shape[0] == 0)
        first = min(runs) if runs else None
        for run, F in sorted(runs.items()):
            if F.shape[0] == 0 or run == first:
                continue
            ax.scatter(F[:, 0], F[:, 1], s=6, color=c, alpha=0.25, lw=0, zorder=2)
        note = f", empty in {empty}/{len(runs)} runs" if empty else ""
        F = runs[first] if first is not None else np.empty((0, 2))
        ax.plot(F[:, 0], F[:, 1], "o-", ms=3, lw=1, color=c, zorder=3,
                label=f"{label(alg)} (run {first}: {F.shape[0]} points{note})")
    ax.set_xlabel("f1: length via the candidate waypoint to the goal (km)")
    ax.set_ylabel("f2: turning angle (rad)")
    ax.set_title(f"Scenario {scenario}: first-step Pareto fronts (feasible, non-dominated); "
                 "faint: other runs", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return _save(fig, path)


# --------------------------------------------------------------------------- 3-D scene


@dataclass(frozen=True, eq=False)
class Flight:
    """A flown trajectory in km on the mission's time axis, with its reference."""

    t_s: np.ndarray
    pos_km: np.ndarray  # (n, 3)
    ref_km: np.ndarray  # (n, 3)

    @classmethod
    def from_columns(cls, cols: Mapping[str, np.ndarray]) -> Flight:
        pos = np.column_stack([cols[k] for k in ("x_m", "y_m", "z_m")]).astype(float) * 1e-3
        ref = np.column_stack([cols[k] for k in ("x_ref_m", "y_ref_m", "z_ref_m")])
        return cls(np.asarray(cols["t_s"], dtype=float), pos, ref.astype(float) * 1e-3)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1]) if self.t_s.size else 0.0

    def until(self, t: float) -> np.ndarray:
        return self.pos_km[self.t_s <= t + 1e-9]


def obstacle_clearance_km(t_s: np.ndarray, pos_km: np.ndarray, scenario: Mapping) -> np.ndarray:
    """(n, m): distance from the drone at each time to each obstacle's surface (km)."""
    c0 = np.asarray(scenario["center_km"], dtype=float)
    v = np.asarray(scenario["velocity_kmps"], dtype=float)
    a = np.asarray(scenario["accel_kmps2"], dtype=float)
    t = np.asarray(t_s, dtype=float)[:, None, None]
    centers = c0[None] + v[None] * t + 0.5 * a[None] * t**2  # (n, m, 3)
    gap = np.linalg.norm(pos_km[:, None, :] - centers, axis=2)
    return gap - np.asarray(scenario["radius_km"], dtype=float)[None]


def clearance_km(flight: Flight, scenario: Mapping) -> np.ndarray:
    """Distance from the drone to the nearest obstacle surface at every logged time (km)."""
    return np.min(obstacle_clearance_km(flight.t_s, flight.pos_km, scenario), axis=1)


_U, _V = np.meshgrid(np.linspace(0, 2 * np.pi, 18), np.linspace(0, np.pi, 10))
_SPHERE = np.stack([np.cos(_U) * np.sin(_V), np.sin(_U) * np.sin(_V), np.cos(_V)])


def _scene_limits(scenario: Mapping, flight: Flight) -> np.ndarray:
    """(3, 2) axis limits: start, goal, the flown path and the search box's height."""
    pts = np.vstack([scenario["start_km"], scenario["goal_km"], flight.pos_km])
    lo, hi = pts.min(axis=0) - 1.5, pts.max(axis=0) + 1.5
    z = scenario.get("world", {}).get("z_range_km", (0.0, 6.0))
    lo[2], hi[2] = z[0], max(hi[2], z[1])  # the floor is the search box's, never below
    return np.column_stack([lo, hi])


def _draw_scene(ax, scenario: Mapping, flight: Flight, t: float, limits: np.ndarray,
                waypoints_km: np.ndarray | None = None, zoom: float = 1.0) -> None:
    centers = obstacle_centers(scenario, t)
    radii = np.asarray(scenario["radius_km"], dtype=float)
    for c, r in zip(centers, radii, strict=True):
        ax.plot_surface(c[0] + r * _SPHERE[0], c[1] + r * _SPHERE[1], c[2] + r * _SPHERE[2],
                        color="tab:red", alpha=0.22, lw=0, shade=True, axlim_clip=True)
    if waypoints_km is not None and len(waypoints_km):
        ax.plot(*waypoints_km.T, ":", color="0.45", lw=0.8, axlim_clip=True)
    done = flight.until(t)
    if len(done):
        ax.plot(*done.T, color="tab:blue", lw=1.6, axlim_clip=True)
        ax.scatter(*done[-1], color="tab:blue", s=18, depthshade=False)
    ax.scatter(*scenario["start_km"], color="green", marker="^", s=28, depthshade=False)
    ax.scatter(*scenario["goal_km"], color="black", marker="*", s=50, depthshade=False)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    span = limits[:, 1] - limits[:, 0]
    ax.set_box_aspect((span[0], span[1], Z_EXAGGERATION * span[2]), zoom=zoom)
    ax.set_xlabel("x (km)", fontsize=7, labelpad=-4)
    ax.set_ylabel("y (km)", fontsize=7, labelpad=-4)
    ax.set_zlabel("z (km)", fontsize=7, labelpad=-6)
    ax.tick_params(labelsize=6, pad=-1)
    ax.view_init(elev=34, azim=-64)


def plot_path_snapshots(flight: Flight, scenario: Mapping, path: Path, title: str,
                        waypoints_km: np.ndarray | None = None) -> Path:
    """Fig. 4: the flown path so far and the obstacles where they are, at T/8, 2T/8, ..., T.

    Each panel's title gives the smallest clearance so far (distance to the nearest sphere's
    surface, negative inside), since a 3-D view cannot show whether the path clears a sphere.
    """
    T = flight.duration_s
    limits = _scene_limits(scenario, flight)
    gap = clearance_km(flight, scenario)
    fig = plt.figure(figsize=(16, 8.2))
    for k in range(1, 9):
        ax = fig.add_subplot(2, 4, k, projection="3d")
        t = k * T / 8
        _draw_scene(ax, scenario, flight, t, limits, waypoints_km, zoom=1.12)
        ax.set_zlabel("")  # it would be clipped by the next panel; the suptitle names z
        name = "T" if k == 8 else ("T/8" if k == 1 else f"{k}T/8")
        so_far = gap[flight.t_s <= t + 1e-9]
        low = f"{so_far.min():.3f} km" if so_far.size else "–"
        ax.set_title(f"({'abcdefgh'[k - 1]}) {name}: t = {t:.0f} s, min clearance {low}",
                     fontsize=9, pad=0)
    fig.suptitle(f"{title}\nblue: flown so far; dotted: planned waypoints; red spheres: "
                 "obstacles at that time; x, y, z in km", fontsize=10)
    fig.subplots_adjust(left=0.0, right=0.98, bottom=0.02, top=0.9, wspace=0.02, hspace=0.12)
    return _save(fig, path)


def animate_mission(flight: Flight, scenario: Mapping, path: Path, title: str,
                    frames: int = 96, fps: int = 12, dpi: int = 64,
                    waypoints_km: np.ndarray | None = None) -> Path:
    """GIF of the mission: the drone's path growing while the obstacles move (PillowWriter)."""
    frames = max(2, min(frames, 120))
    times = np.linspace(0.0, flight.duration_s, frames)
    limits = _scene_limits(scenario, flight)
    gap = clearance_km(flight, scenario)
    fig = plt.figure(figsize=(5.6, 4.0))
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.9)

    def draw(i: int):
        ax.cla()
        _draw_scene(ax, scenario, flight, float(times[i]), limits, waypoints_km, zoom=1.12)
        now = gap[min(int(np.searchsorted(flight.t_s, times[i])), gap.size - 1)]
        ax.set_title(f"{title}\nt = {times[i]:.0f} s of {flight.duration_s:.0f} s, "
                     f"clearance {now:.2f} km", fontsize=8)
        return ()

    path.parent.mkdir(parents=True, exist_ok=True)
    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(path, writer=animation.PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- Figs. 5-9


def plot_tracking(flight: Flight, path: Path, title: str) -> Path:
    """x / y / z against the reference, and the tracking error (m) beside each.

    x and y in km; z in m, since the altitudes are a few hundred metres at most and a km axis
    would hide them.
    """
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True,
                             gridspec_kw={"width_ratios": (2.2, 1)})
    for i, axis in enumerate("xyz"):
        left, right = axes[i]
        scale, unit = (1e3, "m") if axis == "z" else (1.0, "km")
        left.plot(flight.t_s, scale * flight.ref_km[:, i], color="0.2", ls="--", lw=1.2,
                  label=f"{axis} reference")
        left.plot(flight.t_s, scale * flight.pos_km[:, i], color="tab:blue", lw=1.0,
                  label=f"{axis} flown")
        left.set_ylabel(f"{axis} ({unit})")
        left.legend(fontsize=8, loc="best")
        left.grid(alpha=0.3)
        left.set_title(f"({'abc'[i]}) tracking on the {axis.upper()} axis", fontsize=9)
        err = (flight.pos_km[:, i] - flight.ref_km[:, i]) * 1e3
        right.plot(flight.t_s, err, color="tab:orange", lw=0.8)
        right.set_ylabel(f"{axis} - {axis}_ref (m)")
        right.grid(alpha=0.3)
        right.xaxis.set_major_locator(MaxNLocator(4))
        right.set_title(f"error: RMS {np.sqrt(np.mean(err**2)):.2f} m, "
                        f"max {np.max(np.abs(err)):.2f} m", fontsize=9)
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


# --------------------------------------------------------------------------- box plots


def plot_boxes(values: Mapping[str, Mapping[str, np.ndarray]], ylabel: str, path: Path,
               title: str, lower_bound: Mapping[str, float] | None = None) -> Path:
    """One panel per scenario, one box per algorithm; `values[scenario][alg]` are the runs."""
    scenarios = list(values)
    fig, axes = plt.subplots(1, len(scenarios), figsize=(3.2 * len(scenarios) + 1, 4.4),
                             squeeze=False)
    for ax, s in zip(axes[0], scenarios, strict=True):
        algs = list(values[s])
        data = [np.asarray(values[s][a], dtype=float) for a in algs]
        data = [d[np.isfinite(d)] for d in data]
        box = ax.boxplot(data, patch_artist=True, widths=0.6, showfliers=False)  # runs drawn
        for patch, a in zip(box["boxes"], algs, strict=True):
            patch.set_facecolor(color(a))
            patch.set_alpha(0.55)
        for j, d in enumerate(data, start=1):
            ax.scatter(np.full(d.size, j) + np.linspace(-0.12, 0.12, d.size), d, s=7,
                       color="0.15", zorder=3)
        ax.set_xticks(range(1, len(algs) + 1), [label(a) for a in algs], rotation=45,
                      fontsize=8)
        if lower_bound and s in lower_bound:
            ax.axhline(lower_bound[s], color="0.3", ls=":", lw=1)
            ax.text(0.55, lower_bound[s], " straight line", fontsize=7, va="bottom",
                    color="0.3")
        ax.set_title(f"scenario {s}", fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    axes[0, 0].set_ylabel(ylabel)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


# --------------------------------------------------------------------------- CD diagram


def cd_groups(mean_ranks: Sequence[float], cd: float) -> list[tuple[int, int]]:
    """Maximal runs (i, j) of the sorted mean ranks whose span is at most the CD.

    Indices refer to the ascending order; only groups of two or more are returned. Members of
    a group are not significantly different by Nemenyi (|R_i - R_j| <= CD in average ranks).
    """
    r = np.sort(np.asarray(mean_ranks, dtype=float))
    spans = []
    for i in range(r.size):
        j = int(np.searchsorted(r, r[i] + cd + 1e-12, side="right")) - 1
        if j > i:
            spans.append((i, j))
    return [(i, j) for i, j in spans
            if not any(a <= i and j <= b and (a, b) != (i, j) for a, b in spans)]


def plot_cd(mean_ranks: Mapping[str, float], cd: float, path: Path, title: str) -> Path:
    """Demsar-style critical-difference diagram (Nemenyi); rank 1 = best, on the left."""
    names = sorted(mean_ranks, key=lambda a: (mean_ranks[a], a))
    r = np.array([mean_ranks[a] for a in names])
    k = len(names)
    groups = cd_groups(r, cd)
    fig, ax = plt.subplots(figsize=(8, 2.6 + 0.25 * k))
    ax.set_xlim(0.5, k + 0.5)
    top = 0.0
    ax.hlines(top, 1, k, color="k", lw=1)
    for x in range(1, k + 1):
        ax.vlines(x, top, top + 0.08, color="k", lw=1)
        ax.text(x, top + 0.12, str(x), ha="center", va="bottom", fontsize=9)
    if cd <= k - 1:
        ax.hlines(top + 0.45, 1, 1 + cd, color="tab:red", lw=2)
        ax.text(1 + cd / 2, top + 0.5, f"CD = {cd:.3f}", ha="center", va="bottom",
                fontsize=9, color="tab:red")
    else:
        ax.text(1, top + 0.5, f"CD = {cd:.3f} (wider than the whole rank range)",
                va="bottom", fontsize=9, color="tab:red")
    half = (k + 1) // 2
    for i, (a, ri) in enumerate(zip(names, r, strict=True)):
        left = i < half
        depth = -0.35 - 0.3 * (i if left else k - 1 - i)
        xt = 0.6 if left else k + 0.4
        ax.plot([ri, ri, xt], [top, depth, depth], color=color(a), lw=1.2)
        ax.text(xt, depth, f"{label(a)} ({ri:.2f})", ha="right" if not left else "left",
                va="bottom", fontsize=9, color=color(a))
    for g, (i, j) in enumerate(groups):
        y = -0.15 - 0.09 * g
        ax.hlines(y, r[i] - 0.03, r[j] + 0.03, color="0.15", lw=4)
    ax.set_ylim(-0.5 - 0.3 * half, 0.9)
    ax.axis("off")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


# --------------------------------------------------------------------------- drawing


@dataclass(frozen=True)
class FigureFile:
    path: Path
    caption: str


@dataclass(frozen=True, eq=False)
class Job:
    """One figure to draw: `plot(*args)` writes the file and returns its path. Plain data, so a
    job can be drawn in another process."""

    plot: Callable[..., Path]
    args: tuple
    caption: str

    def draw(self) -> FigureFile:
        return FigureFile(self.plot(*self.args), self.caption)


def _draw(job: Job) -> FigureFile:
    return job.draw()


def _warm() -> None:
    """Load what the first figure of a fresh process would: matplotlib, its fonts."""
    fig = plt.figure(figsize=(1, 1))
    fig.text(0.5, 0.5, "x")
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)


class Painter:
    """Draws figure jobs: here, or with workers > 1 in that many fresh ("spawn") processes.

    matplotlib draws on one core and the figures are independent, so the workers draw while
    the caller goes on; they start (and import matplotlib) when the Painter is made, ahead of
    the jobs. The files are the same either way.
    """

    def __init__(self, workers: int = 1) -> None:
        self._pool = None
        if workers > 1:
            self._pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"))
            for _ in range(workers):
                self._pool.submit(_warm)

    def start(self, jobs: Sequence[Job]) -> Callable[[], list[FigureFile]]:
        """Start drawing; the returned function waits for the files, in the jobs' order."""
        if self._pool is None:
            return lambda: [j.draw() for j in jobs]
        futures = [self._pool.submit(_draw, j) for j in jobs]
        return lambda: [f.result() for f in futures]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)

    def __enter__(self) -> Painter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------------------------- from the store


def _fetch(con, sql: str, params: Sequence = ()) -> dict[str, np.ndarray]:
    cur = con.execute(sql, list(params))
    names = [d[0] for d in cur.description]
    rows = cur.fetchall()
    return {n: np.array([r[i] for r in rows]) for i, n in enumerate(names)}


def first_step_fronts(con) -> dict[str, dict[str, dict[int, np.ndarray]]]:
    """Preprocessed first-step fronts [scenario][alg][run] of the missions in `metrics`."""
    from analysis.derive import FIRST_STEP
    from analysis.metrics import preprocess_front

    d = _fetch(con, "SELECT f.scenario, f.algorithm, f.run, f.f1, f.f2, f.feasible "
                    "FROM fronts AS f JOIN metrics AS m USING (scenario, algorithm, run) "
                    "WHERE f.step = ? ORDER BY f.scenario, f.algorithm, f.run, f.member",
               [FIRST_STEP])
    rows: dict[tuple, list[int]] = {}
    for i, key in enumerate(zip(d["scenario"].tolist(), d["algorithm"].tolist(),
                                d["run"].tolist(), strict=True)):
        rows.setdefault(key, []).append(i)
    m = _fetch(con, "SELECT scenario, algorithm, run FROM metrics ORDER BY ALL")
    out: dict[str, dict[str, dict[int, np.ndarray]]] = {}
    for key in zip(m["scenario"].tolist(), m["algorithm"].tolist(), m["run"].tolist(),
                   strict=True):
        idx = rows.get(key, [])  # a mission may have no archive rows at step 1 at all
        F = np.column_stack([d["f1"][idx], d["f2"][idx]]) if idx else np.empty((0, 2))
        feasible = d["feasible"][idx].astype(bool) if idx else np.zeros(0, dtype=bool)
        out.setdefault(key[0], {}).setdefault(key[1], {})[int(key[2])] = preprocess_front(
            F, feasible)
    return out


def read_flight(con, scenario: str, algorithm: str, run: int) -> Flight:
    cols = ", ".join(TRAJECTORY_COLUMNS)
    d = _fetch(con, f"SELECT {cols} FROM trajectories WHERE scenario = ? AND algorithm = ? "
                    "AND run = ? ORDER BY t_s", [scenario, algorithm, run])
    return Flight.from_columns(d)


def read_waypoints(con, scenario: Mapping, algorithm: str, run: int) -> np.ndarray:
    d = _fetch(con, "SELECT x_km, y_km, z_km FROM steps WHERE scenario = ? AND algorithm = ? "
                    "AND run = ? ORDER BY step", [scenario["id"], algorithm, run])
    return np.vstack([scenario["start_km"], np.column_stack([d["x_km"], d["y_km"], d["z_km"]])])


# --------------------------------------------------------------------------- convergence

CONVERGENCE = """
SELECT scenario, algorithm, run, n_evals, hv FROM convergence ORDER BY ALL
"""


def convergence_traces(con) -> dict[str, dict[str, np.ndarray]]:
    """{scenario: {algorithm: (runs, points, 2) array of (n_evals, hv)}}; empty when the store
    has no convergence table (stores of the first version)."""
    try:
        d = _fetch(con, CONVERGENCE)
    except Exception:  # noqa: BLE001 - no such view: nothing to draw
        return {}
    out: dict[str, dict[str, np.ndarray]] = {}
    for s in sorted(set(d["scenario"])):
        for a in ordered(set(d["algorithm"][d["scenario"] == s])):
            sel = (d["scenario"] == s) & (d["algorithm"] == a)
            runs = sorted(set(d["run"][sel]))
            per = [np.column_stack([d["n_evals"][sel & (d["run"] == r)],
                                    d["hv"][sel & (d["run"] == r)]]) for r in runs]
            n = min(len(p) for p in per)
            out.setdefault(s, {})[a] = np.stack([p[:n] for p in per]).astype(float)
    return out


def plot_convergence(trace: Mapping[str, Mapping[str, np.ndarray]], path: Path) -> Path:
    """One panel per scenario: per algorithm the median HV over the runs against the median
    evaluations at each snapshot, with the interquartile band."""
    fig, axes = plt.subplots(1, len(trace), figsize=(3.2 * len(trace), 3.0), sharey=True,
                             squeeze=False)
    for ax, (s, by_alg) in zip(axes[0], trace.items(), strict=True):
        for a, arr in by_alg.items():
            x = np.median(arr[:, :, 0], axis=0)
            q1, med, q3 = np.quantile(arr[:, :, 1], [0.25, 0.5, 0.75], axis=0)
            ax.plot(x, med, color=color(a), label=label(a), marker="o", ms=2)
            ax.fill_between(x, q1, q3, color=color(a), alpha=0.15, lw=0)
        ax.set_title(s)
        ax.set_xlabel("evaluations")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("HV (normalised, ref 1.1)")
    axes[0][-1].legend(fontsize=7)
    fig.suptitle("First-step anytime HV against the reference front", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def figure_jobs(con, scenarios: Mapping[str, Mapping], mean_case: Mapping[tuple[str, str], int],
                runs: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
                cd: Mapping[str, tuple[Mapping[str, float], float]], out: Path,
                gif_frames: int = 96) -> list[Job]:
    """Every figure of the report into `out`, as jobs with their data read from the store.

    mean_case[(scenario, alg)] is the mean-case run; runs[quantity][scenario][alg] the run
    values for the box plots (quantity in {"path_length_km", "flight_time_s"});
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
    quantities = {"path_length_km": "path length (km)", "flight_time_s": "flight time (s)"}
    for q, ylabel in quantities.items():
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


def build_figures(con, scenarios: Mapping[str, Mapping], mean_case: Mapping[tuple[str, str], int],
                  runs: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]],
                  cd: Mapping[str, tuple[Mapping[str, float], float]], out: Path,
                  gif_frames: int = 96) -> list[FigureFile]:
    """Every figure of the report into `out`, drawn here; returns the files with captions."""
    return Painter().start(figure_jobs(con, scenarios, mean_case, runs, cd, out, gif_frames))()
