"""Issue 25, deliverable 1: the fingerprint covers exactly what computes a mission.

The hashed files are checked against the modules Python really imports when it runs a mission
(a clean interpreter, ``sys.modules`` after ``run_mission``), the project's packages against
pyproject.toml, and the per-algorithm scope of the code part by editing a copy of the tree: an
edit reaches exactly the missions whose algorithms import the edited module.
"""

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from pipeline import fingerprint, warm
from planner.optimizers import REGISTRY

ROOT = Path(__file__).resolve().parent.parent
ALGORITHMS = sorted(REGISTRY)


def _forget() -> None:
    for cached in (fingerprint._modules, fingerprint.source_files, fingerprint.code,
                   fingerprint._scope):
        cached.cache_clear()
    fingerprint._MISSION_SOURCES.clear()


def _sources() -> dict[str, str]:
    """Each built-in algorithm's mission code source, and the whole tree's under "*"."""
    record = fingerprint.code()
    return {"*": record["source"],
            **{a: fingerprint.mission_code(record, a)["source"] for a in ALGORITHMS}}


def _copy_tree(to: Path) -> Path:
    for pkg in fingerprint.PACKAGES:
        shutil.copytree(ROOT / pkg, to / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    return to


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, (path, old)  # the edit must apply, or the test proves nothing
    path.write_text(text.replace(old, new, 1))


@pytest.fixture()
def tree(tmp_path, monkeypatch):
    """A copy of the project's packages that the fingerprint (and the warm-up) read instead of
    the real ones; the modules this process runs stay the real ones."""
    copy = _copy_tree(tmp_path / "tree")
    monkeypatch.setattr(fingerprint, "PROJECT", copy)
    monkeypatch.setattr(warm, "PROJECT", copy)
    _forget()
    yield copy
    _forget()


def test_the_packages_are_pyprojects():
    """One constant names the project's packages: the ones pyproject.toml installs."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    include = data["tool"]["setuptools"]["packages"]["find"]["include"]
    assert sorted(p.rstrip("*") for p in include) == sorted(fingerprint.PACKAGES)


def test_the_hashed_files_are_the_modules_a_mission_really_imports(tmp_path):
    """A tiny mission in a clean interpreter: every project module in ``sys.modules`` after it
    ran, and nothing else, is a hashed file (analysis/metrics.py among them)."""
    script = tmp_path / "probe.py"
    script.write_text(
        "import json, sys\n"
        "from dataclasses import replace\n"
        "from pathlib import Path\n"
        "from pipeline.tasks import MissionSpec, run_mission\n"
        "from pipeline.config import load_config\n"
        "root, venv = Path(sys.argv[1]).resolve(), Path(sys.prefix).resolve()\n"
        "cfg = replace(load_config(root / 'tests/data/tiny.toml'), pop_size=4, iterations=2)\n"
        "tables = run_mission(MissionSpec(cfg, cfg.scenario('s1'), 'momvo', 0))\n"
        "assert tables['convergence'].num_rows > 0\n"
        "files = {Path(m.__file__).resolve() for m in list(sys.modules.values())\n"
        "         if getattr(m, '__file__', None)}\n"
        "print(json.dumps(sorted(p.relative_to(root).as_posix() for p in files\n"
        "                        if p.is_relative_to(root) and not p.is_relative_to(venv))))\n")
    r = subprocess.run([sys.executable, str(script), str(ROOT)], cwd=ROOT, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    imported = json.loads(r.stdout)
    assert "analysis/metrics.py" in imported
    assert imported == sorted(fingerprint.source_files())


def test_a_mission_hashes_the_common_modules_its_own_and_its_registry_line():
    record = fingerprint.code()
    files = set(record["files"])
    for a in ALGORITHMS:
        paths, _ = fingerprint._scope(a)
        left_out = files - paths - {"planner/optimizers/__init__.py"}
        assert {"analysis/metrics.py", "planner/optimizers/driver.py"} <= paths
        assert all(p.startswith("planner/optimizers/") for p in left_out), left_out
    assert "planner/optimizers/momvo.py" not in fingerprint._scope("mssa")[0]
    assert "planner/optimizers/random_search.py" in fingerprint._scope("random")[0]
    # a plugin may import any project module: its missions hash the whole closure
    plugin = fingerprint.mission_code(record, "plugin_cases--rastrigin")
    assert plugin == fingerprint.code_summary(record)


@pytest.mark.parametrize("edited, reached", [
    ("planner/optimizers/momvo.py", {"momvo"}),
    ("planner/optimizers/archive/niche.py", {"momvo", "mssa"}),  # the niche archive's users
    ("planner/optimizers/archive/grid.py", {"mogwo", "mopso", "nsga2"}),
    ("planner/optimizers/__init__.py", set(ALGORITHMS)),  # the registry's own code
    ("analysis/metrics.py", set(ALGORITHMS)),  # the convergence table's indicators
    ("planner/mission.py", set(ALGORITHMS)),
])
def test_an_edit_reaches_the_missions_of_the_algorithms_that_import_it(tree, edited, reached):
    before, record = _sources(), fingerprint.code()
    path = tree / edited
    path.write_text(path.read_text() + "\n_EDITED_FOR_THE_TEST = 1\n")
    _forget()
    after = _sources()
    assert {a for a in ALGORITHMS if after[a] != before[a]} == reached
    assert after["*"] != before["*"]  # the whole tree's source (a worker's check) moves too
    assert fingerprint.code_changes(record, fingerprint.code()) == [edited]  # the refusal's


def test_a_docstring_or_comment_edit_reaches_no_mission(tree):
    before = _sources()
    _edit(tree / "planner/optimizers/momvo.py", '"""', '"""An edited docstring.  # ')
    _edit(tree / "analysis/metrics.py", "\nimport", "\n# an added comment\nimport")
    _forget()
    assert _sources() == before


def test_a_module_of_one_algorithm_that_does_more_than_declare_counts_for_all(tree):
    """Importing mopso.py now changes a module every mission computes with: the rule cannot
    leave it out of another algorithm's missions, so they hash the whole closure (mopso's own
    missions hash it anyway)."""
    path = tree / "planner/optimizers/mopso.py"
    path.write_text(path.read_text() + "\ndriver.VARIANTS = driver.VARIANTS\n")
    _forget()
    after = _sources()
    assert {a for a in ALGORITHMS if after[a] == after["*"]} == set(ALGORITHMS) - {"mopso"}


def test_adding_an_optimizer_keeps_every_other_missions_fingerprint(tmp_path):
    """A new module declaring ``foo`` and its line in the registry, in a copy of the tree run
    by its own interpreter (so that its registry holds ``foo``): the other algorithms'
    missions keep their code source; foo's missions have one of their own."""
    copy = _copy_tree(tmp_path / "tree")
    opt = copy / "planner" / "optimizers"
    foo = (opt / "random_search.py").read_text()
    (opt / "foo.py").write_text(foo.replace('Algorithm("random",', 'Algorithm("foo",', 1))
    assert 'Algorithm("foo",' in (opt / "foo.py").read_text()
    _edit(opt / "__init__.py", "from planner.optimizers import driver,",
          "from planner.optimizers import foo\nfrom planner.optimizers import driver,")
    _edit(opt / "__init__.py", "random_search.ALGORITHM", "random_search.ALGORITHM, foo.ALGORITHM")
    probe = ("import json\n"
             "from pipeline import fingerprint as f\n"
             "from planner.optimizers import REGISTRY\n"
             "r = f.code()\n"
             "assert f.PROJECT.resolve() == __import__('pathlib').Path.cwd().resolve()\n"
             "print(json.dumps({a: f.mission_code(r, a)['source'] for a in REGISTRY}))\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}  # not ours
    r = subprocess.run([sys.executable, "-c", probe], cwd=copy, capture_output=True, text=True,
                       env=env)
    assert r.returncode == 0, r.stderr
    after = json.loads(r.stdout)
    before = _sources()
    assert sorted(after) == sorted([*ALGORITHMS, "foo"])
    assert {a: after[a] for a in ALGORITHMS} == {a: before[a] for a in ALGORITHMS}
    assert after["foo"] not in before.values()


def test_the_warm_up_looks_for_kernels_in_every_project_package(tree):
    """fresh_cache's record of the kernel sources covers every package of PACKAGES (a kernel
    module added to configmodel counts) and only modules that name njit in their code."""
    before = warm.kernel_sources()
    _edit(tree / "pipeline/warm.py", "\nimport", "\n# mentions njit in a comment only\nimport")
    assert warm.kernel_sources() == before
    _edit(tree / "analysis/metrics.py", "\nimport", "\n# a comment moves numba's lines\nimport")
    moved = warm.kernel_sources()
    assert moved != before
    (tree / "configmodel" / "kernels.py").write_text("from numba import njit\n")
    assert warm.kernel_sources() != moved
