"""The two tiers' rule (docs/testing.md, tests/tiers.py): a test's folder is its tier and its
marker, and the unit tier starts no process, study, Ray or signal: the guard refuses them at
run time, and no unit-tier module names what would start one."""

from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys

import pytest
import tiers

# What a unit-tier module may not import: each one starts a process, a study, a report over a
# study, a sweep or Ray (hostile.cli is the command line in a subprocess).
FORBIDDEN = {
    "subprocess": None, "ray": None, "multiprocessing": None, "playwright": None,
    "pipeline.runner": {"run_study", "run_studies"}, "pipeline.report": {"build_report",
                                                                         "build_reports"},
    "pipeline.sweep": {"run_sweep"}, "hostile": {"cli"},
}


def unit_modules() -> list:
    return sorted(p for p in tiers.TESTS.glob("test_*.py") if p.name != "test_tiers.py")


def forbidden_imports(source: str) -> list[str]:
    """``module`` or ``module.name`` for every forbidden import in ``source``, anywhere in it."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names
                      if FORBIDDEN.get(a.name.split(".")[0], 0) is None
                      or FORBIDDEN.get(a.name, 0) is None]
        elif isinstance(node, ast.ImportFrom) and node.module in FORBIDDEN:
            names = FORBIDDEN[node.module]
            found += [f"{node.module}.{a.name}" for a in node.names
                      if names is None or a.name in names]
    return found


def test_the_folder_is_the_tier():
    assert tiers.tier_of(tiers.TESTS / "test_archive.py") == "unit"
    assert tiers.tier_of(tiers.TESTS / "integration" / "test_x.py") == "integration"
    assert tiers.tier_of(tiers.TESTS / "system" / "test_x.py") == "system"
    assert tiers.tier_of(tiers.TESTS / "oracles" / "test_x.py") == "unit"


def test_this_test_is_unmarked_and_the_markers_are_registered(request):
    assert not {m.name for m in request.node.iter_markers()} & {"integration", "system"}
    declared = "\n".join(request.config.getini("markers"))
    assert all(f"{name}:" in declared for name in tiers.MARKED)
    assert "--strict-markers" in request.config.getini("addopts")


def test_every_test_file_is_in_a_tier_folder():
    """A test file anywhere else would be collected as unit tier without the unit tier's
    naming (and the folders must keep their names: they are the markers)."""
    stray = [p.relative_to(tiers.TESTS).as_posix() for p in tiers.TESTS.rglob("test_*.py")
             if len(p.relative_to(tiers.TESTS).parts) > 1
             and p.relative_to(tiers.TESTS).parts[0] not in tiers.MARKED]
    assert stray == []
    assert all((tiers.TESTS / name).is_dir() for name in tiers.MARKED)


def test_a_process_in_the_unit_tier_is_refused_naming_the_test(request):
    with pytest.raises(tiers.SlowInUnitTier, match=r"test_tiers.py::test_a_process_in_the_unit"
                                                   r".*subprocess.Popen.*tests/integration/"):
        subprocess.run([sys.executable, "-c", "pass"])
    with pytest.raises(tiers.SlowInUnitTier, match="os.kill"):
        os.kill(os.getpid(), signal.SIGWINCH)  # refused before it is sent (ignored if it were)
    os.kill(os.getpid(), 0)  # asking whether a process lives sends nothing: allowed


def test_outside_a_unit_test_the_hook_lets_everything_through():
    saved = tiers._running[:]
    tiers._running.clear()
    try:
        tiers.audit("subprocess.Popen", (sys.executable, [sys.executable], None, None))
        tiers.audit("os.kill", (1, 15))
    finally:
        tiers._running[:] = saved
    with tiers.armed("x::y"), pytest.raises(tiers.SlowInUnitTier, match="^x::y: os.fork"):
        tiers.audit("os.fork", ())


def test_the_import_check_sees_every_form():
    assert forbidden_imports("import subprocess\nimport ray.util\nimport numpy") == [
        "subprocess", "ray.util"]
    assert forbidden_imports("from pipeline.runner import LOCAL_RAY_ENV, run_study\n"
                             "from hostile import cli, config\ndef f():\n"
                             "    from pipeline.sweep import run_sweep") == [
        "pipeline.runner.run_study", "hostile.cli", "pipeline.sweep.run_sweep"]
    assert forbidden_imports("from pipeline.report import read_inventory") == []


def test_no_unit_module_imports_what_starts_a_process_a_study_or_ray():
    found = {p.name: forbidden_imports(p.read_text(encoding="utf-8")) for p in unit_modules()}
    assert len(found) > 30 and {k: v for k, v in found.items() if v} == {}, (
        "these belong (at least in part) in tests/integration/ (docs/testing.md)")
