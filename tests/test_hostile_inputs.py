"""Issue 10, defects 5-9: a domain for every input. Every number of a config, a scenario file
and the command line has a declared finite range; sizes derived from several of them have a
stated bound (``--force`` passes it); kernels never see what they cannot handle; a NaN or an
infinity fails its mission with one line and is never stored; and the loaders refuse any
mistake with one ConfigError line (property tests, hypothesis, derandomized)."""

import math
import subprocess
import sys
import tomllib

import numpy as np
import pyarrow.parquet as pq
import pytest
from hostile import MISSION, ROOT, cli, config, last_line, one_line, tiny, write_config
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pipeline.runner as runner
from configmodel import ConfigError
from pipeline import budget, store
from pipeline.config import config_from_dict, load_config
from pipeline.runner import run_study
from pipeline.verify import verify
from planner.problem import WaypointProblem
from planner.world import find_scenario, load_scenario, scenario_from_dict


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


def test_a_non_finite_objective_never_reaches_an_optimizer(monkeypatch):
    sc = find_scenario("s1")
    problem = WaypointProblem(sc, sc.start_km, np.array([1.0, 0.0, 0.0]),
                              x_next_km=float(sc.waypoint_x()[1]), t_s=0.0)
    phi, violation = problem(np.full((4, 2), 0.5))
    assert np.isfinite(phi).all() and np.isfinite(violation).all()
    # the kernel's own finiteness flag: a NaN position makes every candidate's legs NaN
    broken = WaypointProblem(sc, np.array([np.nan, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]),
                             x_next_km=float(sc.waypoint_x()[1]), t_s=0.0)
    assert broken._kernel_args is not None
    with pytest.raises(FloatingPointError, match="2 of 2 candidates have a NaN or infinite "
                                                 "objective or constraint at t = 0 s"):
        broken(np.zeros((2, 2)))
    import planner.problem

    monkeypatch.setattr(planner.problem, "objectives", lambda U, *args: (
        np.array([[1.0, np.nan], [1.0, 2.0]]), np.zeros(2), False))
    with pytest.raises(FloatingPointError, match="1 of 2 candidates have a NaN or infinite "
                                                 "objective or constraint at t = 0 s"):
        problem(np.zeros((2, 2)))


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


# ---------------------------------------------------------------- property tests (loaders)

ODD_TEXT = st.sampled_from(["", " ", "s1", "../s1", "s1/../../etc", "nan", "inf", "x" * 300,
                            "é", "\x00", "a\nb", "momvo", "reference", "'; DROP VIEW x; --",
                            "C:\\x", "s1 ", "swept", "goal", "m/s", "least_violation"])
NUMBERS = st.one_of(st.integers(min_value=-(2**70), max_value=2**70),
                    st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([0, 1, -1, 2, 3, 10**400, 1e-300, 5e-324, 1e308, -0.0]))
LEAF = st.one_of(NUMBERS, st.booleans(), ODD_TEXT, st.none())
VALUE = st.recursive(LEAF, lambda inner: st.one_of(
    st.lists(inner, max_size=6), st.dictionaries(ODD_TEXT, inner, max_size=4)), max_leaves=12)

CONFIG_KEYS = ["name", "seed", "scenarios", "algorithms", "runs", "pop_size", "iterations",
               "variant", "world", "algorithm", "flight", "colour"]
WORLD_KEYS = ["radius_km", "velocity_unit", "n_waypoints", "box_margin_km", "z_range_km",
              "initial_heading", "cruise_speed_mps", "margin_km", "constraint", "penalty_mu",
              "topsis_normalization", "fallback", "wait_step_s", "wait_max", "resolve_max"]


def _one_line_error(call) -> None:
    """The loader accepts, or refuses with one ConfigError line; nothing else escapes."""
    try:
        call()
    except ConfigError as e:
        text = str(e)
        assert text and "\n" not in text and len(text) < 600, text


def _nested(data: dict, path: list, value) -> dict:
    out = dict(data)
    if len(path) == 1:
        out[path[0]] = value
    else:
        inner = out.get(path[0])
        out[path[0]] = _nested(inner if isinstance(inner, dict) else {}, path[1:], value)
    return out


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(CONFIG_KEYS), VALUE), max_size=4),
       st.lists(st.tuples(st.sampled_from(WORLD_KEYS), VALUE), max_size=3),
       st.lists(st.tuples(st.sampled_from(["momvo", "nsga2", "pso"]), st.sampled_from(
           ["p", "archive_size", "sigma", "n_grid", "step_form", "wep_min"]), VALUE), max_size=2))
def test_property_any_config_is_accepted_or_refused_with_one_line(top, world, algorithm):
    data = tiny()
    for key, value in top:
        data[key] = value
    for key, value in world:
        data = _nested(data, ["world", key], value)
    for aid, key, value in algorithm:
        data = _nested(data, ["algorithm", aid, key], value)

    def load():
        cfg = config_from_dict(data, "hostile.toml")
        budget.check(budget.study_size(cfg, [cfg.scenario(s) for s in cfg.scenarios]))

    _one_line_error(load)


S1 = tomllib.loads((ROOT / "scenarios" / "s1.toml").read_text())
SCENARIO_PATHS = [["id"], ["start_km"], ["goal_km"], ["obstacles"], ["world"], ["extra"],
                  ["obstacles", "center_km"], ["obstacles", "speed"], ["obstacles", "accel"],
                  ["obstacles", "radius_km"], ["obstacles", "spin"]] + \
                 [["world", k] for k in WORLD_KEYS]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(SCENARIO_PATHS), VALUE), max_size=3),
       st.lists(st.tuples(st.sampled_from(["center_km", "speed", "accel"]),
                          st.integers(0, 4), st.integers(0, 2), NUMBERS), max_size=3))
def test_property_any_scenario_file_is_accepted_or_refused_with_one_line(changes, cells):
    data = {**S1, "obstacles": {k: [list(r) for r in v] for k, v in S1["obstacles"].items()}}
    for path, value in changes:
        data = _nested(data, path, value)
    for key, row, col, number in cells:
        obs = data.get("obstacles")
        if isinstance(obs, dict) and isinstance(obs.get(key), list) and len(obs[key]) > row \
                and isinstance(obs[key][row], list) and len(obs[key][row]) > col:
            obs[key][row][col] = number
    _one_line_error(lambda: scenario_from_dict(data, "hostile.toml"))


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=300), ODD_TEXT)
def test_property_any_file_bytes_are_a_scenario_or_one_line(tmp_path_factory, blob, name):
    folder = tmp_path_factory.mktemp("bytes")
    path = folder / "s1.toml"
    path.write_bytes(blob)
    _one_line_error(lambda: load_scenario(path))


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
