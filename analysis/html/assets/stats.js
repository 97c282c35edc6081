// The statistics' charts: box plots of the runs, critical-difference diagrams, convergence.
"use strict";
(() => {
  // One chart, the quantity chosen above it; per scenario one box per algorithm, runs as dots.
  function boxes(root, data) {
    if (!data.length) { root.textContent = "No run-level values in this store."; return null; }
    const pick = QM.el("select", { id: "box-quantity", "aria-label": "quantity" });
    data.forEach((q, i) => pick.append(QM.el("option", { value: i }, q.label)));
    const plot = QM.el("div", { class: "plot", id: "box-plot" });
    root.append(QM.el("label", {}, "Quantity "), pick, plot);
    const draw = () => {
      const q = data[Number(pick.value)];
      const traces = q.series.map((s) => ({
        type: "box", name: s.label, x: s.scenario, y: s.value, boxpoints: "all",
        jitter: 0.4, pointpos: 0, marker: { color: QM.color(s.algorithm), size: 4 },
        text: s.run.map((r) => `run ${r}`), hovertemplate: "%{x} run %{text}: %{y}<extra>" +
          s.label + "</extra>" }));
      return Plotly.react(plot, traces, {
        boxmode: "group", height: 440, margin: { t: 50, r: 10, b: 45, l: 70 },
        yaxis: { title: { text: q.label + (q.lowerBetter ? " (lower is better)" :
                                           " (higher is better)") } },
        xaxis: { title: { text: "scenario" } },
        legend: { orientation: "h", x: 0, y: 1.02, yanchor: "bottom" } }, QM.config);
    };
    pick.addEventListener("change", draw);
    return draw();
  }

  // Demsar's diagram as SVG: mean ranks on an axis, rank 1 (best) on the left; bars join
  // algorithms whose ranks lie within the Nemenyi CD (the groups analysis.figures computes).
  function cdDiagram(d) {
    const k = d.ranks.length, W = 720, left = 150, right = W - 150;
    const x = (r) => left + (right - left) * (r - 1) / Math.max(k - 1, 1);
    const half = Math.ceil(k / 2), H = 76 + 24 * half;
    const parts = [`<line x1="${x(1)}" y1="40" x2="${x(k)}" y2="40" stroke="#000"/>`];
    for (let r = 1; r <= k; r++) {
      parts.push(`<line x1="${x(r)}" y1="34" x2="${x(r)}" y2="40" stroke="#000"/>`,
                 `<text x="${x(r)}" y="30" text-anchor="middle" font-size="12">${r}</text>`);
    }
    const cdEnd = Math.min(1 + d.cd, k);
    const wide = 1 + d.cd > k ? " (wider than the whole range)" : "";
    parts.push(`<text x="${x(1)}" y="11" font-size="12" fill="#c62828">` +
               `CD = ${d.cd.toFixed(3)}${wide}</text>`,
               `<line x1="${x(1)}" y1="17" x2="${x(cdEnd)}" y2="17" stroke="#c62828" ` +
               `stroke-width="3"/>`);
    d.algorithms.forEach((a, i) => {
      const onLeft = i < half, y = 70 + 24 * (onLeft ? i : k - 1 - i);
      const xt = onLeft ? left - 10 : right + 10;
      parts.push(`<polyline points="${x(d.ranks[i])},40 ${x(d.ranks[i])},${y} ${xt},${y}" ` +
                 `fill="none" stroke="#333"/>`,
                 `<text x="${onLeft ? xt - 4 : xt + 4}" y="${y + 4}" font-size="12" ` +
                 `text-anchor="${onLeft ? "end" : "start"}">${a} (${d.ranks[i].toFixed(2)})</text>`);
    });
    d.groups.forEach(([i, j], g) => {
      const y = 50 + 6 * g;
      parts.push(`<line x1="${x(d.ranks[i]) - 4}" y1="${y}" x2="${x(d.ranks[j]) + 4}" ` +
                 `y2="${y}" stroke="#111" stroke-width="4"/>`);
    });
    return `<svg viewBox="0 0 ${W} ${H}" role="img" aria-label="critical difference, ` +
           `${d.title}">${parts.join("")}</svg>`;
  }

  function cds(root, list) {
    if (!list.length) { root.textContent = "No Friedman test in this store."; return; }
    for (const d of list) {
      const fig = QM.el("figure", { class: "cd" });
      fig.innerHTML = cdDiagram(d);
      fig.append(QM.el("figcaption", {}, `${d.title}: mean ranks over the ` +
        `${d.blocks || "scenarios"} ` +
        "(1 = best); a bar joins algorithms the Nemenyi test does not separate."));
      root.append(fig);
    }
  }

  // Median over the runs per iteration, the quartiles as a band, per algorithm.
  function convergence(root, data) {
    if (!data || !data.curves.length) return null;
    root.textContent = "";
    const scen = [...new Set(data.curves.map((c) => c.scenario))];
    const inds = [...new Set(data.curves.map((c) => c.indicator))];
    const ps = QM.el("select", { "aria-label": "scenario" });
    scen.forEach((s) => ps.append(QM.el("option", { value: s }, s)));
    const pi = QM.el("select", { "aria-label": "indicator" });
    inds.forEach((s) => pi.append(QM.el("option", { value: s }, s)));
    if (inds.includes("hv")) pi.value = "hv";  // the indicator Table 4 reports
    const plot = QM.el("div", { class: "plot" });
    root.append(QM.el("label", {}, "Scenario "), ps, QM.el("label", {}, " Indicator "), pi, plot);
    const draw = () => {
      const traces = [];
      for (const c of data.curves) {
        if (c.scenario !== ps.value || c.indicator !== pi.value) continue;
        const col = QM.color(c.algorithm);
        traces.push({ x: c.x, y: c.q75, mode: "lines", line: { width: 0, color: col },
                      showlegend: false, hoverinfo: "skip" },
                    { x: c.x, y: c.q25, mode: "lines", line: { width: 0, color: col },
                      fill: "tonexty", fillcolor: col + "33", showlegend: false,
                      hoverinfo: "skip" },
                    { x: c.x, y: c.median, mode: "lines", name: c.label, line: { color: col } });
      }
      return Plotly.react(plot, traces, { height: 380, margin: { t: 20, r: 10, b: 40, l: 60 },
        xaxis: { title: { text: data.x + " (median over the runs at each snapshot)" } },
        yaxis: { title: { text: pi.value + " (median and quartiles over the runs)" } } },
        QM.config);
    };
    ps.addEventListener("change", draw);
    pi.addEventListener("change", draw);
    return draw();
  }

  QM.drawStats = (stats) => Promise.all([
    boxes(QM.$("boxes"), stats.boxes), cds(QM.$("cd"), stats.cd),
    QM.$("benchmark-cd") && cds(QM.$("benchmark-cd"), stats.benchmarkCd || []),
    convergence(QM.$("convergence"), stats.convergence)]);
})();
