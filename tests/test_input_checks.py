"""Issue 26, the input checks that need no process: a cruise speed the flight cannot be timed
with, study folders DuckDB would read as a pattern, a suite folder whose ids collide under
scenarios/, an index page that is a user's own file. The command-line halves are in
tests/integration/test_input_refusals_cli.py."""

from __future__ import annotations

import os
import shutil

import pytest
from hostile import config

import pipeline.scenarios_cli as scenarios_cli
from configmodel import ConfigError
from dynamics import speed_envelope
from pipeline.catalog import check_root
from pipeline.environment import check_kernel_cache
from pipeline.family import check_ours


def test_a_cruise_speed_the_schedule_reference_cannot_run_is_refused_at_load():
    # 1000 m/s is inside world.cruise_speed_mps's own domain, but the schedule reference runs
    # up to 1.25 x the cruise speed, outside RefConfig.cruise_mps's: every mission failed
    with pytest.raises(ConfigError) as e:
        config(world={"cruise_speed_mps": 1000.0})
    line = str(e.value)
    assert "\n" not in line
    assert line.startswith("tiny.toml: world.cruise_speed_mps: 1000.0 m/s (scenario s1)")
    assert "1.25 times the cruise speed" in line and "got 1250.0" in line
    cfg = config(world={"cruise_speed_mps": 800.0})  # the fastest the reference allows
    sines, speeds = speed_envelope(**cfg.flight_options(cfg.scenario("s1")))
    assert speeds.max() <= 800.0


@pytest.mark.parametrize("char", list("*?[]{}\\") + [",", "="])
def test_a_study_folder_duckdb_would_read_as_a_pattern_is_refused(tmp_path, char):
    with pytest.raises(ConfigError, match="a study folder's path may not contain") as e:
        check_root(tmp_path / f"out{char}1")
    assert repr(char) in str(e.value)


def test_a_suite_written_beside_itself_under_scenarios_is_refused(scenario_dir, monkeypatch):
    monkeypatch.setattr(scenarios_cli, "SCENARIO_DIR", scenario_dir)
    with pytest.raises(ConfigError, match=r"--out .*copy: the suite's ids \(dyn3d-...\) are "
                                          r"also in .*dyn3d \(60 files, first "
                                          r"dyn3d-easy-01.toml\)"):
        scenarios_cli._check_unique(scenario_dir / "copy", "dyn3d")
    scenarios_cli._check_unique(scenario_dir / "dyn3d", "dyn3d")  # the suite's own folder
    scenarios_cli._check_unique(scenario_dir.parent / "elsewhere", "dyn3d")  # never read
    scenarios_cli._check_unique(scenario_dir / "other", "other")  # no id in common


def test_colliding_ids_under_scenarios_are_one_line_at_load(scenario_dir):
    shutil.copytree(scenario_dir / "dyn3d", scenario_dir / "copy")
    with pytest.raises(ConfigError) as e:
        config(scenarios=["dyn3d/easy"])
    assert "\n" not in str(e.value) and "ids must be unique under" in str(e.value)


def test_index_replaces_only_its_own_pages(tmp_path):
    page = tmp_path / "README.md"
    text = "# The reading family: which reading of the paper reproduces which claim\n\nnew\n"
    check_ours(page, text)  # absent: written
    page.write_text("# The reading family: which reading of the paper reproduces which "
                    "claim\n\nold\n")
    check_ours(page, text)  # the command's own page: rewritten
    page.write_text("# My notes\n\nkeep me\n")
    with pytest.raises(ConfigError, match="README.md: exists and was not written by "
                                          "`python -m pipeline index`"):
        check_ours(page, text)
    page.unlink()
    os.mkfifo(page)  # not a page at all: refused without waiting on it
    with pytest.raises(ConfigError, match="was not written by"):
        check_ours(page, text)


def test_a_kernel_cache_that_cannot_be_a_folder_names_numba_cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/proc/nope")
    with pytest.raises(ConfigError, match=r"^NUMBA_CACHE_DIR=/proc/nope: cannot make the kernel "
                                          r"cache folder \(No such file or directory\)"):
        check_kernel_cache()
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "file"))
    with pytest.raises(ConfigError, match=f"^NUMBA_CACHE_DIR={tmp_path}/file: not a folder"):
        check_kernel_cache()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "new" / "cache"))
    assert check_kernel_cache() == tmp_path / "new" / "cache" and (tmp_path / "new").is_dir()
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    assert check_kernel_cache() is None
