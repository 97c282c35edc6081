"""The five optimizers and the random-search baseline behind one interface (docs/design.md
3.3).

``minimize(name, fun, lower, upper, *, pop_size, iterations, rng, variant="reference", **params)``
returns an :class:`~planner.optimizers.driver.OptimizeResult`.  Adding an optimizer is one module
that declares an :class:`~planner.optimizers.driver.Algorithm` and one line in ``REGISTRY``.
A name outside ``REGISTRY`` is a user's plugin (``"package.module:function"``, an entry point of
``quadmvo.optimizers``, or the store id of either), run by :mod:`planner.optimizers.plugins`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from planner.optimizers import driver, mogwo, momvo, mopso, mssa, nsga2, plugins, random_search
from planner.optimizers.driver import VARIANTS, Algorithm, Objective, Observer, OptimizeResult

__all__ = ["REGISTRY", "VARIANTS", "OptimizeResult", "minimize", "parameters"]

REGISTRY: dict[str, Algorithm] = {a.name: a for a in (
    momvo.ALGORITHM, mssa.ALGORITHM, mogwo.ALGORITHM, mopso.ALGORITHM, nsga2.ALGORITHM,
    random_search.ALGORITHM)}


def _algorithm(name: str) -> Algorithm:
    if name not in REGISTRY:
        raise ValueError(f"unknown algorithm {name!r} (known: {', '.join(REGISTRY)})")
    return REGISTRY[name]


def parameters(name: str, variant: str = "reference", given: Mapping[str, Any] | None = None,
               where: str = "") -> Any:
    """Algorithm ``name``'s parameters: its ``variant`` preset with ``given`` applied.

    A mistake is one :class:`configmodel.ConfigError` line naming the algorithm, the parameter
    and what is allowed: ``"momvo: step_form: 'x' is not allowed (allowed: canonical, range)"``,
    or with ``where`` (a config file) ``"<where>: algorithm.momvo.step_form: ..."``.
    """
    if plugins.is_plugin(name, REGISTRY):  # a user's: its signature checks the names
        return plugins.parameters(name, given or {}, where)
    algorithm = _algorithm(name)
    if where:
        return algorithm.parameters(variant, given or {}, where, prefix=f"algorithm.{name}.")
    return algorithm.parameters(variant, given or {})


def minimize(name: str, fun: Objective, lower, upper, *, pop_size: int, iterations: int,
             rng: np.random.Generator, variant: str = "reference", x0=None,
             observe: Observer | None = None, **params) -> OptimizeResult:
    """Run optimizer ``name`` on ``fun`` (an (n, d) array to an (n, m) array, or to a pair
    ``(F, cv)`` with cv >= 0 the total constraint violation) in the box;
    ``observe(t, steps, n_evals, X, F)`` sees the archive after every step."""
    if plugins.is_plugin(name, REGISTRY):
        return plugins.run(name, fun, lower, upper, pop_size=pop_size, iterations=iterations,
                           rng=rng, variant=variant, x0=x0, observe=observe, **params)
    return driver.run(_algorithm(name), fun, lower, upper, pop_size=pop_size,
                      iterations=iterations, rng=rng, variant=variant, x0=x0, observe=observe,
                      **params)
