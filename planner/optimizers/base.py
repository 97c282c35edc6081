"""What every optimizer shares: the counted evaluator, the result and the initial population."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

Objective = Callable[[np.ndarray], np.ndarray]


class BudgetExceeded(RuntimeError):
    """An optimizer asked for more evaluations than its cap (specs/optimizers.md section 8)."""


@dataclass(frozen=True)
class OptimizeResult:
    """The native output of one run: the archive (or NSGA-II's first front) and its cost."""

    X: np.ndarray  # (k, d) decision variables
    F: np.ndarray  # (k, m) objectives as the optimizer saw them (penalised)
    n_evals: int
    algorithm: str
    variant: str
    params: dict = field(default_factory=dict)


class Evaluator:
    """Counts every call of ``fun`` by rows and refuses to go past ``cap`` (section 1)."""

    def __init__(self, fun: Objective, cap: int):
        self.fun = fun
        self.cap = int(cap)
        self.n_evals = 0

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        if self.n_evals + len(X) > self.cap:
            raise BudgetExceeded(f"{self.n_evals + len(X)} evaluations exceed the cap {self.cap}")
        self.n_evals += len(X)
        F = np.asarray(self.fun(X), dtype=np.float64)
        if F.ndim != 2 or F.shape[0] != len(X):
            raise ValueError(f"fun returned shape {F.shape} for {len(X)} points; "
                             "expected (n, m)")
        return F


REFERENCE_CAP_AT_5000 = 6000  # the evaluator's cap in reference mode at 50 x 100 (section 8)


def budget_cap(variant: str, pop_size: int, iterations: int, needed: int = 0) -> int:
    """The evaluator's cap: exactly ``N T`` in clean; in reference 6000 at 50 x 100, scaled
    with ``N T`` for other sizes and never below what the run is known to need."""
    if variant == "clean":
        return pop_size * iterations
    scaled = -(-REFERENCE_CAP_AT_5000 * pop_size * iterations // 5000)
    return max(scaled, needed)


def initial_population(rng: np.random.Generator, lower: np.ndarray, upper: np.ndarray,
                       pop_size: int, x0: np.ndarray | None = None) -> np.ndarray:
    """Uniform population in the box, or ``x0`` when the caller shares one across algorithms."""
    if x0 is not None:
        x0 = np.array(x0, dtype=np.float64)
        if x0.shape != (pop_size, len(lower)):
            raise ValueError(f"x0 has shape {x0.shape}; expected {(pop_size, len(lower))}")
        return x0
    return lower + rng.random((pop_size, len(lower))) * (upper - lower)


def check_params(name: str, given: dict, defaults: dict) -> dict:
    """Defaults overridden by name; an unknown name is an error, not a silent no-op."""
    unknown = sorted(set(given) - set(defaults))
    if unknown:
        raise ValueError(f"{name}: unknown parameter {unknown[0]!r} "
                         f"(known: {', '.join(sorted(defaults))})")
    return {**defaults, **given}
