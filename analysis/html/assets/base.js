// Helpers every part of the page uses: elements, numbers, the data's compact encodings.
"use strict";
window.QM = (() => {
  const QM = {};
  QM.$ = (id) => document.getElementById(id);
  QM.el = (tag, attrs = {}, text = "") => {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text) e.textContent = text;
    return e;
  };
  // Plotly's options for every chart: no logo link, no cloud export.
  QM.config = { displaylogo: false, responsive: true,
                modeBarButtonsToRemove: ["sendDataToCloud", "toImage"] };
  // The report's algorithm colours (matplotlib's tab10 in the paper's order, as figures.py).
  const TAB10 = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"];
  const ORDER = ["mssa", "momvo", "mogwo", "nsga2", "mopso"];
  QM.color = (alg) => TAB10[ORDER.indexOf(alg) >= 0 ? ORDER.indexOf(alg) : 5];
  QM.num = (v, digits = 3) =>
    v === null || v === undefined ? "–" : typeof v === "string" ? v : Number(v).toFixed(digits);

  // base64 -> typed array (the bytes are little-endian, as every browser's typed arrays).
  QM.typed = (b64, Type) => {
    const s = atob(b64);
    const bytes = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
    return new Type(bytes.buffer);
  };
  const INTS = { i1: Int8Array, i2: Int16Array, i4: Int32Array };
  // analysis/html/encode.py track(): first row plus interleaved x, y, z deltas, in quanta.
  QM.track = (tr) => {
    const d = QM.typed(tr.deltas, INTS[tr.type]);
    const n = d.length / 3 + 1;
    const km = new Float64Array(3 * n);
    const q = tr.first.slice();
    const scale = tr.res / 1000;
    for (let i = 0; i < n; i++) {
      if (i > 0) for (let k = 0; k < 3; k++) q[k] += d[3 * (i - 1) + k];
      for (let k = 0; k < 3; k++) km[3 * i + k] = q[k] * scale;
    }
    return { n, km };
  };
  // Obstacle centres at time t: c0 + v t + a t^2 / 2 (analysis.figures.obstacle_centers).
  QM.centers = (sc, t) => sc.c0.map((c, j) => c.map((c0, k) =>
    c0 + sc.v[j][k] * t + 0.5 * sc.a[j][k] * t * t));
  return QM;
})();
