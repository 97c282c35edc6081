// Start-up: enhance the tables, draw the charts and the viewer, then mark the page ready
// (<html data-ready="true">, what the browser test and the benchmark wait for).
"use strict";
(() => {
  const data = JSON.parse(document.getElementById("report-data").textContent);
  const done = () => { document.documentElement.dataset.ready = "true"; };
  const fail = (e) => {
    document.documentElement.dataset.ready = "error";
    console.error("report: " + (e && e.stack ? e.stack : e));
  };
  try {
    QM.enhanceTables();
    const jobs = [];
    if (data.stats) jobs.push(QM.drawStats(data.stats));
    if (data.viewer && data.viewer.missions.length) jobs.push(QM.startViewer(data.viewer));
    Promise.all(jobs).then(done, fail);
  } catch (e) {
    fail(e);
  }
})();
