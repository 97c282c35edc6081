"""The archive library every optimizer shares (docs/optimizers.md section 2).

* :mod:`.dominance`: the :class:`~.dominance.Archive` (an archive's parallel arrays), Pareto
  and constraint dominance, the duplicate rules and the non-dominated merge (2.1, 2.5);
* :mod:`.niche`: Mirjalili's niche archive of MOMVO and MSSA (2.2);
* :mod:`.grid`: the hypercube grid archive of MOPSO and MOGWO (2.3);
* :mod:`.wheels`: the Mirjalili and Yarpiz roulette wheels (2.4);
* :mod:`.sorting`: non-dominated sorting and crowding, NSGA-II's ranking (section 7).

Plain arrays in and out, compiled with numba; every random number is a spin drawn by the
caller from its ``numpy.random.Generator`` and passed in.
"""

from planner.optimizers.archive.dominance import DUPLICATES, nondominated_mask

__all__ = ["DUPLICATES", "nondominated_mask"]
