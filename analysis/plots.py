"""The report's charts from plain arrays: first-step fronts (Fig. 3), box plots per scenario,
critical-difference diagrams and the anytime convergence curves.  Each writes one file."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from analysis.paper import label
from analysis.plotting import color, margins, plt, save_figure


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
        others = [F for run, F in sorted(runs.items()) if F.shape[0] and run != first]
        if others:  # one collection for the other runs, not one per run: same dots, fewer artists
            P = np.vstack(others)
            ax.scatter(P[:, 0], P[:, 1], s=6, color=c, alpha=0.25, lw=0, zorder=2)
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
    margins(fig, left=0.8, right=0.3, bottom=0.6, top=0.36)
    return save_figure(fig, path)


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
        # the runs of every box as one collection (one colour): fewer artists to draw
        ax.scatter(np.concatenate([np.full(d.size, j) + np.linspace(-0.12, 0.12, d.size)
                                   for j, d in enumerate(data, start=1)]),
                   np.concatenate(data), s=7, color="0.15", zorder=3)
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
    margins(fig, left=0.75, right=0.15, bottom=0.7, top=0.66, wspace=0.25)
    return save_figure(fig, path)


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
    margins(fig, left=0.15, right=0.15, bottom=0.17, top=0.4)
    return save_figure(fig, path)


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
    margins(fig, left=0.72, right=0.15, bottom=0.6, top=0.66, wspace=0.08)
    return save_figure(fig, path)
