// Start-up: enhance the tables, draw the charts and the viewer, then mark the page ready
// (<html data-ready="true">, what the browser test and the benchmark wait for).
"use strict";
(() => {
  // Milestones in ms since navigation, for benchmarks/bench_report.py.
  QM.marks = { scripts: performance.now() };
  const data = JSON.parse(document.getElementById("report-data").textContent);
  QM.marks.data = performance.now();
  const done = () => {
    QM.marks.ready = performance.now();
    document.documentElement.dataset.ready = "true";
  };
  const fail = (e) => {
    document.documentElement.dataset.ready = "error";
    console.error("report: " + (e && e.stack ? e.stack : e));
  };
  try {
    QM.enhanceTables();
    QM.marks.tables = performance.now();
    const jobs = [];
    if (data.stats) jobs.push(QM.drawStats(data.stats).then(() => {
      QM.marks.stats = performance.now(); }));
    if (data.viewer && data.viewer.missions.length) jobs.push(QM.startViewer(data.viewer).then(
      () => { QM.marks.viewer = performance.now(); }));
    Promise.all(jobs).then(done, fail);
  } catch (e) {
    fail(e);
  }
})();
