"""pymoo's NSGA-II, SMS-EMOA or MOEA/D as a quadmvo plugin (needs the optional ``peers`` extra).

    .venv/bin/pip install -c constraints.txt pymoo==0.6.2        # or: pip install -e '.[peers]'
    algorithms = ["momvo", "examples.plugins.pymoo_adapter:optimize"]

    [algorithm."examples.plugins.pymoo_adapter:optimize"]
    algorithm = "smsemoa"                                        # nsga2 (default) | moead

pymoo runs through its ask-and-tell loop, so the adapter decides what is evaluated: exactly
N T points, the last batch cut to what is left (pymoo's duplicate elimination can return a
short generation, after which a whole one would overspend the exact clean cap).  pymoo draws
from its own generator, seeded with an integer drawn from the ``rng`` we are given, so the run
is as reproducible as ours.  The result is pymoo's ``opt``: the non-dominated members of the
final population (MOEA/D: of its population of subproblem solutions).

Without pymoo the import of this module fails with one line naming the extra, and a study
naming it fails its missions with that line (the plugin contract).
"""

import numpy as np

try:
    from pymoo.algorithms.moo.moead import MOEAD
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.algorithms.moo.sms import SMSEMOA
    from pymoo.config import Config
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.individual import Individual
    from pymoo.core.problem import Problem
    from pymoo.util.ref_dirs import get_reference_directions
except ImportError as e:
    raise ImportError("pymoo is not installed (the optional extra 'peers': .venv/bin/pip "
                      "install -c constraints.txt pymoo==0.6.2)") from e

Config.warnings["not_compiled"] = False  # pure-Python pymoo is fine at these sizes

ALGORITHMS = ("nsga2", "smsemoa", "moead")


class _Wrapped(Problem):
    """Our objective as a pymoo problem with plain dominance (the penalised objectives)."""

    def __init__(self, fun, lower, upper, n_obj):
        super().__init__(n_var=len(lower), n_obj=n_obj, n_ieq_constr=0, xl=lower, xu=upper)
        self.fun = fun

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = self.fun(np.clip(x, self.xl, self.xu))  # pymoo's repair can round past


def _algorithm(name: str, pop_size: int, n_obj: int):
    if name == "nsga2":
        return NSGA2(pop_size=pop_size)
    if name == "smsemoa":
        return SMSEMOA(pop_size=pop_size)
    if name == "moead":
        ref_dirs = get_reference_directions("uniform", n_obj, n_points=pop_size)
        return MOEAD(ref_dirs, n_neighbors=min(15, len(ref_dirs)), prob_neighbor_mating=0.7)
    raise ValueError(f"algorithm: {name!r} is not one of {', '.join(ALGORITHMS)}")


def optimize(fun, lower, upper, *, pop_size, iterations, rng, algorithm="nsga2", n_obj=2):
    """Run pymoo's ``algorithm`` on ``fun`` for exactly N T evaluations; see the module."""
    budget = pop_size * iterations
    problem = _Wrapped(fun, lower, upper, n_obj)
    algo = _algorithm(algorithm, pop_size, n_obj)
    algo.setup(problem, termination=("n_eval", budget), seed=int(rng.integers(2**31)),
               verbose=False)
    evaluator = Evaluator()
    spent = 0
    while algo.has_next() and spent < budget:
        infills = algo.ask()
        if isinstance(infills, Individual):  # MOEA/D is steady-state: one child at a time
            evaluator.eval(problem, infills)
            spent += 1
        else:
            if infills is None or len(infills) == 0:
                break
            infills = infills[:budget - spent]  # the last batch: what the budget allows
            evaluator.eval(problem, infills)
            spent += len(infills)
        algo.tell(infills=infills)
    opt = algo.result().opt
    return {"X": np.asarray(opt.get("X"), dtype=float), "F": np.asarray(opt.get("F"),
                                                                        dtype=float),
            "n_evals": spent}
