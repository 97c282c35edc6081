"""The convergence table of a real study: every mission traces its first step to its final archive.
That the observer leaves every run as it is is checked in tests/test_convergence.py."""

from pathlib import Path

import pyarrow.parquet as pq
import pytest

from analysis.sweep import first_step_hv
from pipeline import store
from pipeline.config import config_from_dict
from pipeline.runner import run_study
from pipeline.tasks import mission_specs, reference_front
from planner.optimizers import REGISTRY

CFG = {"name": "conv", "seed": 4, "scenarios": ["s1"], "algorithms": list(REGISTRY),
       "runs": 1, "pop_size": 12, "iterations": 15}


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
