"""Issue 26, end to end: a plugin that ends, crashes, forks or patches its process fails its
own mission with one line and reaches nothing else (pipeline.isolated: every plugin mission in
a process of its own); an edit of a module the plugin imports refuses the rerun naming the
file (the plugin's modules are in its missions' fingerprints); the Ray warm-up survives the
same plugins (pipeline.warm)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pyarrow.parquet as pq
from hostile import ENV, ROOT, cli, one_line, snapshot, tiny, write_config

from pipeline import warm
from pipeline.config import config_from_dict

TESTS = ROOT / "tests"
ATTACKS = ["exits", "hard_exits", "segfaults", "generator_exit", "forks", "patches_norm",
           "raises_its_own", "leaves_a_thread"]


def _env(*paths: Path) -> dict:
    return {**ENV, "PYTHONPATH": os.pathsep.join(map(str, paths))}


def _lengths(out: Path) -> list[float]:
    files = sorted((out / "tables" / "missions" / "scenario=s1" / "algorithm=momvo").glob("*"))
    return [pq.read_table(f)["path_length_km"][0].as_py() for f in files]


def test_a_plugin_that_ends_crashes_forks_or_patches_its_process_fails_alone(tmp_path):
    algorithms = ["momvo", *(f"attack_plugins:{a}" for a in ATTACKS)]
    cfg = write_config(tmp_path / "attacks.toml", tiny(runs=1, pop_size=4, iterations=2,
                                                       algorithms=algorithms))
    ref = write_config(tmp_path / "ref.toml", tiny(runs=1, pop_size=4, iterations=2))
    env = _env(TESTS)
    r = cli("run", cfg, "--out", tmp_path / "s", "--executor", "serial", env=env,
            timeout=900)  # a thread the plugin left in the driver would keep it from exiting
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 1, (r.returncode, r.stdout, r.stderr)
    summaries = [ln for ln in (r.stdout + r.stderr).splitlines() if "skipped" in ln]
    assert len(summaries) == 1, r.stdout + r.stderr  # one driver: the fork did not go on
    errors = {json.loads(p.read_text())["mission"].split("/")[1]:
              json.loads(p.read_text())["error"] for p in (tmp_path / "s" / "failed").glob("*")}
    expect = {
        "exits": "PluginError: plugin attack_plugins:exits raised SystemExit: 0",
        "hard_exits": "PluginMissionError: plugin attack_plugins:hard_exits ended its process "
                      "(exit code 0) without returning",
        "segfaults": "PluginMissionError: plugin attack_plugins:segfaults was killed by SIGSEGV",
        "generator_exit": "PluginError: plugin attack_plugins:generator_exit raised "
                          "GeneratorExit",
        "raises_its_own": "PluginError: plugin attack_plugins:raises_its_own raised Mine: the "
                          "plugin's own exception",
    }
    assert errors == {f"attack_plugins--{k}": v for k, v in expect.items()}
    manifest = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert len(manifest["fingerprints"]) == len(algorithms)
    # the norm-patching plugin ran before momvo (its id sorts first): momvo's lengths are
    # those of a study of momvo alone
    alone = cli("run", ref, "--out", tmp_path / "ref", "--executor", "serial", env=env)
    assert alone.returncode == 0, alone.stderr
    assert _lengths(tmp_path / "s") == _lengths(tmp_path / "ref")
    rerun = cli("run", cfg, "--out", tmp_path / "s", "--executor", "serial", env=env)
    assert rerun.returncode == 1 and "Traceback" not in rerun.stderr, rerun.stderr


def test_an_edit_of_a_module_the_plugin_imports_refuses_the_rerun(tmp_path):
    lib = tmp_path / "lib"
    lib.mkdir()
    helper = lib / "es_helper.py"
    helper.write_text("def width(lower, upper):\n    return upper - lower\n")
    (lib / "es_plugin.py").write_text(
        "from es_helper import width\n\n"
        "def optimize(fun, lower, upper, *, pop_size, iterations, rng):\n"
        "    X = lower + rng.random((pop_size * iterations, len(lower))) * width(lower, upper)\n"
        "    return {'X': X, 'F': fun(X), 'n_evals': len(X)}\n")
    cfg = write_config(tmp_path / "es.toml", tiny(runs=2, pop_size=4, iterations=2,
                                                  algorithms=["es_plugin:optimize"]))
    env = _env(lib)
    out = tmp_path / "s"
    first = cli("run", cfg, "--out", out, "--executor", "serial", env=env)
    assert first.returncode == 0, first.stderr
    helper.write_text("def width(lower, upper):\n    return (upper - lower) * 0.5\n")
    before = snapshot(out)
    refused = cli("run", cfg, "--out", out, "--executor", "serial", env=env)
    line = one_line(refused, "2 complete missions were computed from other inputs")
    assert "protocol.params.sources.es_helper.py" in line and "--redo" in line
    assert snapshot(out) == before
    manifest = json.loads((out / "manifest.json").read_text())
    assert sorted(manifest["plugins"]["es_plugin--optimize"]["sources"]) == [
        "es_helper.py", "es_plugin.py"]


def test_the_warm_up_survives_plugins_that_end_crash_or_hang(monkeypatch):
    monkeypatch.setattr(warm, "PLUGIN_WARM_TIMEOUT_S", 20.0, raising=False)
    monkeypatch.setattr(warm, "_stamp_path", lambda: None)  # never "already warm"; no stamp
    cfg = config_from_dict(tiny(runs=1, algorithms=[
        "momvo", *(f"attack_plugins:{a}" for a in ("exits", "hard_exits", "segfaults",
                                                   "sleeps"))]), "attacks.toml")
    t0 = time.monotonic()
    warm.warm_studies([cfg], processes=2)  # returns: no exit, no broken pool, no hang
    assert time.monotonic() - t0 < 300


def test_a_plugin_mission_past_its_timeout_fails_with_one_line(tmp_path):
    cfg = write_config(tmp_path / "sleeps.toml", tiny(runs=1, pop_size=4, iterations=2,
                                                      algorithms=["attack_plugins:sleeps"]))
    t0 = time.monotonic()
    r = cli("run", cfg, "--out", tmp_path / "s", "--executor", "serial", "--mission-timeout",
            "5", env=_env(TESTS))
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert time.monotonic() - t0 < 120
    [record] = (tmp_path / "s" / "failed").glob("*")
    assert json.loads(record.read_text())["error"] == (
        "PluginMissionError: plugin attack_plugins:sleeps: the mission ran past its timeout of "
        "5 s (--mission-timeout)")


def test_on_ray_a_plugin_that_exits_crashes_or_patches_fails_alone(tmp_path):
    """One worker runs every task in turn: the patching plugin's mission before momvo's."""
    algorithms = ["momvo", *(f"attack_plugins:{a}" for a in ("exits", "hard_exits",
                                                             "patches_norm"))]
    cfg = write_config(tmp_path / "attacks.toml", tiny(runs=1, pop_size=4, iterations=2,
                                                       algorithms=algorithms))
    ref = write_config(tmp_path / "ref.toml", tiny(runs=1, pop_size=4, iterations=2))
    env = _env(TESTS)
    r = cli("run", cfg, "--out", tmp_path / "s", "--workers", 1, env=env)
    assert r.returncode == 1 and "Traceback" not in r.stderr, (r.returncode, r.stderr)
    assert "2 run, 0 skipped, 2 failed of 4 missions" in r.stdout, r.stdout + r.stderr
    errors = sorted(json.loads(p.read_text())["error"]
                    for p in (tmp_path / "s" / "failed").glob("*"))
    assert errors == [
        "PluginError: plugin attack_plugins:exits raised SystemExit: 0",
        "PluginMissionError: plugin attack_plugins:hard_exits ended its process (exit code 0) "
        "without returning"]
    alone = cli("run", ref, "--out", tmp_path / "ref", "--executor", "serial", env=env)
    assert alone.returncode == 0, alone.stderr
    assert _lengths(tmp_path / "s") == _lengths(tmp_path / "ref")


def test_a_plugin_module_patching_at_import_does_not_reach_the_driver(tmp_path):
    """`run` has its plugins imported (checked, fingerprinted) in a process of their own."""
    cfg = write_config(tmp_path / "imports.toml", tiny(runs=1, pop_size=4, iterations=2,
                                                       algorithms=["momvo",
                                                                   "attack_at_import:optimize"]))
    ref = write_config(tmp_path / "ref.toml", tiny(runs=1, pop_size=4, iterations=2))
    env = _env(TESTS)
    r = cli("run", cfg, "--out", tmp_path / "s", "--executor", "serial", env=env)
    assert r.returncode == 0, r.stderr
    alone = cli("run", ref, "--out", tmp_path / "ref", "--executor", "serial", env=env)
    assert alone.returncode == 0, alone.stderr
    assert _lengths(tmp_path / "s") == _lengths(tmp_path / "ref")
    manifest = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert "attack_at_import.py" in manifest["plugins"]["attack_at_import--optimize"]["sources"]
