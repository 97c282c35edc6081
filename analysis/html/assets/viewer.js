// The mission viewer: pick a mission, replay it in 3-D with the obstacles where they are at
// the slider's time, its clearance to every obstacle beneath, its first-step archive beside.
"use strict";
(() => {
  const SPHERE = (() => {  // a unit sphere as a triangle mesh, shared by every obstacle
    const nu = 18, nv = 10, pts = [], tri = [];
    for (let j = 0; j <= nv; j++) {
      const v = Math.PI * j / nv;
      for (let i = 0; i < nu; i++) {
        const u = 2 * Math.PI * i / nu;
        pts.push([Math.cos(u) * Math.sin(v), Math.sin(u) * Math.sin(v), Math.cos(v)]);
      }
    }
    for (let j = 0; j < nv; j++) for (let i = 0; i < nu; i++) {
      const a = j * nu + i, b = j * nu + (i + 1) % nu, c = a + nu, d = b + nu;
      tri.push([a, c, b], [b, c, d]);
    }
    return { pts, tri };
  })();

  function spheres(sc, t) {
    const x = [], y = [], z = [], i = [], j = [], k = [];
    QM.centers(sc, t).forEach((c, n) => {
      const r = sc.r[n], base = n * SPHERE.pts.length;
      for (const p of SPHERE.pts) { x.push(c[0] + r * p[0]); y.push(c[1] + r * p[1]);
                                    z.push(c[2] + r * p[2]); }
      for (const q of SPHERE.tri) { i.push(base + q[0]); j.push(base + q[1]);
                                    k.push(base + q[2]); }
    });
    return { x, y, z, i, j, k };
  }

  // One mission decoded for drawing; cached, since a reader goes back and forth.
  function decode(m) {
    const wp = m.wp ? QM.typed(m.wp, Float32Array) : new Float32Array(0);
    const tr = m.track ? QM.track(m.track) : { n: 0, km: new Float64Array(0) };
    const t = Array.from({ length: tr.n }, (_, i) => (i < tr.n - 1 ? i / QM.viewer.hz
                                                                   : m.track.end));
    const col = (k) => Array.from({ length: tr.n }, (_, i) => tr.km[3 * i + k]);
    const front = m.front ? QM.typed(m.front, Float32Array) : new Float32Array(0);
    return { t, x: col(0), y: col(1), z: col(2), wp, front,
             flags: m.frontFlags || "", end: m.track ? m.track.end : 0 };
  }

  function clearances(sc, d) {  // per obstacle, at the page's samples (km)
    return sc.c0.map((_, j) => d.t.map((t, i) => {
      const c = QM.centers(sc, t)[j];
      return Math.hypot(d.x[i] - c[0], d.y[i] - c[1], d.z[i] - c[2]) - sc.r[j];
    }));
  }

  const V = { cache: new Map(), key: null, t: 0, timer: null };

  function sceneTraces(sc, m, d) {
    const start = sc.start, goal = sc.goal;
    const n = d.wp.length / 4;
    const wx = [start[0]], wy = [start[1]], wz = [start[2]], feas = [true];
    for (let i = 0; i < n; i++) {
      wx.push(d.wp[4 * i + 1]); wy.push(d.wp[4 * i + 2]); wz.push(d.wp[4 * i + 3]);
      feas.push((m.wpFeasible || "")[i] !== "0");
    }
    return [
      { type: "mesh3d", name: "obstacles (radius R)", ...spheres(sc, 0), color: "#d62728",
        opacity: 0.3, flatshading: true, hoverinfo: "skip", showlegend: true },
      { type: "scatter3d", mode: "lines+markers", name: "planned waypoints", x: wx, y: wy, z: wz,
        line: { color: "#555", width: 3, dash: "dash" },
        marker: { size: 3, color: feas.map((f) => (f ? "#555" : "#d62728")) } },
      { type: "scatter3d", mode: "lines", name: "flown (whole)", x: d.x, y: d.y, z: d.z,
        line: { color: "#1f77b4", width: 2 }, opacity: 0.35, hoverinfo: "skip" },
      { type: "scatter3d", mode: "lines", name: "flown so far", x: d.x.slice(0, 1),
        y: d.y.slice(0, 1), z: d.z.slice(0, 1), line: { color: "#1f77b4", width: 6 } },
      { type: "scatter3d", mode: "markers", name: "drone", x: d.x.slice(0, 1),
        y: d.y.slice(0, 1), z: d.z.slice(0, 1),
        marker: { size: 5, color: "#0b3d91", symbol: "diamond" } },
      { type: "scatter3d", mode: "markers+text", name: "start, goal", showlegend: false,
        x: [start[0], goal[0]], y: [start[1], goal[1]], z: [start[2], goal[2]],
        text: ["start", "goal"], marker: { size: 5, color: ["green", "black"] } },
    ];
  }

  function sceneLayout(sc, d, key) {
    const xs = [sc.start[0], sc.goal[0], ...d.x], ys = [sc.start[1], sc.goal[1], ...d.y];
    const lo = [Math.min(...xs) - 1.5, Math.min(...ys) - 1.5, sc.z[0]];
    const hi = [Math.max(...xs) + 1.5, Math.max(...ys) + 1.5, Math.max(sc.z[1], ...d.z)];
    const span = lo.map((l, k) => hi[k] - l), top = Math.max(...span);
    const axis = (k, t) => ({ title: { text: t }, range: [lo[k], hi[k]], autorange: false });
    return { height: 520, margin: { t: 0, r: 0, b: 0, l: 0 }, uirevision: key,
             legend: { x: 0, y: 1, bgcolor: "rgba(255,255,255,0.7)" },
             scene: { xaxis: axis(0, "x (km)"), yaxis: axis(1, "y (km)"), zaxis: axis(2, "z (km)"),
                      aspectmode: "manual",  // true proportions: spheres look like spheres
                      aspectratio: { x: span[0] / top, y: span[1] / top, z: span[2] / top },
                      camera: { eye: { x: -0.62, y: -1.2, z: 0.72 } } } };
  }

  function frontPlot(m, d) {
    const groups = { feasible: [[], []], infeasible: [[], []], chosen: [[], []] };
    let chosenFeasible = true;
    for (let i = 0; i < d.flags.length; i++) {
      const f = Number(d.flags[i]), p = [d.front[2 * i], d.front[2 * i + 1]];
      const g = f & 2 ? "chosen" : f & 1 ? "feasible" : "infeasible";
      if (f & 2) chosenFeasible = Boolean(f & 1);
      groups[g][0].push(p[0]); groups[g][1].push(p[1]);
    }
    const feasible = d.flags.split("").filter((f) => Number(f) & 1).length;
    const traces = [
      { mode: "markers", name: "feasible member", x: groups.feasible[0], y: groups.feasible[1],
        marker: { color: QM.color(m.a), size: 6 } },
      { mode: "markers", name: "infeasible member", x: groups.infeasible[0],
        y: groups.infeasible[1], marker: { color: "#999", size: 6, symbol: "x" } },
      { mode: "markers", x: groups.chosen[0], y: groups.chosen[1],
        name: chosenFeasible ? "TOPSIS choice" : "least-violating fallback (none feasible)",
        marker: { color: "#d62728", size: 15, symbol: "star", line: { color: "#000", width: 1 } } },
    ];
    return Plotly.react(QM.$("v-front"), traces, {
      height: 520, margin: { t: 40, r: 10, b: 50, l: 60 },
      title: { text: `First-step archive: ${d.flags.length} members, ${feasible} feasible`,
               font: { size: 13 } },
      xaxis: { title: { text: "f1: length via the waypoint to the goal (km)" } },
      yaxis: { title: { text: "f2: turning angle (rad)" } },
      legend: { orientation: "h", y: -0.2 } }, QM.config);
  }

  function clearancePlot(sc, m, d) {
    const curves = clearances(sc, d);
    const traces = curves.map((c, j) => ({ mode: "lines", name: `obstacle ${j + 1}`, x: d.t,
                                           y: c, line: { width: 1.2 } }));
    let best = null;
    m.closest.forEach(([g, t], j) => { if (g !== null && (best === null || g < best.g))
      best = { g, t, j }; });
    const shapes = [{ type: "line", xref: "paper", x0: 0, x1: 1, y0: 0, y1: 0,
                      line: { color: "#d62728", dash: "dot" } },
                    { type: "line", yref: "paper", x0: 0, x1: 0, y0: 0, y1: 1,
                      line: { color: "#0b3d91", width: 1.5 } }];
    const annotations = [];
    if (best) {
      const log = QM.viewer.logHz ? `${QM.viewer.logHz} Hz log` : "full log";
      traces.push({ mode: "markers", name: `minimum (${log})`, x: [best.t], y: [best.g],
                    marker: { size: 11, color: "#d62728", symbol: "circle-open",
                              line: { width: 3 } } });
      annotations.push({ x: best.t, y: best.g, ax: 30, ay: -40, xanchor: "left",
                         font: { size: 12 }, bgcolor: "rgba(255,255,255,0.8)",
        text: `min ${best.g.toFixed(3)} km at t = ${best.t.toFixed(1)} s (obstacle ${best.j + 1})` });
    }
    const top = Math.max(4, (best ? best.g : 0) + 1);
    return Plotly.react(QM.$("v-clearance"), traces, {
      height: 300, margin: { t: 20, r: 10, b: 45, l: 60 }, shapes, annotations,
      xaxis: { title: { text: "t (s)" }, range: [0, d.end] },
      yaxis: { title: { text: "clearance to the surface (km)" },
               range: [Math.min(-0.2, best ? best.g - 0.2 : 0), top] },
      legend: { font: { size: 10 } } }, QM.config);
  }

  // Move every time-dependent part to time t: obstacles, flown-so-far, drone, cursor.
  // `drawn`: the 3-D view already shows time t (a mission just drawn at t = 0), so it is not
  // redrawn; software WebGL (a headless browser) pays for every frame.
  function setTime(t, drawn = false) {
    const m = V.mission, d = V.data, sc = QM.viewer.scenarios[m.s];
    V.t = Math.max(0, Math.min(t, d.end));
    let n = 0;
    while (n < d.t.length && d.t[n] <= V.t + 1e-9) n++;
    const last = Math.max(n - 1, 0);
    if (!drawn && V.gl) {
      const sp = spheres(sc, V.t);
      Plotly.restyle(QM.$("v-scene"), { x: [sp.x, d.x.slice(0, n), [d.x[last]]],
                                       y: [sp.y, d.y.slice(0, n), [d.y[last]]],
                                       z: [sp.z, d.z.slice(0, n), [d.z[last]]] }, [0, 3, 4]);
    }
    Plotly.relayout(QM.$("v-clearance"), { "shapes[1].x0": V.t, "shapes[1].x1": V.t });
    QM.$("v-time").value = V.t;
    QM.$("v-clock").textContent = `t = ${V.t.toFixed(0)} s of ${d.end.toFixed(0)} s`;
    QM.$("v-scene").dataset.time = V.t;
  }

  function summary(m) {
    const i = m.info, parts = [`<strong>${m.s} · ${QM.viewer.labels[m.a] || m.a} · run ${m.r}</strong>`];
    const say = (k, label, unit = "", digits = 3) => {
      if (i[k] !== undefined && i[k] !== null) parts.push(`${label} ${typeof i[k] === "boolean" ?
        (i[k] ? "yes" : "no") : typeof i[k] === "number" ? i[k].toFixed(digits) : i[k]}${unit}`);
    };
    say("status", "status");
    say("success", "success");
    say("reached_goal", "reached goal");
    say("path_length_km", "path", " km");
    say("straight_line_km", "straight line", " km");
    say("flight_time_s", "flight", " s", 1);
    say("planned_min_clearance_km", "planned min clearance", " km");
    say("flown_min_clearance_km", "flown min clearance", " km");
    say("collisions_flown", "spheres entered", "", 0);
    say("infeasible_steps", "infeasible steps", "", 0);
    QM.$("v-summary").innerHTML = parts.join(" · ");
  }

  function fill(select, values, labels, keep) {
    select.textContent = "";
    values.forEach((v) => select.append(QM.el("option", { value: v }, labels ? labels(v) : v)));
    if (values.includes(keep)) select.value = keep;
  }

  function syncSelectors(m) {
    const ms = QM.viewer.missions;
    fill(QM.$("v-scenario"), [...new Set(ms.map((x) => x.s))], null, m.s);
    fill(QM.$("v-algorithm"), [...new Set(ms.filter((x) => x.s === m.s).map((x) => x.a))],
         (a) => QM.viewer.labels[a] || a, m.a);
    fill(QM.$("v-run"), ms.filter((x) => x.s === m.s && x.a === m.a).map((x) => String(x.r)),
         null, String(m.r));
  }

  function show(key) {
    const m = QM.viewer.missions.find((x) => `${x.s}/${x.a}/${x.r}` === key);
    if (!m) return Promise.resolve();
    pause();
    if (!V.cache.has(key)) V.cache.set(key, decode(m));
    V.key = key; V.mission = m; V.data = V.cache.get(key);
    const sc = QM.viewer.scenarios[m.s], d = V.data;
    syncSelectors(m);
    summary(m);
    const slider = QM.$("v-time");
    slider.max = Math.ceil(d.end);
    document.querySelectorAll('table[data-name="missions"] tr.current')
      .forEach((r) => r.classList.remove("current"));
    const rowEl = document.querySelector(`table[data-name="missions"] tr[data-key="${key}"]`);
    if (rowEl) rowEl.classList.add("current");
    QM.$("v-scene").dataset.mission = key;
    return Promise.all([
      V.gl ? Plotly.react(QM.$("v-scene"), sceneTraces(sc, m, d), sceneLayout(sc, d, m.s),
                          QM.config) : null,
      frontPlot(m, d), clearancePlot(sc, m, d)]).then(() => setTime(0, true));
  }

  function pick() {  // the selectors changed: the first mission that matches them
    const s = QM.$("v-scenario").value, a = QM.$("v-algorithm").value, r = QM.$("v-run").value;
    const ms = QM.viewer.missions;
    const m = ms.find((x) => x.s === s && x.a === a && String(x.r) === r) ||
              ms.find((x) => x.s === s && x.a === a) || ms.find((x) => x.s === s);
    return show(`${m.s}/${m.a}/${m.r}`);
  }

  function pause() {
    if (V.timer) cancelAnimationFrame(V.timer);
    V.timer = null;
    QM.$("v-play").textContent = "Play";
  }

  function play() {
    if (V.timer) return pause();
    if (V.t >= V.data.end) setTime(0);
    QM.$("v-play").textContent = "Pause";
    let last = performance.now();
    const step = (now) => {
      const speed = Number(QM.$("v-speed").value);
      setTime(V.t + speed * (now - last) / 1000);
      last = now;
      if (V.t >= V.data.end) return pause();
      V.timer = requestAnimationFrame(step);
    };
    V.timer = requestAnimationFrame(step);
  }

  QM.startViewer = (data) => {
    QM.viewer = data;
    V.gl = Boolean(document.createElement("canvas").getContext("webgl"));
    if (!V.gl) {
      QM.$("v-scene").textContent = "This browser offers no WebGL, so the 3-D view is off; " +
        "the clearance against time and the first-step archive still follow the mission.";
    }
    ["v-scenario", "v-algorithm", "v-run"].forEach((id) =>
      QM.$(id).addEventListener("change", pick));
    QM.$("v-time").addEventListener("input", (e) => { pause(); setTime(Number(e.target.value)); });
    QM.$("v-play").addEventListener("click", play);
    const table = document.querySelector('table[data-name="missions"]');
    if (table) {
      const open = (e) => {
        const tr = e.target.closest("tr[data-key]");
        if (tr && (e.type === "click" || e.key === "Enter")) {
          show(tr.dataset.key);
          QM.$("viewer").scrollIntoView({ behavior: "smooth" });
        }
      };
      table.addEventListener("click", open);
      table.addEventListener("keydown", open);
    }
    QM.show = show;
    return show(data.default);
  };
})();
