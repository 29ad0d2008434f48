// The variants report (docs/variants.md): window.VIDA_DATA from report/variants_report.cc.
(function () {
  "use strict";
  const data = window.VIDA_DATA;
  const main = document.getElementById("vida");

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v;
      else e.setAttribute(k, v);
    }
    for (const c of children) e.append(c instanceof Node ? c : document.createTextNode(String(c)));
    return e;
  }
  // d significant digits; trailing zeros after a decimal point dropped (never an integer's).
  function fmt(x, d = 4) {
    if (x === null || x === undefined) return "–";
    const t = Number(x).toPrecision(d);
    const [m, e] = t.split("e");
    const mant = m.includes(".") ? m.replace(/0+$/, "").replace(/\.$/, "") : m;
    return e === undefined ? mant : `${mant}e${e}`;
  }
  function pct(x) {
    return x === null || x === undefined ? "–" : "+" + (100 * x).toFixed(1) + " %";
  }
  function design(c) {
    return `gap ${fmt(1000 * c.gap_m, 3)} mm, COR ${fmt(c.cor, 3)}`;
  }
  function section(id, title, what) {
    const s = el("section", { id: "sec-" + id }, el("h2", {}, title));
    if (what) s.append(el("p", { class: "what" }, what));
    main.append(s);
    return s;
  }
  function table(head, rows) {
    const t = el("table", {}, el("tr", {}, ...head.map((h) => el("th", {}, h))));
    for (const r of rows) t.append(el("tr", {}, ...r.map((c) => el("td", {}, c))));
    return t;
  }

  document.getElementById("title").textContent = "vida — variants of " + data.name;
  const variants = data.variants;
  const cands = data.candidates;
  // A volume is in g times the variant's EDP (a count for n_imp or n_contact_steps).
  const unit = (kind) => (kind === "risk" ? "1/year" : "g·EDP");

  // 1. The decision first.
  const s = section("summary", `Decision under ${variants.length} variants`,
    "Each variant is the same campaign (designs, records, Sa levels) under another modelling " +
    "choice. A design's regret under a variant is what choosing it costs if that variant is the " +
    "truth: its score (the fragility volume, Eq. 23, or the annual rate with a hazard) above the " +
    "best that variant allows, as a share of it. The robust choice has the smallest worst-case " +
    "regret over the variants.");
  const r = data.robust;
  // The variants that score every candidate: the worst case is over them.
  const comparing = variants.filter((v) => cands.length && cands.every((c) => c.cells.some((x) => x.variant === v.name && x.compares)));
  // The robust design's largest regret where the variants that do not compare score it.
  const elsewhere = r ? Math.max(...cands.filter((c) => c.gap_m === r.gap_m && c.cor === r.cor)
    .flatMap((c) => c.cells.filter((x) => !x.compares && x.regret !== null).map((x) => x.regret)), -1) : -1;
  s.append(el("p", { class: "decision" }, r
    ? `Robust choice: ${design(r)} — worst-case regret ${pct(r.worst_regret)} over the ${comparing.length} of ${variants.length} variants that score every candidate` +
      (comparing.length < variants.length ? ` (the other ${variants.length - comparing.length} cannot compare the candidates` +
        (elsewhere >= 0 ? `; where they score it, its regret reaches ${pct(elsewhere)})` : ")") : "")
    : cands.length
      ? "Robust choice: none — no variant scores every candidate design"
      : "Robust choice: none yet — the variants have not all run (vida status --db " + data.database + ")"));
  const chose = variants.filter((v) => v.chosen_gap_m !== null);
  s.append(el("p", {}, `${chose.length} of ${variants.length} variants choose a design; the others ` +
    "choose none (their records do not separate their designs, or the fitted surface is too small " +
    "to compare) and are shown with the design they rank first."));
  if (cands.length && comparing.length < variants.length)
    s.append(el("p", {}, `${variants.length - comparing.length} variant(s) score only some candidates ` +
      "(a design's fitted cells there cover less than stages.fragility.min_coverage of its surface: " +
      "its thresholds are beyond what that count reaches): they cannot say what the others cost, " +
      "and the worst case is taken without them: " +
      variants.filter((v) => !comparing.includes(v)).map((v) => v.name).join(", ") + "."));
  const ul = el("ul");
  for (const v of variants) {
    let what;
    if (v.chosen_gap_m !== null) what = `chooses ${design({ gap_m: v.chosen_gap_m, cor: v.chosen_cor })}`;
    else {
      const first = cands.find((c) => c.cells.some((x) => x.variant === v.name && x.rank === 1));
      what = first ? `chooses none; ranks first ${design(first)}` : "chooses none; scores no candidate";
    }
    ul.append(el("li", {}, el("b", {}, v.name), ` (${v.overrides === "{}" ? "the base" : v.overrides}): ${what}` +
      (v.state !== "done" ? ` — ${v.state}` : "")));
  }
  s.append(ul);

  // 2. The regret of every candidate under every variant.
  const h = section("regret", "Regret of each candidate design under each variant",
    "Colour: the regret (0 % white: the best that variant allows). Grey: no comparable score there " +
    "(the design's fitted cells cover less than stages.fragility.min_coverage of its surface). " +
    "In each cell: the score (a volume is in g times the variant's EDP: the counts of the two EDPs " +
    "differ, so compare regrets, not volumes, across variants) and the design's rank among all the " +
    "designs that variant ran (its own picks and every candidate). The last row is each " +
    "design's worst case over the variants that score every candidate.");
  if (!cands.length) {
    h.append(el("p", { class: "empty" }, "No candidates yet: decision_robustness is empty."));
  } else {
    const x = cands.map((c) => `gap ${fmt(1000 * c.gap_m, 3)} mm<br>COR ${fmt(c.cor, 3)}` + (c.robust ? "<br>★ robust" : ""));
    const y = variants.map((v) => (comparing.includes(v) ? v.name : v.name + " (scores some)")).concat(["worst case"]);
    const z = [], text = [];
    for (const v of variants) {
      z.push(cands.map((c) => {
        const cell = c.cells.find((e) => e.variant === v.name);
        return cell && cell.regret !== null ? 100 * cell.regret : null;
      }));
      text.push(cands.map((c) => {
        const cell = c.cells.find((e) => e.variant === v.name);
        return cell && cell.score !== null ? `${fmt(cell.score, 4)} ${unit(cell.score_kind)}<br>#${cell.rank}, ${pct(cell.regret)}` : "no score";
      }));
    }
    z.push(cands.map((c) => (c.worst_regret === null ? null : 100 * c.worst_regret)));
    text.push(cands.map((c) => (c.worst_regret === null ? "unknown" : pct(c.worst_regret))));
    // 0 % is white; the scale reaches at least 10 % so that small regrets stay pale.
    const top = Math.max(10, ...z.flat().filter((v) => v !== null));
    const div = el("div", { class: "plot", id: "plot-regret" });
    div.style.height = Math.max(360, 34 * y.length + 160) + "px";
    h.append(div);
    Plotly.newPlot(div, [{
      type: "heatmap", x, y, z, text, texttemplate: "%{text}", hovertemplate: "%{y}<br>%{x}<br>%{text}<extra></extra>",
      colorscale: [[0, "#ffffff"], [0.25, "#fcbba1"], [0.6, "#ef3b2c"], [1, "#67000d"]], zmin: 0, zmax: top,
      colorbar: { title: { text: "regret (%)" } }, xgap: 2, ygap: 2, hoverongaps: false,
    }], {
      margin: { l: 150, r: 30, t: 20, b: 90 }, yaxis: { autorange: "reversed", automargin: true },
      xaxis: { automargin: true, tickangle: 0 }, plot_bgcolor: "#c8ccd2", font: { size: 12 },
    }, { responsive: true, displaylogo: false });
    const rows = variants.map((v) => [v.name].concat(cands.map((c) => {
      const cell = c.cells.find((e) => e.variant === v.name);
      return cell && cell.score !== null ? `${fmt(cell.score, 5)} ${unit(cell.score_kind)} (#${cell.rank}, ${pct(cell.regret)})` : "–";
    })));
    rows.push(["chosen by"].concat(cands.map((c) => c.chosen_by || "none (a variant's first-ranked)")));
    rows.push(["worst case"].concat(cands.map((c) => pct(c.worst_regret))));
    h.append(table(["variant"].concat(cands.map((c) => design(c) + (c.robust ? " ★ robust" : ""))), rows));
  }

  // 3. The variants, and where each one's own report comes from.
  const t = section("variants", "The variants",
    "Each variant is a campaign database of its own, with its own report: " +
    `vida report --db ${data.folder}/NAME.db -o NAME.html.`);
  t.append(table(["variant", "overrides", "state", "jobs done", "shares the results of", "decision", "why"],
    variants.map((v) => [v.name, v.overrides, v.state, v.jobs === null ? "–" : `${v.done}/${v.jobs}`,
      v.results_from || "–", v.chosen_gap_m !== null ? design({ gap_m: v.chosen_gap_m, cor: v.chosen_cor }) : (v.decision || "–"),
      v.reason || (v.chosen_gap_m !== null ? "chosen: its 95 % interval overlaps no other design's" : "–")])));
  t.append(el("p", { class: "what" }, "shares the results of: a variant with the same model, integrator " +
    "and records as an earlier one (it differs in its stages only) starts from a copy of that one's " +
    "database, so its simulations are not run twice. Design numbers in the reasons are those of the " +
    "variant's own design_choice table (vida report on its database)."));
  if (data.config_text) {
    const c = section("config", "Configuration", "The variants campaign's config file as run.");
    c.append(el("pre", { class: "config" }, data.config_text));
  }
})();
