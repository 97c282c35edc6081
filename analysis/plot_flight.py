"""The flown mission drawn in 3-D (Fig. 4 and the animation) and against its reference
(Figs. 5-9), from plain arrays.

Obstacles come from the manifest's resolved scenarios (`center_km`, `velocity_kmps`,
`accel_kmps2`, `radius_km`) and move as c0 + v t + a t^2 / 2 on the mission's time axis, the
same axis as the `trajectories` table.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import animation

from analysis.plotting import margins, plt, save_figure

Z_EXAGGERATION = 1.0  # true proportions: the obstacles are spheres and must look like them


def obstacle_centers(scenario: Mapping, t: float) -> np.ndarray:
    """(m, 3) obstacle centres in km at time t (s), from a manifest's resolved scenario."""
    c = np.asarray(scenario["center_km"], dtype=float)
    v = np.asarray(scenario["velocity_kmps"], dtype=float)
    a = np.asarray(scenario["accel_kmps2"], dtype=float)
    return c + v * t + 0.5 * a * t * t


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
    return save_figure(fig, path)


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
    margins(fig, left=0.75, right=0.15, bottom=0.6, top=0.66, wspace=0.2, hspace=0.22)
    return save_figure(fig, path)
