"""What the optimizer quality tests share: ZDT1's true front and the random-search baseline."""

import numpy as np

from analysis.metrics import igd_plus
from planner.optimizers import archive as A
from planner.zdt import zdt1, zdt_front

ZDT1_FRONT = zdt_front("zdt1", 1001)


def random_search_igd_plus(seed: int, n: int = 5000) -> float:
    """IGD+ of the non-dominated set of n uniform points: the no-skill baseline at equal budget."""
    F = zdt1(np.random.default_rng(seed).random((n, 2)))
    return igd_plus(F[A.nondominated_mask(F)], ZDT1_FRONT)
