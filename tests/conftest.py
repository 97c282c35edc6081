"""Test-wide settings: hypothesis draws its examples from a fixed seed, so every run of the
suite tries the same cases (a failure found once is found again, on every machine); the
environment the Makefile gives the suite (a bare ``pytest`` gets it too), set before anything
imports Ray, which reads it once (loopback node addresses, no usage reporting); and a kernel
cache filled from other sources is emptied first (pipeline.warm.fresh_cache), so the suite never
runs stale kernels.

The two tiers (docs/testing.md, tests/tiers.py): the folder is the tier. A test in
``tests/integration/`` is marked ``integration`` (it runs a study, a report, a CLI subprocess or
Ray), one in ``tests/system/`` is marked ``system`` (a multi-node cluster, killed processes and
signals, a browser), and every other test is the unit tier that ``make test-fast`` runs
(``-m "not integration and not system"``). The markers come from the path alone, here, so they
cannot drift; and while a unit-tier test runs, its fixtures included, starting a process or
sending a signal raises ``tiers.SlowInUnitTier`` naming the test and where it belongs."""

import os
import shutil
import sys

import pytest
import tiers
from hypothesis import settings

import pipeline.config as config_module
import planner.world as world
from pipeline import warm
from pipeline.ray_session import LOCAL_RAY_ENV

for _key, _value in {**LOCAL_RAY_ENV, "PYTHONHASHSEED": "0"}.items():
    os.environ.setdefault(_key, _value)
warm.fresh_cache()

settings.register_profile("deterministic", derandomize=True, print_blob=True)
settings.load_profile("deterministic")

sys.addaudithook(tiers.audit)  # inert until a unit-tier test runs (tiers.armed)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        tier = tiers.tier_of(item.path)
        if tier != tiers.UNIT:
            item.add_marker(getattr(pytest.mark, tier))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):
    if tiers.tier_of(item.path) != tiers.UNIT:
        yield
        return
    with tiers.armed(item.nodeid):
        yield


@pytest.fixture
def scenario_dir(tmp_path, monkeypatch):
    """A copy of scenarios/ that the loaders read instead (tests edit it)."""
    folder = tmp_path / "scenarios"
    shutil.copytree(world.SCENARIO_DIR, folder)
    monkeypatch.setattr(world, "SCENARIO_DIR", folder)
    monkeypatch.setattr(config_module, "SCENARIO_DIR", folder)
    return folder
