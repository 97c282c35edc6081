"""The scenario generator, its features, the committed suite and the scenarios commands."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline import suite_files
from pipeline.cli import main
from pipeline.config import config_from_dict
from planner.difficulty import (
    GOAL_LATE,
    GOAL_WINDOW_S,
    START_WINDOW_S,
    Features,
    features,
    line_time_s,
)
from planner.generator import Candidate, candidate_rng, generate
from planner.suite import SUITES, TIERS, Entry, SuiteSpec, select, spread
from planner.world import SCENARIO_DIR, ConfigError, find_scenario, load_scenario, scenario_files

SPEC = SUITES["dyn3d"]
SUITE = SCENARIO_DIR / "dyn3d"
FILES = sorted(SUITE.glob("*.toml"))


def header(path: Path) -> tuple[int, int, int]:
    """(seed, candidate, candidates) from a suite file's provenance line."""
    m = re.search(r"seed (\d+), candidate (\d+) of (\d+)\.", path.read_text(encoding="utf-8"))
    return int(m.group(1)), int(m.group(2)), int(m.group(3))


@pytest.mark.parametrize("sid", ["dyn3d-easy-01", "dyn3d-medium-10", "dyn3d-hard-20"])
def test_an_instance_regenerates_bit_for_bit(sid):
    path = SUITE / f"{sid}.toml"
    seed, index, n = header(path)
    tier, rank = sid.split("-")[1], int(sid.split("-")[2])
    entry = Entry(sid, tier, rank, generate(seed, SPEC.name, index, SPEC.ranges))
    assert suite_files.render_scenario(entry, SPEC, seed, n) == path.read_text(encoding="utf-8")
    # and the file loads to exactly the arrays the generator measured
    sc, gen = load_scenario(path), entry.candidate.scenario
    for name in ("start_km", "goal_km", "center_km", "velocity_kmps", "accel_kmps2",
                 "radius_km"):
        assert np.array_equal(getattr(sc, name), getattr(gen, name)), name


def test_every_suite_file_loads_with_its_id_and_tier():
    assert len(FILES) == 60
    ids = scenario_files()  # also refuses an id found twice in the tree
    for path in FILES:
        sc = load_scenario(path)
        assert sc.id == path.stem and ids[sc.id] == path
        tier = next(t for t in TIERS if t.name == sc.id.split("-")[1])
        f = features(sc)
        assert tier.admits(f), (sc.id, f)
        assert f"Tier rule ({tier.name})" in path.read_text(encoding="utf-8")
        # geometry only in [world]: the protocol comes from the study config
        assert sc.world.z_range_km == (0.005, 6.0) and sc.world.constraint == "swept"
    per_tier = {t.name: sum(p.stem.split("-")[1] == t.name for p in FILES) for t in TIERS}
    assert per_tier == {"easy": 20, "medium": 20, "hard": 20}


def brute_force(sc, n=50_001):
    """Features by dense time sampling of the straight line against the moving spheres."""
    T = line_time_s(sc)
    t = np.linspace(0.0, T, n)
    p = sc.start_km + (sc.goal_km - sc.start_km) * (t / T)[:, None]
    tt = t[:, None, None]
    c = sc.center_km[None] + sc.velocity_kmps[None] * tt + 0.5 * sc.accel_kmps2[None] * tt**2
    d = np.linalg.norm(p[:, None] - c, axis=2)  # (n, m)
    reach = sc.radius_km + sc.world.margin_km
    inside = d <= reach
    near = d <= sc.radius_km + 1.0
    v = sc.velocity_kmps[None] + sc.accel_kmps2[None] * tt
    return {
        "line_hits": int(np.sum(d.min(axis=0) < reach)),
        "blocked_share": float(inside.any(axis=1).mean()),
        "corridor_share": float(near.any(axis=1).mean()),
        "corridor_load": float(near.mean(axis=0).sum()),
        "first_block_s": float(t[inside.any(axis=1).argmax()]) if inside.any() else math.nan,
        "min_clearance_km": float((d - sc.radius_km).min()),
        "speed_ratio_max": float(np.linalg.norm(v, axis=2).max() / 0.02),
    }


