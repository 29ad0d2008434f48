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

  // Where a new section goes: on the page at once, so that Plotly measures the width it has
  // (a plot drawn detached takes Plotly's default 700 px).
  let PAGE = null;

  function section(id, title, what) {
    const s = el("section", { id: "sec-" + id }, el("h2", {}, title));
    if (what) s.append(el("p", { class: "what" }, what));
    if (PAGE) PAGE.append(s);
    return s;
  }

  function empty(sec, why) {
    sec.append(el("p", { class: "empty" }, "Nothing to show: " + why + "."));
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
    const title = layout.title && typeof layout.title === "object" ? layout.title.text : layout.title;
    if (title) {
      const lines = wrap(title);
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
      const width = 1100;
      let rows = 1, used = 0;
      for (const n of names) {
        const w = 50 + 6.5 * n.length;
        if (used + w > width && used > 0) { ++rows; used = 0; }
        used += w;
      }
      lay.margin.b += 20 * rows + 10;
      lay.height = (layout.height || BASE.height) + 20 * rows + 10;
    }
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
    for (const r of rows) b.append(el("tr", {}, ...r.map((c) => el("td", {}, c))));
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
    plot(sec, [{
      type: "scatter", mode: "markers", x: p.map((q) => q.gap * 1e3), y: p.map((q) => q.cor),
      text: p.map((q) => `${q.kind}, ${IM.label} ${fmt(q.sa)} ${IM.unit}`), marker: { size: p.map((q) => 6 + 4 * q.sa), color: p.map((q) => q.sa),
        colorscale: "Viridis", showscale: true, colorbar: { title: `${IM.label} ${IM.unit}` } }, name: "design points",
    }], { title: `Design points (marker size and colour: ${IM.label})`, xaxis: { title: "gap, mm" }, yaxis: { title: "COR" } });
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
      "Per design point, across records: n_imp (rebounds approaching at ≥ count_speed) beside n_imp_all (every rebound: " +
      "the difference is what the count cut-off removes), impact episodes, the largest bending stress and support force, " +
      "and the largest approach speed (docs/demands.md).");
    if (d.empty) return null;
    if (d.missing) sec.append(el("p", { class: "empty" }, "Partly missing: " + d.missing + "."));
    const p = d.points;
    const label = (q) => `#${q.point} ${fmt(q.gap * 1e3, 4)} mm, ${fmt(q.cor, 4)}, ${fmt(q.sa, 4)} ${IM.unit}`;
    const layout = (title, y) => ({ title, yaxis: { title: y }, xaxis: { tickangle: -45 },
      margin: { b: 140, l: 70, t: 40, r: 20 }, height: 480 });
    // One box per point, of the values it has (an older engine's results have none).
    const boxes = (key, name, color) => p.map((q) => {
      const y = [], text = [];
      q[key].forEach((v, i) => { if (v !== null) { y.push(v); text.push(q.records[i]); } });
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
      ["max_impact_speed_ms", "Largest approach speed across records", "max_impact_speed, m/s", "#ff7f0e"]]) {
      const t = boxes(key, y, color);
      if (t.length && key === "n_episodes") plot(sec, t.map(countBox), Object.assign(layout(title, y), { yaxis: countAxis(y) }));
      else if (t.length) plot(sec, t, layout(title, y));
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
    if (d.empty) sec.append(el("p", { class: "what" }, "No validation designs: " + d.empty + "; the leave-one-out check only."));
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
      "Warning: " + w.map((o) => o.warning).join("; ") + ". Its predictions (surfaces, fronts, the designs picked from them) " +
      "should not be trusted without the simulations that check them (see Surrogate validation).");
  }

  function surfaces(d) {
    const sec = section("surfaces", "Response surfaces over (gap, COR)",
      "Kriging means of O1 and n_imp at three Sa levels, with that level's Pareto points (max O1, min n_imp).");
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
    for (const lv of d.levels) {
      const here = training.filter((q) => Math.abs(q.sa - lv.sa) <= 1e-9 * Math.max(1, lv.sa));
      for (const [key, name] of [["o1", "O1"], ["o2", "n_imp"]]) {
        const before = clipped;
        const z = key === "o1" ? clip(lv[key]) : lv[key];
        const traces = [{ type: "contour", x: lv.gap.map((g) => g * 1e3), y: lv.cor, z, colorscale: "Viridis",
          colorbar: { title: name }, contours: { coloring: "heatmap", showlabels: true }, name, showlegend: false }];
        if (here.length)
          traces.push({ type: "scatter", mode: "markers", x: here.map((q) => q.gap * 1e3), y: here.map((q) => q.cor),
            marker: { color: "white", size: 9, symbol: "circle-open", line: { color: "black", width: 2 } }, name: "training points (simulated)" });
        if (lv.pareto.length)
          traces.push({ type: "scatter", mode: "markers", x: lv.pareto.map((q) => q[0] * 1e3), y: lv.pareto.map((q) => q[1]),
            marker: { color: "red", size: 8, line: { color: "white", width: 1 } }, name: "Pareto points" });
        const note = clipped > before ? ` (${clipped - before} predictions below 0 clipped to 0)` : "";
        plot(sec, traces, { title: `${name} at ${IM.label} = ${fmt(lv.sa, 3)} ${IM.unit}${note}`, xaxis: { title: "gap, mm" }, yaxis: { title: "COR" } });
        const sd = lv[key + "_sd"];
        if (sd)
          plot(sec, [{ type: "contour", x: lv.gap.map((g) => g * 1e3), y: lv.cor, z: sd, colorscale: "Greys",
            colorbar: { title: "σ" }, contours: { coloring: "heatmap", showlabels: true }, name: name + " σ", showlegend: false },
          ...(here.length ? [{ type: "scatter", mode: "markers", x: here.map((q) => q.gap * 1e3), y: here.map((q) => q.cor),
            marker: { color: "#c0392b", size: 8 }, name: "training points (simulated)" }] : [])],
          { title: `Kriging standard deviation of ${name} at ${IM.label} = ${fmt(lv.sa, 3)} ${IM.unit} (small near the training points)`,
            xaxis: { title: "gap, mm" }, yaxis: { title: "COR" }, height: 400 });
      }
    }
    if (clipped) {
      const flag = el("p", { class: "banner", id: "o1-clipped" }, `${clipped} Kriging predictions of O1 were below 0 and are drawn as 0: ` +
        "O1 = E_imp/E_tot cannot be negative, so the surrogate is extrapolating there (see Surrogate validation).");
      sec.insertBefore(flag, sec.querySelector(".plot"));
      WARNINGS.push(flag.textContent);
    }
    return sec;
  }

  // The IDA's designs (gap, COR), from its curves: marked wherever a design is drawn.
  let IDA_DESIGNS = [];

  function fronts(d) {
    const sec = section("fronts", "Pareto fronts", "Non-dominated designs (max O1, min n_imp): the global front over the " +
      "cloud of every prediction of the grid (grey), then the front at each Sa level; the surrogate's predictions (solid) and, " +
      "when stages.pareto.source asks for them, the record means of a simulated grid (dashed). Stars: the designs the IDA ran.");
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

  function ida(d) {
    const edp = d.edp || { name: "n_imp", unit: "" };
    const axis = edp.unit ? `${edp.name}, ${edp.unit}` : edp.name;
    const sec = section("ida", "IDA curves", `${edp.name} (the fragility stage's EDP) against ${IM.label} per record (thin), ` +
      `moving averages over ${d.window} levels (thick), the 16/50/84 % fractiles over the records (black), per design, and the ` +
      "fragility thresholds (dotted verticals).");
    if (d.empty) return null;
    const designs = [...new Set(d.curves.map((c) => c.design))];
    for (const des of designs) {
      const cs = d.curves.filter((c) => c.design === des);
      const traces = [];
      cs.forEach((c, i) => {
        const color = PALETTE[i % PALETTE.length];
        const x = c.edp || c.n_imp;
        traces.push({ type: "scatter", mode: "lines+markers", x, y: c.sa, name: c.label || c.record, legendgroup: c.record,
          line: { width: 1, color }, marker: { size: 4, color }, opacity: 0.5 });
        traces.push({ type: "scatter", mode: "lines", x: smooth(x, d.window), y: c.sa, name: (c.label || c.record) + " (smoothed)",
          legendgroup: c.record, showlegend: false, line: { width: 3, color } });
      });
      // The 16, 50 and 84 % fractiles over the records of the EDP at each Sa level three or more
      // records reached (linear interpolation between order statistics).
      const levels = [...new Set(cs.flatMap((c) => c.sa))].sort((p, q) => p - q);
      const at = levels.map((sa) => cs.map((c) => { const k = c.sa.indexOf(sa); return k < 0 ? null : (c.edp || c.n_imp)[k]; })
        .filter((v) => v !== null && Number.isFinite(v)).sort((p, q) => p - q));
      const fractile = (v, p) => { const h = (v.length - 1) * p, i = Math.floor(h); return v[i] + (h - i) * ((v[i + 1] ?? v[i]) - v[i]); };
      const kept = levels.map((sa, i) => [sa, at[i]]).filter(([, v]) => v.length >= 3);
      if (kept.length > 1)
        for (const [p, dash] of [[0.16, "dash"], [0.5, "solid"], [0.84, "dash"]])
          traces.push({ type: "scatter", mode: "lines", x: kept.map(([, v]) => fractile(v, p)), y: kept.map(([sa]) => sa),
            name: `${Math.round(p * 100)} % fractile`, legendgroup: "fractiles", line: { width: 3, color: "#111", dash } });
      // The thresholds the fragility stage fitted for this design, within the curves' range.
      const xs = cs.flatMap((c) => c.edp || c.n_imp).filter(Number.isFinite);
      const scale = edp.scale || 1, top = Math.max(...xs);
      const thresholds = FRAGILITY && FRAGILITY.fits ? [...new Set(FRAGILITY.fits.filter((f) => f.gap === cs[0].gap && f.cor === cs[0].cor)
        .map((f) => f.threshold * scale))].filter((t) => t <= 1.5 * top) : [];
      plot(sec, traces, { title: `IDA design ${des}: gap ${fmt(cs[0].gap * 1e3, 3)} mm, COR ${fmt(cs[0].cor, 3)}` +
          (thresholds.length ? ` (${thresholds.length} fragility thresholds dotted)` : ""),
        xaxis: { title: axis }, yaxis: { title: imAxis() }, height: 520,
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

  function fragility(d) {
    const sec = section("fragility", "Fragility", `Lognormal fragility curves P[EDP ≥ threshold | ${IM.label}] with the records` + "' empirical " +
      "exceedance fractions (points), the fragility surface per design (blank where a threshold has no fit), and the volume " +
      "under its fitted cells (Eq. 23; the smallest is chosen) with its 95 % bootstrap interval and the share of the surface it covers.");
    if (d.empty) return null;
    const edp = d.edp ? (d.edp.unit ? `${d.edp.name}, ${d.edp.unit}` : d.edp.name) : "EDP";
    const designs = [...new Set(d.fits.map((f) => f.design))];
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
        traces.push({ type: "scatter", mode: "lines", x: sas, line: { color },
          y: sas.map((s) => 0.5 * (1 + erf(Math.log(s / f.median_sa) / (f.beta * Math.SQRT2)))),
          name: `${d.edp ? d.edp.name : "EDP"} ≥ ${fmt(f.threshold, 4)} (Xm ${fmt(f.median_sa, 3)} g, β ${fmt(f.beta, 3)}; ` +
            `${f.used} records reach it, ${f.censored} censored)`, legendgroup: "t" + k });
        const row = surf ? surf.threshold.indexOf(f.threshold) : -1;
        if (row >= 0 && surf.observed)
          traces.push({ type: "scatter", mode: "markers", x: surf.sa, y: surf.observed[row], marker: { color, size: 6 },
            name: "observed", legendgroup: "t" + k, showlegend: false });
      });
      const nofit = d.fits.filter((f) => f.design === des && f.median_sa === null).length;
      plot(sec, traces, { title: `Design ${des}: fragility curves (${fits.length ? fits[0].method : ""}; ${nofit} threshold(s) without a fit)`,
        xaxis: { title: imAxis(), range: [lo, hi] }, yaxis: { title: "probability", range: [0, 1] } });
      if (surf)
        plot(sec, [{ type: "heatmap", x: surf.sa, y: surf.threshold, z: surf.p, colorscale: PROBABILITY, zmin: 0, zmax: 1,
          colorbar: { title: "P" } }], { title: `Design ${des}: fragility surface (P = 1 dark; blank: no fit)`, xaxis: { title: imAxis() },
          yaxis: { title: `threshold (${edp})` } });
    }
    // The medians and dispersions with their 95 % bootstrap intervals, per design and threshold.
    const iv = (v, lo, hi, dig) => (v === null ? "no fit" : fmt(v, dig) + (lo !== null && lo !== undefined && hi !== null && hi !== undefined
      ? ` (${fmt(lo, dig)}–${fmt(hi, dig)})` : ""));
    const tab = table(["design", "gap, mm", "COR", `threshold (${edp})`, `median ${IM.label}, ${IM.unit} (95 %)`, "β (95 %)", "records reaching it / censored"],
      d.fits.map((f) => [String(f.design), f.gap === null ? "–" : fmt(f.gap * 1e3, 3), f.cor === null ? "–" : fmt(f.cor, 3), fmt(f.threshold, 4),
        iv(f.median_sa, f.median_lo, f.median_hi, 3), iv(f.beta, f.beta_lo, f.beta_hi, 3), `${f.used} / ${f.censored}`]));
    tab.id = "fragility-table";
    sec.append(el("h3", {}, "Fragility medians and dispersions"), tab);
    // The designs side by side at a few thresholds (the paper's Fig. 15 d–f): each design's curve.
    const fitted = [...new Set(d.fits.filter((f) => f.median_sa !== null && f.beta > 0).map((f) => f.threshold))].sort((p, q) => p - q);
    const at = fitted.length <= 3 ? fitted : [fitted[0], fitted[Math.floor(fitted.length / 2)], fitted[fitted.length - 1]];
    const allSa = d.surface.flatMap((x) => x.sa);
    const lo = allSa.length ? Math.min(...allSa) : 0.05, hi = allSa.length ? Math.max(...allSa) : 6;
    const sas = Array.from({ length: 80 }, (_, i) => lo + (hi - lo) * i / 79);
    for (const t of at) {
      const fs = d.fits.filter((f) => f.threshold === t && f.median_sa !== null && f.beta > 0);
      plot(sec, fs.map((f, k) => ({ type: "scatter", mode: "lines", x: sas, line: { color: PALETTE[k % PALETTE.length], width: 3 },
        y: sas.map((x) => 0.5 * (1 + erf(Math.log(x / f.median_sa) / (f.beta * Math.SQRT2)))),
        name: `design ${f.design}: ${f.gap === null ? "" : fmt(f.gap * 1e3, 3) + " mm, COR " + fmt(f.cor, 3) + "; "}median ${fmt(f.median_sa, 3)} ${IM.unit}, β ${fmt(f.beta, 3)}` })),
        { title: `The designs side by side: P[${d.edp ? d.edp.name : "EDP"} ≥ ${fmt(t, 4)} | ${IM.label}]`,
          xaxis: { title: imAxis(), range: [lo, hi] }, yaxis: { title: "probability of exceedance", range: [0, 1] } });
    }
    const vols = d.volumes.filter((v) => v.volume !== null);
    if (vols.length) {
      plot(sec, [{ type: "bar", x: vols.map((v) => `#${v.design}: ${fmt(v.gap * 1e3, 3)} mm, COR ${fmt(v.cor, 3)}`),
        y: vols.map((v) => v.volume), marker: { color: vols.map((v) => (v.chosen ? "#c0392b" : "#1f3b73")) },
        text: vols.map((v) => (v.coverage === null ? "" : `${fmt(100 * v.coverage, 3)} % of the surface`)),
        error_y: { type: "data", symmetric: false, array: vols.map((v) => (v.volume_hi === null ? 0 : v.volume_hi - v.volume)),
          arrayminus: vols.map((v) => (v.volume_lo === null ? 0 : v.volume - v.volume_lo)) } }],
        { title: "Volume under each fitted fragility surface, 95 % interval (red: chosen)", yaxis: { title: `volume, ${IM.unit} × ${edp}` } });
      const chosen = vols.find((v) => v.chosen);
      if (chosen && chosen.overlaps)
        sec.append(el("p", { class: "banner", id: "choice-overlap" }, `The chosen design's volume interval overlaps another's: ` +
          `with these records the choice is not decided (it is the smallest in ${chosen.smallest_share === null ? "n/a" : fmt(100 * chosen.smallest_share, 3) + " %"} of the resamples).`));
      if (vols.some((v) => v.coverage !== null && v.coverage < 1))
        sec.append(el("p", { class: "what" }, "A volume covers only the fitted part of its surface (the share is on its bar): " +
          "volumes of different coverage compare different EDP ranges."));
    }
    const none = d.volumes.find((v) => v.decision === "none");
    if (none)
      sec.append(el("p", { class: "banner", id: "no-decision" }, `No design is chosen: ${none.reason}`));
    const risk = (d.risk || []).filter((r) => r.annual_rate !== null);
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
      plot(sec, traces, { title: "Annual rate of exceeding each threshold at the site (95 % interval)",
        xaxis: { title: `threshold (${edp})` }, yaxis: { title: "annual rate, 1/year", type: "log" } });
    }
    if ((d.hazard || []).length)
      plot(sec, [{ type: "scatter", mode: "lines+markers", x: d.hazard.map((h) => h.sa), y: d.hazard.map((h) => h.annual_rate),
        name: "site hazard" }], { title: `The site's hazard curve of ${IM.label}`, xaxis: { title: imAxis(), type: "log" },
        yaxis: { title: "annual rate of exceedance, 1/year", type: "log" } });
    return sec;
  }

  // The design choice when the winner's volume interval overlaps another design's: the page
  // says so at its top, where the recommendation is read.
  function choiceBanner(d) {
    const none = d && d.volumes ? d.volumes.find((v) => v.decision === "none") : null;
    if (none) return el("div", { id: "choice-warning", class: "banner" }, `No design is chosen: ${none.reason}`);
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
    for (const r of d.records)
      traces.push({ type: "scatter", mode: "lines", x: d.periods, y: r.sa_g, name: r.name, line: { width: 1, color: "#9aa5b8" }, showlegend: false,
        hovertemplate: `${r.name}<br>T %{x:.3f} s, Sa %{y:.3f} g<extra></extra>` });
    // ln Sa of the records at each period (a zero ordinate has no logarithm and is left out).
    const logs = d.periods.map((_, k) => d.records.map((r) => r.sa_g[k]).filter((v) => v > 0).map(Math.log));
    const mu = logs.map((l) => (l.length ? l.reduce((s, v) => s + v, 0) / l.length : NaN));
    const beta = logs.map((l, k) => (l.length > 1 ? Math.sqrt(l.reduce((s, v) => s + (v - mu[k]) ** 2, 0) / (l.length - 1)) : 0));
    traces.push({ type: "scatter", mode: "lines", x: d.periods, y: mu.map(Math.exp), name: "geometric mean", line: { width: 3, color: "#1f3b73" } });
    traces.push({ type: "scatter", mode: "lines", x: d.periods, y: mu.map((m, k) => Math.exp(m + beta[k])), name: "geometric mean ×/÷ exp(σ_ln)", line: { dash: "dash", color: "#1f3b73" } });
    traces.push({ type: "scatter", mode: "lines", x: d.periods, y: mu.map((m, k) => Math.exp(m - beta[k])), showlegend: false, line: { dash: "dash", color: "#1f3b73" } });
    if (d.target) traces.push({ type: "scatter", mode: "lines", x: d.periods, y: d.target.sa_g, name: d.target.name, line: { width: 3, color: "#c0392b" } });
    plot(sec, traces, { title: `${n} records (T1 = ${fmt(d.t1, 4)} s)` + (d.target ? ` and ${d.target.name}` : ", no target spectrum in the config"),
      xaxis: { title: "period, s", type: "log" }, yaxis: { title: "Sa, g", type: "log" }, height: 520,
      shapes: [{ type: "line", x0: d.t1, x1: d.t1, yref: "paper", y0: 0, y1: 1, line: { dash: "dot" } }],
      annotations: [{ x: Math.log10(d.t1), y: 1, yref: "paper", text: `T1 = ${fmt(d.t1, 3)} s`, showarrow: false,
        xanchor: "left", yanchor: "top", font: { size: 12 }, bgcolor: "rgba(255,255,255,0.8)" }] });
    return sec;
  }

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
    const band = (edges) => `${(edges || []).length ? Math.ceil(((edges || []).length + 1) / 2) : 0} stop band(s) shaded`;
    const traces = [];
    for (const [z, v] of Object.entries(d.ppr_r)) traces.push({ type: "scatter", mode: "lines", x: d.f_hz, y: v, name: `PPR_r ζ=${z}` });
    plot(sec, traces, { title: `PPR_r: attenuation per span, rigid supports (${band(d.ppr_r_edges)})`,
      xaxis: { title: "frequency, Hz", range: [0, fmax] }, yaxis: { title: "Re μ" }, shapes: bands(d.ppr_r_edges) });
    const tf = [];
    for (const [z, v] of Object.entries(d.ppr_f1)) tf.push({ type: "scatter", mode: "lines", x: d.f_hz, y: v, name: `PPR_f μ1 ζ=${z}` });
    for (const [z, v] of Object.entries(d.ppr_f2)) tf.push({ type: "scatter", mode: "lines", x: d.f_hz, y: v, name: `PPR_f μ2 ζ=${z}`, line: { dash: "dot" } });
    plot(sec, tf, { title: "PPR_f: attenuation per span, rack supports (both roots" + (d.ppr_f_edges ? `; ${band(d.ppr_f_edges)})` : ")"),
      xaxis: { title: "frequency, Hz", range: [0, fmax] }, yaxis: { title: "Re μ" }, shapes: d.ppr_f_edges ? bands(d.ppr_f_edges) : [] });
    plot(sec, [{ type: "scatter", mode: "lines", x: d.frf.f_hz, y: d.frf.db, name: "FRF" }],
      { title: `FRF of ${d.frf.spans} spans, rigid supports, ζ = ${d.frf.zeta} (the rigid supports' stop bands shaded)`,
        xaxis: { title: "frequency, Hz", range: [0, fmax] }, yaxis: { title: "dB" }, shapes: bands(d.ppr_r_edges) });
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

  function campaign(c) {
    const sec = section("campaign", "Campaign configuration", `${c.config_path} — ${c.engine}; database ${c.database}`);
    sec.append(el("pre", { class: "config" }, c.config_text));
    return sec;
  }

  // Set by render before the sections are drawn: what one section shows of another's data.
  let DESIGN_POINTS = [], WARNINGS = [];

  const TITLES = { design: "Design points", demands: "Demands", validation: "Surrogate validation", surfaces: "Response surfaces",
    fronts: "Pareto fronts", ida: "IDA curves", fragility: "Fragility", spectra: "Record spectra", waves: "Dispersion and FRF",
    bifurcation: "Bifurcation diagram" };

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
    sec.append(el("p", { class: "decision", id: "decision" }, decision));
    if (vols.length) {
      const t = table(["design", "gap, mm", "COR", `fragility volume, ${IM.unit} × ${edp}`, "share of its surface fitted",
        "smallest in the resamples", "annual rate, 1/year", "decision"],
      vols.map((v) => [String(v.design), fmt(v.gap * 1e3, 3), fmt(v.cor, 3), iv(v.volume, v.volume_lo, v.volume_hi, 3),
        v.coverage === null ? "–" : `${fmt(100 * v.coverage, 3)} %`, v.smallest_share === null ? "–" : `${fmt(100 * v.smallest_share, 3)} %`,
        v.annual_rate === null || v.annual_rate === undefined ? "–" : fmt(v.annual_rate, 3), v.decision || (v.chosen ? "chosen" : "")]));
      t.id = "decision-table";
      sec.append(t);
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
      ["IDA", curves.length ? `${idaDesigns} design(s) × ${idaRecords} record(s) × ${idaLevels} ${IM.label} level(s)` : "not run"],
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
      for (const l of lines) ul.append(el("li", {}, l));
      sec.append(ul);
    } else if (!banners.length) sec.append(el("p", { id: "warnings" }, "None."));
    if (skipped.length) {
      const ul = el("ul", { id: "not-shown" });
      for (const [key, why] of skipped) ul.append(el("li", {}, `${TITLES[key] || key}: ${why}.`));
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
    FRAGILITY = data.fragility || null;
    WARNINGS = [];
    const banners = [energyBanner(data.demands), validationBanner(data.validation), choiceBanner(data.fragility)].filter((b) => b);
    const builders = [["design", design], ["demands", demands], ["validation", validation], ["surfaces", surfaces], ["fronts", fronts], ["ida", ida], ["fragility", fragility],
      ["spectra", spectra], ["waves", waves], ["bifurcation", bifurcation]];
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
