"""The benchmark's tiny suite study (3 instances x 2 algorithms x 2 runs at 10 x 5) as an ordinary
store: report, sql, verify, resume, the same hash serial and on Ray. The block values, tests and
verdict on synthetic missions are in tests/test_benchmark.py."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hostile import ENV

from pipeline.catalog import query
from pipeline.config import load_config
from pipeline.report import build_report
from pipeline.runner import run_study
from pipeline.verify import verify

ROOT = Path(__file__).resolve().parents[2]
SUITE_TINY = ROOT / "tests" / "data" / "suite_tiny.toml"


# ------------------------------------------------------------------------------ a tiny study


@pytest.fixture(scope="module")
def suite_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("suite") / "suite_tiny"
    summary = run_study(load_config(SUITE_TINY), out, executor="serial")
    assert summary.done == 12 and not summary.failed
    return out, summary.content_sha256


def cli(*argv):
    return subprocess.run([sys.executable, "-m", "pipeline", *map(str, argv)], cwd=ROOT,
                          capture_output=True, text=True, env=ENV)


def test_a_suite_study_is_an_ordinary_store(suite_study, tmp_path):
    out, content = suite_study
    assert verify(out) == []
    cols, rows = query(out, "SELECT split_part(scenario, '-', 2) AS tier, algorithm, "
                       "count(*) FROM missions GROUP BY ALL ORDER BY ALL")
    assert [r[0] for r in rows] == ["easy", "easy", "hard", "hard", "medium", "medium"]
    assert {r[2] for r in rows} == {2}
    again = run_study(load_config(SUITE_TINY), out, executor="serial")
    assert again.skipped == 12 and again.done == 0 and again.content_sha256 == content


def test_its_report_has_the_benchmark_section(suite_study):
    out, _ = suite_study
    text = build_report(out, gif_frames=0).path.read_text()
    assert "> This study is a benchmark over 3 instances of the suite `dyn3d`: section 9." in text
    section = text[text.index("## 9. Benchmark over instances"):]
    for head in ("### 9.1 Success rate per tier", "### 9.2 Outcomes per tier",
                 "### 9.3 Tests over the instances as blocks", "### 9.4 Verdict"):
        assert head in section
    assert "| algorithm | easy | medium | hard | all |" in section
    assert "| MOMVO vs random |" in section and "MOMVO against each peer" in section
    figures = out / "report" / "figures"
    for key in ("success", "path_ratio", "clearance"):
        assert (figures / f"benchmark_cd_{key}.png").stat().st_size > 0
    assert "benchmark_cd_" not in text[:text.index("## 9. Benchmark")]  # not in section 5
    # report.html: the same section, its tables, and the CD diagrams' data for stats.js
    page = (out / "report" / "report.html").read_text()
    assert '<section id="benchmark"><h2>9. Benchmark over instances</h2>' in page
    assert '<a href="#benchmark">' in page and 'id="benchmark-cd"' in page
    assert "MOMVO against each peer" in page and "<th scope=\"col\">medium</th>" in page
    data = json.loads(re.search(r'<script type="application/json" id="report-data">(.*?)'
                                r"</script>", page, re.S)[1].replace("<\\/", "</"))
    cds = {d["key"]: d for d in data["stats"]["benchmarkCd"]}
    assert set(cds) == {"benchmark_success", "benchmark_path_ratio", "benchmark_clearance"}
    for d in cds.values():  # the mean ranks the Markdown section states, best first
        assert d["blocks"] == "3 instances" and d["ranks"] == sorted(d["ranks"])
        line = next(x for x in section.split("\n")[section.split("\n").index(
            f"#### {d['title'].capitalize()}"):] if x.startswith("- Mean ranks"))
        for label, r in zip(d["algorithms"], d["ranks"], strict=True):
            assert f"{label} {r:.2f}" in line


def test_ray_gives_the_serial_hash(suite_study, tmp_path):
    _, content = suite_study
    r = cli("run", SUITE_TINY, "--out", tmp_path / "ray", "--workers", 2)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "ray" / "manifest.json").read_text())[
        "content_sha256"] == content
