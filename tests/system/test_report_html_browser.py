"""report.html in a real browser: Debian's headless Chromium driven by Playwright, every
request that leaves the file refused and counted, over a small study run here.

Checks: no console error; every table shows the store's row count; filtering and sorting
work; choosing another mission changes the 3-D view; the time slider moves the obstacles; the
decoded trajectory is the store's; a screenshot is written. Without the browser the browser
tests skip and say why; the file-level checks (offline, deterministic) run anyway. The page's
pieces that need no study are checked in tests/test_report_html.py.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from pipeline.catalog import reading
from pipeline.config import load_config
from pipeline.family import build_index
from pipeline.report import build_report
from pipeline.runner import run_study

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SHOT = ROOT / "build" / "report-viewer.png"  # the viewer, for a reader of the test run
# Two scenarios and two algorithms: the least that gives every table, a Friedman test included.
CONFIG = """name = "html_tiny"
seed = 5
scenarios = ["s1", "s2"]
algorithms = ["momvo", "mssa"]
runs = 2
pop_size = 10
iterations = 8
variant = "reference"
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("html")
    cfg_path = base / "html_tiny.toml"
    cfg_path.write_text(CONFIG, encoding="utf-8")
    out = base / "html_tiny"
    summary = run_study(load_config(cfg_path), out, executor="serial")
    assert summary.done == 8 and not summary.failed
    return out


@pytest.fixture(scope="module")
def html(study) -> Path:
    built = build_report(study)
    assert built.html.exists()
    return built.html


def store_query(study: Path, sql: str) -> list[tuple]:
    with reading(study) as con:
        return con.execute(sql).fetchall()


# ----------------------------------------------------------------------------- the file


def test_page_is_self_contained(html):
    text = html.read_text(encoding="utf-8")
    # nothing fetched: an image is a data URI (the execution timeline), never a file or URL
    assert not re.search(r"<(script|img|iframe)[^>]*\ssrc=(?!\"data:image/png;base64,)", text)
    assert not re.search(r"<link[^>]*\shref=", text)
    assert "default-src 'none'" in text  # the page's CSP refuses every request
    assert "plotly.js v" in text  # the bundle is inside, not fetched
    assert not (html.parent / "figures" / "animation_s2_momvo.gif").exists()  # GIF is opt-in


def test_same_store_same_bytes(study, html):
    first = html.read_bytes()
    again = build_report(study).html.read_bytes()
    assert first == again


def test_family_index_links_into_the_reports(study, html, tmp_path):
    family = tmp_path / "results"
    for name in ("paper", "balanced"):
        shutil.copytree(study, family / name, ignore=shutil.ignore_patterns("report"))
    build_index(family)
    index = (family / "index.html").read_text(encoding="utf-8")
    links = re.findall(r'href="(paper|balanced)/report/report.html#(claim-[a-z0-9-]+)"', index)
    ids = set(re.findall(r'<tr id="(claim-[a-z0-9-]+)"', html.read_text(encoding="utf-8")))
    assert links and {anchor for _, anchor in links} <= ids
    assert {study for study, _ in links} == {"paper", "balanced"}


def test_convergence_curves_reach_the_page(html):
    text = html.read_text(encoding="utf-8")
    data = json.loads(re.search(r'<script type="application/json" id="report-data">(.*?)'
                                r"</script>", text, re.S).group(1))
    curves = data["stats"]["convergence"]["curves"]
    assert {c["indicator"] for c in curves} >= {"hv", "igd_plus"}
    assert {(c["scenario"], c["algorithm"]) for c in curves} == {
        (s, a) for s in ("s1", "s2") for a in ("momvo", "mssa")}
    assert len(data["viewer"]["missions"]) == 8


# ----------------------------------------------------------------------------- the browser


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        pytest.skip(f"headless Chromium is not available: {CHROMIUM} is missing (`make "
                    "system-deps` installs Debian's chromium package, as root)")
    try:
        from playwright.sync_api import Error, sync_playwright
    except ImportError as e:
        pytest.skip(f"Playwright's Python package is missing ({e}); `make install` adds it")
    pw = sync_playwright().start()
    try:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
    except Error as e:
        pw.stop()
        pytest.skip(f"headless Chromium at {CHROMIUM} does not start: "
                    f"{str(e).splitlines()[0]}")
    yield b
    b.close()
    pw.stop()


@pytest.fixture(scope="module")
def page(browser, html):
    """The report opened offline, ready; what it logged and tried to fetch is recorded."""
    context = browser.new_context(viewport={"width": 1300, "height": 1300})
    log = {"errors": [], "requests": []}

    def route(r):
        if r.request.url.startswith("file://"):
            r.continue_()
        else:
            log["requests"].append(r.request.url)
            r.abort()

    context.route("**/*", route)
    pg = context.new_page()
    pg.on("console", lambda m: log["errors"].append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: log["errors"].append(str(e)))
    pg.goto(html.as_uri())
    pg.wait_for_selector("html[data-ready]", timeout=60_000)
    pg.wait_for_selector("html[data-viewer], html[data-ready=error]", timeout=60_000)
    pg.log = log
    yield pg
    context.close()


def scene(pg, expr: str):
    """Evaluate `expr` on the 3-D view's plotly div `gd`."""
    return pg.evaluate(f"(() => {{ const gd = document.getElementById('v-scene'); "
                       f"return {expr}; }})()")


