// Start-up: enhance the tables and draw the charts, then mark the page ready
// (<html data-ready="true">); the mission viewer, whose WebGL scene costs most, is built
// next, when the browser is idle or the reader scrolls near it (<html data-viewer="ready">).
// The browser test and benchmarks/bench_report.py wait for these marks.
"use strict";
(() => {
  // Milestones in ms since navigation, for benchmarks/bench_report.py.
  QM.marks = { scripts: performance.now() };
  const data = JSON.parse(document.getElementById("report-data").textContent);
  const root = document.documentElement;
  const mark = (name) => { QM.marks[name] = performance.now(); };
  const fail = (e) => {
    root.dataset.ready = "error";
    console.error("report: " + (e && e.stack ? e.stack : e));
  };

  function viewerSoon(viewer) {
    let started = false;
    const go = () => {
      if (started) return;
      started = true;
      QM.startViewer(viewer).then(() => { mark("viewer"); root.dataset.viewer = "ready"; },
                                  fail);
    };
    const near = new IntersectionObserver((seen) => {
      if (seen.some((e) => e.isIntersecting)) { near.disconnect(); go(); }
    }, { rootMargin: "600px" });
    near.observe(QM.$("viewer"));
    if (window.requestIdleCallback) requestIdleCallback(go, { timeout: 1000 });
    else setTimeout(go, 100);
  }

  try {
    QM.enhanceTables();
    mark("tables");
    const first = data.stats ? QM.drawStats(data.stats) : Promise.resolve();
    first.then(() => {
      mark("ready");
      root.dataset.ready = "true";
      if (data.viewer && data.viewer.missions.length) viewerSoon(data.viewer);
    }, fail);
  } catch (e) {
    fail(e);
  }
})();
