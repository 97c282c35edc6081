"""The true first-step front of a scenario, by brute force, as the yardstick of every archive.

The first planning step is the same problem for every algorithm and run of a study: the drone
at the start at t = 0 with the world's initial heading, choosing ``(y_2, z_2)`` in a 2-D box.
Two decision variables are few enough to evaluate the whole box on a dense grid and keep its
feasible non-dominated points: a reference front that depends on the scenario and the world
alone, not on which algorithms or budgets a study ran, so the hypervolume and IGD+ of an
archive (its anytime convergence, a budget sweep) compare across studies.
"""

from __future__ import annotations

import numpy as np

from planner.optimizers.archive import nondominated_mask
from planner.problem import SpeedEnvelope, first_step_problem
from planner.world import Scenario

RESOLUTION = 401  # grid points per axis: 25-45 m in y and 15 m in z for the paper's boxes


def first_step_front(scenario: Scenario, envelope: SpeedEnvelope | None = None,
                     resolution: int = RESOLUTION) -> np.ndarray:
    """The feasible, non-dominated raw (f1, f2) of the first step, sorted by f1 (k, 2); empty
    when no point is feasible.

    A ``resolution`` x ``resolution`` grid over the whole box finds where the front lies; a
    second grid as fine over the bounding box of the front's decision points (widened by two
    cells) resolves it, since the front is a thin curve in the box.
    """
    problem = first_step_problem(scenario, envelope)
    lo, hi = np.zeros(2), np.ones(2)
    fronts = []
    for _ in range(2):
        grid = _grid(lo, hi, resolution)
        # the optimizer's view: feasible exactly where the total violation is 0, and there
        # phi is f (no penalty); it spares the exact g of every infeasible point
        phi, cv = problem(grid)
        feasible = cv == 0.0
        if not feasible.any():
            break
        U, F = problem.to_unit(problem.to_physical(grid[feasible])), phi[feasible]
        keep = nondominated_mask(F, "first")
        fronts.append(F[keep])
        cell = (hi - lo) / (resolution - 1)
        lo = np.maximum(U[keep].min(axis=0) - 2 * cell, 0.0)
        hi = np.minimum(U[keep].max(axis=0) + 2 * cell, 1.0)
    if not fronts:
        return np.empty((0, 2))
    F = np.vstack(fronts)
    F = F[nondominated_mask(F, "first")]
    return F[np.lexsort((F[:, 1], F[:, 0]))]


def _grid(lo: np.ndarray, hi: np.ndarray, n: int) -> np.ndarray:
    """n x n points of the unit-box rectangle [lo, hi], row-major in (y, z)."""
    y, z = np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)
    return np.column_stack([np.repeat(y, n), np.tile(z, n)])
