"""Issue 10, defects 5-9, on the command line and in studies: out-of-domain and oversized studies
are one line before any work (--force passes a stated bound, never a domain), extreme but valid
values never crash a kernel, a NaN fails its mission and verify reports it, usage mistakes and
files that are no text are one line. The loaders' domains and property tests are in
tests/test_hostile_inputs.py."""

import math
import subprocess
import sys

import pyarrow.parquet as pq
import pytest
from hostile import MISSION, ROOT, cli, config, last_line, one_line, tiny, write_config

import pipeline.runner as runner
from configmodel import ConfigError
from pipeline import budget, store
from pipeline.config import config_from_dict, load_config
from pipeline.runner import run_study
from pipeline.verify import verify


@pytest.mark.parametrize("change, needle", [
    ({"world": {"box_margin_km": 1e200}}, "world.box_margin_km: must be in [0, 1000], got 1e+200"),
    ({"world": {"z_range_km": [-1e308, 1e308]}}, "world.z_range_km[0]: must be in [-100, 100]"),
    ({"runs": 10**9}, "runs: must be in [1, 10000], got 1000000000"),
    ({"pop_size": 10**7}, "pop_size: must be in [2, 10000]"),
    ({"iterations": 10**9}, "iterations: must be in [1, 100000]"),
    ({"world": {"n_waypoints": 10**6}}, "world.n_waypoints: must be in [3, 1000]"),
    ({"flight": {"dt_s": 1e-9}}, "flight.dt_s: must be in [0.0001, 0.05], got 1e-09"),
    ({"world": {"cruise_speed_mps": 1e-300}}, "world.cruise_speed_mps: must be in [0.1, 1000]"),
    ({"algorithm": {"momvo": {"p": math.nan}}}, "algorithm.momvo.p: nan is not finite"),
    ({"flight": {"colour": 1}}, "flight.colour: unknown option"),
    ({"pop_size": 10_000, "iterations": 100_000},
     "the study is larger than its stated bound: 5.4e+10 evaluations (bound 2e+09); make it "
     "smaller, or pass --force to run it anyway"),
    ({"flight": {"dt_s": 1e-4, "t_max_s": 36000.0}}, "3.6e+08 RK4 steps in one flight"),
    ({"flight": {"log_hz": 1000.0, "dt_s": 0.001, "t_max_s": 36000.0}}, "GiB for one mission"),
    ({"runs": 10_000, "algorithms": ["momvo", "mssa", "mogwo"]}, "3e+04 missions (bound 2e+04)"),
])
def test_out_of_domain_and_oversized_studies_are_one_line_before_any_work(change, needle,
                                                                          tmp_path):
    """They were: a numba segfault on every rerun (box_margin_km = 1e200), 50 s of silence and
    an exhausted memory (runs = 10**9), hangs (pop_size, iterations, n_waypoints, dt_s), NaN
    constraints stored as done (cruise_speed_mps, a NaN parameter), a TypeError traceback (an
    unknown [flight] key)."""
    cfg = write_config(tmp_path / "c.toml", tiny(**change))
    r = cli("run", cfg, "--out", tmp_path / "o", "--executor", "serial")
    one_line(r, needle)
    assert not (tmp_path / "o").exists()


def test_force_passes_a_stated_bound_but_never_a_domain():
    cfg = config(pop_size=10_000, iterations=100_000)
    size = budget.study_size(cfg, [cfg.scenario("s1")])
    assert budget.check(size) and size.missions == 3
    with pytest.raises(ConfigError, match="larger than its stated bound"):
        run_study(cfg, "/nonexistent/never-created", executor="serial")
    with pytest.raises(ConfigError, match="must be in"):
        config(pop_size=10**7)  # --force changes nothing here: there is no such config
    for name in ("paper", "clean", "smoke", "topsis-minmax", "heading-goal",
                 "constraint-printed", "flight-pid"):
        shipped = load_config(ROOT / "configs" / f"{name}.toml")
        scenarios = [shipped.scenario(s) for s in shipped.scenarios]
        assert budget.check(budget.study_size(shipped, scenarios)) is None, name


