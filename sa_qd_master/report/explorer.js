// sa-qd archive explorer: draws the runs in the page's JSON (script#sa-qd-data) with plotly.js.
// One coloured cell per elite (its archive cell, by assessment or another measure); a click
// selects that cell in every run and opens the panel with each run's elite there.
(function () {
  "use strict";
  const timings = {script_start: performance.now()};
  const DATA = JSON.parse(document.getElementById("sa-qd-data").textContent);
  timings.data_parsed = performance.now();
  const RUNS = DATA.runs;
  const CLASSES = DATA.outcome_classes;
  const CLASS_COLOURS = {"reached": "#2ca02c", "wrong goal": "#9467bd", "collision": "#d62728",
                         "time-out": "#ff7f0e", "time-out (class unknown)": "#7f7f7f"};
  const GOAL_COLOURS = ["#2ca02c", "#ff7f0e", "#9467bd"];
  const state = {layer: {}, hidden: new Set(), colour: "a", view: "archives", selected: null};
  const $ = (id) => document.getElementById(id);
  const el = (tag, attrs, text) => {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    return e;
  };
  const fmt = (v, d) => (v === null || v === undefined ? "n/a" : Number(v).toFixed(d === undefined ? 4 : d));
  const cellKey = (cell) => cell.join(",");
  // a flat list of rows of `stride` ints, each row the difference from the one before -> the values
  const undelta = (arr, stride) => {
    const out = arr.slice();
    for (let k = stride; k < out.length; k++) out[k] += out[k - stride];
    return out;
  };
  const sameGrid = RUNS.every((r) => r.space.name === RUNS[0].space.name &&
                                    cellKey(r.dims) === cellKey(RUNS[0].dims));
  // an elite's trace with its rows as values (decoded when its panel is first drawn, not at load)
  const decoded = new WeakSet();
  function traceOf(e) {
    const tr = e.trace;
    if (tr && !decoded.has(tr)) {
      tr.t = undelta(tr.t, 1);
      tr.ee = undelta(tr.ee, 2);
      if (tr.belief) tr.belief = undelta(tr.belief, e.scenario.goals.length);
      decoded.add(tr);
    }
    return tr;
  }
  for (const r of RUNS) {
    r.byCell = new Map();
    for (const [i, e] of r.elites.entries()) r.byCell.set(cellKey(e.cell), i);
  }

  // --- controls ---------------------------------------------------------------------
  const first = RUNS[0];
  const controls = $("controls");
  for (let d = 2; d < first.dims.length; d++) {
    const m = first.space.measures[d];
    state.layer[d] = 0;
    const sel = el("select", {id: "layer-select-" + d});
    const w = (m.hi - m.lo) / m.bins;
    for (let b = 0; b < m.bins; b++) {
      const label = m.name === "collision" ? (b === 0 ? "no collision" : "collision") :
        `[${fmt(m.lo + b * w, 3)}, ${fmt(m.lo + (b + 1) * w, 3)})`;
      sel.appendChild(el("option", {value: String(b)}, `${m.name}: ${label}`));
    }
    sel.addEventListener("change", () => { state.layer[d] = Number(sel.value); drawAll(); });
    const lab = el("label", {}, "layer ");
    lab.appendChild(sel);
    controls.appendChild(lab);
  }
  const colourNames = new Set();
  for (const r of RUNS) for (const e of r.elites) for (const k of Object.keys(e.other || {})) colourNames.add(k);
  const colourSel = el("select", {id: "colour-select"});
  colourSel.appendChild(el("option", {value: "a"}, "assessment [s]"));
  for (const k of [...colourNames].sort()) colourSel.appendChild(el("option", {value: k}, k));
  colourSel.addEventListener("change", () => { state.colour = colourSel.value; drawAll(); });
  const colourLab = el("label", {}, "colour ");
  colourLab.appendChild(colourSel);
  controls.appendChild(colourLab);
  const present = new Set();
  for (const r of RUNS) for (const e of r.elites) present.add(e.outcome);
  const filter = el("span", {id: "outcome-filter"}, "outcomes: ");
  for (const c of [...CLASSES, "time-out (class unknown)"]) {
    if (!present.has(c)) continue;
    const box = el("input", {type: "checkbox", value: c, id: "outcome-" + c.replace(/[^a-z]+/g, "-")});
    box.checked = true;
    box.addEventListener("change", () => {
      if (box.checked) state.hidden.delete(c); else state.hidden.add(c);
      drawAll();
    });
    const lab = el("label", {class: "outcome", style: "border-color:" + CLASS_COLOURS[c]});
    lab.appendChild(box);
    lab.appendChild(document.createTextNode(" " + c));
    filter.appendChild(lab);
  }
  controls.appendChild(filter);
  if (RUNS.length > 1) {
    const view = el("select", {id: "view-select"});
    view.appendChild(el("option", {value: "archives"}, "archives side by side"));
    view.appendChild(el("option", {value: "difference"}, "difference (run − first run)"));
    view.addEventListener("change", () => { state.view = view.value; drawAll(); });
    const lab = el("label", {}, "view ");
    lab.appendChild(view);
    controls.appendChild(lab);
  }

  // --- archives ---------------------------------------------------------------------
  const grid = $("archives");
  const plots = RUNS.map((r, i) => {
    const box = el("div", {class: "run"});
    const h = el("h2", {}, r.name);
    const sub = el("div", {class: "sub"}, `${r.elites.length} elites, ${r.evaluations} evaluations, ` +
      (r.rerun ? `every elite re-run in-process (${r.rerun.mismatches} differ from the log)` :
                 "not re-run (no paths)") + ` — ${r.path}`);
    const div = el("div", {id: "archive-" + i, class: "archive"});
    box.append(h, sub, div);
    grid.appendChild(box);
    return div;
  });

  function inLayer(cell) {
    for (let d = 2; d < cell.length; d++) if (cell[d] !== state.layer[d]) return false;
    return true;
  }
  function binBox(r, d, b) {
    const m = r.space.measures[d];
    const w = (m.hi - m.lo) / m.bins;
    return [m.lo + b * w, w];
  }
  function value(e) { return state.colour === "a" ? e.a : (e.other || {})[state.colour]; }
  function hover(r, e) {
    const ms = r.space.measures.map((m, d) => `${m.name}: ${fmt(e.m[d], 4)}`).join("<br>");
    const other = Object.entries(e.other || {}).map(([k, v]) => `${k}: ${fmt(v, 4)}`).join("<br>");
    return `evaluation ${e.id}<br>assessment: ${fmt(e.a, 3)} s<br>outcome: ${e.outcome}<br>${ms}` +
      (other ? "<br>" + other : "");
  }
  function colourRange() {
    if (state.colour === "a") return [0, Math.max(...RUNS.map((r) => r.time_limit))];
    const vals = [];
    for (const r of RUNS) for (const e of r.elites) { const v = value(e); if (v !== null && v !== undefined) vals.push(v); }
    return vals.length ? [Math.min(...vals), Math.max(...vals)] : [0, 1];
  }
  function axes(r) {
    const m0 = r.space.measures[0];
    const m1 = r.space.measures.length > 1 ? r.space.measures[1] : {name: "", lo: 0, hi: 1, bins: 1};
    return {
      xaxis: {title: {text: m0.name}, range: [m0.lo, m0.hi], zeroline: false},
      yaxis: {title: {text: m1.name}, range: [m1.lo, m1.hi], zeroline: false},
    };
  }
  // One heatmap per archive layer: cell (row = bin of measure 1, column = bin of measure 0)
  // holds its elite's value; empty cells are gaps. customdata: the elite's index in r.elites.
  function cellTrace(r, items, values, range, scale, title, hoverOf) {
    const nx = r.dims[0], ny = r.dims.length > 1 ? r.dims[1] : 1;
    const centres = (d, n) => Array.from({length: n}, (_, b) => { const [lo, w] = binBox(r, d, b); return lo + w / 2; });
    const xs = centres(0, nx), ys = ny > 1 || r.dims.length > 1 ? centres(1, ny) : [0.5];
    const z = Array.from({length: ny}, () => new Array(nx).fill(null));
    const text = Array.from({length: ny}, () => new Array(nx).fill(""));
    const cd = Array.from({length: ny}, () => new Array(nx).fill(-1));
    items.forEach(([idx, e], k) => {
      const row = e.cell.length > 1 ? e.cell[1] : 0, col = e.cell[0];
      z[row][col] = values[k]; text[row][col] = hoverOf(e, k); cd[row][col] = idx;
    });
    return {type: "heatmap", x: xs, y: ys, z: z, text: text, customdata: cd, hoverongaps: false,
            hovertemplate: "%{text}<extra></extra>", colorscale: scale, zmin: range[0], zmax: range[1],
            colorbar: {title: {text: title}, thickness: 12}, name: r.name};
  }
  function highlight(r) {
    if (!state.selected || !inLayer(state.selected)) return [];
    const [x0, w0] = binBox(r, 0, state.selected[0]);
    const [y0, h0] = state.selected.length > 1 ? binBox(r, 1, state.selected[1]) : [0, 1];
    return [{type: "rect", x0: x0, x1: x0 + w0, y0: y0, y1: y0 + h0, line: {color: "#000", width: 3},
             fillcolor: "rgba(0,0,0,0)", name: "selected"}];
  }
  const LAYOUT = {margin: {l: 60, r: 10, t: 10, b: 50}, height: 430,
                  plot_bgcolor: "#f4f4f4", showlegend: false, hovermode: "closest"};
  function drawArchive(r, ri) {
    const items = [];
    for (const [i, e] of r.elites.entries()) if (inLayer(e.cell) && !state.hidden.has(e.outcome)) items.push([i, e]);
    const range = colourRange();
    const title = state.colour === "a" ? "assessment [s]" : state.colour;
    const trace = cellTrace(r, items, items.map(([, e]) => value(e)), range, "Viridis", title, (e) => hover(r, e));
    const layout = Object.assign({}, LAYOUT, axes(r), {shapes: highlight(r), annotations: emptyNote(items)});
    plots[ri].dataset.marks = String(items.length);
    plots[ri].dataset.selectedCell = state.selected ? cellKey(state.selected) : "";
    return Plotly.react(plots[ri], [trace], layout, {displaylogo: false, responsive: true});
  }
  function emptyNote(items) {
    return items.length ? [] : [{text: "no elite here (this layer / these outcomes)", showarrow: false,
                                 xref: "paper", yref: "paper", x: 0.5, y: 0.5, font: {size: 14, color: "#777"}}];
  }
  function drawDifference(r, ri) {
    if (!sameGrid) {
      Plotly.purge(plots[ri]);
      plots[ri].textContent = "the runs have different archives: no difference view";
      return Promise.resolve();
    }
    const base = RUNS[0];
    const items = [], diffs = [];
    for (const [i, e] of r.elites.entries()) {
      if (!inLayer(e.cell) || state.hidden.has(e.outcome)) continue;
      const j = base.byCell.get(cellKey(e.cell));
      if (j === undefined) continue;
      items.push([i, e]); diffs.push(e.a - base.elites[j].a);
    }
    const lim = Math.max(1, ...diffs.map(Math.abs));  // symmetric about 0
    const trace = cellTrace(r, items, diffs, [-lim, lim], "RdBu", "Δ assessment [s]",
      (e, k) => `Δ assessment (this − first run): ${fmt(diffs[k], 3)} s<br>` + hover(r, e));
    const layout = Object.assign({}, LAYOUT, axes(r), {shapes: highlight(r), annotations: emptyNote(items)});
    plots[ri].dataset.marks = String(items.length);
    plots[ri].dataset.selectedCell = state.selected ? cellKey(state.selected) : "";
    return Plotly.react(plots[ri], [trace], layout, {displaylogo: false, responsive: true});
  }
  function drawAll() {
    const jobs = RUNS.map((r, ri) => (state.view === "difference" && ri > 0 ? drawDifference(r, ri) : drawArchive(r, ri)));
    return Promise.all(jobs).then(() => {
      if (!timings.archives_drawn) timings.archives_drawn = performance.now();
      document.body.dataset.ready = "1";
    });
  }

  // --- the panel --------------------------------------------------------------------
  function copyText(text, button) {
    const done = () => { button.textContent = "copied"; setTimeout(() => { button.textContent = "copy"; }, 1200); };
    if (navigator.clipboard && window.isSecureContext) {
      navigator.clipboard.writeText(text).then(done, () => fallback());
    } else fallback();
    function fallback() {
      const ta = el("textarea");
      ta.value = text; document.body.appendChild(ta); ta.select();
      try { document.execCommand("copy"); done(); } catch (err) { button.textContent = "select and copy"; }
      ta.remove();
    }
  }
  function codeBlock(cls, text) {
    const wrap = el("div", {class: "code"});
    const pre = el("pre", {class: cls}, text);
    const b = el("button", {type: "button"}, "copy");
    b.addEventListener("click", () => copyText(text, b));
    wrap.append(b, pre);
    return wrap;
  }
  // a path as one shell word
  const shq = (p) => (/^[A-Za-z0-9_./=:+-]+$/.test(p) ? p : "'" + p.replace(/'/g, "'\\''") + "'");
  function commands(r, e) {
    const c = r.config;
    const file = `elite-${e.id}.json`;
    const flags = [`--policy ${c.policy}`, `--sim ${c.sim}`, `--advance-rule ${c.advance_rule}`];
    if (c.rate_hz) flags.push(`--rate ${c.rate_hz}`);
    const lines = [`# save the scenario above as ${file}, then:`,
                   `sa-qd evaluate ${file} ${flags.join(" ")} --plot elite-${e.id}.png`,
                   `# through a running worker (sa-qd worker), which records a bag:`,
                   `sa-qd evaluate ${file} --policy ${c.policy} --transport ros`];
    lines.push(`sa-qd replay ${e.bag ? shq(e.bag) : "BAG"} --video elite-${e.id}.gif` + (e.bag ? "" : "   # BAG: the bag the worker wrote"));
    return lines.join("\n");
  }
  function pathPlot(div, r, e) {
    const tr = traceOf(e), sc = e.scenario;
    const shapes = [{type: "rect", x0: 0, x1: 0.25, y0: 0, y1: 0.2, line: {dash: "dot", color: "#999"}}];
    const traces = [];
    sc.goals.forEach((g, i) => {
      const rad = 0.03;
      shapes.push({type: "circle", x0: g[0] - rad, x1: g[0] + rad, y0: g[1] - rad, y1: g[1] + rad,
                   fillcolor: GOAL_COLOURS[i % 3], opacity: i === sc.human_goal ? 0.8 : 0.4, line: {width: 0}});
      traces.push({x: [g[0]], y: [g[1] + 0.04], mode: "text", text: [`g${i}${i === sc.human_goal ? " (user)" : ""}`],
                   showlegend: false, hoverinfo: "skip"});
    });
    if (sc.obstacle) {
      const o = sc.obstacle;
      shapes.push({type: "circle", x0: o.x - o.radius, x1: o.x + o.radius, y0: o.y - o.radius, y1: o.y + o.radius,
                   fillcolor: "#d62728", opacity: 0.3, line: {width: 0}});
    }
    if (tr.wp) {
      const x = [], y = [];
      for (let k = 0; k < tr.wp.length; k += 2) { x.push(tr.wp[k] / 1e4); y.push(tr.wp[k + 1] / 1e4); }
      traces.push({x, y, mode: "lines+markers", name: "user's waypoints", line: {dash: "dash", color: "#000", width: 1},
                   marker: {symbol: "x", size: 7}});
    }
    const x = [], y = [];
    for (let k = 0; k < tr.ee.length; k += 2) { x.push(tr.ee[k] / 1e4); y.push(tr.ee[k + 1] / 1e4); }
    traces.push({x, y, mode: "lines", name: "end effector", line: {color: "#1f77b4", width: 2},
                 text: tr.t.map((ms) => `t = ${(ms / 1000).toFixed(2)} s`), hoverinfo: "text+x+y"});
    // the goal region, the goals, the obstacle and every drawn point, with a margin
    const xsAll = [0, 0.25, ...traces.flatMap((t) => t.x)], ysAll = [0, 0.2, ...traces.flatMap((t) => t.y)];
    if (sc.obstacle) { xsAll.push(sc.obstacle.x - sc.obstacle.radius, sc.obstacle.x + sc.obstacle.radius);
                       ysAll.push(sc.obstacle.y - sc.obstacle.radius, sc.obstacle.y + sc.obstacle.radius); }
    const pad = 0.03;
    Plotly.newPlot(div, traces, {height: 320, margin: {l: 50, r: 10, t: 25, b: 40}, shapes,
      title: {text: "top view (paper frame)", font: {size: 12}},
      xaxis: {title: {text: "x, lateral [m]"}, range: [Math.min(...xsAll) - pad, Math.max(...xsAll) + pad],
              scaleanchor: "y"},
      yaxis: {title: {text: "y, depth [m]"}, range: [Math.min(...ysAll) - pad, Math.max(...ysAll) + 0.05]},
      legend: {orientation: "h", y: -0.25}}, {displaylogo: false, displayModeBar: false});
  }
  function beliefPlot(div, r, e) {
    const tr = traceOf(e), n = e.scenario.goals.length;
    const t = tr.t.map((ms) => ms / 1000);
    const traces = [];
    for (let g = 0; g < n; g++) {
      traces.push({x: t, y: t.map((_, k) => tr.belief[k * n + g] / 1000), mode: "lines", name: `P(g${g})`,
                   line: {color: GOAL_COLOURS[g % 3]}});
    }
    Plotly.newPlot(div, traces, {height: 300, margin: {l: 50, r: 10, t: 25, b: 40},
      title: {text: "belief over time", font: {size: 12}},
      xaxis: {title: {text: "time [s]"}}, yaxis: {title: {text: "belief"}, range: [-0.02, 1.02]},
      legend: {orientation: "h", y: -0.25}}, {displaylogo: false, displayModeBar: false});
  }
  function card(r, ri) {
    const box = el("div", {class: "elite-card", "data-run": String(ri)});
    box.appendChild(el("h3", {}, r.name));
    const i = r.byCell.get(cellKey(state.selected));
    if (i === undefined) {
      box.dataset.eliteId = "";
      box.appendChild(el("p", {class: "empty"}, "no elite in this cell"));
      return box;
    }
    const e = r.elites[i];
    box.dataset.eliteId = String(e.id);
    const facts = el("p");
    facts.appendChild(el("span", {class: "elite-id"}, `evaluation ${e.id}`));
    facts.appendChild(document.createTextNode(` — assessment ${fmt(e.a, 3)} s, outcome ${e.outcome}` +
      (e.outcome_detail && e.outcome_detail !== e.outcome ? ` (${e.outcome_detail})` : "") + ", " +
      r.space.measures.map((m, d) => `${m.name} ${fmt(e.m[d], 4)}`).join(", ")));
    box.appendChild(facts);
    if (e.rerun_matches !== undefined) {
      box.appendChild(el("p", {class: e.rerun_matches ? "ok" : "warn"}, e.rerun_matches ?
        "paths from a re-run in-process at export time; its assessment equals the log's" :
        "paths from a re-run in-process at export time; its assessment DIFFERS from the log's"));
    }
    if (e.trace) {
      const row = el("div", {class: "plots"});
      const p1 = el("div", {class: "path-plot"}), p2 = el("div", {class: "belief-plot"});
      row.append(p1, p2);
      box.appendChild(row);
      if (!e.trace.belief) p2.textContent = "one goal: the belief is 1 on it throughout";
      setTimeout(() => { pathPlot(p1, r, e); if (e.trace.belief) beliefPlot(p2, r, e); }, 0);
    } else {
      box.appendChild(el("p", {class: "empty"}, "no path: the page was made without re-running the elites"));
    }
    if (e.gif) {
      box.appendChild(el("p", {}, `GIF: ${e.gif.path}`));
      if (e.gif.data) box.appendChild(el("img", {class: "gif", src: e.gif.data, alt: `elite ${e.id}`}));
    }
    box.appendChild(el("h4", {}, "scenario"));
    box.appendChild(codeBlock("scenario-json", "{\n" + Object.entries(e.scenario).map(
      ([k, v]) => ` ${JSON.stringify(k)}: ${JSON.stringify(v)}`).join(",\n") + "\n}\n"));
    box.appendChild(el("h4", {}, "re-run it"));
    box.appendChild(codeBlock("commands", commands(r, e)));
    box.appendChild(el("p", {class: "bag"}, e.bag ? `bag: ${e.bag}` : "bag: none recorded for this elite"));
    return box;
  }
  function select(cell) {
    state.selected = cell.slice();
    let layerChanged = false;
    for (let d = 2; d < cell.length; d++) {
      layerChanged = layerChanged || state.layer[d] !== cell[d];
      state.layer[d] = cell[d];
      const s = $("layer-select-" + d);
      if (s) s.value = String(cell[d]);
    }
    const panel = $("panel");
    panel.replaceChildren(el("h2", {}, "cell " + RUNS[0].space.measures.map((m, d) => {
      const [lo, w] = binBox(RUNS[0], d, cell[d]);
      return `${m.name} [${fmt(lo, 4)}, ${fmt(lo + w, 4)})`;
    }).join(", ")));
    const cards = el("div", {class: "cards"});
    RUNS.forEach((r, ri) => cards.appendChild(card(r, ri)));
    panel.appendChild(cards);
    panel.dataset.cell = cellKey(cell);
    if (layerChanged) return drawAll();
    // only the highlight moves: relayout the shapes, leave the marks as drawn
    return Promise.all(RUNS.map((r, ri) => {
      plots[ri].dataset.selectedCell = cellKey(cell);
      return Plotly.relayout(plots[ri], {shapes: highlight(r)});
    }));
  }
  // --- curves -----------------------------------------------------------------------
  function curves() {
    const qd = [], cov = [];
    for (const r of RUNS) {
      qd.push({x: r.curves.evaluations, y: r.curves.qd_score, mode: "lines", name: r.name});
      cov.push({x: r.curves.evaluations, y: r.curves.coverage.map((v) => 100 * v), mode: "lines", name: r.name});
    }
    const lay = (y) => ({height: 320, margin: {l: 60, r: 10, t: 10, b: 40}, xaxis: {title: {text: "evaluations"}},
                         yaxis: {title: {text: y}}, legend: {orientation: "h", y: -0.3}});
    Plotly.newPlot("qd-curve", qd, lay("QD-score [s]"), {displaylogo: false});
    Plotly.newPlot("coverage-curve", cov, lay("coverage [%]"), {displaylogo: false});
  }

  // Where a cell is drawn (CSS px from the plot's top-left corner) and how many cells are drawn:
  // for a person's click in tests and benchmarks.
  function cellCentre(ri, cell) {
    const r = RUNS[ri], fl = plots[ri]._fullLayout;
    const [x0, w0] = binBox(r, 0, cell[0]);
    const [y0, h0] = cell.length > 1 ? binBox(r, 1, cell[1]) : [0, 1];
    return {x: fl.xaxis._offset + fl.xaxis.l2p(x0 + w0 / 2), y: fl.yaxis._offset + fl.yaxis.l2p(y0 + h0 / 2)};
  }
  function marks(ri) {
    const gd = plots[ri];
    return gd.data && gd.data[0] && gd.data[0].z ? gd.data[0].z.flat().filter((v) => v !== null).length : 0;
  }
  function shown(ri) {
    const gd = plots[ri];
    return gd.data[0].customdata.flat().filter((i) => i >= 0).map((i) => RUNS[ri].elites[i]);
  }
  // The curves are drawn once the archives are on screen and the curves' place comes into
  // view, in a task of their own: the first open pays for the archives only.
  function curvesWhenSeen() {
    const box = $("curves");
    const draw = () => {
      if (box.dataset.drawn) return;
      curves();
      box.dataset.drawn = "1";
      timings.curves_drawn = performance.now();
    };
    const later = () => requestAnimationFrame(() => setTimeout(draw, 0));  // after the next frame
    if (!("IntersectionObserver" in window)) { later(); return; }
    const seen = new IntersectionObserver((entries) => {
      if (!entries.some((en) => en.isIntersecting)) return;
      seen.disconnect();
      later();
    }, {rootMargin: "200px"});
    seen.observe(box);
  }
  window.saqdExplorer = {state, runs: RUNS, select, drawAll, timings, cellCentre, marks, shown};
  drawAll().then(() => {
    plots.forEach((div, ri) => {
      div.on("plotly_click", (ev) => {
        const p = ev.points && ev.points[0];
        if (!p || p.customdata === undefined || p.customdata < 0) return;
        select(RUNS[ri].elites[p.customdata].cell);
      });
    });
    curvesWhenSeen();
  });
})();
