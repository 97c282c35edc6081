"""Issue 26, compare on real stores: ``--out`` never deletes what compare did not write nor an
input store, concurrent compares into one OUT take turns (the second refused in one line), and
an altered store is named before anything is computed from it. Archives' extraction is in
tests/integration/test_hostile_archive_study.py."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from hostile import ENV, ROOT, cli

from pipeline import bundle
from pipeline import compare as cmp
from pipeline.compare import compare_stores
from pipeline.config import config_from_dict
from pipeline.lock import StudyLock
from pipeline.runner import run_study
from planner.world import ConfigError

PROTOCOL = {"seed": 11, "scenarios": ["s1", "s2"], "runs": 1, "pop_size": 6, "iterations": 3,
            "variant": "reference"}


def study(tmp: Path, name: str, algorithms: list[str]) -> Path:
    cfg = config_from_dict({"name": name, **PROTOCOL, "algorithms": algorithms}, f"{name}.toml")
    out = tmp / name
    assert not run_study(cfg, out, executor="serial").failed
    return out


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hcmp")
    return {"mine": study(tmp, "mine", ["mssa"]), "ref": study(tmp, "ref", ["momvo"]),
            "ref2": study(tmp, "ref2", ["momvo", "mogwo"])}


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADMVO_CACHE", str(tmp_path / "cache"))


def everything(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` (hostile.snapshot looks at tables/ only)."""
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file() and ".lock" not in p.parts[-1]}


def refused(capsys, needle: str, *argv) -> None:
    from pipeline.cli import main

    capsys.readouterr()
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.splitlines()) == 1 and needle in err, err


@pytest.mark.parametrize("where", ["mine", "ref/tables", "ref", "parent", "someone"])
def test_compare_never_deletes_what_it_did_not_write(stores, tmp_path, capsys, where):
    """Before: every one of these exit 0 having deleted the folder (the study, the reference's
    run files, the folder holding both, a folder of someone's files)."""
    mine, ref = stores["mine"], stores["ref"]
    someone = tmp_path / "important"
    someone.mkdir()
    (someone / "thesis.tex").write_text("years of work")
    out = {"mine": mine, "ref/tables": ref / "tables", "ref": ref, "parent": mine.parent,
           "someone": someone}[where]
    before = {p: everything(p) for p in (mine, ref, someone)}
    needle = "was not written by compare" if where == "someone" else "--out"
    refused(capsys, needle, "compare", mine, ref, "--out", out)
    assert {p: everything(p) for p in (mine, ref, someone)} == before


def test_the_default_out_beside_an_archive_is_replaced_only_when_compare_wrote_it(
        stores, tmp_path, capsys):
    packed = bundle.pack(stores["mine"], tmp_path / "mine.zip")
    beside = tmp_path / "mine-compare"
    beside.mkdir()
    (beside / "notes.txt").write_text("mine")
    refused(capsys, "was not written by compare", "compare", packed.path, stores["ref"])
    assert (beside / "notes.txt").read_text() == "mine"
    (beside / "notes.txt").unlink()  # empty: nothing to lose, so compare may write it
    done = compare_stores(str(packed.path), [str(stores["ref"])])
    assert done.path == beside / "compare.md" and (beside / cmp.MARKER).is_file()
    again = compare_stores(str(packed.path), [str(stores["ref"])])  # its own: replaced
    assert again.path.read_text() == done.path.read_text()


def test_a_held_out_lock_refuses_a_second_compare(stores, tmp_path):
    """Before: no lock; a compare went ahead while another wrote the same OUT."""
    out = tmp_path / "cmp"
    cmp.lock_of(out).mkdir()
    with StudyLock(cmp.lock_of(out), "compare"):
        r = cli("compare", stores["mine"], stores["ref"], "--out", out)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert f"--out {out}" in r.stderr and "in use by `compare`" in r.stderr
    assert not out.exists()


def test_a_compare_into_a_study_being_run_is_refused(stores):
    """MINE/compare is written under MINE's own lock: a run there would sweep compare's temp
    folder as a dead writer's."""
    with StudyLock(stores["mine"], "run"):
        r = cli("compare", stores["mine"], stores["ref"])
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert "in use by `run`" in r.stderr


def test_concurrent_compares_each_succeed_or_are_refused(stores, tmp_path):
    """Before: three concurrent compares failed in 4 of 6 trials, two reported success while
    one result survived."""
    out = tmp_path / "cmp"
    refs = [stores["ref"], stores["ref2"], stores["ref"]]
    procs = [subprocess.Popen([sys.executable, "-m", "pipeline", "compare",
                               str(stores["mine"]), str(r), "--out", str(out)], cwd=ROOT,
                              env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for r in refs]
    results = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    ok = [i for i, (rc, _, _) in enumerate(results) if rc == 0]
    assert ok, results
    for rc, _, err in results:
        assert rc == 0 or (rc == 2 and len(err.splitlines()) == 1 and "in use by" in err), err
    text = (out / "compare.md").read_text()
    # the survivor is the last successful one's: its reference is named in it
    assert any(str(refs[i]) in text for i in ok)
    assert not [p for p in tmp_path.iterdir() if ".tmp." in p.name]  # no temp folder left


def test_an_altered_reference_is_named_before_any_comparison(stores, tmp_path, capsys):
    """Before: one altered Parquet file in the reference changed the comparison silently."""
    ref = tmp_path / "ref"
    shutil.copytree(stores["ref"], ref)
    rel = next(r for r in json.loads((ref / "manifest.json").read_text())["files"]
               if r.startswith("tables/missions/"))
    table = pq.read_table(ref / rel)
    col = table.column_names.index("path_length_km")
    table = table.set_column(col, "path_length_km", [[v * 2 for v in
                                                     table["path_length_km"].to_pylist()]])
    pq.write_table(table, ref / rel)
    out = tmp_path / "cmp"
    refused(capsys, f"{ref / rel}: content does not match its digest in the manifest",
            "compare", stores["mine"], ref, "--out", out)
    assert not out.exists()
    with pytest.raises(ConfigError, match="altered"):
        compare_stores(str(ref), [str(stores["ref2"])], out)