@pytest.mark.parametrize("sid", ["dyn3d-easy-02", "dyn3d-medium-05", "dyn3d-hard-20", "s5"])
def test_features_match_a_brute_force_sampling(sid):
    sc = find_scenario(sid)
    f = features(sc)
    b = brute_force(sc)
    assert f.line_hits == b["line_hits"]
    for key in ("blocked_share", "corridor_share", "corridor_load"):
        assert getattr(f, key) == pytest.approx(b[key], abs=1e-3), key
    assert f.first_block_s == pytest.approx(b["first_block_s"], abs=0.05)
    assert f.min_clearance_km == pytest.approx(b["min_clearance_km"], abs=1e-5)
    assert f.speed_ratio_max == pytest.approx(b["speed_ratio_max"], rel=1e-9)


def test_the_paper_scenarios_blocked_lines():
    # docs/design.md section 2: the straight line enters a sphere in s2, s3 and s5 only
    hits = {sid: features(find_scenario(sid)).line_hits for sid in ("s1", "s2", "s3", "s4", "s5")}
    assert [sid for sid, h in hits.items() if h] == ["s2", "s3", "s5"]


def test_candidates_are_keyed_by_name():
    a, b = generate(13, "dyn3d", 7), generate(13, "dyn3d", 7)
    assert a.document == b.document and a.features == b.features
    assert generate(13, "dyn3d", 8).document != a.document
    assert generate(14, "dyn3d", 7).document != a.document
    assert generate(13, "other", 7).document["obstacles"] != a.document["obstacles"]
    r1, r2 = candidate_rng(13, "dyn3d", 7), candidate_rng(13, "dyn3d", 7)
    assert r1.random() == r2.random()


def clear_by_sampling(sc) -> bool:
    """Start clear of every inflated sphere on [0, START_WINDOW_S], the goal on
    [T - GOAL_WINDOW_S, GOAL_LATE T], checked on a 0.1 s grid (independent of collision.py)."""
    T = line_time_s(sc)
    reach = sc.radius_km + sc.world.margin_km
    for point, t0, t1 in ((sc.start_km, 0.0, START_WINDOW_S),
                          (sc.goal_km, max(T - GOAL_WINDOW_S, 0.0), GOAL_LATE * T)):
        t = np.append(np.arange(t0, t1, 0.1), t1)[:, None, None]
        c = sc.center_km[None] + sc.velocity_kmps[None] * t + 0.5 * sc.accel_kmps2[None] * t**2
        if np.any(np.linalg.norm(c - point, axis=2) <= reach):
            return False
    return True


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), index=st.integers(0, 10**6))
def test_accepted_candidates_have_clear_start_and_goal(seed, index):
    c = generate(seed, "prop", index)
    if not c.accepted:
        assert c.reason in ("start", "goal", "box")
        return
    sc = c.scenario
    assert clear_by_sampling(sc)
    lo, hi = sc.box_km()
    for t in (0.0, line_time_s(sc)):  # no sphere buried in the ground or above the ceiling
        z = sc.centers_at(t)[:, 2]
        assert np.all(z >= lo[1] - sc.radius_km) and np.all(z <= hi[1] + sc.radius_km)
    f = c.features
    assert 5 <= f.n_obstacles <= 15 and 16.0 - 1e-3 <= f.line_km <= 20.0 + 1e-3


def fake(index: int, blocked: float, hits: int) -> Candidate:
    f = Features(10, 18.0, 900.0, hits, blocked, 0.5, 1.0, 10.0, 0.01, -1.0, 0.1, 0.2, 0.0,
                 1.0, 1.0)
    return Candidate(index, {}, None, None, f)


