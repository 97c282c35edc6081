"""Issue 26, a run's lifecycle over a reported study: a run that adds missions removes the
derived tables and the report built from the missions before it; report on a full disk is one
line and leaves no temp folder; a truncated run file is named."""

from __future__ import annotations

import errno
import resource
import shutil
import subprocess
import sys

import pytest
from hostile import ENV, ROOT, config, one_line

import pipeline.report as report
from pipeline.catalog import catalog_files
from pipeline.cli import main
from pipeline.report import build_report
from pipeline.runner import run_study


@pytest.fixture(scope="module")
def reported(tmp_path_factory):
    """A two-run serial study with its report."""
    root = tmp_path_factory.mktemp("lifecycle") / "study"
    run_study(config(runs=2), root, executor="serial")
    build_report(root)
    assert (root / "tables" / "metrics").is_dir() and (root / "report" / "report.md").is_file()
    return root


@pytest.fixture
def study(reported, tmp_path):
    return shutil.copytree(reported, tmp_path / "study", symlinks=True)


def test_adding_runs_removes_the_derived_tables_and_the_report_of_before(study):
    """It was: after a third run was added, `metrics` and report/ still showed two runs."""
    summary = run_study(config(runs=3), study, executor="serial")
    assert summary.done == 1
    assert any("removed the derived tables and report/" in n for n in summary.notes)
    assert not (study / "report").exists() and not (study / "tables" / "metrics").exists()
    assert not {"metrics", "coverage"} & set(catalog_files(study))
    assert not list(study.glob(".report*"))
    build_report(study)  # built again, from the three
    assert "metrics" in catalog_files(study) and (study / "report" / "report.md").is_file()
    again = run_study(config(runs=3), study, executor="serial")  # nothing to add: kept
    assert again.done == 0 and (study / "report" / "report.md").is_file()


def _temps(root):
    return sorted(p.name for p in root.iterdir() if ".tmp." in p.name)


def test_report_on_a_full_disk_is_one_line_and_leaves_no_temp_folder(study, monkeypatch,
                                                                    capsys):
    """It was: a traceback, and `.report.tmp.<pid>/` left beside the report."""
    old = (study / "report" / "report.md").read_bytes()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(study / "report.html"))

    monkeypatch.setattr(report, "report_html", full)
    assert main(["report", str(study)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {study / 'report.html'}: No space left on device"]
    assert _temps(study) == [] and (study / "report" / "report.md").read_bytes() == old


def test_report_under_a_file_size_limit_is_one_line(study):
    """It was: a 29-line DuckDB traceback ("CHECKPOINT during DETACH failed") for the catalog
    the report rebuilds."""
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200 * 1024, resource.RLIM_INFINITY))

    r = subprocess.run([sys.executable, "-m", "pipeline", "report", str(study)], cwd=ROOT,
                       env=ENV, capture_output=True, text=True, preexec_fn=limit, timeout=300)
    one_line(r, "the catalog could not be written (Could not write file")
    assert "File too large" in r.stderr and _temps(study) == []


def test_report_names_a_truncated_run_file(study, capsys):
    """It was: "error: Parquet magic bytes not found in footer..." naming no file."""
    bad = study / "tables/trajectories/scenario=s1/algorithm=momvo/run=001.parquet"
    bad.write_bytes(bad.read_bytes()[:300])
    assert main(["report", str(study)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {bad}: cannot be read (Parquet magic")
