"""The five optimizers behind one interface (DESIGN.md section 3.3).

``minimize(name, fun, lower, upper, *, pop_size, iterations, rng, variant="reference", **params)``
returns an :class:`~planner.optimizers.base.OptimizeResult`.  Adding an optimizer is one module
with a ``run(fun, lower, upper, *, pop_size, iterations, rng, variant, x0, **params)`` function
and one line in ``REGISTRY``.
"""

from __future__ import annotations

import importlib
import importlib.util

import numpy as np

from planner.optimizers.base import Objective, OptimizeResult

REGISTRY: dict[str, str] = {
    "momvo": "planner.optimizers.momvo",
    "mssa": "planner.optimizers.mssa",
    "mogwo": "planner.optimizers.mogwo",
    "mopso": "planner.optimizers.mopso",
    "nsga2": "planner.optimizers.nsga2",
}
VARIANTS = ("reference", "clean")


def available() -> list[str]:
    """Algorithm ids whose module is present."""
    return [name for name, mod in REGISTRY.items() if importlib.util.find_spec(mod) is not None]


def minimize(name: str, fun: Objective, lower, upper, *, pop_size: int, iterations: int,
             rng: np.random.Generator, variant: str = "reference", x0=None,
             **params) -> OptimizeResult:
    """Run optimizer ``name`` on ``fun`` (an (n, d) array to an (n, m) array) in the box."""
    if name not in REGISTRY:
        raise ValueError(f"unknown algorithm {name!r} (known: {', '.join(REGISTRY)})")
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r} (known: {', '.join(VARIANTS)})")
    if pop_size < 2 or iterations < 1:
        raise ValueError(f"pop_size must be >= 2 and iterations >= 1, got {pop_size}, "
                         f"{iterations}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (no global RNG)")
    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    if lower.shape != upper.shape or lower.ndim != 1 or np.any(upper <= lower):
        raise ValueError("lower and upper must be 1-D of equal length with upper > lower")
    try:
        module = importlib.import_module(REGISTRY[name])
    except ModuleNotFoundError as e:
        if e.name != REGISTRY[name]:
            raise
        raise ValueError(f"algorithm {name!r} is not implemented yet") from None
    return module.run(fun, lower, upper, pop_size=pop_size, iterations=iterations, rng=rng,
                      variant=variant, x0=x0, **params)