def test_opens_ready_offline_without_errors(page):
    marks = page.evaluate("[document.documentElement.dataset.ready, "
                          "document.documentElement.dataset.viewer]")
    assert marks == ["true", "ready"]
    assert page.log["requests"] == []
    assert page.log["errors"] == []


def test_tables_have_the_stores_rows(page, html, study):
    csvs = sorted((html.parent / "tables").glob("*.csv"))
    assert len(csvs) == 8  # Tables 3-10
    for csv in csvs:
        rows = page.locator(f'table[data-name="{csv.stem}"] tbody tr').count()
        assert rows == len(pd.read_csv(csv)), csv.stem
    missions = store_query(study, "SELECT count(*) FROM missions")[0][0]
    assert page.locator('table[data-name="missions"] tbody tr').count() == missions == 8
    assert page.evaluate("QM.viewer.missions.length") == missions


def test_filter_and_sort(page):
    table = 'table[data-name="table6_pl_et"]'
    box = page.locator("section#table6_pl_et input[type=search]")
    box.fill("s2")
    assert page.locator(f"{table} tbody tr:not([hidden])").count() == 2
    box.fill("")
    assert page.locator(f"{table} tbody tr:not([hidden])").count() == 4
    heading = page.locator(f"{table} thead th", has_text=re.compile(r"^pl_mean$"))
    heading.click()
    heading.click()  # descending
    col = page.evaluate(f"""(() => {{
        const t = document.querySelector('{table}');
        const i = [...t.tHead.rows[0].cells].findIndex((c) => c.textContent === 'pl_mean');
        return [...t.tBodies[0].rows].map((r) => Number(r.cells[i].dataset.v));
    }})()""")
    assert col == sorted(col, reverse=True)
    assert page.locator(f"{table} td.disagree").count() > 0  # ours is not the paper's


def test_another_mission_changes_the_view(page):
    before = scene(page, "[gd.dataset.mission, Array.from(gd.data[2].x)]")
    page.select_option("#v-algorithm", "mssa" if "momvo" in before[0] else "momvo")
    page.wait_for_function(f"document.getElementById('v-scene').dataset.mission !== "
                           f"'{before[0]}'")
    after = scene(page, "[gd.dataset.mission, Array.from(gd.data[2].x)]")
    assert after[0] != before[0] and after[1] != before[1]
    # a row of the missions table opens its mission too
    page.locator('table[data-name="missions"] tr[data-key="s1/momvo/1"]').click()
    page.wait_for_function("document.getElementById('v-scene').dataset.mission === "
                           "'s1/momvo/1'")
    assert page.input_value("#v-run") == "1" and page.input_value("#v-scenario") == "s1"


def test_the_scene_is_drawn_to_scale(page, study):
    """The same length per km on x, y and z, so the obstacles are spheres, not ellipsoids;
    the log rate the page names is the store's, read from its data."""
    per_km = scene(page, """(() => { const s = gd._fullLayout.scene, r = s.aspectratio;
        return ['x', 'y', 'z'].map((k) => r[k] / (s[k + 'axis'].range[1] -
                                                   s[k + 'axis'].range[0])); })()""")
    assert per_km == pytest.approx([per_km[0]] * 3, rel=1e-9)
    (dt,) = store_query(study, "SELECT median(dt) FROM (SELECT t_s - lag(t_s) OVER (PARTITION "
                        "BY scenario, algorithm, run ORDER BY t_s) AS dt FROM trajectories)")[0:1]
    assert page.evaluate("QM.viewer.logHz") == pytest.approx(1 / dt[0], rel=1e-6)


def test_time_slider_moves_the_obstacles(page):
    at0 = scene(page, "[gd.data[0].x[0], gd.data[0].y[0], gd.data[3].x.length]")
    page.evaluate("""(() => { const s = document.getElementById('v-time');
        s.value = Math.floor(s.max / 2); s.dispatchEvent(new Event('input')); })()""")
    mid = scene(page, "[gd.data[0].x[0], gd.data[0].y[0], gd.data[3].x.length]")
    assert mid[:2] != at0[:2]  # the spheres moved
    assert mid[2] > at0[2]  # and the flown-so-far path grew
    assert page.log["errors"] == []


def test_trajectory_decodes_to_the_store(page, study):
    rows = store_query(study, "SELECT t_s, x_m, y_m, z_m FROM trajectories WHERE scenario = "
                       "'s1' AND algorithm = 'momvo' AND run = 1 AND round(t_s, 6) IN "
                       "(0, 1, 2, 10) ORDER BY t_s")
    decoded = page.evaluate("""(() => {
        const m = QM.viewer.missions.find((x) => x.s === 's1' && x.a === 'momvo' && x.r === 1);
        const d = QM.track(m.track);
        return [0, 1, 2, 10].map((i) => [0, 1, 2].map((k) => d.km[3 * i + k] * 1000));
    })()""")
    assert len(rows) == 4
    for (_, *xyz), got in zip(rows, decoded, strict=True):
        assert got == pytest.approx(xyz, abs=0.26)  # quantised to 0.5 m


def test_screenshot(page, tmp_path):
    page.locator("#viewer").scroll_into_view_if_needed()
    page.wait_for_timeout(200)
    shot = tmp_path / "report.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000
    SHOT.parent.mkdir(exist_ok=True)
    page.evaluate("document.querySelector('nav').style.position = 'static'")  # not over it
    page.locator("#viewer").screenshot(path=str(SHOT))
    assert SHOT.stat().st_size > 10_000
