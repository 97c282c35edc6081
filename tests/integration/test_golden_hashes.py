"""The committed content hashes of small studies (tests/data/golden_hashes.toml): a change in
what any mission computes shows here, instead of passing every behavioural test silently.

A commit that changes results on purpose records the new hashes in the table, with its name.
"""

import io
import tomllib
from pathlib import Path

import pytest

from pipeline.config import load_config
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parents[2]
TABLE = tomllib.loads((ROOT / "tests" / "data" / "golden_hashes.toml").read_text())


def test_the_table_names_the_commit_that_set_it():
    assert TABLE["set_by"].strip() and TABLE["study"]
    for entry in TABLE["study"]:
        assert (ROOT / entry["config"]).is_file() and len(entry["content_sha256"]) == 64


# the entries another test runs (``checked_by``) or that take minutes (``checked = false``,
# recorded for ``make smoke`` and the like) are not run here
@pytest.mark.parametrize("entry", [e for e in TABLE["study"]
                                   if e.get("checked", True) and "checked_by" not in e],
                         ids=lambda e: e["config"])
def test_a_small_study_gives_its_golden_hash(entry, tmp_path):
    summary = run_study(load_config(ROOT / entry["config"]), tmp_path / "study",
                        executor="serial", stream=io.StringIO())
    assert not summary.failed
    assert summary.content_sha256 == entry["content_sha256"]
