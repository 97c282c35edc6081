"""The budget sweep's figures: one per reading and quantity, a panel per scenario, a curve per
algorithm against the evaluations per step (log scale) with its 95 % bootstrap band."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from analysis.criteria import by_key, criteria
from analysis.formatting import alg_order
from analysis.painter import FigureFile
from analysis.paper import label
from analysis.plotting import color, plt, save_figure
from analysis.sweep import curves


def plot_curves(c: pd.DataFrame, quantity: str, title: str, path: Path) -> Path:
    """``c`` is analysis.sweep.curves of one reading; one panel per scenario."""
    q = c[c["quantity"] == quantity]
    scenarios = sorted(q["scenario"].unique())
    fig, axes = plt.subplots(1, len(scenarios), figsize=(3.2 * len(scenarios), 3.0),
                             sharey=True, squeeze=False)
    for ax, s in zip(axes[0], scenarios, strict=True):
        sub = q[q["scenario"] == s]
        for a in alg_order(sub["algorithm"].unique()):
            g = sub[sub["algorithm"] == a].sort_values("evals")
            ax.plot(g["evals"], g["mean"], marker="o", ms=3, color=color(a), label=label(a))
            ax.fill_between(g["evals"], g["low"], g["high"], color=color(a), alpha=0.15, lw=0)
        ax.set_xscale("log")
        ax.set_title(s)
        ax.set_xlabel("evaluations per step")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(by_key(quantity).phrase, fontsize=8)
    axes[0][-1].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def sweep_figures(values: Mapping[str, Mapping[int, pd.DataFrame]],
                  out: Path) -> dict[str, list[FigureFile]]:
    """Every reading's curves, quantity by quantity: {reading: [figure files]}."""
    figs: dict[str, list[FigureFile]] = {}
    for reading, by_budget in values.items():
        c = curves(by_budget)
        for q, title in ((c.key, c.phrase) for c in criteria("sweep")):
            caption = f"{reading}: {title} against the budget (95 % bootstrap intervals)"
            path = plot_curves(c, q, caption, out / f"{reading}_{q}.png")
            figs.setdefault(reading, []).append(FigureFile(path, caption))
    return figs
