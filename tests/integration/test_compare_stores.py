"""compare and archives on real stores (docs/pipeline.md sections 7 and 8): a plugin's study beside
a reference store, the same from the reference's archive; mismatched protocols refused in one
line; archives round-trip through verify, sql and report, and a damaged one is named. The
statistics against scipy are in tests/test_compare.py."""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import pandas as pd
import pytest

from analysis.compare import CRITERIA
from pipeline import bundle as archive
from pipeline.cli import main
from pipeline.compare import compare_stores
from pipeline.config import check_plugins, config_from_dict
from pipeline.runner import run_study
from planner.world import ConfigError

MU_LAMBDA = "examples.plugins.mu_lambda:optimize"
PROTOCOL = {"seed": 11, "scenarios": ["s1", "s2"], "runs": 1, "pop_size": 6, "iterations": 3,
            "variant": "reference"}


def study(tmp: Path, name: str, algorithms: list[str], **change) -> Path:
    cfg = config_from_dict({"name": name, **PROTOCOL, "algorithms": algorithms, **change},
                           f"{name}.toml")
    check_plugins(cfg, f"{name}.toml")
    out = tmp / name
    summary = run_study(cfg, out, executor="serial")
    assert not summary.failed
    return out


def cli(capsys, *args) -> tuple[int, str, str]:
    """The command line in-process (the subprocess form is tested in test_pipeline)."""
    capsys.readouterr()
    rc = main([str(a) for a in args])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cmp")
    return {"ref": study(tmp, "ref", ["momvo", "mssa"]),
            "mine": study(tmp, "mine", [MU_LAMBDA, "momvo"]), "tmp": tmp}


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("QUADMVO_CACHE", str(tmp_path / "cache"))


# ------------------------------------------------------------------------------ archives


def test_an_archive_round_trips_through_verify_and_sql(stores, tmp_path, capsys):
    ref = stores["ref"]
    packed = archive.pack(ref, tmp_path / "ref.zip")
    again = archive.pack(ref, tmp_path / "again.zip")
    assert packed.sha256 == again.sha256  # the same store packs to the same bytes
    manifest = json.loads((ref / "manifest.json").read_text())
    assert packed.content_sha256 == manifest["content_sha256"]
    with zipfile.ZipFile(packed.path) as z:
        names = z.namelist()
        assert names[0] == archive.INDEX and "study.duckdb" not in names
        assert all(i.compress_type == zipfile.ZIP_STORED for i in z.infolist())
        assert sorted(names[1:]) == sorted(["manifest.json", *manifest["files"]])
    rc, out, err = cli(capsys, "verify", packed.path)
    assert rc == 0, out + err
    assert f"archive sha256 {packed.sha256}" in out
    q = "SELECT scenario, algorithm, run, path_length_km FROM missions ORDER BY ALL"
    folder, packed_rows = cli(capsys, "sql", ref, q), cli(capsys, "sql", packed.path, q)
    assert folder[0] == 0 and folder[1] == packed_rows[1] and "mssa" in folder[1]
    extracted = archive.study_folder(packed.path)
    assert extracted.is_relative_to(tmp_path / "cache")
    assert archive.study_folder(packed.path) == extracted  # extracted once


def test_a_damaged_archive_is_named_by_verify(stores, tmp_path, capsys):
    packed = archive.pack(stores["ref"], tmp_path / "ref.zip")
    data = bytearray(packed.path.read_bytes())
    with zipfile.ZipFile(packed.path) as z:
        info = next(i for i in z.infolist() if i.filename.startswith("tables/steps/"))
    at = info.header_offset + 30 + len(info.filename) + 100  # inside the member's bytes
    data[at] ^= 0xFF
    bad = tmp_path / "bad.zip"
    bad.write_bytes(bytes(data))
    problems, root, _ = archive.verify_archive(bad)
    assert root is None and len(problems) == 1 and info.filename in problems[0]
    with pytest.raises(ConfigError, match="verify"):
        archive.study_folder(bad)
    rc, out, err = cli(capsys, "verify", bad)
    assert rc == 1 and info.filename in out and "Traceback" not in err


def test_what_is_not_an_archive_is_one_line(tmp_path, capsys):
    (tmp_path / "x.zip").write_text("not a zip")
    with zipfile.ZipFile(tmp_path / "other.zip", "w") as z:
        z.writestr("readme.txt", "hello")
    for path, needle in ((tmp_path / "x.zip", "not a zip"),
                         (tmp_path / "other.zip", "no ARCHIVE.json")):
        rc, _, err = cli(capsys, "sql", path, "SELECT 1")
        assert rc == 2 and needle in err and len(err.splitlines()) == 1


def test_an_unfinished_store_is_not_archived(stores, tmp_path):
    copy = tmp_path / "partial"
    shutil.copytree(stores["ref"], copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["complete"] = False
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError, match="not complete"):
        archive.pack(copy)
    assert not (tmp_path / "partial.zip").exists()


def test_report_reads_an_archive(stores, tmp_path, capsys):
    packed = archive.pack(stores["ref"], tmp_path / "ref.zip")
    rc, _, err = cli(capsys, "report", packed.path)
    assert rc == 0, err
    report = tmp_path / "ref" / "report"
    assert (report / "report.md").exists() and (report / "report.html").exists()
    # the cache stays as extracted: the report's derived tables went to the working copy
    assert not (archive.study_folder(packed.path) / "report").exists()
    assert archive.verify_archive(packed.path)[0] == []


# ------------------------------------------------------------------------------ compare


def test_a_plugin_beside_the_reference_store_and_its_archive(stores, tmp_path):
    done = compare_stores(str(stores["mine"]), [str(stores["ref"])], tmp_path / "a")
    assert done.new == ("examples-plugins-mu_lambda--optimize",)
    assert set(done.reference) == {"momvo", "mssa"}
    text = done.path.read_text()
    assert "momvo" not in done.new and "reproduces it digest for digest" in text
    assert done.html.exists() and "<section id=\"tests\">" in done.html.read_text()
    tests = pd.read_csv(tmp_path / "a" / "tables" / "tests.csv")
    assert set(tests["criterion"]) == {c.key for c in CRITERIA}
    assert set(tests["reference"]) == {"momvo", "mssa"}
    packed = archive.pack(stores["ref"], tmp_path / "ref.zip")
    compare_stores(str(stores["mine"]), [str(packed.path)], tmp_path / "b")
    assert (tmp_path / "b" / "tables" / "tests.csv").read_text() == \
        (tmp_path / "a" / "tables" / "tests.csv").read_text()
    assert f"archive sha256 `{packed.sha256}`" in (tmp_path / "b" / "compare.md").read_text()


@pytest.mark.parametrize("change,needle", [
    ({"iterations": 4}, "iterations 4 (mine 3)"),
    ({"seed": 12}, "seed 12 (mine 11)"),
    ({"scenarios": ["s1", "s3"]}, "scenarios only in it: s3; only in mine: s2"),
    ({"world": {"margin_km": 0.2}}, "scenario definitions differ: s1, s2"),
])
def test_a_mismatched_comparison_is_refused_in_one_line(stores, change, needle, capsys):
    other = study(stores["tmp"], "other-" + "-".join(change), ["mssa"], **change)
    out = stores["tmp"] / "refused"
    rc, _, err = cli(capsys, "compare", stores["mine"], stores["ref"], other, "--out", out)
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert needle in err and f"{other} did not run the protocol" in err
    assert not out.exists()
