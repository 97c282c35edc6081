"""Whole solves in one compiled call, for the objective that offers it: the waypoint kernel.

A solve of 100 iterations used to cross from Python into numba a few times an iteration: the
objective, then the algorithm's kernels, with numpy draws and Python bookkeeping in between.
Those crossings (argument checks of a dozen arrays each) cost as much as the arithmetic.
An objective that carries ``compiled_args`` (:class:`planner.problem.WaypointProblem`, in
every constraint mode) is the kernel :func:`planner.kernel.objectives` applied to those
arguments; an algorithm with a ``compiled`` function (see :class:`~planner.optimizers.driver.
Algorithm`) then runs its steps inside numba, calling :func:`evaluate` below where its Python
step calls ``run.evaluate``.

Nothing changes in what a run computes: the algorithm's Python step and its compiled loop call
the same kernels in the same order, and the random numbers are the same ``Generator`` draws:
the step makes them in numpy, the loop inside numba from the caller's generator, advancing the
very same stream (numba's ``random``/``standard_normal`` give numpy's numbers bit for bit).
The step does not hand the generator to numba itself: that costs about 8 us a call.

Where the compiled call cannot go on (the budget's cap, a non-finite objective) it stops
before that evaluation and hands the population back; the driver evaluates it the Python way,
which raises the error the Python loop would have raised.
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
