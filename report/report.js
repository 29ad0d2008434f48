// vida's report and live status page. Draws window.VIDA_DATA (see report/report_data.h) with
// plotly.js (inlined in the page; nothing is fetched). In live mode (window.VIDA_LIVE) it polls
// /api/status every second and /api/report every ten.
"use strict";

(function () {
  // No mode bar: it sat over every title (drag to zoom, double-click to reset still work).
  const CONFIG = { responsive: true, displaylogo: false, displayModeBar: false };
  // 24 colours distinct side by side (Plotly's 10, then darker and lighter variants apart from
  // them), so that a legend of 11 or 20 curves repeats none.
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf", "#393b79", "#e6550d", "#006d2c", "#843c39", "#7b4173", "#08519c", "#fdae6b",
    "#74c476", "#f768a1", "#636363", "#8c6d31", "#6baed6", "#b5cf6b", "#000000"];
  // The intensity measure of the levels (data.campaign.im, docs/intensity.md): Sa(T1) in g
  // unless the campaign chose another.
  let IM = { label: "Sa(T1)", unit: "g" };
  const imAxis = () => `${IM.label}, ${IM.unit}`;
  // Legends below the plot, across its width, so that they never take the plot's place.
  const LEGEND = { orientation: "h", x: 0, xanchor: "left", yref: "container", y: 0, yanchor: "bottom", font: { size: 11 } };
  const BASE = { margin: { t: 50, r: 30, b: 60, l: 70 }, height: 460, font: { size: 12 }, hovermode: "closest", colorway: PALETTE };
  // P[exceedance]: pale at 0, dark at 1 (ColorBrewer YlOrRd, in that order).
  const PROBABILITY = [[0, "#ffffcc"], [0.25, "#fed976"], [0.5, "#fd8d3c"], [0.75, "#e31a1c"], [1, "#800026"]];

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v;
      else e.setAttribute(k, v);
    }
    for (const c of children) e.append(c instanceof Node ? c : document.createTextNode(String(c)));
    return e;
  }

  // Impact counts span decades and are often 0: drawn as count + 1 on a log axis (0 sits at 1),
  // the count itself in the hover text.
  const countAxis = (name) => ({ title: `${name} + 1 (log axis; 0 impacts at 1)`, type: "log" });
  const countBox = (t) => Object.assign(t, { y: t.y.map((v) => v + 1), text: t.y.map((v, i) => `${t.text ? t.text[i] + ": " : ""}${v}`),
    hoverinfo: "text+name" });

  function fmt(x, d = 4) {
    if (x === null || x === undefined || Number.isNaN(x)) return "–";
    return typeof x === "number" ? Number(x.toPrecision(d)).toString() : String(x);
  }

  // Text with the config's keys in code style: `quoted` spans, and key paths such as
  // stages.pareto.source, which the sentence around them explains in words.
  const KEY = /`([^`]+)`|\b((?:model|records|intensity|design|integrator|execution|stages|checks|campaign|hazard|bumpers?)\.[A-Za-z_][A-Za-z0-9_.]*[A-Za-z0-9_])/g;
  function prose(text) {
    const out = [], t = String(text);
    let at = 0;
    for (const m of t.matchAll(KEY)) {
      if (m.index > at) out.push(document.createTextNode(t.slice(at, m.index)));
      out.push(el("code", {}, m[1] || m[2]));
      at = m.index + m[0].length;
    }
    if (at < t.length) out.push(document.createTextNode(t.slice(at)));
    return out;
  }

  // Where a new section goes: on the page at once, so that Plotly measures the width it has
  // (a plot drawn detached takes Plotly's default 700 px).
  let PAGE = null;

  function section(id, title, what) {
    const s = el("section", { id: "sec-" + id }, el("h2", {}, title));
    if (what) s.append(el("p", { class: "what" }, ...prose(what)));
    if (PAGE) PAGE.append(s);
    return s;
  }

  function empty(sec, why) {
    sec.append(el("p", { class: "empty" }, ...prose("Nothing to show: " + why + ".")));
  }

  // A title on lines of at most `n` characters (Plotly never wraps one, and clips it).
  function wrap(text, n = 95) {
    const words = String(text).split(" "), lines = [""];
    for (const w of words) {
      if (lines[lines.length - 1].length + w.length + 1 > n && lines[lines.length - 1]) lines.push("");
      lines[lines.length - 1] += (lines[lines.length - 1] ? " " : "") + w;
    }
    return lines;
  }

  // Log-axis ticks labelled with their decade: 1, 2, 5 x 10^k across at most three decades, the
  // decades alone beyond (Plotly's own labels minor ticks "2 5" without it).
  function logTicks(values) {
    const v = values.filter((x) => Number.isFinite(x) && x > 0);
    if (!v.length) return null;
    const lo = Math.floor(Math.log10(Math.min(...v))), hi = Math.ceil(Math.log10(Math.max(...v)));
    const mantissas = hi - lo <= 3 ? [1, 2, 5] : [1];
    const vals = [];
    for (let k = lo; k <= hi; ++k) for (const m of mantissas) vals.push(m * 10 ** k);
    const text = vals.map((x) => (x >= 1e5 || x < 1e-3 ? x.toExponential(0).replace("e+", "e") : String(Number(x.toPrecision(2)))));
    return { tickvals: vals, ticktext: text };
  }

  function axisValues(traces, axis) {
    const out = [];
    for (const t of traces) {
      const a = t[axis];
      if (!a) continue;
      for (const x of a) if (Array.isArray(x)) out.push(...x); else out.push(x);
    }
    return out;
  }

  function plot(sec, traces, layout) {
    const div = el("div", { class: "plot" });
    sec.append(div);
    const lay = Object.assign({}, BASE, layout);
    lay.margin = Object.assign({}, BASE.margin, layout.margin || {});
    lay.legend = Object.assign({}, LEGEND, layout.legend || {});
    // The width the figure has: the section's, or its cell's in a grid of small multiples.
    const width = Math.max(300, div.clientWidth || 1100);
    const title = layout.title && typeof layout.title === "object" ? layout.title.text : layout.title;
    if (title) {
      const lines = wrap(title, Math.max(30, Math.floor((width - 30) / 8.4)));
      lay.title = { text: lines.join("<br>"), x: 0, xanchor: "left", xref: "paper", font: { size: 14 } };
      lay.margin.t = Math.max(lay.margin.t, 22 + 20 * lines.length);
    }
    // Room for the legend below the axis title, reserved in the bottom margin: its rows from the
    // entries' names (Plotly lays them out in rows across the width; ~6.5 px a character).
    const names = [];
    const groups = new Set();
    for (const t of traces) {
      if (t.showlegend === false || !t.name || groups.has(t.legendgroup || t.name)) continue;
      groups.add(t.legendgroup || t.name);
      names.push(String(t.name));
    }
    if (lay.showlegend !== false && names.length > 1) {
      let rows = 1, used = 0;
      for (const n of names) {
        const w = 50 + 6.5 * n.length;
        if (used + w > width && used > 0) { ++rows; used = 0; }
        used += w;
      }
      lay.margin.b += 20 * rows + 10;
      lay.height = (layout.height || BASE.height) + 20 * rows + 10;
    }
    // Axis titles clear of their tick labels: Plotly moves the margin to fit both.
    for (const key of Object.keys(lay).filter((k) => /^[xy]axis\d*$/.test(k)))
      lay[key] = Object.assign({ automargin: true }, lay[key], lay[key].title && typeof lay[key].title !== "object"
        ? { title: { text: lay[key].title, standoff: 8 } } : {});
    for (const [key, data] of [["xaxis", "x"], ["yaxis", "y"]]) {
      const ax = lay[key];
      if (ax && ax.type === "log" && !ax.tickvals) {
        const ticks = logTicks(axisValues(traces, data));
        if (ticks) lay[key] = Object.assign({}, ax, ticks, { tickmode: "array" });
      }
    }
    Plotly.newPlot(div, traces, lay, CONFIG);
    return div;
  }

  function table(head, rows) {
    const t = el("table", {}, el("thead", {}, el("tr", {}, ...head.map((h) => el("th", {}, h)))));
    const b = el("tbody");
    for (const r of rows) b.append(el("tr", {}, ...r.map((c) => el("td", {}, ...(c instanceof Node ? [c] : prose(c))))));
    t.append(b);
    return t;
  }

  // ---- status ----
  function statusBlock(s) {
    const wrap = el("div", { id: "status" });
    const j = s.jobs || { total: 0, pending: 0, leased: 0, done: 0, failed: 0 };
    const frac = j.total ? (j.done + j.failed) / j.total : 0;
    const bar = el("div", { class: "bar" }, el("div", { class: "fill", style: `width:${(100 * frac).toFixed(1)}%` }));
    wrap.append(bar,
      el("p", { class: "counts" },
        `${j.done} done, ${j.failed} failed, ${j.leased} running, ${j.pending} pending of ${j.total} jobs` +
        (s.timing && s.timing.jobs_per_s ? ` — ${fmt(s.timing.jobs_per_s, 3)} jobs/s` : "") +
        (s.duplicates ? ` — ${s.duplicates} duplicate result(s) ignored` : "")));
    if (s.timing) {
      const t = s.timing;
      const span = t.first_result && t.last_result ? t.last_result - t.first_result : null;
      wrap.append(el("p", {}, `Worker CPU ${fmt(t.worker_cpu_s, 3)} s for ${t.results} results` +
        (span !== null ? `; first to last result ${fmt(span, 3)} s` : "")));
    }
    const st = s.stages || [];
    if (st.length) {
      wrap.append(el("h3", {}, "Timings per stage"));
      wrap.append(table(["stage", "results", "worker CPU s", "first to last result, s", "CPU per result, ms", "impacts simulated"],
        st.map((x) => [x.stage, x.results, fmt(x.cpu_s, 4), fmt(x.wall_s, 4), fmt(1e3 * x.cpu_s / Math.max(1, x.results), 3), x.impacts])));
    }
    const ws = s.workers || [];
    wrap.append(el("h3", {}, `Workers (${ws.length})`));
    if (ws.length)
      wrap.append(table(["worker", "host", "threads", "status", "jobs done", "jobs/s", "CPU s", "last heartbeat"],
        ws.map((w) => [w.id, w.host, w.threads, w.status, w.jobs_done, fmt(w.jobs_per_s, 3), fmt(w.cpu_s, 3),
          `${fmt(w.last_seen_s_ago, 2)} s ago`])));
    else wrap.append(el("p", { class: "empty" }, "No worker has joined."));
    const qs = s.quarantined || [];
    if (qs.length) {
      wrap.append(el("h3", {}, `Quarantined workers (${qs.length})`));
      wrap.append(table(["worker", "why", "failures", "outcomes", "results withdrawn and run again"],
        qs.map((q) => [q.worker, q.reason, q.failures, q.outcomes, q.withdrawn])));
    }
    const v = s.verification;
    if (v && v.match + v.mismatch + v.withdrawn > 0)
      wrap.append(el("p", {}, `Verification: ${v.match + v.mismatch} result(s) run again on another worker, ` +
        `${v.match} the same bits, ${v.mismatch} different.`));
    const fs = s.failures || [];
    wrap.append(el("h3", {}, `Failures (${fs.length})`));
    if (fs.length)
      wrap.append(table(["job", "stage", "gap m", "COR", `${IM.label} ${IM.unit}`, "record", "attempts", "why"],
        fs.map((f) => [f.job, f.stage, fmt(f.gap), fmt(f.cor), fmt(f.sa), f.record, f.attempts, f.error])));
    else wrap.append(el("p", {}, "No job has failed."));
    return wrap;
  }

  // ---- sections ----
  function design(d) {
    const sec = section("design", "Design points and record-to-record spread",
      `The design (gap, COR, ${IM.label} in ${IM.unit}) and, per point, the records' O1 = E_imp/E_tot and impact counts.`);
    if (d.empty) return null;
    const p = d.points;
    // The largest levels first, so that the smaller markers of the same (gap, COR) stay on top:
    // the points of one design at several levels show as rings, not as one marker.
    const byLevel = [...p].sort((a, b) => b.sa - a.sa);
    const big = Math.max(...p.map((q) => q.sa)) || 1;
    plot(sec, [{
      type: "scatter", mode: "markers", x: byLevel.map((q) => q.gap * 1e3), y: byLevel.map((q) => q.cor),
      text: byLevel.map((q) => `${q.kind}, ${IM.label} ${fmt(q.sa)} ${IM.unit}`),
      marker: { size: byLevel.map((q) => 8 + 22 * q.sa / big), color: byLevel.map((q) => q.sa), line: { color: "white", width: 1 },
        colorscale: "Viridis", showscale: true, colorbar: { title: `${IM.label} ${IM.unit}` } }, name: "design points",
    }], { title: `Design points (marker size and colour: ${IM.label}; one design at several levels shows as rings)`,
      xaxis: { title: "gap, mm" }, yaxis: { title: "COR" } });
    const label = (q) => `#${q.point} ${fmt(q.gap * 1e3, 4)} mm, ${fmt(q.cor, 4)}, ${fmt(q.sa, 4)} ${IM.unit}`;
    plot(sec, p.map((q) => ({ type: "box", y: q.o1, name: label(q), boxpoints: "all", jitter: 0.4, pointpos: 0 })),
      { title: "O1 across records, per design point", showlegend: false, yaxis: { title: "O1" }, xaxis: { tickangle: -45 },
        margin: { b: 140, l: 60, t: 40, r: 20 }, height: 480 });
    plot(sec, p.map((q) => countBox({ type: "box", y: q.n_imp, name: label(q), boxpoints: "all", jitter: 0.4, pointpos: 0 })),
      { title: "Impacts across records, per design point", showlegend: false, yaxis: countAxis("n_imp"),
        xaxis: { tickangle: -45 }, margin: { b: 140, l: 60, t: 40, r: 20 }, height: 480 });
    return sec;
  }

  // The measures of docs/demands.md per design point of the campaign, across records.
  function demands(d) {
    const sec = section("demands", "Demands per design point",
      "Per design point, across records: `n_imp`, the rebounds that approach the bumper at the model's counting speed or faster " +
      "(`bumper.count_speed`, 1 mm/s unless the model sets it), beside `n_imp_all`, every rebound (the difference is what that " +
      "cut-off removes); impact episodes; the largest bending stress and support force; and the largest approach speed (docs/demands.md).");
    if (d.empty) return null;
    if (d.missing) sec.append(el("p", { class: "empty" }, "Partly missing: " + d.missing + "."));
    const p = d.points;
    const label = (q) => `#${q.point} ${fmt(q.gap * 1e3, 4)} mm, ${fmt(q.cor, 4)}, ${fmt(q.sa, 4)} ${IM.unit}`;
    const layout = (title, y) => ({ title, yaxis: { title: y }, xaxis: { tickangle: -45 },
      margin: { b: 140, l: 70, t: 40, r: 20 }, height: 480 });
    // One box per point, of the values it has (an older engine's results have none).
    const boxes = (key, name, color) => p.map((q) => {
      const y = [], text = [];
      // A run without an impact has no approach speed (its 0 is not a speed).
      const none = (i) => key === "max_impact_speed_ms" && q.n_imp_all && q.n_imp_all[i] === 0;
      q[key].forEach((v, i) => { if (v !== null && !none(i)) { y.push(v); text.push(q.records[i]); } });
      return { type: "box", x: y.map(() => label(q)), y, text, name, boxpoints: "all", jitter: 0.4, pointpos: 0,
        marker: { color }, legendgroup: name, showlegend: false };
    }).filter((t) => t.y.length);
    const counts = [...boxes("n_imp", "n_imp (≥ count_speed)", "#1f3b73"), ...boxes("n_imp_all", "n_imp_all (every rebound)", "#c0392b")]
      .map(countBox);
    const shown = new Set();
    for (const t of counts) if (!shown.has(t.name)) { shown.add(t.name); t.showlegend = true; }
    plot(sec, counts, Object.assign(layout("Impacts across records: n_imp beside n_imp_all", "impacts"),
      { boxmode: "group", legend: { orientation: "h", y: 1.08 }, yaxis: countAxis("impacts") }));
    for (const [key, title, y, color] of [
      ["n_episodes", "Impact episodes across records", "n_episodes", "#2e8b57"],
      ["max_bending_stress_mpa", "Largest bending stress across records", "max_bending_stress, MPa", "#8c564b"],
      ["max_support_force_kn", "Largest support force across records", "max_support_force, kN", "#9467bd"],
      ["max_impact_speed_ms", "Largest approach speed across records (the runs with an impact)", "max_impact_speed, m/s", "#ff7f0e"]]) {
      const t = boxes(key, y, color);
      if (t.length && key === "n_episodes") plot(sec, t.map(countBox), Object.assign(layout(title, y), { yaxis: countAxis(y) }));
      else if (t.length) plot(sec, t, layout(title, y));
      else if (key === "max_impact_speed_ms" && p.some((q) => (q[key] || []).some((v) => v !== null)))
        sec.append(el("p", { class: "what" }, "No run has an impact, so none has an approach speed."));
      else sec.append(el("p", { class: "empty" }, `No ${y.split(",")[0]} in these results.`));
    }
    return sec;
  }

  // The warning of docs/demands.md §5: an impact law that added kinetic energy.
  function energyBanner(d) {
    const g = d && d.energy_gain;
    if (!g || !(g.n_energy_gain > 0)) return null;
    const law = g.impact_law || "of this campaign";
    return el("div", { id: "energy-warning", class: "banner" },
      `Warning: the impact law ${law} added kinetic energy in ${g.n_energy_gain} impact(s) ` +
      `(${fmt(g.e_gain_j, 4)} J in all, over ${g.results} results); mass_impulse never does. ` +
      "These results rest on an impact law that is not energy-consistent (docs/demands.md, section 5).");
  }

  // The surrogate against simulations it was not fitted to (issue 14 items 3 and 8): the
  // validation designs, and each design point predicted from the others (leave-one-out).
  function validation(d) {
    const sec = section("validation", "Surrogate validation", "Each validation design simulated under every record " +
      "(its record median, back from the fitted space) against the surrogate's prediction and 95 % interval, and each " +
      "training design point against its prediction from the other points (leave-one-out); the diagonal is a perfect surrogate.");
    const label = (o) => (o.output === "o2" ? "n_imp" : "O1");
    const q2 = (v) => (v === null || v === undefined ? "n/a" : fmt(v, 3));
    // Predicted against simulated with the 95 % intervals; counts on log axes (they span decades).
    const scatter = (o, title) => {
      const lo = Math.min(...o.simulated, ...o.lower), hi = Math.max(...o.simulated, ...o.upper);
      const axis = o.output === "o2" && lo >= 0 ? { type: "log" } : {};
      const shift = axis.type === "log" ? 1 : 0;  // log axes show count + 1, so a zero count has a place
      const sh = (a) => a.map((v) => v + shift);
      plot(sec, [
        { type: "scatter", mode: "markers", x: sh(o.simulated), y: sh(o.predicted), name: "designs",
          error_y: { type: "data", symmetric: false, array: o.upper.map((u, i) => u - o.predicted[i]),
            arrayminus: o.lower.map((l, i) => o.predicted[i] - l) } },
        { type: "scatter", mode: "lines", x: [lo + shift, hi + shift], y: [lo + shift, hi + shift], name: "predicted = simulated",
          line: { dash: "dot", color: "#888" } },
      ], { title, xaxis: Object.assign({ title: shift ? "simulated + 1" : "simulated" }, axis),
        yaxis: Object.assign({ title: shift ? "predicted + 1" : "predicted" }, axis) });
    };
    if (d.empty && !(d.loo || []).length) return null;
    if (d.empty) sec.append(el("p", { class: "what" }, ...prose("No validation designs: " + d.empty + "; the leave-one-out check only.")));
    else {
      sec.append(table(["output", "points", "Q² (fitted space)", "Q² (output's units)", "RMSE", "95 % coverage"],
        d.outputs.map((o) => [label(o), String(o.points),
          o.q2 === null ? "n/a" : `${fmt(o.q2, 3)} (${o.transform})`, q2(o.q2_original),
          fmt(o.rmse_original, 3), `${fmt(100 * o.coverage, 3)} %`])));
      for (const o of d.outputs)
        scatter(o, `${label(o)}, validation designs: predicted against simulated (Q² ${q2(o.q2)}, coverage ${fmt(100 * o.coverage, 3)} %)`);
    }
    for (const o of d.loo || [])
      scatter(o, `${label(o)}, leave-one-out over the training designs (Q² ${q2(o.q2)} in the output's units, ` +
        `coverage ${fmt(100 * o.coverage, 3)} %)`);
    return sec;
  }

  // A surrogate that failed its validation (Q² < 0.5 or coverage < 80 %).
  function validationBanner(d) {
    const w = d && d.outputs ? d.outputs.filter((o) => o.warning) : [];
    if (!w.length) return null;
    return el("div", { id: "validation-warning", class: "banner" },
      ...prose("Warning: " + w.map((o) => o.warning).join("; ") + ". Its predictions (surfaces, fronts, the designs picked from them) " +
      "should not be trusted without the simulations that check them (see Surrogate validation)."));
  }

  function surfaces(d) {
    const sec = section("surfaces", "Response surfaces over (gap, COR)",
      "Kriging means of O1 and n_imp at three Sa levels over the (gap, COR) box of the Pareto grid, with that level's Pareto points " +
      "(max O1, min n_imp) and the campaign's design points at that level (the surrogate's training data), and the Kriging " +
      "standard deviation σ of each (dark: large).");
    if (d.empty) return null;
    const quality = (key) => {
      const q = d.quality && d.quality[key];
      if (!q) return "";
      const loo = q.loo_q2 === null ? "n/a" : fmt(q.loo_q2, 3) + (q.transform !== "none" ? ` (${q.transform} space)` : "");
      return `leave-one-out Q² ${loo}` + (q.validation_q2 !== null && q.validation_q2 !== undefined
        ? `, validation Q² ${fmt(q.validation_q2, 3)}, coverage ${fmt(100 * q.coverage, 3)} %` : ", not validated");
    };
    sec.append(el("p", { class: "quality" }, `O1: ${quality("o1")}. n_imp: ${quality("o2")}.`));
    // O1 is a share of the input energy, never negative: a Kriging mean below 0 is clipped to 0
    // and said so in the title.
    let clipped = 0;
    const clip = (z) => z.map((row) => row.map((v) => { if (v < 0) { ++clipped; return 0; } return v; }));
    // The campaign's design points (the surrogate's training data) at each level.
    const training = (DESIGN_POINTS || []);
    // Small multiples: per output a row of its means at the levels, then a row of their Kriging
    // standard deviations; each axis spans the grid's (gap, COR) box and nothing else.
    for (const [key, name] of [["o1", "O1"], ["o2", "n_imp"]]) {
      sec.append(el("h3", {}, `${name}: the Kriging mean at ${d.levels.length} ${IM.label} level(s), then its standard deviation`));
      const means = grid(sec, d.levels.length), sds = d.levels.some((lv) => lv[key + "_sd"]) ? grid(sec, d.levels.length) : null;
      for (const lv of d.levels) {
        const here = training.filter((q) => Math.abs(q.sa - lv.sa) <= 1e-9 * Math.max(1, lv.sa));
        const gaps = lv.gap.map((g) => g * 1e3);
        const box = { xaxis: { title: "gap, mm", range: [Math.min(...gaps), Math.max(...gaps)] },
          yaxis: { title: "COR", range: [Math.min(...lv.cor), Math.max(...lv.cor)] } };
        const points = here.length ? [{ type: "scatter", mode: "markers", x: here.map((q) => q.gap * 1e3), y: here.map((q) => q.cor),
          marker: { color: "white", size: 9, symbol: "circle-open", line: { color: "black", width: 2 } }, name: "training points (simulated)",
          cliponaxis: false }] : [];
        const before = clipped;
        // Counts span decades, most of a surface near its smallest: coloured by log10(1 + n_imp),
        // the colour bar labelled in counts, so that the low region is not one flat colour.
        const counts = key === "o2";
        const z = counts ? lv[key].map((row) => row.map((v) => Math.log10(1 + Math.max(0, v)))) : clip(lv[key]);
        const top = Math.max(...z.flat()), ticks = [0, 1, 3, 10, 30, 100, 300, 1000, 3000, 10000, 30000].filter((n) => Math.log10(1 + n) <= top * 1.02);
        const traces = [{ type: "contour", x: gaps, y: lv.cor, z, colorscale: "Viridis", showlegend: false, name,
          colorbar: Object.assign({ title: { text: counts ? `${name} (log scale)` : name, side: "right" }, thickness: 12, xpad: 4, tickfont: { size: 10 } },
            counts ? { tickvals: ticks.map((n) => Math.log10(1 + n)), ticktext: ticks.map(String) } : {}),
          contours: { coloring: "heatmap", showlabels: !counts }, text: lv[key].map((row) => row.map((v) => fmt(v, 3))),
          hovertemplate: `gap %{x:.3g} mm, COR %{y:.3g}: ${name} %{text}<extra></extra>` }, ...points];
        if (lv.pareto.length)
          traces.push({ type: "scatter", mode: "markers", x: lv.pareto.map((q) => q[0] * 1e3), y: lv.pareto.map((q) => q[1]),
            marker: { color: "red", size: 7, line: { color: "white", width: 1 } }, name: "Pareto points", cliponaxis: false });
        const note = clipped > before ? ` (${clipped - before} predictions below 0 clipped to 0)` : "";
        plot(means, traces, Object.assign({ title: `${name} at ${IM.label} = ${fmt(lv.sa, 3)} ${IM.unit}${note}`, height: 400,
          margin: { r: 10, l: 60 } }, box));
        const sd = lv[key + "_sd"];
        if (sd && sds)
          plot(sds, [{ type: "contour", x: gaps, y: lv.cor, z: sd, colorscale: "Greys", reversescale: true,
            colorbar: { title: { text: "σ", side: "right" }, thickness: 12, xpad: 4, tickfont: { size: 10 } }, contours: { coloring: "heatmap", showlabels: true }, name: name + " σ", showlegend: false },
          ...points.map((t) => Object.assign({}, t, { marker: { color: "#c0392b", size: 8 } }))],
          Object.assign({ title: `Kriging σ of ${name} at ${IM.label} = ${fmt(lv.sa, 3)} ${IM.unit} (small near the training points)`,
            height: 380, margin: { r: 10, l: 60 } }, box));
      }
    }
    if (clipped) {
      const flag = el("p", { class: "banner", id: "o1-clipped" }, `${clipped} Kriging predictions of O1 were below 0 and are drawn as 0: ` +
        "O1 = E_imp/E_tot cannot be negative, so the surrogate is extrapolating there (see Surrogate validation).");
      sec.insertBefore(flag, sec.querySelector(":scope > h3"));
      WARNINGS.push(flag.textContent);
    }
    return sec;
  }

  // The IDA's designs (gap, COR), from its curves: marked wherever a design is drawn.
  let IDA_DESIGNS = [], IDA_RECORDS = new Set();

  function fronts(d) {
    const sec = section("fronts", "Pareto fronts", "Non-dominated designs (max O1, min n_imp): the global front over the " +
      "cloud of every prediction of the grid (grey), then the front at each Sa level; the surrogate's predictions (solid) and, " +
      "when the config asks for the fronts of simulations too (`stages.pareto.source`: `simulations` or `both`), the record means " +
      "of a simulated grid (dashed). Stars: the designs the IDA ran.");
    if (d.empty) return null;
    const name = (f) => (f.front === "global" ? "global front" : `${IM.label} = ${fmt(f.sa_level, 3)} ${IM.unit}`);
    const trace = (f, simulated, i) => ({
      type: "scatter", mode: "lines+markers", x: f.o2, y: f.o1,
      text: f.gap.map((g, k) => `gap ${fmt(g * 1e3, 3)} mm, COR ${fmt(f.cor[k], 3)}, ${IM.label} ${fmt(f.sa[k], 3)} ${IM.unit}`),
      name: (simulated ? "simulated: " : "") + name(f), marker: { size: 5, color: PALETTE[i % PALETTE.length] },
      line: Object.assign({ color: PALETTE[i % PALETTE.length], width: 2 }, simulated ? { dash: "dash" } : {}),
      legendgroup: "g" + i,
    });
    // The IDA's designs where a front has them (the same gap and COR).
    const marks = (fs) => {
      const x = [], y = [], text = [];
      for (const f of fs)
        f.gap.forEach((g, k) => {
          const m = IDA_DESIGNS.find((q) => q.gap === g && q.cor === f.cor[k]);
          if (m) { x.push(f.o2[k]); y.push(f.o1[k]); text.push(`IDA design ${m.design}: gap ${fmt(g * 1e3, 3)} mm, COR ${fmt(f.cor[k], 3)}`); }
        });
      return x.length ? [{ type: "scatter", mode: "markers", x, y, text, name: "IDA designs",
        marker: { symbol: "star", size: 14, color: "#111", line: { color: "white", width: 1 } } }] : [];
    };
    const global = (d.fronts || []).filter((f) => f.front === "global"), levels = (d.fronts || []).filter((f) => f.front !== "global");
    const dglobal = (d.direct || []).filter((f) => f.front === "global"), dlevels = (d.direct || []).filter((f) => f.front !== "global");
    const cloud = d.cloud && d.cloud.o1 && d.cloud.o1.length ? [{ type: "scattergl", mode: "markers", x: d.cloud.o2, y: d.cloud.o1,
      name: `every prediction of the grid (${d.cloud.o1.length})`, marker: { size: 3, color: "rgba(120,120,120,0.25)" }, hoverinfo: "skip" }] : [];
    // The cloud spans decades of n_imp: the global plot's count axis is logarithmic (n_imp + 1,
    // so that 0 has a place), the front at its low end readable beside the cloud.
    const plus1 = (t) => Object.assign({}, t, { x: t.x.map((v) => v + 1) });
    if (global.length || dglobal.length)
      plot(sec, [...cloud, ...global.map((f) => trace(f, false, 0)), ...dglobal.map((f) => trace(f, true, 0)), ...marks([...global, ...dglobal])].map(plus1),
        { title: "Global Pareto front over every prediction", xaxis: countAxis("n_imp (minimise)"), yaxis: { title: "O1 (maximise)" } });
    if (levels.length || dlevels.length)
      plot(sec, [...levels.map((f, i) => trace(f, false, i + 1)), ...dlevels.map((f, i) => trace(f, true, i + 1)), ...marks([...levels, ...dlevels])],
        { title: `Pareto fronts at each ${IM.label} level`, xaxis: { title: "n_imp (minimise)" }, yaxis: { title: "O1 (maximise)" } });
    if (d.checks && d.checks.length) {
      sec.append(el("p", {}, "The surrogate's front checked on the simulated grid: the designs whose predictions are " +
        "non-dominated, scored by their simulated means (hypervolume of O1 x n_imp from the grid's worst point)."));
      sec.append(table(["front", "designs", "on the simulated front", "of them on the surrogate's", "hypervolume reached", "missed (gap mm / COR)"],
        d.checks.map((c) => [c.sa_level === null ? "global" : `${IM.label} = ${fmt(c.sa_level, 3)} ${IM.unit}`, String(c.designs),
          String(c.direct_size), String(c.found),
          c.hv_direct > 0 ? `${fmt(100 * c.hv_surrogate / c.hv_direct, 3)} %` : "—",
          c.missed.length ? c.missed.slice(0, 8).map((m) => `${fmt(m[0] * 1e3, 3)}/${fmt(m[1], 2)}`).join(", ") +
            (c.missed.length > 8 ? ` and ${c.missed.length - 8} more` : "") : "none"])));
    }
    return sec;
  }

  function smooth(v, w) {
    if (w <= 1) return v.slice();
    const h = Math.floor(w / 2);
    return v.map((_, i) => {
      const a = Math.max(0, i - h), b = Math.min(v.length, i + h + 1);
      let s = 0;
      for (let k = a; k < b; ++k) s += v[k];
      return s / (b - a);
    });
  }

  // The fragility thresholds of an IDA design, in the IDA plot's unit (data.ida.edp.scale).
  let FRAGILITY = null;

  // A record in a legend: its event, year and magnitude and its file, without the station or the
  // event's parenthesised details (the full label, report/record_label.h, is in the hover text and
  // above the plots).
  function shortLabel(c) {
    const label = c.label || c.record, tail = ` (${c.record})`;
    if (!label.endsWith(tail)) return label;
    const head = label.slice(0, -tail.length), cut = head.lastIndexOf(", ");
    const event = (cut > 0 ? head.slice(0, cut) : head).replace(/\s*\([^)]*\)/g, "");
    return `${event.length > 48 ? event.slice(0, 47) + "…" : event}${tail}`;
  }

  function ida(d) {
    const edp = d.edp || { name: "n_imp", unit: "" };
    const axis = edp.unit ? `${edp.name}, ${edp.unit}` : edp.name;
    const sec = section("ida", "IDA curves", `${edp.name} (the fragility stage's EDP) against ${IM.label} per record (thin), ` +
      `moving averages over ${d.window} levels (thick), the 16/50/84 % fractiles over the records (black), per design, and the ` +
      "fragility thresholds (dotted verticals).");
    if (d.empty) return null;
    const nrec = SPECTRA_RECORDS || 0;
    const names = [...new Set(d.curves.map((c) => c.label || c.record))];
    sec.append(el("p", { class: "what", id: "ida-records" }, ...prose(`Records: ${idaRecordsWhy(d, nrec)}: ${names.join("; ")}.`)));
    const designs = [...new Set(d.curves.map((c) => c.design))];
    for (const des of designs) {
      const cs = d.curves.filter((c) => c.design === des);
      const traces = [];
      cs.forEach((c, i) => {
        const color = PALETTE[i % PALETTE.length];
        const x = c.edp || c.n_imp;
        traces.push({ type: "scatter", mode: "lines+markers", x, y: c.sa, name: shortLabel(c), legendgroup: c.record,
          hovertext: c.label || c.record, hoverinfo: "text+x+y",
          line: { width: 1, color }, marker: { size: 4, color }, opacity: 0.5 });
        traces.push({ type: "scatter", mode: "lines", x: smooth(x, d.window), y: c.sa, name: shortLabel(c) + " (smoothed)",
          legendgroup: c.record, showlegend: false, line: { width: 3, color } });
      });
      // The 16, 50 and 84 % fractiles over the records of the EDP at each Sa level three or more
      // records reached (linear interpolation between order statistics).
      const levels = [...new Set(cs.flatMap((c) => c.sa))].sort((p, q) => p - q);
      const at = levels.map((sa) => cs.map((c) => { const k = c.sa.indexOf(sa); return k < 0 ? null : (c.edp || c.n_imp)[k]; })
        .filter((v) => v !== null && Number.isFinite(v)).sort((p, q) => p - q));
      const fractile = (v, p) => { const h = (v.length - 1) * p, i = Math.floor(h); return v[i] + (h - i) * ((v[i + 1] ?? v[i]) - v[i]); };
      const kept = levels.map((sa, i) => [sa, at[i]]).filter(([, v]) => v.length >= 3);
      // 16 % dotted, 50 % solid, 84 % dashed, each named at its top end.
      const labels = [];
      if (kept.length > 1)
        for (const [p, dash, width] of [[0.16, "dot", 3], [0.5, "solid", 3.5], [0.84, "dash", 3]]) {
          const x = kept.map(([, v]) => fractile(v, p)), y = kept.map(([sa]) => sa);
          traces.push({ type: "scatter", mode: "lines", x, y, name: `${Math.round(p * 100)} % fractile`, legendgroup: "f" + p,
            line: { width, color: "#111", dash } });
          labels.push({ x: x[x.length - 1], y: y[y.length - 1], text: `<b>${Math.round(p * 100)} %</b>`, showarrow: false,
            xanchor: p < 0.5 ? "right" : "left", yanchor: "bottom", font: { size: 12 }, bgcolor: "rgba(255,255,255,0.85)" });
        }
      // The thresholds the fragility stage fitted for this design, within the curves' range.
      const xs = cs.flatMap((c) => c.edp || c.n_imp).filter(Number.isFinite);
      const scale = edp.scale || 1, top = Math.max(...xs);
      const thresholds = FRAGILITY && FRAGILITY.fits ? [...new Set(FRAGILITY.fits.filter((f) => f.gap === cs[0].gap && f.cor === cs[0].cor)
        .map((f) => f.threshold * scale))].filter((t) => t <= 1.5 * top) : [];
      plot(sec, traces, { title: `IDA design ${des}: gap ${fmt(cs[0].gap * 1e3, 3)} mm, COR ${fmt(cs[0].cor, 3)}` +
          (thresholds.length ? ` (${thresholds.length} fragility thresholds dotted)` : ""),
        xaxis: { title: axis }, yaxis: { title: imAxis() }, height: 520, annotations: labels,
        shapes: thresholds.map((t) => ({ type: "line", x0: t, x1: t, yref: "paper", y0: 0, y1: 1,
          line: { dash: "dot", width: 1, color: "#c0392b" } })) });
    }
    return sec;
  }

  function erf(x) {  // Abramowitz & Stegun 7.1.26
    const s = Math.sign(x), a = Math.abs(x), t = 1 / (1 + 0.3275911 * a);
    const y = 1 - (((((1.061405429 * t - 1.453152027) * t) + 1.421413741) * t - 0.284496736) * t + 0.254829592) * t * Math.exp(-a * a);
    return s * y;
  }

  // Small multiples: `columns` figures side by side (each a cell of the section's width).
  function grid(sec, columns) {
    const g = el("div", { class: "grid", style: `grid-template-columns: repeat(${columns}, minmax(0, 1fr))` });
    sec.append(g);
    return g;
  }

  const lognormal = (sa, f) => 0.5 * (1 + erf(Math.log(sa / f.median_sa) / (f.beta * Math.SQRT2)));

  // The fragility stage in small multiples: per design its curves beside its surface; a table of
  // the medians and β with a column per design; the designs side by side at three thresholds; the
  // volumes, the risk and the hazard in one row.
  function fragility(d) {
    const sec = section("fragility", "Fragility", `Lognormal fragility curves P[EDP ≥ threshold | ${IM.label}] with the records` + "' empirical " +
      "exceedance fractions (points), the fragility surface per design (blank where a threshold has no fit), and the volume " +
      "under its fitted cells (Eq. 23; the smallest is chosen) with its 95 % bootstrap interval and the share of the surface it covers.");
    if (d.empty) return null;
    const edpName = d.edp ? d.edp.name : "EDP";
    const edp = d.edp ? (d.edp.unit ? `${d.edp.name}, ${d.edp.unit}` : d.edp.name) : "EDP";
    const designs = [...new Set(d.fits.map((f) => f.design))];
    const where = (des) => {
      const v = d.volumes.find((x) => x.design === des) || d.fits.find((f) => f.design === des && f.gap !== null);
      return v && v.gap !== null && v.gap !== undefined ? `: ${fmt(v.gap * 1e3, 3)} mm, COR ${fmt(v.cor, 3)}` : "";
    };
    sec.append(el("h3", {}, "Each design: its fragility curves (left) and surface (right)"));
    const cells = grid(sec, 2);
    for (const des of designs) {
      const fits = d.fits.filter((f) => f.design === des && f.median_sa !== null && f.beta > 0);
      const surf = d.surface.find((s) => s.design === des);
      // The IM axis covers the IDA's range (the surface's Sa levels).
      const lo = surf && surf.sa.length ? Math.min(...surf.sa) : 0.05, hi = surf && surf.sa.length ? Math.max(...surf.sa) : 6;
      const sas = Array.from({ length: 80 }, (_, i) => lo + (hi - lo) * i / 79);
      const pick = fits.filter((_, i) => i % Math.max(1, Math.floor(fits.length / 6)) === 0);
      const traces = [];
      pick.forEach((f, k) => {
        const color = PALETTE[k % PALETTE.length];
        traces.push({ type: "scatter", mode: "lines", x: sas, line: { color }, y: sas.map((s) => lognormal(s, f)),
          name: `≥ ${fmt(f.threshold, 4)}`, legendgroup: "t" + k,
          hovertext: `${edpName} ≥ ${fmt(f.threshold, 4)}: Xm ${fmt(f.median_sa, 3)} ${IM.unit}, β ${fmt(f.beta, 3)}; ` +
            `${f.used} records reach it, ${f.censored} censored`, hoverinfo: "text" });
        const row = surf ? surf.threshold.indexOf(f.threshold) : -1;
        if (row >= 0 && surf.observed)
          traces.push({ type: "scatter", mode: "markers", x: surf.sa, y: surf.observed[row], marker: { color, size: 5 },
            name: "observed", legendgroup: "t" + k, showlegend: false });
      });
      const nofit = d.fits.filter((f) => f.design === des && f.median_sa === null).length;
      const div = plot(cells, traces, { title: `Design ${des}${where(des)}: fragility curves of ${edpName} (${fits.length ? fits[0].method : ""}; ` +
          `${nofit} of ${nofit + fits.length} thresholds without a fit)`, height: 380, margin: { r: 16 },
        xaxis: { title: imAxis(), range: [lo, hi] }, yaxis: { title: "probability", range: [0, 1] } });
      // What the records show and how many reach each threshold: the table below, and each curve's hover.
      div.dataset.counts = pick.map((f) => `${f.used}/${f.censored}`).join(" ");
      if (surf) {
        // Only the band of thresholds that has a fit: the rows beyond it are blank.
        const rows = surf.p.map((r, i) => (r.some((v) => v !== null) ? i : -1)).filter((i) => i >= 0);
        const a = rows.length ? rows[0] : 0, b = rows.length ? rows[rows.length - 1] : surf.threshold.length - 1;
        const cut = surf.threshold.length - (b - a + 1);
        plot(cells, [{ type: "heatmap", x: surf.sa, y: surf.threshold.slice(a, b + 1), z: surf.p.slice(a, b + 1), colorscale: PROBABILITY,
          zmin: 0, zmax: 1, colorbar: { title: "P", thickness: 14 }, hovertemplate: `${IM.label} %{x:.3g}, ${edpName} ≥ %{y:.4g}: P %{z:.3f}<extra></extra>` }],
        { title: `Design ${des}: fragility surface (P = 1 dark; blank: no fit${cut ? `; ${cut} thresholds above or below without a fit left out` : ""})`,
          height: 380, xaxis: { title: imAxis() }, yaxis: { title: `threshold (${edp})` } });
      } else cells.append(el("p", { class: "empty" }, `Design ${des}: no surface.`));
    }
    // The medians and dispersions with their 95 % bootstrap intervals: a row per threshold, a
    // column per design; thresholds no design has a fit for are named, not listed.
    const iv = (v, lo, hi, dig) => (v === null ? "no fit" : fmt(v, dig) + (lo !== null && lo !== undefined && hi !== null && hi !== undefined
      ? ` (${fmt(lo, dig)}–${fmt(hi, dig)})` : ""));
    const thresholds = [...new Set(d.fits.map((f) => f.threshold))].sort((p, q) => p - q);
    const some = thresholds.filter((t) => d.fits.some((f) => f.threshold === t && f.median_sa !== null));
    const none = thresholds.filter((t) => !some.includes(t));
    const cell = (des, t) => {
      const f = d.fits.find((x) => x.design === des && x.threshold === t);
      if (!f) return "–";
      if (f.median_sa === null) return `no fit (${f.used} reach it)`;
      return `${iv(f.median_sa, f.median_lo, f.median_hi, 3)} ${IM.unit}; β ${iv(f.beta, f.beta_lo, f.beta_hi, 3)}; ${f.used} / ${f.censored}`;
    };
    const tab = table([`threshold (${edp})`, ...designs.map((des) => `design ${des}${where(des)}`)],
      some.map((t) => [fmt(t, 4), ...designs.map((des) => cell(des, t))]));
    tab.id = "fragility-table";
    sec.append(el("h3", {}, "Fragility medians and dispersions"),
      el("p", { class: "what" }, `Each cell: the median ${IM.label} (95 % interval); β, the logarithmic standard deviation (95 % interval); ` +
        "the records that reach the threshold / those censored (never reaching it within the IDA's range)." +
        (none.length ? ` ${none.length} threshold(s) have no fit for any design (${fmt(none[0], 4)}${none.length > 1 ? "–" + fmt(none[none.length - 1], 4) : ""}): ` +
          "too few records reach them." : "")), tab);
    // The designs side by side at a few thresholds (the paper's Fig. 15 d–f): each design's curve.
    const fitted = [...new Set(d.fits.filter((f) => f.median_sa !== null && f.beta > 0).map((f) => f.threshold))].sort((p, q) => p - q);
    const at = fitted.length <= 3 ? fitted : [fitted[0], fitted[Math.floor(fitted.length / 2)], fitted[fitted.length - 1]];
    const allSa = d.surface.flatMap((x) => x.sa);
    const lo = allSa.length ? Math.min(...allSa) : 0.05, hi = allSa.length ? Math.max(...allSa) : 6;
    const sas = Array.from({ length: 80 }, (_, i) => lo + (hi - lo) * i / 79);
    if (at.length) sec.append(el("h3", {}, "The designs side by side at three thresholds"));
    const side = grid(sec, Math.max(1, at.length));
    for (const t of at) {
      const fs = d.fits.filter((f) => f.threshold === t && f.median_sa !== null && f.beta > 0);
      plot(side, fs.map((f, k) => ({ type: "scatter", mode: "lines", x: sas, line: { color: PALETTE[k % PALETTE.length], width: 3 },
        y: sas.map((x) => lognormal(x, f)), name: `design ${f.design}: median ${fmt(f.median_sa, 3)} ${IM.unit}, β ${fmt(f.beta, 3)}`,
        hovertext: `design ${f.design}${where(f.design)}`, hoverinfo: "text+name" })),
      { title: `The designs side by side: P[${edpName} ≥ ${fmt(t, 4)} | ${IM.label}]`, height: 360, margin: { r: 12 },
        xaxis: { title: imAxis(), range: [lo, hi] }, yaxis: { title: "probability of exceedance", range: [0, 1] } });
    }
    const vols = d.volumes.filter((v) => v.volume !== null);
    const risk = (d.risk || []).filter((r) => r.annual_rate !== null);
    const last = grid(sec, (vols.length ? 1 : 0) + (risk.length ? 1 : 0) + ((d.hazard || []).length ? 1 : 0) || 1);
    if (vols.length) {
      plot(last, [{ type: "bar", x: vols.map((v) => `#${v.design}: ${fmt(v.gap * 1e3, 3)} mm, COR ${fmt(v.cor, 3)}`),
        y: vols.map((v) => v.volume), marker: { color: vols.map((v) => (v.chosen ? "#c0392b" : "#1f3b73")) },
        text: vols.map((v) => (v.coverage === null ? "" : `${fmt(100 * v.coverage, 3)} % of the surface`)),
        error_y: { type: "data", symmetric: false, array: vols.map((v) => (v.volume_hi === null ? 0 : v.volume_hi - v.volume)),
          arrayminus: vols.map((v) => (v.volume_lo === null ? 0 : v.volume - v.volume_lo)) } }],
      { title: "Volume under each fitted fragility surface, 95 % interval " +
          (vols.some((v) => v.chosen) ? "(red: chosen)" : "(no design chosen: see the decision above)"), height: 380,
        yaxis: { title: `volume, ${IM.unit} × ${edp}` } });
    }
    if (risk.length) {
      // The loss-curve view: how often each threshold is exceeded at the site, per design.
      const traces = [...new Set(risk.map((r) => r.design))].map((des) => {
        const rs = risk.filter((r) => r.design === des);
        const v = d.volumes.find((x) => x.design === des);
        return { type: "scatter", mode: "lines+markers", x: rs.map((r) => r.threshold), y: rs.map((r) => r.annual_rate),
          error_y: { type: "data", symmetric: false, array: rs.map((r) => (r.rate_hi === null ? 0 : r.rate_hi - r.annual_rate)),
            arrayminus: rs.map((r) => (r.rate_lo === null ? 0 : r.annual_rate - r.rate_lo)) },
          name: v ? `#${des}: ${fmt(v.gap * 1e3, 3)} mm, COR ${fmt(v.cor, 3)}${v.decision === "chosen" ? " (chosen)" : ""}` : `#${des}` };
      });
      plot(last, traces, { title: "Annual rate of exceeding each threshold at the site (95 % interval)", height: 380,
        xaxis: { title: `threshold (${edp})` }, yaxis: { title: "annual rate, 1/year", type: "log" } });
    }
    if ((d.hazard || []).length)
      plot(last, [{ type: "scatter", mode: "lines+markers", x: d.hazard.map((h) => h.sa), y: d.hazard.map((h) => h.annual_rate),
        name: "site hazard" }], { title: `The site's hazard curve of ${IM.label}`, height: 380, xaxis: { title: imAxis(), type: "log" },
        yaxis: { title: "annual rate of exceedance, 1/year", type: "log" } });
    if (vols.length) {
      const chosen = vols.find((v) => v.chosen);
      if (chosen && chosen.overlaps)
        sec.append(el("p", { class: "banner", id: "choice-overlap" }, `The chosen design's volume interval overlaps another's: ` +
          `with these records the choice is not decided (it is the smallest in ${chosen.smallest_share === null ? "n/a" : fmt(100 * chosen.smallest_share, 3) + " %"} of the resamples).`));
      if (vols.some((v) => v.coverage !== null && v.coverage < 1))
        sec.append(el("p", { class: "what" }, "A volume covers only the fitted part of its surface (the share is on its bar): " +
          "volumes of different coverage compare different EDP ranges."));
    }
    const nodecision = d.volumes.find((v) => v.decision === "none");
    if (nodecision)
      sec.append(el("p", { class: "banner", id: "no-decision" }, ...prose(`No design is chosen: ${nodecision.reason}`)));
    return sec;
  }

  // The design choice when the winner's volume interval overlaps another design's: the page
  // says so at its top, where the recommendation is read.
  function choiceBanner(d) {
    const none = d && d.volumes ? d.volumes.find((v) => v.decision === "none") : null;
    if (none) return el("div", { id: "choice-warning", class: "banner" }, ...prose(`No design is chosen: ${none.reason}`));
    const chosen = d && d.volumes ? d.volumes.find((v) => v.chosen && v.volume !== null) : null;
    if (!chosen || !chosen.overlaps) return null;
    return el("div", { id: "choice-warning", class: "banner" },
      `Warning: the chosen design (${fmt(chosen.gap * 1e3, 3)} mm, COR ${fmt(chosen.cor, 3)}) is not decided by these records: ` +
      "its fragility volume's 95 % interval overlaps another design's (see Fragility).");
  }

  function spectra(d) {
    const sec = section("spectra", "Record spectra", "5 %-damped pseudo-spectral acceleration of each record, their geometric mean " +
      "and ±1 logarithmic standard deviation (the statistics of a lognormal spectrum, which stay positive on the log axis), and the target when the campaign has one.");
    if (d.empty) return null;
    const n = d.records.length, traces = [];
    // The records the IDA also ran, a shade darker (the campaign may run the IDA on some of them).
    const inIda = d.records.filter((r) => IDA_RECORDS.has(r.name)).length;
    const some = inIda > 0 && inIda < n;
    d.records.forEach((r, k) => {
      const ida = some && IDA_RECORDS.has(r.name);
      traces.push({ type: "scatter", mode: "lines", x: d.periods, y: r.sa_g, name: some ? (ida ? `the ${inIda} records of the IDA` :
        `the other ${n - inIda} records`) : "records", legendgroup: ida ? "ida" : "rec", line: { width: 1, color: ida ? "#5d6b85" : "#b4bccb" },
        showlegend: some && (ida ? !d.records.slice(0, k).some((q) => IDA_RECORDS.has(q.name)) : !d.records.slice(0, k).some((q) => !IDA_RECORDS.has(q.name))),
        hovertemplate: `${r.name}${ida ? " (IDA)" : ""}<br>T %{x:.3f} s, Sa %{y:.3f} g<extra></extra>` });
    });
    // ln Sa of the records at each period (a zero ordinate has no logarithm and is left out).
    const logs = d.periods.map((_, k) => d.records.map((r) => r.sa_g[k]).filter((v) => v > 0).map(Math.log));
    const mu = logs.map((l) => (l.length ? l.reduce((s, v) => s + v, 0) / l.length : NaN));
    const beta = logs.map((l, k) => (l.length > 1 ? Math.sqrt(l.reduce((s, v) => s + (v - mu[k]) ** 2, 0) / (l.length - 1)) : 0));
    traces.push({ type: "scatter", mode: "lines", x: d.periods, y: mu.map(Math.exp), name: "geometric mean", line: { width: 3, color: "#1f3b73" } });
    traces.push({ type: "scatter", mode: "lines", x: d.periods, y: mu.map((m, k) => Math.exp(m + beta[k])), name: "geometric mean ×/÷ exp(σ_ln)", line: { dash: "dash", color: "#1f3b73" } });
    traces.push({ type: "scatter", mode: "lines", x: d.periods, y: mu.map((m, k) => Math.exp(m - beta[k])), showlegend: false, line: { dash: "dash", color: "#1f3b73" } });
    if (d.target) traces.push({ type: "scatter", mode: "lines", x: d.periods, y: d.target.sa_g, name: d.target.name, line: { width: 3, color: "#c0392b" } });
    plot(sec, traces, { title: `${n} records${some ? ` (${inIda} of them in the IDA)` : ""} (T1 = ${fmt(d.t1, 4)} s)` + (d.target ? ` and ${d.target.name}` : ", no target spectrum in the config"),
      xaxis: { title: "period, s", type: "log" }, yaxis: { title: "Sa, g", type: "log" }, height: 520,
      shapes: [{ type: "line", x0: d.t1, x1: d.t1, yref: "paper", y0: 0, y1: 1, line: { dash: "dot" } }],
      annotations: [{ x: Math.log10(d.t1), y: 1, yref: "paper", text: `T1 = ${fmt(d.t1, 3)} s`, showarrow: false,
        xanchor: "left", yanchor: "top", font: { size: 12 }, bgcolor: "rgba(255,255,255,0.8)" }] });
    return sec;
  }

  const FRF_FLOOR = -300;  // dB: the FRF axis's lower end (the third passband's top shows at ζ = 0.01)

  function waves(d) {
    const sec = section("waves", "Dispersion and FRF of the periodic pipe", "Attenuation per span Re μ on rigid supports (PPR_r, Eq. 8) and rack supports (PPR_f, Eq. 5, both roots), undamped and with internal damping; the 40-span FRF (Eq. 9).");
    if (d.empty) return null;
    // The undamped stop bands, shaded: from 0 to the first edge, then between every second pair.
    const fmax = d.f_hz[d.f_hz.length - 1];
    const bands = (edges) => {
      const e = [0, ...(edges || [])], out = [];
      for (let i = 0; i < e.length; i += 2)
        out.push({ type: "rect", xref: "x", yref: "paper", x0: e[i], x1: i + 1 < e.length ? e[i + 1] : fmax, y0: 0, y1: 1,
          fillcolor: "rgba(31,59,115,0.10)", line: { width: 0 }, layer: "below" });
      return out;
    };
    // The bands that start below the axis's end: those the plot shows.
    const band = (edges) => {
      const e = [0, ...(edges || [])];
      const shown = (edges || []).length ? e.filter((x, i) => i % 2 === 0 && x < fmax).length : 0;
      return `${shown} stop band(s) shaded`;
    };
    const traces = [];
    for (const [z, v] of Object.entries(d.ppr_r)) traces.push({ type: "scatter", mode: "lines", x: d.f_hz, y: v, name: `PPR_r ζ=${z}` });
    plot(sec, traces, { title: `PPR_r: attenuation per span, rigid supports (${band(d.ppr_r_edges)})`,
      xaxis: { title: "frequency, Hz", range: [0, fmax] }, yaxis: { title: "Re μ" }, shapes: bands(d.ppr_r_edges) });
    const tf = [];
    for (const [z, v] of Object.entries(d.ppr_f1)) tf.push({ type: "scatter", mode: "lines", x: d.f_hz, y: v, name: `PPR_f μ1 ζ=${z}` });
    for (const [z, v] of Object.entries(d.ppr_f2)) tf.push({ type: "scatter", mode: "lines", x: d.f_hz, y: v, name: `PPR_f μ2 ζ=${z}`, line: { dash: "dot" } });
    plot(sec, tf, { title: "PPR_f: attenuation per span, rack supports (both roots" + (d.ppr_f_edges ? `; ${band(d.ppr_f_edges)})` : ")"),
      xaxis: { title: "frequency, Hz", range: [0, fmax] }, yaxis: { title: "Re μ" }, shapes: d.ppr_f_edges ? bands(d.ppr_f_edges) : [] });
    // Eq. 9: the rotation at the far end over the rotation imposed at the near end. Deep in the stop
    // bands it falls to hundreds of dB, which no reader needs: the axis stops at FRF_FLOOR.
    const top = Math.max(0, ...d.frf.db.filter(Number.isFinite)), low = Math.min(...d.frf.db.filter(Number.isFinite));
    const floor = Math.max(FRF_FLOOR, low);
    plot(sec, [{ type: "scatter", mode: "lines", x: d.frf.f_hz, y: d.frf.db, name: "FRF" }],
      { title: `FRF of ${d.frf.spans} spans on rigid supports, ζ = ${d.frf.zeta}: the rotation at the far end over the rotation ` +
          `imposed at the near end (Eq. 9; the stop bands shaded` + (low < floor ? `; it falls to ${fmt(low, 3)} dB, below the axis)` : ")"),
        xaxis: { title: "frequency, Hz", range: [0, fmax] },
        yaxis: { title: "rotation transmissibility |φ_end/φ_start|, dB", range: [floor, top + 10] },
        shapes: bands(d.ppr_r_edges) });
    return sec;
  }

  function bifurcation(d) {
    const sec = section("bifurcation", "Bifurcation diagram", "Stroboscopic displacement of the bumper node, one sample per forcing period after the transient (dark: periodic columns).");
    if (d.empty) return null;
    const byFreq = d.sweep === "frequency";
    const xs = [], ys = [], cs = [];
    for (const p of d.points)
      for (const v of p.disp) {
        xs.push(byFreq ? p.frequency : p.amplitude);
        ys.push(v * 1e3);
        cs.push(p.period > 0 ? "#1f3b73" : "#c0392b");
      }
    plot(sec, [{ type: "scatter", mode: "markers", x: xs, y: ys, marker: { size: 3, color: cs }, name: "samples" }],
      { title: `gap ${fmt(d.gap * 1e3, 3)} mm, COR ${fmt(d.cor, 3)}`, xaxis: { title: byFreq ? "frequency, Hz" : "amplitude, m/s²" },
        yaxis: { title: "displacement, mm" },
        shapes: [1, -1].map((s) => ({ type: "line", xref: "paper", x0: 0, x1: 1, y0: s * d.gap * 1e3, y1: s * d.gap * 1e3, line: { dash: "dash", color: "#888" } })) });
    return sec;
  }

  // A few IDA runs simulated again when the report was made (report/time_history.h): the bumper
  // node's displacement with its gap and the counted impacts, and the energies, against time.
  function histories(d) {
    const sec = section("histories", "Time histories of representative IDA runs",
      "For each IDA design, the record nearest the records' median demand at the middle level of the IDA's grid and the run " +
      "with the most impacts, simulated again with the campaign's model and integrator when this report was made: " +
      "the bumper node's displacement against its gap (dashed, ±gap), the impacts n_imp counts (×, at the stop they hit), " +
      "and the input energy with where it went (damping, impacts, and what the span still holds).");
    if (d.empty) return null;
    for (const n of d.notes || []) sec.append(el("p", { class: "what" }, n));
    // A row per design: its runs side by side.
    const designs = [...new Set(d.runs.map((r) => r.design))];
    const rows = new Map(designs.map((des) => [des, grid(sec, Math.max(...designs.map((x) => d.runs.filter((r) => r.design === x).length)))]));
    for (const r of d.runs) {
      const cell = el("div", { class: "cell" });
      rows.get(r.design).append(cell);
      const h = r.history, gap = r.bumper_gap * 1e3;
      const same = r.n_imp === r.n_imp_stored ? `n_imp ${r.n_imp}, as stored` : `n_imp ${r.n_imp} here, ${r.n_imp_stored} stored`;
      const who = `Design ${r.design} (gap ${fmt(r.gap * 1e3, 3)} mm, COR ${fmt(r.cor, 3)}): ${r.label} at ${IM.label} = ` +
        `${fmt(r.sa, 3)} ${IM.unit} (record × ${fmt(r.scale_factor, 3)}); ${same}`;
      const share = r.e_in_end > 0 ? ` The impacts dissipated ${fmt(r.e_imp_end / 1e3, 3)} kJ, ${fmt(100 * r.e_imp_end / r.e_in_end, 3)} % ` +
        `of the input energy (${fmt(r.e_in_end / 1e3, 3)} kJ), damping ${fmt(100 * r.e_dam_end / r.e_in_end, 3)} %.` : "";
      const p = el("p", { class: "run" }, el("b", {}, who), ` — ${r.why}` +
        (r.edp !== "n_imp" && r.edp_value !== null ? ` (${r.edp} ${fmt(r.edp_value, 4)})` : "") + "." + share);
      cell.append(p);
      const it = r.impacts.t, sides = r.impacts.side;
      const traces = [
        { type: "scatter", mode: "lines", x: h.t, y: h.disp.map((v) => v * 1e3), name: `node ${r.bumper_node} displacement`,
          line: { width: 1, color: "#1f3b73" } },
        { type: "scatter", mode: "markers", x: it, y: sides.map((s) => s * gap), name: `impacts counted (${r.impacts_counted})`,
          marker: { symbol: "x-thin", size: 7, color: "#c0392b", line: { width: 1.5, color: "#c0392b" } } },
        { type: "scatter", mode: "lines", x: h.t, y: h.e_in.map((v) => v / 1e3), name: "input", xaxis: "x2", yaxis: "y2",
          line: { width: 2, color: "#111" } },
        { type: "scatter", mode: "lines", x: h.t, y: h.e_dam.map((v) => v / 1e3), name: "damped", xaxis: "x2", yaxis: "y2",
          line: { width: 2, color: "#2e8b57" } },
        { type: "scatter", mode: "lines", x: h.t, y: h.e_imp.map((v) => v / 1e3), name: "dissipated by impacts", xaxis: "x2", yaxis: "y2",
          line: { width: 2, color: "#c0392b" } },
        { type: "scatter", mode: "lines", x: h.t, y: h.e_mech.map((v) => v / 1e3), name: "kinetic + strain (held)", xaxis: "x2", yaxis: "y2",
          line: { width: 1, color: "#888", dash: "dot" } },
      ];
      const tmax = h.t.length ? h.t[h.t.length - 1] : 1;
      const dmax = Math.max(gap, ...h.disp.map((v) => Math.abs(v) * 1e3)) * 1.08;
      plot(cell, traces, {
        title: `${r.record}, ${IM.label} = ${fmt(r.sa, 3)} ${IM.unit}, gap ${fmt(gap, 3)} mm, COR ${fmt(r.cor, 3)}`,
        height: 560, grid: { rows: 2, columns: 1, pattern: "independent", roworder: "top to bottom" },
        xaxis: { title: "", range: [0, tmax], anchor: "y", domain: [0, 1] },
        yaxis: { title: "displacement, mm", domain: [0.52, 1], range: [-dmax, dmax] },
        xaxis2: { title: "time, s", range: [0, tmax], anchor: "y2", matches: "x", domain: [0, 1] },
        yaxis2: { title: "energy, kJ", domain: [0, 0.4], rangemode: "tozero" },
        shapes: [1, -1].map((s) => ({ type: "line", xref: "x", yref: "y", x0: 0, x1: tmax, y0: s * gap, y1: s * gap,
          line: { dash: "dash", color: "#c0392b", width: 1 } })).concat(r.duration < tmax ? [{ type: "line", xref: "x2",
          yref: "y2 domain", x0: r.duration, x1: r.duration, y0: 0, y1: 1, line: { dash: "dot", color: "#888", width: 1 } }] : []),
        annotations: [{ xref: "paper", yref: "y", x: 1, y: gap, text: `+gap ${fmt(gap, 3)} mm`, showarrow: false, xanchor: "right",
          yanchor: "bottom", font: { size: 11, color: "#c0392b" } },
        { xref: "paper", yref: "y", x: 1, y: -gap, text: `−gap`, showarrow: false, xanchor: "right", yanchor: "top",
          font: { size: 11, color: "#c0392b" } }].concat(r.duration < tmax ? [{ xref: "x2", yref: "y2 domain", x: r.duration, y: 1,
          text: "end of the record; free decay →", showarrow: false, xanchor: "right", yanchor: "top", font: { size: 11, color: "#555" } }] : []),
      });
    }
    return sec;
  }

  // The paper's published numbers (Aloschi, Andreotti & Bursi, Sci. Rep. 2023; the page and
  // figure of each), which a campaign on the paper's span is set beside.
  const PAPER = {
    gaps: [[0, 5.25], [11.94, 21.01], [32.79, 47.27], [64.30, 84.03]],  // Hz, PPR_r undamped (Fig. 7, Results)
    designs: [{ n: 1, gap: 0.064, cor: 0.49, volume: 6698 }, { n: 2, gap: 0.058, cor: 0.52, volume: 7069 },
      { n: 3, gap: 0.080, cor: 0.39, volume: 7270 }],  // Fig. 9 circles; V1-V3 in g x n_imp (Fig. 15a-c)
    reach3000: [1, 1.6, 1.7, 2.4, 2.5, 5, 5.3, 7],  // g: design #1, Sa(T1) where each record reaches 3000 impacts (Fig. 14a)
  };

  // A short comparison with the paper, from this database, for a campaign on the paper's span.
  function paper(data) {
    const sec = section("paper", "This campaign beside the paper", "The campaign's model is the span of Aloschi, Andreotti & " +
      "Bursi (2023), under real records: a few of the paper's published numbers (\"paper\") beside this database's (\"vida\"). docs/paper-comparison.md " +
      "sets every number of the paper beside vida's, under both impact laws, with the reason for each difference.");
    const rows = [];
    const w = data.waves || {};
    if (w.ppr_r_edges && w.ppr_r_edges.length >= 7) {
      const e = [0, ...w.ppr_r_edges];
      const vida = PAPER.gaps.map((_, i) => [e[2 * i], e[2 * i + 1]]);
      const worst = Math.max(...PAPER.gaps.flatMap((g, i) => g.map((x, k) => (x > 0 ? Math.abs(vida[i][k] / x - 1) : 0))));
      rows.push(["stop bands of the span on rigid supports (PPR_r, undamped)", PAPER.gaps.map((g) => `${g[0]}–${g[1]}`).join(", ") + " Hz (Fig. 7)",
        vida.map((g) => `${fmt(g[0], 4)}–${fmt(g[1], 4)}`).join(", ") + " Hz", `edges within ${fmt(100 * worst, 2)} %`]);
    }
    const law = data.demands && data.demands.energy_gain ? data.demands.energy_gain.impact_law : null;
    rows.push(["impact law", "the node's velocity reversed, v⁺ = −COR·v⁻ (Eq. 10, MATLAB)", law || "mass_impulse (the default)",
      law === "nodal_velocity" ? "the paper's law" : "vida's energy-consistent law: the counts and volumes differ from the paper's (docs/impact-laws.md)"]);
    const global = ((data.fronts || {}).fronts || []).find((f) => f.front === "global");
    if (global)
      rows.push(["CORs on the global Pareto front", "the whole range 0–1 (Fig. 9)", `${fmt(Math.min(...global.cor), 2)}–${fmt(Math.max(...global.cor), 2)}`,
        `${global.cor.length} front points`]);
    const curves = (data.ida || {}).curves || [];
    const ida = [...new Map(curves.map((c) => [c.design, c])).values()];
    if (ida.length) {
      const same = (a, b) => Math.abs(a.gap - b.gap) < 1e-9 && Math.abs(a.cor - b.cor) < 1e-9;
      rows.push(["the IDA's designs (gap, COR)", PAPER.designs.map((p) => `#${p.n} ${p.gap * 1e3} mm/${p.cor}`).join(", ") + " (Fig. 9)",
        ida.map((c) => `${c.design}: ${fmt(c.gap * 1e3, 3)} mm/${fmt(c.cor, 3)}`).join(", "),
        ida.some((c) => PAPER.designs.some((p) => same(p, c))) ? "the paper's designs" : "vida's own picks from its front (stages.ida.pick)"]);
      const sas = curves.flatMap((c) => c.sa);
      rows.push(["IDA records and levels", "the 8 records marked * in Table 2, Sa(T1) to ≈ 7 g (Fig. 14)",
        `${new Set(curves.map((c) => c.record)).size} records, ${IM.label} ${fmt(Math.min(...sas), 3)}–${fmt(Math.max(...sas), 3)} ${IM.unit}`, ""]);
      for (const [n, c] of ida.entries()) {
        const cs = curves.filter((x) => x.design === c.design);
        // The paper gives these for its design #1 only: beside vida's design of the same (gap,
        // COR), or beside the first when none is the paper's #1.
        const paperOne = PAPER.designs.length && same(PAPER.designs[0], c);
        const beside = paperOne || (n === 0 && !ida.some((x) => PAPER.designs.length && same(PAPER.designs[0], x)));
        const reach = cs.map((x) => { const k = x.n_imp.findIndex((v) => v >= 3000); return k < 0 ? null : x.sa[k]; });
        const got = reach.filter((v) => v !== null).sort((a, b) => a - b);
        const top = Math.max(...cs.flatMap((x) => x.n_imp));
        rows.push([`design ${c.design}: ${IM.label} where each record first reaches n_imp = 3000`,
          beside ? `design #1: ${PAPER.reach3000.join(", ")} g (all 8)` : "— (given for the paper's design #1 only)", got.length ? `${got.map((v) => fmt(v, 3)).join(", ")} ${IM.unit} (${got.length} of ${cs.length})`
            : `none of ${cs.length} within the grid (largest n_imp ${top})`, ""]);
      }
    }
    const vols = ((data.fragility || {}).volumes || []).filter((v) => v.volume !== null);
    if (vols.length) {
      const same = (a, b) => Math.abs(a.gap - b.gap) < 1e-9 && Math.abs(a.cor - b.cor) < 1e-9;
      rows.push(["fragility volumes", PAPER.designs.map((p) => `V${p.n} ${p.volume}`).join(", ") + " g (Fig. 15a–c); smallest #1",
        vols.map((v) => `${v.design}: ${fmt(v.volume, 4)} (${v.coverage === null ? "–" : fmt(100 * v.coverage, 3) + " % of its surface"})`).join(", "),
        vols.map((v) => { const p = PAPER.designs.find((q) => same(q, v)); return p ? `design ${v.design} is #${p.n}: ${fmt(100 * v.volume / p.volume, 3)} % of V${p.n}` : null; })
          .filter((x) => x).join("; ") || "other designs than the paper's: volumes not comparable one to one"]);
    }
    const t = table(["quantity", "paper", "vida (this database)", "note"], rows);
    t.id = "paper-table";
    sec.append(t);
    return sec;
  }

  function campaign(c) {
    const sec = section("campaign", "Campaign configuration", `${c.config_path} — ${c.engine}; database ${c.database}`);
    sec.append(el("pre", { class: "config" }, c.config_text));
    return sec;
  }

  // Set by render before the sections are drawn: what one section shows of another's data.
  let DESIGN_POINTS = [], WARNINGS = [], SPECTRA_RECORDS = 0;

  const TITLES = { design: "Design points", demands: "Demands", validation: "Surrogate validation", surfaces: "Response surfaces",
    fronts: "Pareto fronts", ida: "IDA curves", fragility: "Fragility", spectra: "Record spectra", waves: "Dispersion and FRF",
    bifurcation: "Bifurcation diagram", histories: "Time histories", paper: "This campaign beside the paper" };

  // Which records the IDA ran and why: those `stages.ida.records` names, or every record.
  function idaRecordsWhy(d, nrec) {
    const used = new Set((d.curves || []).map((c) => c.record)).size;
    if (d.records_named && d.records_named.length)
      return `the ${used} record(s) the config names for it (stages.ida.records), of the campaign's ${nrec}`;
    return `every record of the campaign (the config names none for it in stages.ida.records)`;
  }

  // The first section: what was decided, the campaign in numbers, every warning, and what the
  // report leaves out and why; the figures follow.
  function summary(data, skipped, banners) {
    const sec = section("summary", "Summary", "The decision, the campaign in numbers and every warning; the figures follow.");
    const fr = data.fragility || {}, vols = fr.volumes || [];
    const chosen = vols.find((v) => v.chosen && v.decision !== "none"), none = vols.find((v) => v.decision === "none");
    const iv = (v, lo, hi, dig) => (v === null || v === undefined ? "–" : fmt(v, dig) +
      (lo !== null && lo !== undefined && hi !== null && hi !== undefined ? ` (95 %: ${fmt(lo, dig)} to ${fmt(hi, dig)})` : ""));
    const edp = fr.edp ? (fr.edp.unit ? `${fr.edp.name}, ${fr.edp.unit}` : fr.edp.name) : "EDP";
    let decision;
    if (chosen)
      decision = `Decision: design ${chosen.design}, gap ${fmt(chosen.gap * 1e3, 3)} mm, COR ${fmt(chosen.cor, 3)}` +
        ` (chosen by ${chosen.choose_by || "volume"} among ${vols.length} IDA design(s)).`;
    else if (none) decision = `Decision: none. ${none.reason}`;
    else decision = "Decision: none yet (the fragility stage has not run in this campaign).";
    sec.append(el("p", { class: "decision", id: "decision" }, ...prose(decision)));
    if (vols.length) {
      const t = table(["design", "gap, mm", "COR", `fragility volume, ${IM.unit} × ${edp}`, "share of its surface fitted",
        "smallest volume in what share of the resamples", "annual rate, 1/year", "decision"],
      vols.map((v) => [String(v.design), fmt(v.gap * 1e3, 3), fmt(v.cor, 3), iv(v.volume, v.volume_lo, v.volume_hi, 3),
        v.coverage === null ? "–" : `${fmt(100 * v.coverage, 3)} %`, v.smallest_share === null ? "–" : `${fmt(100 * v.smallest_share, 3)} %`,
        v.annual_rate === null || v.annual_rate === undefined ? "–" : fmt(v.annual_rate, 3), v.decision || (v.chosen ? "chosen" : "")]));
      t.id = "decision-table";
      sec.append(t);
      sec.append(el("p", { class: "what", id: "decision-caption" }, ...prose("Fragility volume: the volume under the design's " +
        "fitted fragility surface (Eq. 23; the smaller, the less likely the thresholds are exceeded), with its 95 % interval over " +
        "bootstrap resamples of the records (`stages.fragility.bootstrap` of them). Share of its surface fitted: the (threshold, " +
        "intensity) cells with a fit, which the volume covers. Smallest volume in what share of the resamples: how often, over " +
        "those resamples, this design's volume was the smallest of all, i.e. how firmly the records decide the choice " +
        "(100 %: every resample picks it).")));
    }
    const risk = (fr.risk || []).filter((r) => chosen && r.design === chosen.design && r.annual_rate !== null);
    if (risk.length) {
      sec.append(el("h3", {}, `Risk of the chosen design at the site`));
      sec.append(table([`threshold (${edp})`, "annual rate of exceedance (95 %)", "return period, years", "P in 50 years"],
        risk.map((r) => [fmt(r.threshold, 4), iv(r.annual_rate, r.rate_lo, r.rate_hi, 3), fmt(r.return_period_years, 4),
          r.p_50_years === null ? "–" : `${fmt(100 * r.p_50_years, 3)} %`])));
    }
    // The campaign in numbers.
    const st = data.status || {}, j = st.jobs || {}, tm = st.timing || {};
    const curves = (data.ida && data.ida.curves) || [];
    const idaDesigns = new Set(curves.map((c) => c.design)).size, idaRecords = new Set(curves.map((c) => c.record)).size;
    const idaLevels = new Set(curves.flatMap((c) => c.sa)).size;
    const fits = (fr.fits || []), fitted = fits.filter((f) => f.median_sa !== null).length;
    const nrec = data.spectra && data.spectra.records ? data.spectra.records.length : 0;
    const rows = [
      ["records", String(nrec)],
      ["design points of the campaign", String(DESIGN_POINTS.length)],
      ["jobs", `${j.done || 0} done, ${j.failed || 0} failed, ${(j.pending || 0) + (j.leased || 0)} not finished, of ${j.total || 0}`],
      ["first natural period T1", `${fmt(data.campaign.t1_s, 4)} s`],
      ["IDA", curves.length ? `${idaDesigns} design(s) × ${idaRecords} record(s) × ${idaLevels} ${IM.label} level(s); ` +
        idaRecordsWhy(data.ida, nrec) : "not run"],
      ["fragility fits", fits.length ? `${fitted} of ${fits.length} (design, threshold) pairs fitted` : "not run"],
      ["worker CPU", `${fmt(tm.worker_cpu_s, 3)} s for ${tm.results || 0} results`],
    ];
    sec.append(el("h3", {}, "The campaign in numbers"), table(["", ""], rows));
    // Every warning.
    const w = data.warnings || {};
    const lines = [...(w.sanity || []).map((x) => "Sanity: " + x), ...(w.units || []).map((x) => "Units: " + x), ...WARNINGS];
    if ((st.failures || []).length) lines.push(`${st.failures.length} job(s) failed (see Progress, workers, failures and timings).`);
    if (data.demands && data.demands.missing) lines.push("Demands partly missing: " + data.demands.missing + ".");
    sec.append(el("h3", {}, `Warnings (${lines.length + banners.length})`));
    for (const b of banners) sec.append(b);
    if (lines.length) {
      const ul = el("ul", { id: "warnings" });
      for (const l of lines) ul.append(el("li", {}, ...prose(l)));
      sec.append(ul);
    } else if (!banners.length) sec.append(el("p", { id: "warnings" }, "None."));
    if (skipped.length) {
      const ul = el("ul", { id: "not-shown" });
      for (const [key, why] of skipped) ul.append(el("li", {}, ...prose(`${TITLES[key] || key}: ${why}.`)));
      sec.append(el("h3", {}, "Not in this report"), ul);
    }
    return sec;
  }

  function render(data) {
    const root = document.getElementById("vida");
    root.replaceChildren();
    document.getElementById("title").textContent = `vida — ${data.campaign.name}`;
    if (data.campaign.im) IM = data.campaign.im;
    DESIGN_POINTS = data.design && data.design.points ? data.design.points : [];
    const seen = new Map();
    for (const c of (data.ida && data.ida.curves) || []) seen.set(`${c.gap}/${c.cor}`, { design: c.design, gap: c.gap, cor: c.cor });
    IDA_DESIGNS = [...seen.values()];
    IDA_RECORDS = new Set(((data.ida && data.ida.curves) || []).map((c) => c.record));
    FRAGILITY = data.fragility || null;
    SPECTRA_RECORDS = data.spectra && data.spectra.records ? data.spectra.records.length : 0;
    WARNINGS = [];
    const banners = [energyBanner(data.demands), validationBanner(data.validation), choiceBanner(data.fragility)].filter((b) => b);
    const builders = [...(data.campaign.paper ? [["paper", () => paper(data)]] : []), ["design", design], ["demands", demands], ["validation", validation], ["surfaces", surfaces], ["fronts", fronts], ["ida", ida], ["fragility", fragility],
      ["histories", histories], ["spectra", spectra], ["waves", waves], ["bifurcation", bifurcation]];
    // The summary goes first but is written last: it lists what the figures warned about.
    const top = el("div");
    root.append(top);
    PAGE = root;
    const skipped = [];
    for (const [key, f] of builders) {
      try {
        const sec = f(data[key] || { empty: "no data" });
        if (!sec) {
          // No empty sections: the summary says what is left out and why.
          const drawn = document.getElementById("sec-" + key);
          if (drawn) drawn.remove();
          skipped.push([key, (data[key] && data[key].empty) || "no data"]);
        }
      } catch (e) {
        const sec = document.getElementById("sec-" + key) || section(key, TITLES[key] || key);
        sec.append(el("p", { class: "error" }, "This section could not be drawn: " + e));
        console.error(e);
      }
    }
    const s = section("status", "Progress, workers, failures and timings");
    s.append(statusBlock(data.status));
    campaign(data.campaign);
    PAGE = null;
    top.replaceWith(summary(data, skipped, banners));
  }

  function live() {
    let data = window.VIDA_DATA;
    const refreshStatus = () => fetch("/api/status").then((r) => r.json()).then((s) => {
      const old = document.getElementById("status");
      if (old) old.replaceWith(statusBlock(s));
    }).catch(() => {});
    const refreshReport = () => fetch("/api/report").then((r) => r.json()).then((d) => { data = d; render(d); }).catch(() => {});
    render(data);
    setInterval(refreshStatus, 1000);
    setInterval(refreshReport, 10000);
  }

  window.addEventListener("DOMContentLoaded", () => (window.VIDA_LIVE ? live() : render(window.VIDA_DATA)));
})();
