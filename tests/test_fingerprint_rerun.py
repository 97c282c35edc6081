"""Issue 25, deliverable 1, end to end: a copy of the project runs a tiny study; an edit of
another algorithm's module keeps every mission, an edit of analysis/metrics.py (the convergence
table's indicators) refuses the rerun with one line naming that file, and ``--redo``
recomputes the missions to the same content."""

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from hostile import ENV, ROOT, content, one_line, snapshot, tiny, write_config

from pipeline import fingerprint, warm


def _cache_dir(folder: Path) -> str:
    """numba's cache folder for the modules of ``folder`` (numba.core.caching's locator)."""
    folder = os.path.abspath(folder)
    return f"{os.path.basename(folder)}_{hashlib.sha1(folder.encode()).hexdigest()}"


def _seed(cache: Path, tree: Path, monkeypatch) -> None:
    """Give the copy the kernels this tree's cache holds, so that it loads them instead of
    compiling them all (minutes): numba keys its cache by the source folder's path and checks
    each file's own time stamp and size, which the copy keeps (an edited file's kernels are
    compiled again); the stamp says which kernel sources the cache is for, else the copy's
    run would empty it (pipeline.warm.fresh_cache).  Without a cache to seed from, the copy
    compiles (slower, same results)."""
    ours = os.environ.get("NUMBA_CACHE_DIR")
    if not ours or not Path(ours).is_dir():
        return
    with monkeypatch.context() as m:
        m.setattr(warm, "PROJECT", tree)
        cache.mkdir(exist_ok=True)
        (cache / warm.STAMP).write_text(json.dumps({"kernels": warm.kernel_sources()}))
    for pkg in fingerprint.PACKAGES:
        for folder in [ROOT / pkg, *(p for p in (ROOT / pkg).rglob("*") if p.is_dir())]:
            found = Path(ours) / _cache_dir(folder)
            if found.is_dir():
                shutil.copytree(found, cache / _cache_dir(tree / folder.relative_to(ROOT)),
                                dirs_exist_ok=True)


def test_an_edit_of_the_metrics_refuses_the_rerun_and_redo_recomputes(tmp_path, monkeypatch):
    tree, cache, out = tmp_path / "tree", tmp_path / "numba-cache", tmp_path / "study"
    for folder in (*fingerprint.PACKAGES, "scenarios"):  # copy2: the files keep their times
        shutil.copytree(ROOT / folder, tree / folder,
                        ignore=shutil.ignore_patterns("__pycache__"))
    cfg = write_config(tmp_path / "tiny.toml", tiny(runs=2, pop_size=4, iterations=2))
    env = {**ENV, "NUMBA_CACHE_DIR": str(cache), "PYTHONHASHSEED": "0"}

    def run(*extra: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "pipeline", "run", str(cfg), "--out",
                               str(out), "--executor", "serial", *extra], cwd=tree, env=env,
                              capture_output=True, text=True)

    _seed(cache, tree, monkeypatch)
    first = run()
    assert first.returncode == 0, first.stderr
    clean, stamps = content(out), json.loads((out / "manifest.json").read_text())["fingerprints"]

    mssa = tree / "planner" / "optimizers" / "mssa.py"  # not an algorithm of this study
    mssa.write_text(mssa.read_text() + "\n_EDITED_FOR_THE_TEST = 1\n")
    kept = run()
    assert kept.returncode == 0, kept.stderr
    assert "0 run, 2 skipped" in kept.stdout + kept.stderr, kept.stderr

    metrics = tree / "analysis" / "metrics.py"
    metrics.write_text(metrics.read_text() + "\n_EDITED_FOR_THE_TEST = 1\n")
    before = snapshot(out)
    refused = run()
    line = one_line(refused, "2 complete missions were computed from other inputs (code "
                             "changed in analysis/metrics.py; code.source ")
    assert "--redo" in line
    assert snapshot(out) == before  # nothing touched

    _seed(cache, tree, monkeypatch)  # the refusal emptied the copy's cache (other kernel sources)
    redone = run("--redo")
    assert redone.returncode == 0, redone.stderr
    assert "2 run, 0 skipped" in redone.stdout + redone.stderr, redone.stderr
    assert content(out) == clean  # the edit changes no arithmetic
    after = json.loads((out / "manifest.json").read_text())["fingerprints"]
    assert sorted(after) == sorted(stamps) and not set(after.values()) & set(stamps.values())