def test_selection_spans_each_tier_and_replaces_only_the_excluded():
    pool = [fake(i, 0.01 * (i % 24) + 0.001, 2) for i in range(48)]  # all easy
    spec = SuiteSpec("t", 0, candidates=48, per_tier=5, tiers=TIERS[:1])
    picked = select(pool, spec)
    order = sorted(pool, key=lambda c: (c.features.blocked_share, c.index))
    assert [e.candidate.index for e in picked] == [order[p].index for p in spread(48, 5)]
    assert picked[0].candidate is order[0] and picked[-1].candidate is order[-1]
    assert [e.id for e in picked] == [f"t-easy-0{k}" for k in range(1, 6)]
    gone = picked[2].candidate.index
    again = select(pool, SuiteSpec("t", 0, 48, 5, TIERS[:1], excluded=(gone,)))
    changed = [k for k in range(5) if again[k].candidate is not picked[k].candidate]
    assert changed == [2] and again[2].candidate.index != gone
    with pytest.raises(ValueError, match="fewer than 5"):
        select(pool[:4], spec)


def test_configs_name_a_suite_or_a_tier():
    base = dict(name="x", seed=1, algorithms=["momvo"], runs=1, pop_size=4, iterations=1)
    easy = config_from_dict({**base, "scenarios": ["s1", "dyn3d/easy"]}, "inline").scenarios
    assert easy == ("s1", *sorted(p.stem for p in FILES if "-easy-" in p.stem))
    every = config_from_dict({**base, "scenarios": ["dyn3d/*"]}, "inline").scenarios
    assert every == tuple(p.stem for p in FILES)
    for bad, match in ((["dyn3d/nope"], "names no scenario"), (["dyn3d/*", "dyn3d-hard-01"],
                                                               "duplicate ids")):
        with pytest.raises(ConfigError, match=match):
            config_from_dict({**base, "scenarios": bad}, "inline")
    assert find_scenario("dyn3d-hard-07").source.endswith("dyn3d/dyn3d-hard-07.toml")


def test_duplicate_ids_across_suite_folders_are_refused(tmp_path):
    text = (SCENARIO_DIR / "s1.toml").read_text(encoding="utf-8")
    (tmp_path / "s1.toml").write_text(text)
    (tmp_path / "suite").mkdir()
    (tmp_path / "suite" / "s1.toml").write_text(text)
    with pytest.raises(ConfigError, match="ids must be unique"):
        find_scenario("s1", directory=tmp_path)


def test_write_folder_refuses_a_folder_that_is_not_the_suite(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not a suite folder"):
        suite_files.write_folder(tmp_path, {"dyn3d-easy-01.toml": "x"}, "dyn3d")
    out = tmp_path / "suite"
    suite_files.write_folder(out, {"dyn3d-easy-01.toml": "a\n", "README.md": "r\n"}, "dyn3d")
    suite_files.write_folder(out, {"dyn3d-easy-02.toml": "b\n"}, "dyn3d")
    assert sorted(p.name for p in out.iterdir()) == ["dyn3d-easy-02.toml"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp left


def test_scenarios_commands(capsys):
    assert main(["scenarios", "show", "dyn3d-medium-01"]) == 0
    out = capsys.readouterr().out
    assert "tier medium" in out and "line_hits" in out and "blocked_share" in out
    assert main(["scenarios", "list", "dyn3d"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 61 and lines[1].split()[:2] == ["dyn3d-easy-01", "easy"]
    for argv, message in ((["scenarios", "show", "nope"], "unknown scenario 'nope'"),
                          (["scenarios", "list", "nosuite"], "unknown suite"),
                          (["scenarios", "generate", "--candidates", "x"], "expected an integer"),
                          (["scenarios", "generate", "--seed", "-3"], "must be in"),
                          (["scenarios", "generate", "--suite", "zz"], "unknown suite"),
                          (["scenarios", "generate", "--seed", "5"], "--out DIR")):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err and "Traceback" not in err
