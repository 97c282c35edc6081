"""Every optimizer, both variants, on a fixed set of problems and seeds: save the results, or
check them bit for bit against a saved file (the quick oracle for hash-neutral changes).

    .venv/bin/python benchmarks/bitwise_snapshot.py save build/before.npz
    .venv/bin/python benchmarks/bitwise_snapshot.py check build/before.npz

Problems: 2- and 10-variable ZDT1 at 50 x 100, scenario 5's first waypoint problem (as
planner.mission builds it), small archives that overflow, coarse objectives full of duplicates,
three objectives, tiny and large populations, a shared x0 and non-default parameters.  A run
that raises is recorded as raising.  Takes a few seconds once compiled.
"""

from __future__ import annotations

import sys

import numpy as np

from pipeline.warm import fresh_cache
from planner.optimizers import REGISTRY, VARIANTS, minimize
from planner.problem import WaypointProblem
from planner.world import find_scenario
from planner.zdt import zdt1

CAPACITY = {name: a.capacity for name, a in REGISTRY.items() if a.capacity}
EXTRA = {"momvo": [{"step_form": "range"}, {"duplicates": "drop"}, {"duplicates": "keep"}],
         "mssa": [{"step_form": "range", "duplicates": "drop"},
                  {"leader_share": 0.3, "c1_scale": 1.0}],
         "mogwo": [{"n_grid": 5, "alpha": 0.2, "beta": 2.0, "gamma": 1.0}],
         "mopso": [{"reflect_velocity": True, "dedupe_tol": 1e-9},
                   {"reflect_velocity": False, "dedupe_tol": None}, {"n_grid": 10, "c1": 1.0}],
         "nsga2": [{"clamp_mutants": True}, {"clamp_mutants": False, "p_crossover": 0.5}]}


def first_step(sid: str = "s5") -> WaypointProblem:
    sc = find_scenario(sid)
    return WaypointProblem(sc, sc.start_km, sc.initial_heading(), float(sc.waypoint_x()[1]), 0.0)


def coarse(U):
    return np.round(zdt1(U) * 8.0) / 8.0


def three(U):
    U = np.clip(U, 0, 1)
    g = 1 + U[:, 2:].sum(1)
    return np.column_stack([U[:, 0] * g, U[:, 1] * g, (2 - U[:, 0] - U[:, 1]) * g])


def coarse3(U):
    return np.round(three(U) * 4) / 4


def cases():
    """(key, fun, d, N, T, params, x0)."""
    waypoint = first_step()
    x0 = np.random.default_rng(42).random((20, 2))
    for name in REGISTRY:
        small = {CAPACITY[name]: 10} if name in CAPACITY else {}
        for v in VARIANTS:
            for s in (0, 1):
                yield (name, v, "zdt1_2", s), zdt1, 2, 50, 100, {}, None
                yield (name, v, "s5", s), waypoint, 2, 50, 100, {}, None
            yield (name, v, "zdt1_10", 0), zdt1, 10, 50, 100, {}, None
            yield (name, v, "zdt1_3_small", 3), zdt1, 3, 20, 20, small, None
            yield (name, v, "coarse_small", 4), coarse, 2, 20, 30, small, None
            yield (name, v, "coarse", 5), coarse, 2, 30, 30, {}, None
            yield (name, v, "three", 6), three, 4, 30, 20, small, None
            yield (name, v, "coarse3", 7), coarse3, 3, 30, 20, {}, None
            yield (name, v, "big_pop", 8), zdt1, 2, 120, 5, {}, None
            for pop, it in ((2, 1), (2, 2), (3, 1), (5, 3)):
                yield (name, v, f"tiny{pop}x{it}", 9), zdt1, 2, pop, it, {}, None
            yield (name, v, "x0", 10), zdt1, 2, 20, 10, {}, x0
            for k, params in enumerate(EXTRA.get(name, [])):
                yield (name, v, f"extra{k}", 11), zdt1, 2, 30, 30, params, None
                yield (name, v, f"extra{k}_s5", 12), waypoint, 2, 30, 30, params, None


def snapshot() -> dict[str, np.ndarray]:
    out = {}
    for key, fun, d, pop, it, params, x0 in cases():
        k = "|".join(map(str, key))
        rng = np.random.default_rng(np.random.SeedSequence([key[3], 77]))
        try:
            res = minimize(key[0], fun, np.zeros(d), np.ones(d), pop_size=pop, iterations=it,
                           rng=rng, variant=key[1], x0=x0, **params)
        except Exception:  # noqa: BLE001 - recorded: that it raises is part of the behaviour
            out[k + "|X"], out[k + "|F"], out[k + "|n"] = np.array("raised"), np.zeros(0), -1
            continue
        out[k + "|X"], out[k + "|F"], out[k + "|n"] = res.X, res.F, np.array(res.n_evals)
    return out


def main() -> int:
    if len(sys.argv) != 3 or sys.argv[1] not in ("save", "check"):
        print(__doc__)
        return 2
    fresh_cache()  # never check stale kernels (pipeline.warm)
    out = snapshot()
    if sys.argv[1] == "save":
        np.savez(sys.argv[2], **out)
        print(f"{len(out) // 3} runs saved to {sys.argv[2]}")
        return 0
    ref = np.load(sys.argv[2])
    differ = sorted(set(ref.files) ^ set(out))
    differ += [k for k in ref.files if k in out and not (
        ref[k].shape == np.shape(out[k]) and np.array_equal(ref[k], out[k]))]
    for k in differ:
        print("differs:", k)
    print(f"{len(out) // 3} runs: " + ("bit for bit" if not differ else f"{len(differ)} differ"))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
