"""Issue 10, defects 1, 2 and 13, on real stores: every run-table file carries its mission's
fingerprint (protocol, resolved scenario, code); a rerun from other inputs is refused with one
line naming what changed, --redo recomputes exactly the affected missions, a lost manifest is
rebuilt from the files' own stamps, and a file whose stamp does not hold is never kept. That a
scenario's id is its file's name is checked in tests/test_hostile_store.py."""

import json
import shutil

import pyarrow.parquet as pq
import pytest
from hostile import MISSION, cli, config, one_line, snapshot, tiny, write_config

from pipeline import fingerprint, store
from pipeline.config import config_from_dict, load_config
from pipeline.runner import run_study
from pipeline.verify import verify
from planner.world import ConfigError


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("bound") / "tiny"
    summary = run_study(config(), out, executor="serial")
    assert summary.done == 3 and not summary.failed
    return out, summary.content_sha256


def test_every_file_carries_its_mission_fingerprint_and_content_ignores_it(study):
    out, clean = study
    manifest = json.loads((out / "manifest.json").read_text())
    for rel, digest in manifest["files"].items():
        table = pq.read_table(out / rel)
        stamp = store.Stamp.of(table.schema.metadata)
        label = "s1/momvo/run=" + rel.rsplit("run=", 1)[1][:3]
        assert stamp.fingerprint == manifest["fingerprints"][label]
        assert fingerprint.digest(json.loads(stamp.inputs)) == stamp.fingerprint
        assert stamp.digest == digest == store.table_digest(table)  # metadata not hashed
        assert store.table_digest(table.replace_schema_metadata(None)) == digest
    inputs = json.loads(stamp.inputs)
    assert set(inputs) == {"mission", "protocol", "scenario", "code"}
    assert inputs["code"] == fingerprint.mission_code(manifest["code"], "momvo")
    assert inputs["code"]["source"] != manifest["code"]["source"]  # momvo's part of the code
    assert "planner/mission.py" in manifest["code"]["files"]
    assert "analysis/metrics.py" in manifest["code"]["files"]  # the convergence table's
    assert "pipeline/runner.py" not in manifest["code"]["files"]  # not a mission's computation


def test_lost_manifest_and_another_protocol_is_refused_then_redone(study, tmp_path):
    """Defect 1, lost manifest: runs of one protocol, the manifest gone, a rerun with another
    iteration count. It was "46 already complete"; now one line, nothing touched."""
    out, _ = study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "manifest.json").unlink()
    before = snapshot(copy)
    cfg = write_config(tmp_path / "other.toml", tiny(iterations=10))
    r = cli("run", cfg, "--out", copy, "--executor", "serial")
    one_line(r, "3 complete missions were computed from other inputs (protocol.iterations "
                "8 -> 10); `--redo` recomputes them")
    assert snapshot(copy) == before
    summary = run_study(load_config(cfg), copy, executor="serial", redo=True)
    assert (summary.done, summary.skipped) == (3, 0)
    fresh = run_study(load_config(cfg), tmp_path / "fresh", executor="serial")
    assert summary.content_sha256 == fresh.content_sha256 and verify(copy) == []


def test_a_lost_manifest_is_rebuilt_from_the_files(study, tmp_path):
    out, clean = study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "manifest.json").unlink()
    summary = run_study(config(), copy, executor="serial")
    assert (summary.skipped, summary.done) == (3, 0) and summary.content_sha256 == clean
    assert verify(copy) == []


def test_an_edited_scenario_is_refused_and_redo_recomputes_only_its_missions(scenario_dir,
                                                                           tmp_path):
    """Defect 1, edited scenario: it was "20 skipped" and verify's 20 problems stayed."""
    data = tiny(scenarios=["s1", "s2"], runs=2)
    out = tmp_path / "two"
    assert run_study(config_from_dict(data, "two.toml"), out, executor="serial").done == 4
    s2 = scenario_dir / "s2.toml"
    s2.write_text(s2.read_text().replace("radius_km = 1.25", "radius_km = 1.0"))
    with pytest.raises(ConfigError) as e:
        run_study(config_from_dict(data, "two.toml"), out, executor="serial")
    assert str(e.value) == (f"{out}: 2 complete missions were computed from other inputs "
                            "(scenario s2: radius_km [1.25,1.25,1.2...5,1.25,1.25] -> "
                            "[1.0,1.0,1.0,1.0,1.0,1.0,1.0]; scenario s2: world.radius_km 1.25 "
                            "-> 1.0); "
                            "`--redo` recomputes them, or choose another --out")
    summary = run_study(config_from_dict(data, "two.toml"), out, executor="serial", redo=True)
    assert (summary.done, summary.skipped) == (2, 2)  # s1's missions are kept
    assert verify(out) == []


def test_adding_runs_scenarios_or_algorithms_keeps_every_mission(study, tmp_path):
    out, _ = study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    more = config(runs=4, algorithms=["momvo", "mssa"], name="bigger")
    summary = run_study(more, copy, executor="serial")
    assert (summary.skipped, summary.done) == (3, 5) and verify(copy) == []


def test_changed_code_is_refused_naming_the_file(study, tmp_path, monkeypatch):
    out, _ = study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    real = fingerprint.code()
    files = {**real["files"], "planner/mission.py": "0" * 64}
    monkeypatch.setattr(fingerprint, "code", lambda: {**real, "files": files,
                                                      "source": fingerprint.digest(files)})
    with pytest.raises(ConfigError, match=r"computed from other inputs \(code changed in "
                                          r"planner/mission.py; code.source "):
        run_study(config(), copy, executor="serial")


@pytest.mark.parametrize("keep_metadata", [True, False])
def test_a_tampered_file_without_its_manifest_is_never_kept(study, tmp_path, keep_metadata):
    """Defect 13: the manifest deleted together with a tampered file made the tampered
    content the new truth."""
    out, clean = study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "manifest.json").unlink()
    path = copy / MISSION.format("missions", 1)
    t = pq.read_table(path)
    t = t.set_column(t.column_names.index("path_length_km"), "path_length_km", [[1.0]])
    if keep_metadata:  # the stamp copied along: its own digest no longer matches
        pq.write_table(t, path)
    else:
        store.write_table(t, path)
    summary = run_study(config(), copy, executor="serial")
    assert (summary.skipped, summary.done) == (2, 1) and summary.content_sha256 == clean


def test_a_mixed_mission_is_redone_when_the_manifest_vouches_for_the_inputs(study, tmp_path):
    out, clean = study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    other = tmp_path / "other"
    run_study(config(iterations=9), other, executor="serial")
    shutil.copy(other / MISSION.format("fronts", 2), copy / MISSION.format("fronts", 2))
    problems = "\n".join(verify(copy))
    assert "s1/momvo/run=002: its files carry different fingerprints (mixed inputs)" in problems
    summary = run_study(config(), copy, executor="serial")
    assert (summary.skipped, summary.done) == (2, 1) and summary.content_sha256 == clean
