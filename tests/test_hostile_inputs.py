"""Issue 10, defects 5-9: a domain for every input. Every number of a config, a scenario file
and the command line has a declared finite range; sizes derived from several of them have a
stated bound (``--force`` passes it); kernels never see what they cannot handle; a NaN or an
infinity fails its mission with one line and is never stored; and the loaders refuse any
mistake with one ConfigError line (property tests, hypothesis, derandomized)."""

import tomllib

import numpy as np
import pytest
from hostile import ROOT, tiny
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from configmodel import ConfigError
from pipeline import budget
from pipeline.config import config_from_dict
from planner.problem import WaypointProblem
from planner.world import find_scenario, load_scenario, scenario_from_dict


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
