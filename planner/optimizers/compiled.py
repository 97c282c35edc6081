"""The driver's loop compiled: every step of a run inside numba, whatever the objective.

A solve of 100 iterations used to cross from Python into numba a few times an iteration: the
objective, then the algorithm's kernels, with numpy draws and Python bookkeeping in between.
Those crossings (argument checks and boxing of a dozen arrays each, 5-10 us) cost as much as
the arithmetic.  :func:`loop` is the driver's Python loop (:func:`planner.optimizers.driver.run`)
line for line, with :func:`evaluate` where that one calls ``run.evaluate``:

* an objective that carries ``compiled_args`` (:class:`planner.problem.WaypointProblem`, in
  every constraint mode) is the kernel :func:`planner.kernel.objectives` applied to those
  arguments, evaluated inside numba;
* any other objective (``args`` is None: ZDT, a user's Python function) is called back in
  Python through numba's object mode, one crossing a step, by the run's own
  :class:`~planner.optimizers.driver.Evaluator`, which counts it, checks it against the cap and
  raises what it raises (the exception goes through the compiled loop unchanged).  The run
  being evaluated is the innermost of :func:`evaluating` (an objective may itself run an
  optimizer).

Nothing changes in what a run computes: both loops call the algorithm's own ``tell`` and
``ask`` kernels in the same order, and the random numbers are the same ``Generator`` draws:
the Python loop makes them in numpy, :func:`loop` inside numba from the caller's generator,
advancing the very same stream (numba's ``random``/``standard_normal`` give numpy's numbers
bit for bit).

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

Where the compiled call cannot go on against the kernel (the budget's cap, a non-finite
objective) it stops before that evaluation and hands the candidates back; the driver evaluates
them the Python way, which raises the error the Python loop would have raised.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
from numba import njit, objmode

from planner.kernel import objectives

M = 2  # objectives of the waypoint kernel
_RUNS = threading.local()  # .stack: the evaluators of the runs in progress, innermost last


@contextmanager
def evaluating(evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]) -> Iterator[None]:
    """Within this block, a compiled loop given ``args = None`` evaluates through ``evaluate``
    (the run's Evaluator: ``X -> (F, C)``, C-contiguous float64)."""
    stack = _RUNS.__dict__.setdefault("stack", [])
    stack.append(evaluate)
    try:
        yield
    finally:
        stack.pop()


def _call_back(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return _RUNS.stack[-1](X)


@njit(cache=True)
def evaluate_in_python(X):
    """``(F, C)`` of ``X`` by the innermost run's Evaluator, called back in object mode."""
    with objmode(F="float64[:, ::1]", C="float64[::1]"):
        F, C = _call_back(X)
    return F, C


@njit(cache=True)
def evaluate(X, args, violation, spent, cap):
    """``(F, C, ok)`` of the population ``X``, as ``run.evaluate`` gives them: by the waypoint
    kernel, or (``args`` None, a branch numba removes when it compiles) by the run's Evaluator
    in Python, which counts, checks and raises itself.  From the kernel, the violation C is 0
    unless the algorithm compares by constraint domination (``violation``), and ``ok`` is
    False, with nothing evaluated or kept, when the ``spent`` evaluations plus X's rows would
    pass ``cap``, or when any value is not finite."""
    if args is None:
        F, C = evaluate_in_python(X)
        return F, C, True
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
    """Steps t0..t1 of the driver's loop: evaluate the candidates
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
