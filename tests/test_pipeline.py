"""The study pipeline: configs, the store, the catalog, executors, resume, faults, security."""

import json
import re
from pathlib import Path

import pytest
from hostile import config as tiny_config

from pipeline.config import config_from_dict, load_config
from planner.world import ConfigError

ROOT = Path(__file__).resolve().parent.parent


# ----------------------------------------------------------------------------------- configs

@pytest.mark.parametrize("change, needle", [
    ({"colour": 1}, "colour: unknown key"),
    ({"runs": "3"}, "runs: expected an integer"),
    ({"runs": 0}, "runs: must be in [1, 10000], got 0"),
    ({"scenarios": ["s1", "s7"]}, "scenarios: unknown id 's7'"),
    ({"algorithms": ["momvo", "pso"]}, "algorithms: unknown id 'pso'"),
    ({"world": {"radius_km": -1}}, "world.radius_km: must be > 0"),
    ({"algorithm": {"momvo": {"wep_mx": 1}}}, "algorithm.momvo.wep_mx: unknown parameter"),
    ({"variant": "fast"}, "variant: 'fast' is not allowed (allowed: reference, clean)"),
    ({"flight": {"tilt_max_deg": 95}}, "flight.tilt_max_deg: must be in (0, 89.9], got 95"),
    ({"flight": {"cruise_speed_mps": -1}}, "flight.cruise_speed_mps: must be in"),
    ({"flight": {"cruise_speed_mps": 15}}, "flight.cruise_speed_mps: 15 differs from the "
                                           "world's 20.0 m/s"),
    ({"flight": {"cruise_speed": 15}}, "flight.cruise_speed: unknown option"),
])
def test_bad_config_fails_with_one_line(change, needle, tmp_path):
    data = {"name": "t", "seed": 1, "scenarios": ["s1"], "algorithms": ["momvo"], "runs": 1,
            "pop_size": 10, "iterations": 5, **change}
    with pytest.raises(ConfigError, match=re.escape(needle)):
        config_from_dict(data, "bad.toml")


def test_shipped_configs_load():
    for name in ("paper", "clean", "smoke", "topsis-minmax", "heading-goal",
                 "constraint-printed", "flight-pid", "closest"):
        cfg = load_config(ROOT / "configs" / f"{name}.toml")
        assert cfg.name == name
    paper = load_config(ROOT / "configs" / "paper.toml")
    assert (len(paper.scenarios), len(paper.algorithms), paper.runs) == (5, 5, 10)
    assert (paper.pop_size, paper.iterations, paper.variant) == (50, 100, "reference")


def test_warming_several_configs_flies_each_kind_once(tmp_path, monkeypatch):
    """`python -m pipeline.warm CONFIG...` (make install): configs that differ only in what
    the kernels never see (here the seed) are one kind of study, warmed once; the stamp then
    says both are warm, and a kind it never warmed (another variant) is not."""
    from dataclasses import replace

    from pipeline import warm

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # only the stamp goes there
    flown = []
    monkeypatch.setattr(warm, "_fly_tiny", lambda cfg, a: flown.append((cfg.name, a)) or a)
    smoke = load_config(ROOT / "configs" / "smoke.toml")
    other_seed = replace(smoke, name="other-seed", seed=smoke.seed + 1)
    assert warm.warm_studies([smoke, other_seed], processes=1) > 0
    assert flown == [("smoke", a) for a in sorted(smoke.algorithms)]
    assert warm.is_warm(smoke) and warm.is_warm(other_seed)
    assert not warm.is_warm(replace(smoke, variant="clean"))
    assert warm.warm_studies([other_seed], processes=1) == 0.0
    assert len(flown) == len(smoke.algorithms)


def test_a_cache_of_other_kernel_sources_is_emptied(tmp_path, monkeypatch):
    """numba checks a cached kernel against its own file only, so a cache filled from other
    kernel sources is emptied of numba's files (nothing else) before anything runs, once."""
    from pipeline import warm

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    cached = tmp_path / "planner_0123" / "kernel.objectives-320.py311.nbi"
    cached.parent.mkdir()
    cached.write_bytes(b"index")
    (tmp_path / "planner_0123" / "kernel.objectives-320.py311.1.nbc").write_bytes(b"code")
    (tmp_path / "notes.txt").write_text("not numba's")
    (tmp_path / warm.STAMP).write_text(json.dumps({"kernels": "another tree"}))
    assert warm.fresh_cache()
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["notes.txt", warm.STAMP]
    assert json.loads((tmp_path / warm.STAMP).read_text()) == {"kernels": warm.kernel_sources()}
    cached.parent.mkdir()
    cached.write_bytes(b"index of these sources")
    assert not warm.fresh_cache() and cached.exists()  # the sources on record: kept
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "new"))  # a first install's cache
    assert not warm.fresh_cache()
    assert json.loads((tmp_path / "new" / warm.STAMP).read_text()) == {
        "kernels": warm.kernel_sources()}


# --------------------------------------------------------------------------- shared plans


def _tiny(name: str, **change):
    """tests/data/tiny.toml with three runs, named ``name``, with ``change`` applied."""
    return tiny_config(f"{name}.toml", name=name, **change)


def test_plan_share_hands_a_plan_to_each_later_mission_with_its_key():
    from pipeline.landing import PlanShare
    from pipeline.tasks import mission_specs

    a, b, c = (mission_specs(_tiny("a"))[0], mission_specs(_tiny("b", iterations=9))[0],
               mission_specs(_tiny("c", flight={"paper_literal": True}))[0])
    share = PlanShare([a, b, c, c])  # b plans otherwise (more iterations): never shared
    assert share.take(b) == (None, False)
    assert share.take(a) == (None, True)  # the first of three: plan and send it back
    share.keep(a, "plan of a")
    assert share.take(c) == ("plan of a", False)
    assert share.take(c) == ("plan of a", False)
    assert share.left == {} and share.plans == {}  # nothing held once the last one went


def test_a_plan_failing_to_come_back_is_made_again_by_the_next_mission():
    from pipeline.landing import PlanShare
    from pipeline.tasks import mission_specs

    a = mission_specs(_tiny("a"))[0]
    share = PlanShare([a, a, a])
    assert share.take(a) == (None, True)  # its mission fails: no keep()
    assert share.take(a) == (None, True)
    share.keep(a, "plan")
    assert share.take(a) == ("plan", False)
