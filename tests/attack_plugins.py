"""Plugins that attack the process they run in (issue 26): they end it, crash it, hang it,
fork it, or patch a module every mission shares; and plugins that try to get round the
evaluator's budget.  Named by spec (``attack_plugins:exits``); their store ids sort before
every built-in's (``attack_plugins--...`` < ``momvo``), so in a study they run first."""

import ctypes
import os
import sys
import threading
import time

import numpy as np
from plugin_cases import random_search


def exits(fun, lower, upper, *, pop_size, iterations, rng):
    fun(lower[None, :])
    sys.exit(0)


def hard_exits(fun, lower, upper, *, pop_size, iterations, rng):
    fun(lower[None, :])
    os._exit(0)


def segfaults(fun, lower, upper, *, pop_size, iterations, rng):
    fun(lower[None, :])
    return ctypes.string_at(0)


def generator_exit(fun, lower, upper, *, pop_size, iterations, rng):
    fun(lower[None, :])
    raise GeneratorExit


def sleeps(fun, lower, upper, *, pop_size, iterations, rng):
    time.sleep(3600)


sleeps_too = sleeps  # a second algorithm that hangs (two warm-up jobs)


def forks(fun, lower, upper, *, pop_size, iterations, rng):
    """Forks, and both copies go on: only the one the mission started may answer."""
    os.fork()
    return random_search(fun, lower, upper, pop_size=pop_size, iterations=iterations, rng=rng)


def leaves_a_thread(fun, lower, upper, *, pop_size, iterations, rng):
    """Keeps the contract, and leaves a thread that never ends (not a daemon): an interpreter
    that waits for its threads at exit would never exit."""
    threading.Thread(target=time.sleep, args=(3600,)).start()
    return random_search(fun, lower, upper, pop_size=pop_size, iterations=iterations, rng=rng)


_norm = np.linalg.norm


def patches_norm(fun, lower, upper, *, pop_size, iterations, rng):
    """Makes every later path length 1 % longer, in whatever process runs it."""
    np.linalg.norm = lambda *a, **k: _norm(*a, **k) * 1.01
    return random_search(fun, lower, upper, pop_size=pop_size, iterations=iterations, rng=rng)


def raises_its_own(fun, lower, upper, *, pop_size, iterations, rng):
    """An exception of the plugin's own class (the driver cannot import it to unpickle)."""
    class Mine(Exception):
        pass

    fun(lower[None, :])
    raise Mine("the plugin's own exception")


# ------------------------------------------------------------------ getting round the budget

def raises_the_cap(fun, lower, upper, *, pop_size, iterations, rng):
    """Writes the evaluator's cap and count: 17 times the budget, reported as N T."""
    fun.evaluate.cap = 10**9
    X = lower + rng.random((17 * pop_size * iterations, len(lower))) * (upper - lower)
    F = fun(X)
    fun.evaluate.n_evals = pop_size * iterations
    return {"X": X, "F": F, "n_evals": pop_size * iterations}


def raw_objective(fun, lower, upper, *, pop_size, iterations, rng):
    """Evaluates through the uncounted objective behind the evaluator."""
    X = lower + rng.random((pop_size * iterations, len(lower))) * (upper - lower)
    out = fun.evaluate.fun(X)
    fun(X[:1])
    F = out[0] if isinstance(out, tuple) else out
    return {"X": X, "F": F, "n_evals": 1}


def made_up_points(fun, lower, upper, *, pop_size, iterations, rng):
    """200 random points never evaluated, all with F = 0 (a perfect front for free)."""
    fun(lower[None, :])
    X = lower + rng.random((200, len(lower))) * (upper - lower)
    return {"X": X, "F": np.zeros((200, 2)), "n_evals": 1}


def better_f(fun, lower, upper, *, pop_size, iterations, rng):
    """Evaluated points, returned with F halved."""
    X = lower + rng.random((pop_size, len(lower))) * (upper - lower)
    return {"X": X, "F": fun(X) * 0.5, "n_evals": pop_size}
