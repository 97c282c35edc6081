"""What every figure shares: matplotlib's Agg backend (files only), the resolution, one colour
per algorithm (the paper's order), and the save that closes the figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a display

import matplotlib.pyplot as plt  # noqa: E402

from analysis.paper import ALGORITHMS  # noqa: E402

__all__ = ["COLORS", "DPI", "color", "plt", "save_figure"]

DPI = 110
COLORS = {a: plt.get_cmap("tab10")(i) for i, a in enumerate(ALGORITHMS)}


def color(alg: str):
    return COLORS.get(alg, "0.3")


def save_figure(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` (its folder made) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
