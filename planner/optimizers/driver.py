"""The run every optimizer shares: checks, counted objective, initial population, loop, result.

An algorithm is an :class:`Algorithm`: its parameter class and one preset per variant (the
whole difference between ``reference`` and ``clean``, docs/optimizers.md section 1), how many
evaluations a run spends, its state and two kernels, which the driver's one loop calls::

    state, X = start(run, X0)             # X0: the initial population (or the caller's x0)
    for t in (0 if initial_evaluation else 1) .. steps(params, N, T):
        F, C = run.evaluate(X)            # the only place a run evaluates
        state, n_u, n_z = tell(state, t, X, F, C)     # absorb; say what the next ask draws
        state, X = ask(state, t, rng.random(n_u), rng.standard_normal(n_z))  # propose
    X, F = output(state)

``tell`` and ``ask`` are numba kernels of plain arguments (the state is a NamedTuple of
arrays and numbers), so the same two functions serve this loop and its compiled twin,
:func:`planner.optimizers.compiled.loop`, which the driver runs instead through the
algorithm's ``compiled`` entry: against the waypoint kernel inside numba when the objective
carries ``compiled_args``, else calling the Python objective back once a step (Python to numba
and back twice a step, for ``tell`` and ``ask``, would cost more than their arithmetic).
A step ends with its ``ask``: the archive a step leaves, after deletions that share their
draws with the next move (MOMVO, MSSA, MOPSO), is what an observer sees and the output; the
``ask`` of the last step proposes nothing more than it must (an empty set, except where the
reference code moves once more).  Every random number comes from the run's generator in the
order the loop draws it (``start`` may draw too, once), so a run is a pure function of its
inputs and its generator's state.  docs/optimizers.md, "Adding an optimizer", is the recipe.

The objective ``fun(X)`` returns an (n, m) array (unconstrained: every point feasible) or a pair
``(F, cv)`` with ``cv`` (n,) >= 0 the total constraint violation (0: feasible).
``run.evaluate`` always answers ``(F, cv)``; the violation reaches the algorithm only under
constraint domination (the clean variants, docs/optimizers.md section 2.5), otherwise it is 0
for every point and the algorithm sees F alone, as the reference codes do.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from configmodel import ConfigError, build, describe, values
from planner.optimizers import compiled

# X (n, d) -> F (n, m), or -> (F, cv) with cv (n,) >= 0 the total constraint violation
Objective = Callable[[np.ndarray], np.ndarray | tuple[np.ndarray, np.ndarray]]
# observe(t, steps, n_evals, X, F): after step t of ``steps``, the archive as output() gives it.
# An observer with a ``wants(t, steps) -> bool`` method is called only at the steps it wants,
# which lets a compiled run go on between them.
Observer = Callable[[int, int, int, np.ndarray, np.ndarray], None]
# tell(state, t, X, F, C) -> (state, uniforms, normals the next ask draws), a numba kernel
Tell = Callable[[Any, int, np.ndarray, np.ndarray, np.ndarray], tuple[Any, int, int]]
# ask(state, t, u, z) -> (state, the candidates to evaluate next), a numba kernel
Ask = Callable[[Any, int, np.ndarray, np.ndarray], tuple[Any, np.ndarray]]
# compiled(state, X, t0, t1, rng, args, violation, cap) -> (state, X, spent, every evaluation
# made): the module's compiled.loop with its tell and ask; see planner.optimizers.compiled
Compiled = Callable[..., tuple[Any, np.ndarray, int, bool]]
NO_DRAWS = np.empty(0)
VARIANTS = ("reference", "clean")
REFERENCE_CAP_AT_5000 = 6000  # the evaluator's cap in reference mode at 50 x 100 (section 8)


class BudgetExceeded(RuntimeError):
    """An optimizer asked for more evaluations than its cap (docs/optimizers.md section 8)."""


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
    """Counts every call of ``fun`` by rows and refuses to go past ``cap`` (section 1).

    Answers ``(F, cv)``.  ``cv`` is the objective's violation when ``violation`` is set (the
    algorithm compares by constraint domination), else 0 for every point: then a constrained
    objective is seen through its (penalised) F only.
    """

    def __init__(self, fun: Objective, cap: int, violation: bool = False):
        self.fun = fun
        self.cap = int(cap)
        self.violation = violation
        self.n_evals = 0

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if X.ndim != 2:  # (np.atleast_2d costs more than a solve's kernels can spare)
            X = np.atleast_2d(X)
        n = len(X)
        if self.n_evals + n > self.cap:
            raise BudgetExceeded(f"{self.n_evals + n} evaluations exceed the cap {self.cap}")
        self.n_evals += n
        out = self.fun(X)
        cv = None
        if isinstance(out, tuple):
            if len(out) != 2:
                raise ValueError(f"fun returned a tuple of {len(out)}; expected (F, cv)")
            out, cv = out
        F = np.ascontiguousarray(out, dtype=np.float64)
        if F.ndim != 2 or F.shape[0] != n:
            raise ValueError(f"fun returned shape {F.shape} for {n} points; expected (n, m)")
        if cv is None or not self.violation:
            return F, np.zeros(n)
        cv = np.ascontiguousarray(cv, dtype=np.float64)
        if cv.shape != (n,) or not np.all(cv >= 0.0):  # NaN fails too
            raise ValueError(f"fun returned a violation of shape {cv.shape} for {n} points; "
                             "expected (n,) values >= 0")
        return F, cv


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
        return np.ascontiguousarray(x0)
    return lower + rng.random((pop_size, len(lower))) * (upper - lower)


@dataclass(frozen=True)
class Run:
    """What the algorithm's functions see of one run."""

    lower: np.ndarray  # (d,) box, C-contiguous float64
    upper: np.ndarray
    pop_size: int  # N
    iterations: int  # T, as the caller asked
    params: Any  # the algorithm's parameter instance (its variant's preset, overridden)
    evaluate: Evaluator
    rng: np.random.Generator


