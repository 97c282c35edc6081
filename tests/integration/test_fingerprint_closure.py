"""Issue 25, deliverable 1, the halves that start interpreters: the hashed files are the
modules a clean interpreter really imports when it runs a mission (``sys.modules`` after
``run_mission``), and a copy of the tree with one more optimizer, run by its own interpreter,
keeps every other algorithm's fingerprint.  The in-process half is tests/test_fingerprint.py."""

import json
import os
import subprocess
import sys

from test_fingerprint import ALGORITHMS, ROOT, _copy_tree, _edit, _sources

from pipeline import fingerprint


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
