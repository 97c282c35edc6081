// Every table.data becomes sortable (click a heading) and filterable (the box above it).
"use strict";
(() => {
  const value = (td) => {
    if (!td) return null;
    const v = td.dataset.v;
    if (v !== undefined && v !== "" && !isNaN(Number(v))) return Number(v);
    return td.textContent.trim().toLowerCase();
  };
  const compare = (a, b) => {
    if (a === b) return 0;
    if (a === null || a === "–") return 1;  // gaps last, whichever the direction
    if (b === null || b === "–") return -1;
    if (typeof a === "number" && typeof b === "number") return a - b;
    return String(a).localeCompare(String(b), "en", { numeric: true });
  };

  function enhance(table) {
    const body = table.tBodies[0];
    const rows = Array.from(body.rows);
    const box = QM.el("div", { class: "tablebox" });
    const bar = QM.el("div", { class: "toolbar" });
    const input = QM.el("input", { type: "search", placeholder: "filter rows (all words)",
                                   "aria-label": "filter rows" });
    const count = QM.el("span", { class: "count" });
    bar.append(input, count);
    table.before(bar);
    table.before(box);
    box.append(table);
    const show = () => {
      const words = input.value.toLowerCase().split(/\s+/).filter(Boolean);
      let shown = 0;
      for (const r of rows) {
        const text = r.textContent.toLowerCase();
        r.hidden = !words.every((w) => text.includes(w));
        if (!r.hidden) shown++;
      }
      count.textContent = `${shown} of ${rows.length} rows`;
      table.dataset.shown = shown;
    };
    input.addEventListener("input", show);
    table.querySelectorAll("thead th").forEach((th, col) => {
      th.addEventListener("click", () => {
        const dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
        table.querySelectorAll("thead th").forEach((h) => h.removeAttribute("aria-sort"));
        th.setAttribute("aria-sort", dir > 0 ? "ascending" : "descending");
        const keyed = rows.map((r, i) => [value(r.cells[col]), i, r]);
        keyed.sort((x, y) => {
          const c = compare(x[0], y[0]);
          return c === 0 ? x[1] - y[1] : (x[0] === null || y[0] === null ? c : dir * c);
        });
        body.append(...keyed.map((k) => k[2]));
      });
    });
    table.dataset.rows = rows.length;
    show();
  }

  QM.enhanceTables = () => document.querySelectorAll("table.data").forEach(enhance);
})();