@dataclass(frozen=True)
class Budget:
    """The evaluations a run spends: ``needed`` exactly when ``exact``, else about that many
    at most (MOPSO's reference mutants are random)."""

    needed: int
    exact: bool = True


def every_iteration(params: Any, pop_size: int, iterations: int) -> int:
    """``steps`` of an algorithm that evaluates inside its step: one step per iteration."""
    return iterations


def one_population_per_iteration(params: Any, pop_size: int, iterations: int) -> Budget:
    """``budget`` of an algorithm that evaluates its population once per iteration: N T."""
    return Budget(pop_size * iterations)


@functools.lru_cache(maxsize=64)
def schedule(fn: Callable[..., float], T: int, *args: float) -> np.ndarray:
    """``[fn(t, T, *args) for t = 1..T]`` as an array, computed once per process for each
    ``(fn, T, args)``: an algorithm's per-iteration coefficients (Eq. 17-18, c1(t), pm(t),
    a(t)), which a mission's every solve would otherwise recompute, T calls from Python each
    (a tenth of a solve's time).  The array is shared between runs: kernels only read it."""
    return np.array([fn(t, T, *args) for t in range(1, T + 1)])


@functools.lru_cache(maxsize=256)
def _preset_with(Params: type, base: Any, given: tuple, where: str, prefix: str) -> Any:
    """:func:`configmodel.build` of ``given`` ((name, type, value) triples) over ``base``, once
    per process for each set of values: every solve of a study asks for the same few (Params
    are frozen).  The type is in the key because equal values of other types must not share
    an entry: ``1 == True == 1.0``, and 1 for a bool or 1.0 for an int is a mistake to refuse."""
    return build(Params, {k: v for k, _, v in given}, where, base=base, prefix=prefix,
                 kind="parameter")


def archive_output(state: Any) -> tuple[np.ndarray, np.ndarray]:
    """``output`` of an algorithm whose result is its archive, the state's ``A``."""
    return state.A.X, state.A.F


@dataclass(frozen=True)
class Algorithm:
    """One optimizer, all its facts in one entry of ``REGISTRY``: names, parameters, variants,
    budget, and the functions of its run (module docstring)."""

    name: str  # the id of configs and the store: "nsga2"
    label: str  # the paper's name: "NSGA-II"
    Params: type  # a frozen configmodel dataclass: declared fields are the user's parameters
    presets: Mapping[str, Any]  # variant -> Params instance
    start: Callable[[Run, np.ndarray], tuple[Any, np.ndarray]]  # (run, X0) -> (state, X)
    tell: Tell
    ask: Ask
    compiled: Compiled | None  # None: every run takes the Python loop
    output: Callable[[Any], tuple[np.ndarray, np.ndarray]] = archive_output
    capacity: str | None = None  # the parameter that bounds the output's size, if one does
    steps: Callable[[Any, int, int], int] = every_iteration
    budget: Callable[[Any, int, int], Budget] = one_population_per_iteration
    initial_evaluation: bool = False  # X0 is evaluated as step 0, before the first of steps

    def parameters(self, variant: str, given: Mapping[str, Any], where: str = "",
                   prefix: str = "") -> Any:
        """The variant's preset with ``given`` applied; a mistake is one ConfigError line."""
        if variant not in self.presets:
            raise ValueError(f"unknown variant {variant!r} (known: {', '.join(self.presets)})")
        where = where or self.name
        base = self.presets[variant]
        try:
            try:
                key = tuple((k, type(v), v) for k, v in given.items())
                return _preset_with(self.Params, base, key, where, prefix)
            except TypeError:  # an unhashable value: built uncached, which names the mistake
                return build(self.Params, given, where, base=base, prefix=prefix,
                             kind="parameter")
        except ConfigError as e:  # name the domain where the message does not ("nan is not
            message = str(e)      # finite", "must be > 0"), so that one line says it all
            name = message[len(f"{where}: {prefix}"):].split(":")[0]
            domain = {f.name: f.domain for f in describe(self.Params)}.get(name)
            if domain and domain not in message and "allowed" not in message:
                message += f" (allowed: {domain})"
            raise ConfigError(message) from None


