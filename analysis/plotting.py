"""What every figure shares: matplotlib's Agg backend (files only), the resolution, one colour
per algorithm (the paper's order), the margins, and the save that closes the figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a display

import matplotlib.pyplot as plt  # noqa: E402

from analysis.paper import ALGORITHMS  # noqa: E402

__all__ = ["COLORS", "DPI", "color", "margins", "plt", "save_figure"]

DPI = 110
COLORS = {a: plt.get_cmap("tab10")(i) for i, a in enumerate(ALGORITHMS)}


def color(alg: str):
    return COLORS.get(alg, "0.3")


def margins(fig, left: float, right: float, bottom: float, top: float,
            wspace: float | None = None, hspace: float | None = None) -> None:
    """Fixed margins around the axes, in inches (so they hold whatever the figure's width),
    and the gaps between panels as fractions of a panel; ``tight_layout`` would measure them
    by laying the whole figure out once more before the save draws it, a third of a 2-D
    figure's cost.  Each figure's values are tight_layout's on the paper study with room to
    spare for wider tick labels."""
    width, height = fig.get_size_inches()
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, wspace=wspace, hspace=hspace)


def save_figure(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` (its folder made) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path
