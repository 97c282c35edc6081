"""Plugins for tests/test_plugins.py: one that keeps the contract and one per way of breaking it.

Named by spec from the tests (``plugin_cases:raises``); pytest puts tests/ on the import path,
so these run in-process (the serial executor), never on Ray workers.
"""

from types import SimpleNamespace

import numpy as np


def _random(fun, lower, upper, pop_size, iterations, rng):
    X = lower + rng.random((pop_size * iterations, len(lower))) * (upper - lower)
    return X, fun(X)


def random_search(fun, lower, upper, *, pop_size, iterations, rng):
    """Keeps the contract: N T uniform points, every one returned (a mapping, not an object)."""
    X, F = _random(fun, lower, upper, pop_size, iterations, rng)
    return {"X": X, "F": F, "n_evals": len(X)}


def raises(fun, lower, upper, *, pop_size, iterations, rng):
    fun(lower[None, :])
    raise ZeroDivisionError("the plugin's own bug\nwith a second line")


def wrong_x_shape(fun, lower, upper, *, pop_size, iterations, rng):
    X, F = _random(fun, lower, upper, pop_size, 1, rng)
    return SimpleNamespace(X=X[:, :-1], F=F, n_evals=len(X))


def wrong_f_shape(fun, lower, upper, *, pop_size, iterations, rng):
    X, F = _random(fun, lower, upper, pop_size, 1, rng)
    return SimpleNamespace(X=X, F=F[:-1], n_evals=len(X))


def evaluates_a_vector(fun, lower, upper, *, pop_size, iterations, rng):
    fun(lower[:-1][None, :])  # one coordinate short
    raise AssertionError("not reached")


def evaluates_outside(fun, lower, upper, *, pop_size, iterations, rng):
    X = np.vstack([lower, upper + 1e-9])
    F = fun(X)
    return SimpleNamespace(X=X, F=F, n_evals=2)


def returns_outside(fun, lower, upper, *, pop_size, iterations, rng):
    X, F = _random(fun, lower, upper, pop_size, 1, rng)
    X = X.copy()
    X[-1] = upper * 2.0 - lower  # outside, never evaluated
    return SimpleNamespace(X=X, F=F, n_evals=len(X))


def overspends(fun, lower, upper, *, pop_size, iterations, rng):
    X, F = _random(fun, lower, upper, pop_size, iterations, rng)
    while True:  # one more batch until the evaluator refuses
        X2, F2 = _random(fun, lower, upper, pop_size, 1, rng)


def overspends_quietly(fun, lower, upper, *, pop_size, iterations, rng):
    """Catches the evaluator's refusal and returns what it has: still a failed run."""
    X, F = _random(fun, lower, upper, pop_size, iterations, rng)
    try:
        _random(fun, lower, upper, pop_size, iterations, rng)
    except Exception:
        pass
    return SimpleNamespace(X=X, F=F, n_evals=len(X))


def miscounts(fun, lower, upper, *, pop_size, iterations, rng):
    X, F = _random(fun, lower, upper, pop_size, 1, rng)
    return SimpleNamespace(X=X, F=F, n_evals=len(X) - 1)


def returns_nothing(fun, lower, upper, *, pop_size, iterations, rng):
    fun(lower[None, :])


def never_evaluates(fun, lower, upper, *, pop_size, iterations, rng):
    return SimpleNamespace(X=lower[None, :], F=np.zeros((1, 2)), n_evals=0)


def not_a_plugin(fun, lower):
    return None


def with_params(fun, lower, upper, *, pop_size, iterations, rng, scale=1.0):
    """Returns the first 1 / scale of its points (with their own F: the contract)."""
    X, F = _random(fun, lower, upper, pop_size, iterations, rng)
    k = int(len(X) / scale)
    return SimpleNamespace(X=X[:k], F=F[:k], n_evals=len(X))


def moves_the_box(fun, lower, upper, *, pop_size, iterations, rng):
    """Writes into the box it was given; ours must not move."""
    upper += 100.0
    return random_search(fun, lower, upper - 100.0, pop_size=pop_size, iterations=iterations,
                         rng=rng)
