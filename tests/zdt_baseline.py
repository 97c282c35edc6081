"""What the optimizer quality tests share: ZDT1's true front and the random-search baseline.

:func:`random_search_igd_plus` is the independent oracle of the library's ``random``
(tests/test_random_search.py checks the two equal seed for seed); the quality tests compare an
optimizer with the library's own baseline, ``minimize("random", ...)``."""

import numpy as np

from analysis.metrics import igd_plus
from planner.optimizers import archive as A
from planner.zdt import zdt1, zdt_front

ZDT1_FRONT = zdt_front("zdt1", 1001)


def random_search_igd_plus(seed: int, n: int = 5000, front: np.ndarray = ZDT1_FRONT) -> float:
    """IGD+ of the non-dominated set of n uniform points: the no-skill baseline at equal budget."""
    F = zdt1(np.random.default_rng(seed).random((n, 2)))
    return igd_plus(F[A.nondominated_mask(F)], front)


def igd_plus_against_random_search(algorithm: str, variant: str, seeds, *,
                                   front: np.ndarray = ZDT1_FRONT,
                                   random_seed_offset: int = 0) -> tuple[list[float], list[float]]:
    """IGD+ of ``algorithm`` on 2-variable ZDT1 at 50 x 100 and of random search, seed by seed.

    Random search for seed s draws from seed ``s + random_seed_offset``.
    """
    from planner.optimizers import minimize

    ours, rand = [], []
    for seed in seeds:
        res = minimize(algorithm, zdt1, np.zeros(2), np.ones(2), pop_size=50, iterations=100,
                       rng=np.random.default_rng(seed), variant=variant)
        ours.append(igd_plus(res.F, front))
        baseline = minimize("random", zdt1, np.zeros(2), np.ones(2), pop_size=50,
                            iterations=100, rng=np.random.default_rng(seed + random_seed_offset))
        rand.append(igd_plus(baseline.F, front))
    return ours, rand
