"""`report` on a finished study: build time split by phase, report.html's size, first render.

    .venv/bin/python benchmarks/bench_report.py [STUDY] [--no-render]   (default results/paper)

Targets: the whole build (Markdown and HTML) <= 5 s (issue 27; issue 16 asked 10 s),
report.html <= 8 MB, first render in headless Chromium <= 3 s (time from navigation to
<html data-ready="true">, which the page sets once its tables and charts are drawn; the
time until the mission viewer's 3-D scene is drawn too, <html data-viewer="ready">, is
printed beside it). The study is copied to a temporary folder first, so its own report/ is
left as it is; its report is built once to warm up, then timed twice: afresh (every figure
drawn, as a study's first report) and rebuilt over the unchanged store (figures copied from
the report before, analysis.painter). Wall and CPU seconds are both printed: on a shared
machine the wall clock includes other processes' turns, the CPU time does not. Prints;
asserts nothing.
"""

from __future__ import annotations

import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / "build" / "numba-cache"))

from pipeline.report import build_report  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
TARGETS = {"build_s": 5.0, "html_mb": 8.0, "render_s": 3.0}
TOP = 8  # the costliest figures printed


def verdict(value: float, target: float) -> str:
    return "met" if value <= target else "MISSED"


def first_render(html: Path, repeats: int = 3) -> tuple[list[float], list[float]] | str:
    """Seconds from navigation to the page's ready marks, per fresh page; or why not.

    The page books its marks itself (QM.marks, performance.now() since navigation): read from
    outside, the first mark would also wait for the viewer, which the page builds right after
    it on the same thread.
    """
    if not Path(CHROMIUM).exists():
        return f"no {CHROMIUM}"
    from playwright.sync_api import sync_playwright

    ready, viewer = [], []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        for _ in range(repeats):
            page = browser.new_page(viewport={"width": 1300, "height": 1000})
            page.route("**/*", lambda r: r.continue_() if r.request.url.startswith("file:")
                       else r.abort())
            page.goto(html.as_uri())
            page.wait_for_selector('html[data-viewer="ready"]', timeout=120_000)
            marks = page.evaluate("QM.marks")
            ready.append(marks["ready"] / 1e3)
            viewer.append(marks["viewer"] / 1e3)
            page.close()
        browser.close()
    print("  in-page marks (ms since navigation, last load): "
          + ", ".join(f"{k} {v:.0f}" for k, v in marks.items()))
    return ready, viewer


def timed(copy: Path, fresh: bool):
    """One build of ``copy``'s report, timed; ``fresh``: its earlier report removed first, so
    every figure is drawn (a study's first report), otherwise figures are reused."""
    if fresh:
        shutil.rmtree(copy / "report", ignore_errors=True)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu, wall = time.process_time(), time.perf_counter()
    built = build_report(copy)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    now = resource.getrusage(resource.RUSAGE_CHILDREN)
    kids = now.ru_utime + now.ru_stime - kids.ru_utime - kids.ru_stime
    what = "first report, every figure drawn" if fresh else "rebuilt, figures reused"
    print(f"  build ({what}): {wall:.2f} s wall (target <= {TARGETS['build_s']} s: "
          f"{verdict(wall, TARGETS['build_s'])}); CPU {cpu:.2f} s here and {kids:.2f} s in "
          "the figure processes")
    for name, s in built.watch.wall.items():
        print(f"    {name:<12} {s:6.2f} s wall {built.watch.cpu[name]:6.2f} s CPU")
    costs = sorted(built.figure_cpu.items(), key=lambda kv: -kv[1])
    print(f"  figures: {len(costs)} drawn, {sum(built.figure_cpu.values()):.2f} s CPU in all"
          + (f"; the {min(TOP, len(costs))} costliest:" if costs else ""))
    for name, s in costs[:TOP]:
        print(f"    {name:<36} {s:6.2f} s CPU")
    return built


def main() -> None:
    args = [a for a in sys.argv[1:] if a != "--no-render"]
    study = Path(args[0] if args else ROOT / "results" / "paper")
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / study.name
        shutil.copytree(study, copy, ignore=shutil.ignore_patterns("report"))
        build_report(copy)  # warm: imports, numba cache, OS file cache
        print(f"report of {study}, load average {os.getloadavg()[0]:.1f} on "
              f"{os.cpu_count()} cores")
        timed(copy, fresh=True)
        built = timed(copy, fresh=False)
        size = built.html.stat().st_size / 1e6
        print(f"  {built.status}; report.html: {size:.2f} MB (target <= {TARGETS['html_mb']} "
              f"MB); report.md {built.path.stat().st_size / 1e3:.0f} kB")
        if "--no-render" in sys.argv:
            return
        render = first_render(built.html)
        if isinstance(render, str):
            print(f"  first render: not measured ({render})")
        else:
            ready, viewer = render
            print(f"  first render: {min(ready):.2f} s best, {max(ready):.2f} s worst of "
                  f"{len(ready)} (target <= {TARGETS['render_s']} s); mission viewer drawn "
                  f"at {min(viewer):.2f} s best, {max(viewer):.2f} s worst")


if __name__ == "__main__":
    main()
