"""The driver's loop compiled, for the objective that offers it: the waypoint kernel.

A solve of 100 iterations used to cross from Python into numba a few times an iteration: the
objective, then the algorithm's kernels, with numpy draws and Python bookkeeping in between.
Those crossings (argument checks of a dozen arrays each) cost as much as the arithmetic.
An objective that carries ``compiled_args`` (:class:`planner.problem.WaypointProblem`, in
every constraint mode) is the kernel :func:`planner.kernel.objectives` applied to those
arguments; the driver then runs the steps inside numba: :func:`loop` is the driver's Python
loop (:func:`planner.optimizers.driver.run`) line for line, with :func:`evaluate` where that
one calls ``run.evaluate``.

Nothing changes in what a run computes: both loops call the algorithm's own ``tell`` and
``ask`` kernels in the same order, and the random numbers are the same ``Generator`` draws:
the Python loop makes them in numpy, :func:`loop` inside numba from the caller's generator,
advancing the very same stream (numba's ``random``/``standard_normal`` give numpy's numbers
bit for bit).  The Python loop does not hand the generator to numba itself: that costs about
8 us a call.

Why each algorithm module has its own three-line ``solve`` calling :func:`loop` with its kernels,
and not one cached loop that takes the kernels as arguments: numba types a jitted function
passed as an argument, but it cannot cache such a call.  From Python the cache key names the
function's dispatcher by its address, which differs in every process; inside numba a call that
passes a dispatcher on makes the caller use "dynamic globals", which numba refuses to cache.
Either way the loop would be compiled again in every Ray worker.  A closure made by a factory
fails the same way (its cache key pickles the closed-over dispatchers, uuid included).  So
:func:`loop` is inlined into each ``solve`` (``inline="always"``: numba splices its IR in, where
``tell`` and ``ask`` are then plain calls of the module's globals), ``solve`` has a signature of
arrays and tuples only, numba caches it, and ``pipeline.warm`` fills that cache before a study.

Where the compiled call cannot go on (the budget's cap, a non-finite objective) it stops
before that evaluation and hands the candidates back; the driver evaluates them the Python
way, which raises the error the Python loop would have raised.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from planner.kernel import objectives

M = 2  # objectives of the waypoint kernel


@njit(cache=True)
def evaluate(X, args, violation, spent, cap):
    """``(F, C, ok)`` of the population ``X`` by the waypoint kernel, as ``run.evaluate`` gives
    them: the violation C is 0 unless the algorithm compares by constraint domination
    (``violation``).  ``ok`` is False, with nothing evaluated or kept, when the ``spent``
    evaluations plus X's rows would pass ``cap``, or when any value is not finite."""
    n = X.shape[0]
    if spent + n > cap:
        return np.empty((0, M)), np.empty(0), False
    F, C, finite = objectives(X, *args)
    if not finite:
        return F, C, False
    if not violation:
        C = np.zeros(n)
    return F, C, True


@njit(inline="always")
def loop(tell, ask, state, X, t0, t1, rng, args, violation, cap):
    """Steps t0..t1 of the driver's loop against the waypoint kernel: evaluate the candidates
    ``X``, ``tell`` the algorithm, draw what it asks for, ``ask`` it for the next candidates.
    Returns the state, the candidates, the evaluations spent and whether every evaluation was
    made (if not, ``X`` is the set that was refused)."""
    spent = 0
    for t in range(t0, t1 + 1):
        F, C, ok = evaluate(X, args, violation, spent, cap)
        if not ok:
            return state, X, spent, False
        spent += X.shape[0]
        state, n_uniform, n_normal = tell(state, t, X, F, C)
        state, X = ask(state, t, rng.random(n_uniform), rng.standard_normal(n_normal))
    return state, X, spent, True
