"""The anytime trace of the first step: the `convergence` table, and the observer it comes from
leaving every run exactly as it is."""

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from analysis.sweep import first_step_hv
from pipeline import store
from pipeline.config import config_from_dict
from pipeline.runner import run_study
from pipeline.tasks import mission_specs, reference_front
from planner.optimizers import REGISTRY, minimize
from planner.zdt import zdt1

CFG = {"name": "conv", "seed": 4, "scenarios": ["s1"], "algorithms": list(REGISTRY),
       "runs": 1, "pop_size": 12, "iterations": 15}


@pytest.mark.parametrize("name", list(REGISTRY))
@pytest.mark.parametrize("variant", ["reference", "clean"])
def test_observing_a_run_changes_nothing(name, variant):
    seen = []
    a = minimize(name, zdt1, np.zeros(3), np.ones(3), pop_size=10, iterations=12,
                 rng=np.random.default_rng(9), variant=variant)
    b = minimize(name, zdt1, np.zeros(3), np.ones(3), pop_size=10, iterations=12,
                 rng=np.random.default_rng(9), variant=variant,
                 observe=lambda t, n, e, X, F: seen.append((t, n, e, X.copy(), F.copy())))
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F) and a.n_evals == b.n_evals
    steps = seen[-1][1]
    assert [s[0] for s in seen] == list(range(1, steps + 1))
    assert np.array_equal(seen[-1][3], b.X) and seen[-1][2] == b.n_evals  # the last is the end
    assert all(x[2] <= y[2] for x, y in zip(seen, seen[1:], strict=False))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("conv")
    cfg = config_from_dict(CFG, "conv.toml")
    assert not run_study(cfg, out, executor="serial").failed
    return out, cfg


def test_every_mission_traces_its_first_step_to_its_final_archive(study):
    out, cfg = study
    spec = mission_specs(cfg)[0]
    R = reference_front(cfg, spec.scenario)
    for a in REGISTRY:
        t = pq.read_table(store.mission_path(out, "convergence", "s1", a, 0)).to_pylist()
        assert len(t) == 10 and all(r["step"] == 1 for r in t)
        evals = [r["n_evals"] for r in t]
        assert evals == sorted(evals) and evals[-1] == _step_one(out, a)["n_evals"]
        assert all(0.0 <= r["hv"] <= 1.21 + 1e-12 for r in t)
        assert all(r["reference_size"] == len(R) for r in t)
        # the last snapshot is the final archive: its HV is that of the stored first front
        fronts = pq.read_table(store.mission_path(out, "fronts", "s1", a, 0)).to_pandas()
        F = fronts[(fronts["step"] == 1) & fronts["feasible"]][["f1", "f2"]].to_numpy()
        assert t[-1]["hv"] == pytest.approx(first_step_hv(F, R), abs=1e-12)
        assert t[-1]["feasible_size"] == len(F)


def _step_one(out: Path, algorithm: str) -> dict:
    steps = pq.read_table(store.mission_path(out, "steps", "s1", algorithm, 0)).to_pylist()
    return next(s for s in steps if s["step"] == 1)