def test_extreme_but_valid_values_never_crash_a_kernel(tmp_path):
    """The edges of every domain at once: the mission plans and flies, or fails with one
    line; the process never dies of a signal (the segfault of box_margin_km = 1e200)."""
    cfg = write_config(tmp_path / "c.toml", tiny(runs=1, pop_size=4, iterations=2, world={
        "box_margin_km": 1000.0, "z_range_km": [-100.0, 100.0], "cruise_speed_mps": 0.1,
        "penalty_mu": 1e15, "margin_km": 100.0, "radius_km": 100.0, "n_waypoints": 3}))
    r = cli("run", cfg, "--out", tmp_path / "o", "--executor", "serial", timeout=600)
    assert r.returncode in (0, 1, 2) and "Traceback" not in r.stderr, r.stderr
    if r.returncode == 1:
        assert [ln for ln in r.stderr.splitlines() if ln.startswith("FAILED")]


def test_a_nan_fails_its_mission_the_study_goes_on_and_verify_reports_one(tmp_path,
                                                                          monkeypatch):
    """It was: NaN constraints stored as `done`, and verify passed them."""
    real = runner.run_mission

    def nan_flight(spec):
        tables = real(spec)
        if spec.run == 1:  # as a NaN state or constraint would come out
            raise_on = tables["missions"]
            col = raise_on.column_names.index("energy_J")
            tables["missions"] = raise_on.set_column(col, "energy_J", [[math.nan]])
            from pipeline.tasks import NonFiniteError, schema
            bad = schema.nonfinite("missions", tables["missions"])
            raise NonFiniteError(f"NaN or infinite values in missions.{bad[0]}")
        return tables

    monkeypatch.setattr(runner, "run_mission", nan_flight)
    summary = run_study(config(), tmp_path / "n", executor="serial")
    assert summary.done == 2 and summary.failed == [
        ("s1/momvo/run=001", "NonFiniteError: NaN or infinite values in missions.energy_J "
                             "(1 of 1)")]
    monkeypatch.setattr(runner, "run_mission", real)
    assert run_study(config(), tmp_path / "n", executor="serial").done == 1
    path = tmp_path / "n" / MISSION.format("steps", 2)
    t = pq.read_table(path)
    t = t.set_column(t.column_names.index("f1"), "f1", [[math.nan] * t.num_rows])
    pq.write_table(t, path)  # the stamp kept: only the content changed
    problems = "\n".join(verify(tmp_path / "n"))
    assert f"{MISSION.format('steps', 2)}: NaN or infinite values in f1 (19 of 19)" in problems


def test_cli_numbers_have_domains_and_usage_mistakes_are_one_line(tmp_path):
    for argv, needle in ((["run", "x.toml", "--workers", "0"],
                          "error: --workers: must be in [1, 1024], got 0"),
                         (["run", "x.toml", "--workers", "1e9"],
                          "argument --workers: invalid int value: '1e9'"),
                         (["mission", "s1", "momvo", "--run", "-1"],
                          "error: --run: must be in [0, 1e+06], got -1"),
                         (["mission", "../../etc/passwd", "momvo"],
                          "error: scenario: expected a path-safe name"),
                         (["sweep", "--runs", "0"], "error: --runs: must be in [1, 10000]"),
                         (["sweep", "--readings", "../x"], "error: --readings: expected a "
                                                           "path-safe name"),
                         (["run"], "the following arguments are required: config"),
                         (["frobnicate"], "invalid choice: 'frobnicate'")):
        one_line(cli(*argv), needle)


def test_a_config_or_scenario_that_is_no_text_is_one_line(tmp_path):
    for content, needle in ((b"\xff\xfe\x00bad", "not UTF-8 text"),
                            (b"a = " + b"[" * 5000 + b"]" * 5000, "c.toml: "),
                            (b"x" * (5 * 2**20), "bytes; a config file holds at most")):
        (tmp_path / "c.toml").write_bytes(content)
        last_line(cli("run", tmp_path / "c.toml", "--out", tmp_path / "o"), needle, 2)


def test_property_tests_cover_the_crash_the_issue_found():
    """A NaN parameter and a huge margin, the two crashes of the issue, are one line each."""
    for change in ({"algorithm": {"momvo": {"p": math.nan}}},
                   {"world": {"box_margin_km": 1e200}}):
        with pytest.raises(ConfigError):
            config_from_dict(tiny(**change), "c.toml")
    code = "from pipeline.config import config_from_dict\n" \
           "config_from_dict({'name': 'x', 'seed': 1, 'scenarios': ['s1'], 'algorithms': " \
           "['momvo'], 'runs': 1, 'pop_size': 4, 'iterations': 2, 'world': " \
           "{'box_margin_km': 1e200}}, 'c')\n"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 1 and "ConfigError" in r.stderr  # an exception, not a segfault
    assert store.TMP_MARK == ".tmp."