def check_call(pop_size: int, iterations: int, rng: np.random.Generator, lower,
               upper) -> tuple[np.ndarray, np.ndarray]:
    """The checks of a call every optimizer shares (ours and plugins); returns the box as
    C-contiguous float64."""
    if pop_size < 2 or iterations < 1:
        raise ValueError(f"pop_size must be >= 2 and iterations >= 1, got {pop_size}, "
                         f"{iterations}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (no global RNG)")
    lower = np.ascontiguousarray(lower, dtype=np.float64)
    upper = np.ascontiguousarray(upper, dtype=np.float64)
    if lower.shape != upper.shape or lower.ndim != 1 or np.any(upper <= lower):
        raise ValueError("lower and upper must be 1-D of equal length with upper > lower")
    return lower, upper


def run(algorithm: Algorithm, fun: Objective, lower, upper, *, pop_size: int, iterations: int,
        rng: np.random.Generator, variant: str = "reference", x0=None,
        observe: Observer | None = None, **given) -> OptimizeResult:
    """One run of ``algorithm`` on ``fun`` (an (n, d) array to an (n, m) array, or to
``(F, cv)``) in the box.

    ``observe``, if given, sees the archive after every step (anytime traces); it must not
    change what it is given, and the run is the same with or without it.
    """
    params = algorithm.parameters(variant, given)
    lower, upper = check_call(pop_size, iterations, rng, lower, upper)
    budget = algorithm.budget(params, pop_size, iterations)
    if variant == "clean" and budget != Budget(pop_size * iterations):  # e.g. no offspring
        spends = budget.needed if budget.exact else "a random number of"
        raise ValueError(f"{algorithm.name}: the clean variant spends exactly N T = "
                         f"{pop_size * iterations} evaluations; these parameters spend {spends}")
    evaluate = Evaluator(fun, budget_cap(variant, pop_size, iterations, budget.needed),
                         violation=getattr(params, "constraint_domination", False))
    ctx = Run(lower, upper, pop_size, iterations, params, evaluate, rng)
    state, X = algorithm.start(ctx, initial_population(rng, lower, upper, pop_size, x0))
    n_steps = algorithm.steps(params, pop_size, iterations)
    args = getattr(fun, "compiled_args", None)  # None: a Python objective, called back
    wants = getattr(observe, "wants", lambda t, steps: True)
    tell, ask = algorithm.tell, algorithm.ask
    t = 0 if algorithm.initial_evaluation else 1
    while t <= n_steps:
        last = t
        if algorithm.compiled is None:
            F, C = evaluate(X)
            state, n_u, n_z = tell(state, t, X, F, C)
            state, X = ask(state, t, rng.random(n_u),
                           rng.standard_normal(n_z) if n_z else NO_DRAWS)
        else:  # on to the next step the observer wants to see (step 0 it never sees)
            while last < n_steps and (last < 1 or observe is None or not wants(last, n_steps)):
                last += 1
            with compiled.evaluating(evaluate):
                state, X, spent, done = algorithm.compiled(state, X, t, last, rng, args,
                                                           evaluate.violation,
                                                           evaluate.cap - evaluate.n_evals)
            if args is not None:  # (a Python objective's Evaluator counted its own calls)
                evaluate.n_evals += spent
            if not done:  # raises what the Python loop would have raised
                evaluate(X)
                raise AssertionError(f"{algorithm.name}: the compiled run stopped before an "
                                     "evaluation that the objective accepts")
        if observe is not None and last >= 1 and wants(last, n_steps):
            observe(last, n_steps, evaluate.n_evals, *algorithm.output(state))
        t = last + 1
    X, F = algorithm.output(state)
    if budget.exact and evaluate.n_evals != budget.needed:
        raise AssertionError(f"{algorithm.name} spent {evaluate.n_evals} evaluations, "
                             f"not {budget.needed}")
    return OptimizeResult(X, F, evaluate.n_evals, algorithm.name, variant, values(params))
