// The HTML report and the live status page in a real headless Chromium (Debian's chromium,
// driven by playwright-core from the npm registry): every plot section draws a non-empty plot
// or says it has no data, no console error, from file:// with the network off.
// Options before a REPORT.html apply to it: --demands (its Demands section draws every plot with
// data), --warn LAW (it shows the energy-gain banner naming LAW; without, it shows none),
// --ida-axis TITLE (its IDA plots' x axis), --fragility-axis TITLE (the y axis of its fragility
// surfaces), --missing TEXT (its Demands and IDA sections say,
// with TEXT, what is missing), --front-check (its fronts section overlays the simulated fronts,
// dashed, and tables the surrogate's check against them), --fractiles (each IDA plot draws the
// 16/50/84 % fractiles in order, and the spectra their geometric mean and a positive band),
// --validation (its validation section tables and plots both outputs, and the warning banner
// shows exactly when a Q² is below 0.5 or a coverage below 80 %), --fragility-check (its fragility
// curves carry the records' observed fractions as points and the used/censored counts, over the
// IDA's Sa range, and the volumes their intervals), --im-axis TITLE (the intensity axis of its IDA
// plots and fragility curves and surfaces: "Sa(T1), g", "PGV, m/s", docs/intensity.md).
// Usage: node tests/report_test.mjs [options] REPORT.html [more.html ...] [--live URL] [--shot FILE.png]
import { createRequire } from "node:module";
import path from "node:path";
import url from "node:url";

const here = path.dirname(url.fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, "..", "report", "package.json"));
const { chromium } = require("playwright-core");

const args = process.argv.slice(2);
const files = [], lives = [], expect = new Map();
let shot = null, next = {};
for (let i = 0; i < args.length; ++i) {
  if (args[i] === "--live") lives.push(args[++i]);
  else if (args[i] === "--shot") shot = args[++i];
  else if (args[i] === "--demands") next.demands = true;
  else if (args[i] === "--warn") next.warn = args[++i];
  else if (args[i] === "--ida-axis") next.idaAxis = args[++i];
  else if (args[i] === "--missing") next.missing = args[++i];
  else if (args[i] === "--fragility-axis") next.fragilityAxis = args[++i];
  else if (args[i] === "--im-axis") next.imAxis = args[++i];
  else if (args[i] === "--front-check") next.frontCheck = true;
  else if (args[i] === "--fractiles") next.fractiles = true;
  else if (args[i] === "--validation") next.validation = true;
  else if (args[i] === "--fragility-check") next.fragilityCheck = true;
  else if (args[i] === "--histories") next.histories = true;
  else if (args[i] === "--paper") next.paper = true;
  else if (args[i] === "--ida-records") next.idaRecords = args[++i];
  else {
    files.push(args[i]);
    expect.set(args[i], next);
    next = {};
  }
}

let passed = 0, failed = 0;
function check(cond, what) {
  if (cond) ++passed;
  else {
    ++failed;
    console.log("FAIL: " + what);
  }
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
});

async function inspect(target, offline, label) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
  if (offline) {
    await context.setOffline(true);
    // Anything but the page itself would be a fetch from the network: refuse and count it.
    await context.route("**/*", (route) => (route.request().url().startsWith("file:") ? route.continue() : route.abort()));
  }
  const page = await context.newPage();
  const errors = [], external = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("request", (r) => { if (!r.url().startsWith("file:") && !r.url().startsWith(target)) external.push(r.url()); });
  await page.goto(target, { waitUntil: "load" });
  await page.waitForSelector("#sec-status", { timeout: 30000 });
  // Every figure laid out by Plotly (its SVG drawn), rather than a pause that may be too short.
  await page.waitForFunction(() => [...document.querySelectorAll(".plot")].every((p) => p._fullLayout && p.querySelector(".main-svg")),
    null, { timeout: 30000 });
  const sections = await page.$$eval("section", (ss) => ss.map((s) => {
    const plots = [...s.querySelectorAll(".plot")];
    return {
      id: s.id,
      empty: !!s.querySelector("p.empty"),
      error: s.querySelector("p.error") ? s.querySelector("p.error").textContent : null,
      plots: plots.length,
      drawn: plots.filter((p) => p.data && p.data.length > 0 && p.querySelector(".main-svg") &&
        p.querySelectorAll(".main-svg .plot *, .main-svg .subplot *, .main-svg path").length > 0).length,
    };
  }));
  // The summary comes first; a plot section without data is left out and listed there.
  const top = await page.evaluate(() => ({
    first: (document.querySelector("main > section") || {}).id,
    decision: (document.getElementById("decision") || {}).textContent || "",
    notShown: (document.getElementById("not-shown") || {}).textContent || "",
  }));
  check(top.first === "sec-summary" && /^Decision: /.test(top.decision),
    `${label}: the first section is ${top.first}, decision '${top.decision}'`);
  const titles = { histories: "Time histories", design: "Design points", demands: "Demands", validation: "Surrogate validation", surfaces: "Response surfaces",
    fronts: "Pareto fronts", ida: "IDA curves", fragility: "Fragility", spectra: "Record spectra", waves: "Dispersion and FRF",
    bifurcation: "Bifurcation diagram" };
  const plotSections = ["design", "demands", "validation", "surfaces", "fronts", "ida", "fragility", "histories", "spectra", "waves", "bifurcation"];
  for (const id of plotSections) {
    const s = sections.find((x) => x.id === "sec-" + id);
    if (!s) {
      check(top.notShown.includes(titles[id] + ": "), `${label}: section ${id} is neither drawn nor listed as not shown`);
      continue;
    }
    check(!s.error, `${label}: section ${id}: ${s.error}`);
    check(!s.empty && s.plots > 0 && s.drawn === s.plots,
      `${label}: section ${id}: ${s.drawn} of ${s.plots} plots drawn${s.empty ? ", and a 'no data' note" : ""}`);
  }
  // Every figure full width, with a plot area the legend leaves room for, its title and legend
  // inside it and uncovered (no mode bar), data on it, and log axes labelled with their decades.
  const figures = await page.evaluate(() => [...document.querySelectorAll("section .plot")].map((p) => {
    // Its width is its container's: the section's, or its cell's in a grid of small multiples.
    const sec = p.closest("section"), box = p.getBoundingClientRect(), holder = p.parentElement.closest(".grid") || sec;
    const cols = holder === sec ? 1 : getComputedStyle(holder).gridTemplateColumns.split(" ").length;
    const gap = holder === sec ? 0 : parseFloat(getComputedStyle(holder).columnGap) || 0;
    const inner = (holder.clientWidth - parseFloat(getComputedStyle(holder).paddingLeft) - parseFloat(getComputedStyle(holder).paddingRight) -
      gap * (cols - 1)) / cols;
    const svg = p.querySelector(".main-svg"), sb = svg ? svg.getBoundingClientRect() : null;
    const drag = p.querySelector(".nsewdrag"), db = drag ? drag.getBoundingClientRect() : null;
    const within = (e) => { if (!e || !sb) return true; const b = e.getBoundingClientRect();
      return b.width === 0 || (b.left >= sb.left - 1 && b.right <= sb.right + 1 && b.top >= sb.top - 1 && b.bottom <= sb.bottom + 1); };
    // The legend over the x axis's tick labels or title hides them.
    const lg = p.querySelector(".legend"), lb = lg ? lg.getBoundingClientRect() : null;
    const hit = (e) => { const b = e.getBoundingClientRect();
      return b.width > 0 && lb && lb.width > 0 && b.left < lb.right && b.right > lb.left && b.top < lb.bottom && b.bottom > lb.top; };
    const overAxis = lb ? [...p.querySelectorAll(".xtick text, .g-xtitle text")].some(hit) : false;
    // An axis title over its own tick labels.
    const meets = (a, b) => { const x = a.getBoundingClientRect(), y = b.getBoundingClientRect();
      return x.width > 0 && y.width > 0 && x.left < y.right && x.right > y.left && x.top < y.bottom && x.bottom > y.top; };
    const titleOnTicks = [["x", ".g-xtitle text"], ["y", ".g-ytitle text"]].some(([a, sel]) => {
      const t = p.querySelector(sel);
      return t ? [...p.querySelectorAll(`.${a}tick text`)].some((k) => meets(t, k)) : false;
    });
    const title = (p.layout.title && (p.layout.title.text || p.layout.title)) || "";
    const values = p.data.reduce((n, t) => n + ["x", "y", "z"].reduce((m, k) => m + (Array.isArray(t[k])
      ? t[k].flat().filter((v) => v !== null && (typeof v !== "number" || Number.isFinite(v))).length : 0), 0), 0);
    const logs = ["xaxis", "yaxis"].filter((k) => p.layout[k] && p.layout[k].type === "log").map((k) => {
      const texts = [...p.querySelectorAll(`.${k[0]}tick text`)].map((t) => t.textContent.replace("\u2212", "-"));
      return texts.every((t) => t === "" || Number.isFinite(Number(t)) && Number(t) > 0);
    });
    return { sec: sec.id, title: String(title).slice(0, 60), width: box.width, inner,
      plotArea: db ? [db.width / box.width, db.height] : [0, 0], titleIn: within(p.querySelector(".gtitle")),
      legendIn: within(p.querySelector(".legend")), notesIn: [...p.querySelectorAll(".annotation-text")].every(within), axisTitlesIn: [...p.querySelectorAll(".g-xtitle text, .g-ytitle text, .g-x2title text, .g-y2title text")].every(within), overAxis, titleOnTicks, modebar: !!p.querySelector(".modebar-container .modebar-group"),
      values, logs };
  }));
  for (const f of figures) {
    const what = `${label}: ${f.sec} '${f.title}'`;
    check(f.width >= 0.97 * f.inner, `${what}: ${Math.round(f.width)} px wide of the section's ${Math.round(f.inner)}`);
    check(f.plotArea[0] >= 0.6 && f.plotArea[1] >= 180, `${what}: a plot area of ${JSON.stringify(f.plotArea)} (share of the width, px high)`);
    check(f.titleIn && f.legendIn, `${what}: the title or legend is clipped`);
    check(f.axisTitlesIn, `${what}: an axis title is clipped`);
    check(f.notesIn, `${what}: a note on the figure is clipped`);
    check(!f.overAxis, `${what}: the legend covers the x axis's labels or title`);
    check(!f.titleOnTicks, `${what}: an axis title over its tick labels`);
    check(!f.modebar, `${what}: a mode bar over the figure`);
    check(f.values > 0, `${what}: a blank figure (no values)`);
    check(f.logs.every((ok) => ok), `${what}: a log axis label without its decade`);
  }
  // A run without an impact has no approach speed (no 0 m/s among the boxes); the design points
  // of one design at several levels are drawn largest first (rings, not one hidden marker).
  const demandsCheck = await page.evaluate(() => {
    const plots = [...document.querySelectorAll("section .plot")].filter((p) => p.layout && p.layout.title);
    const title = (p) => (typeof p.layout.title === "string" ? p.layout.title : p.layout.title.text) || "";
    const speed = plots.find((p) => /approach speed/.test(title(p)));
    const zeros = speed ? speed.data.reduce((n, t) => n + t.y.filter((v) => v === 0).length, 0) : 0;
    const design = plots.find((p) => /^Design points/.test(title(p)));
    const sizes = design ? design.data[0].marker.size : [];
    const ordered = sizes.every((v, i) => i === 0 || v <= sizes[i - 1]);
    return { zeros, ordered };
  });
  check(demandsCheck.zeros === 0, `${label}: ${demandsCheck.zeros} approach speed(s) of 0 m/s (runs without an impact)`);
  check(demandsCheck.ordered,
    `${label}: design points not drawn largest first`);
  check(errors.length === 0, `${label}: console errors: ${errors.join(" | ")}`);
  if (offline) check(external.length === 0, `${label}: requests to the network: ${external.join(", ")}`);
  const drawn = sections.reduce((n, s) => n + s.drawn, 0);
  console.log(`${label}: ${sections.length} sections, ${drawn} plots drawn, ` +
    `${sections.filter((s) => s.empty).map((s) => s.id.slice(4)).join(", ") || "none"} without data`);
  return { page, context, sections };
}

for (const u of lives) {
  const { page, context } = await inspect(u, false, "live " + u);
  // The page refreshes itself: the progress line changes or the campaign is complete.
  const first = await page.textContent("p.counts");
  // Until the line changes (the page polls /api/status every second) or the campaign is done.
  await page.waitForFunction((was) => { const now = document.querySelector("p.counts").textContent;
    return now !== was || /0 running, 0 pending/.test(now); }, first, { timeout: 30000 }).catch(() => {});
  const later = await page.textContent("p.counts");
  check(first !== later || /0 running, 0 pending/.test(later), `live page did not refresh: '${first}'`);
  await context.close();
}

// The Demands section, the energy banner and the IDA axis of one report.
async function checkDemands(page, label, want) {
  const got = await page.evaluate(() => {
    const sec = document.getElementById("sec-demands"), ida = document.getElementById("sec-ida");
    const banner = document.getElementById("energy-warning");
    const plots = sec ? [...sec.querySelectorAll(".plot")] : [];
    return {
      banner: banner ? banner.textContent : null,
      empty: sec && sec.querySelector("p.empty") ? sec.querySelector("p.empty").textContent : null,
      titles: plots.map((p) => p.layout.title.text || p.layout.title),
      // per plot: the traces and the values they hold
      traces: plots.map((p) => p.data.length),
      values: plots.map((p) => p.data.reduce((n, t) => n + t.y.filter((v) => Number.isFinite(v)).length, 0)),
      names: plots.map((p) => [...new Set(p.data.map((t) => t.name))]),
      // Counts on a log axis (count + 1), in the Demands and the Design sections
      countAxes: [plots[0], [...document.querySelectorAll("#sec-design .plot")].find((p) => /^Impacts/.test(p.layout.title.text || p.layout.title))]
        .map((p) => (p ? p.layout.yaxis.type : null)),
      idaEmpty: ida && ida.querySelector("p.empty") ? ida.querySelector("p.empty").textContent : null,
      idaAxes: ida ? [...ida.querySelectorAll(".plot")].map((p) => p.layout.xaxis.title.text || p.layout.xaxis.title) : [],
      surfaceAxes: [...document.querySelectorAll("#sec-fragility .plot")].filter((p) => p.data[0].type === "heatmap")
        .map((p) => p.layout.yaxis.title.text || p.layout.yaxis.title),
      // The intensity axes: the IDA plots' y, the fragility curves' and surfaces' x.
      imAxes: [...(ida ? [...ida.querySelectorAll(".plot")].map((p) => p.layout.yaxis.title.text || p.layout.yaxis.title) : []),
        ...[...document.querySelectorAll("#sec-fragility .plot")].filter((p) => p.layout.yaxis.title &&
          /^(probability|threshold)/.test(p.layout.yaxis.title.text || p.layout.yaxis.title))
          .map((p) => p.layout.xaxis.title.text || p.layout.xaxis.title)],
    };
  });
  if (want.warn) check(got.banner && got.banner.includes(want.warn) && got.banner.includes("mass_impulse never does"),
    `${label}: no energy-gain banner naming ${want.warn}: ${got.banner}`);
  else check(got.banner === null, `${label}: an energy-gain banner where no run gained energy: ${got.banner}`);
  if (want.demands) {
    check(got.empty === null && got.titles.length === 5, `${label}: demands: ${got.titles.length} plots, note '${got.empty}'`);
    check(got.values.every((n) => n > 0), `${label}: demands: a plot without values: ${got.values}`);
    check(got.names[0] && got.names[0].some((n) => n.startsWith("n_imp ")) && got.names[0].some((n) => n.startsWith("n_imp_all")),
      `${label}: demands: n_imp is not drawn beside n_imp_all: ${JSON.stringify(got.names[0])}`);
    check(got.countAxes.every((t) => t === "log"), `${label}: impact counts not on a log axis: ${JSON.stringify(got.countAxes)}`);
    check(got.titles.some((t) => /bending stress/.test(t)) && got.titles.some((t) => /support force/.test(t)),
      `${label}: demands: plot titles ${JSON.stringify(got.titles)}`);
  }
  if (want.idaAxis)
    check(got.idaAxes.length > 0 && got.idaAxes.every((t) => t === want.idaAxis),
      `${label}: IDA x axes ${JSON.stringify(got.idaAxes)}, not '${want.idaAxis}'`);
  if (want.imAxis)
    check(got.imAxes.length > 0 && got.imAxes.every((t) => t === want.imAxis),
      `${label}: intensity axes ${JSON.stringify(got.imAxes)}, not '${want.imAxis}'`);
  if (want.fragilityAxis)
    check(got.surfaceAxes.length > 0 && got.surfaceAxes.every((t) => t === want.fragilityAxis),
      `${label}: fragility surface axes ${JSON.stringify(got.surfaceAxes)}, not '${want.fragilityAxis}'`);
  if (want.frontCheck) {
    const f = await page.evaluate(() => {
      const sec = document.getElementById("sec-fronts");
      const ps = sec ? [...sec.querySelectorAll(".plot")] : [];
      return {
        dashed: ps.reduce((n, p) => n + p.data.filter((t) => t.line && t.line.dash === "dash" && t.x.length > 0).length, 0),
        solid: ps.reduce((n, p) => n + p.data.filter((t) => t.mode === "lines+markers" && !(t.line && t.line.dash)).length, 0),
        stars: ps.reduce((n, p) => n + p.data.filter((t) => t.name === "IDA designs" && t.x.length > 0).length, 0),
        cloud: ps.some((p) => p.data.some((t) => /^every prediction/.test(t.name) && t.x.length > 0)),
        rows: sec ? [...sec.querySelectorAll("table tbody tr")].map((r) => [...r.children].map((c) => c.textContent)) : [],
      };
    });
    check(f.dashed > 0 && f.solid > 0, `${label}: fronts: ${f.dashed} simulated and ${f.solid} surrogate traces`);
    check(f.stars > 0 && f.cloud, `${label}: fronts: IDA designs marked ${f.stars} time(s), prediction cloud ${f.cloud}`);
    check(f.rows.length === f.dashed && f.rows.every((r) => r.length === 6 && /%$/.test(r[4])),
      `${label}: fronts: the check table ${JSON.stringify(f.rows)}`);
    console.log(`${label}: fronts check: ${f.rows.map((r) => r[0] + " " + r[4]).join(", ")}`);
  }
  if (want.validation) {
    const v = await page.evaluate(() => {
      const sec = document.getElementById("sec-validation");
      const banner = document.getElementById("validation-warning");
      return {
        plots: sec ? [...sec.querySelectorAll(".plot")].filter((p) => p.data[0].x.length > 0 && /validation designs/.test(p.layout.title.text || p.layout.title)).length : 0,
        loo: sec ? [...sec.querySelectorAll(".plot")].filter((p) => p.data[0].x.length > 0 && /leave-one-out/.test(p.layout.title.text || p.layout.title)).length : 0,
        rows: sec ? [...sec.querySelectorAll("table tbody tr")].map((r) => [...r.children].map((c) => c.textContent)) : [],
        banner: banner ? banner.textContent : null,
        quality: document.querySelector("#sec-surfaces p.quality") ? document.querySelector("#sec-surfaces p.quality").textContent : "",
      };
    });
    check(v.plots === 2 && v.rows.length === 2, `${label}: validation: ${v.plots} plots, ${v.rows.length} table rows`);
    check(v.loo === 2, `${label}: validation: ${v.loo} leave-one-out plots, not one per surrogate`);
    check((v.quality.match(/leave-one-out Q² [-0-9.]+/g) || []).length === 2 && (v.quality.match(/validation Q² [-0-9.]+/g) || []).length === 2,
      `${label}: the surfaces do not give both Q² of both surrogates: '${v.quality}'`);
    const bad = v.rows.some((r) => parseFloat(r[2]) < 0.5 || parseFloat(r[5]) < 80);
    check(bad === (v.banner !== null), `${label}: validation banner ${v.banner ? "shown" : "not shown"} for ${JSON.stringify(v.rows)}`);
    console.log(`${label}: validation ${v.rows.map((r) => r[0] + " Q² " + r[2] + ", coverage " + r[5]).join("; ")}`);
  }
  if (want.fragilityCheck) {
    const f = await page.evaluate(() => {
      const plots = [...document.querySelectorAll("#sec-fragility .plot")];
      const curves = plots.filter((p) => p.data.length && p.data[0].type === "scatter" && p.data[0].mode === "lines" &&
        /fragility curves/.test(p.layout.title.text || p.layout.title));
      const sideBySide = plots.filter((p) => /side by side/.test(p.layout.title.text || p.layout.title));
      const scale = plots.filter((p) => p.data.length && p.data[0].type === "heatmap").map((p) => p.data[0].colorscale);
      const lum = (c) => { const h = c.replace("#", ""); return [0, 2, 4].reduce((n, i, k) => n + [0.3, 0.59, 0.11][k] * parseInt(h.slice(i, i + 2), 16), 0); };
      const surfaces = plots.filter((p) => p.data.length && p.data[0].type === "heatmap");
      const bars = plots.filter((p) => p.data.length && p.data[0].type === "bar");
      return {
        curves: curves.length,
        observed: curves.map((p) => p.data.filter((t) => t.mode === "markers" && t.y.some((v) => v !== null)).length),
        counted: curves.every((p) => p.data.filter((t) => t.mode === "lines").every((t) => / records reach it, \d+ censored/.test(t.hovertext))),
        ranges: curves.map((p) => p.layout.xaxis.range),
        saRange: surfaces.map((p) => [Math.min(...p.data[0].x), Math.max(...p.data[0].x)]),
        intervals: bars.map((p) => !!(p.data[0].error_y && p.data[0].error_y.array.some((v) => v > 0))),
        sideBySide: sideBySide.map((p) => p.data.length),
        darkAtOne: scale.every((cs) => Array.isArray(cs) && lum(cs[cs.length - 1][1]) < lum(cs[0][1])),
        table: document.querySelectorAll("#fragility-table tbody tr").length,
        fits: document.querySelectorAll("#fragility-table tbody tr").length,
        thresholdLines: [...document.querySelectorAll("#sec-ida .plot")].map((p) => (p.layout.shapes || []).length),
        overlapNote: !!document.getElementById("choice-overlap") || !!document.getElementById("no-decision"),
        overlapBanner: !!document.getElementById("choice-warning"),
        noDecision: (document.getElementById("no-decision") || {}).textContent || "",
        banner: (document.getElementById("choice-warning") || {}).textContent || "",
      };
    });
    check(f.overlapNote === f.overlapBanner,
      `${label}: the design choice's doubt is ${f.overlapNote ? "noted" : "not noted"} in Fragility but ${f.overlapBanner ? "bannered" : "not bannered"} at the top`);
    // A decision of none says why, in Fragility and at the top alike.
    check(!f.noDecision || (f.noDecision.startsWith("No design is chosen: ") && f.banner === f.noDecision),
      `${label}: no decision, but the page says "${f.noDecision}" in Fragility and "${f.banner}" at the top`);
    console.log(`${label}: design choice ${f.noDecision ? "none: " + f.noDecision : f.overlapNote ? "overlaps another design (bannered)" : "decided (no overlap)"}`);
    check(f.curves > 0 && f.observed.every((n) => n > 0) && f.counted,
      `${label}: fragility curves without observed points or counts: ${JSON.stringify(f.observed)}`);
    check(f.ranges.every((r, i) => f.saRange[i] && r[0] === f.saRange[i][0] && r[1] === f.saRange[i][1]),
      `${label}: fragility Sa axis ${JSON.stringify(f.ranges)} is not the IDA's ${JSON.stringify(f.saRange)}`);
    check(f.intervals.length === 1 && f.intervals[0], `${label}: the volumes have no interval`);
    check(f.table > 0, `${label}: no table of fragility medians and β`);
    check(f.sideBySide.length > 0 && f.sideBySide.every((n) => n > 1), `${label}: the designs side by side: ${JSON.stringify(f.sideBySide)}`);
    check(f.darkAtOne, `${label}: a fragility surface whose colour scale is not dark at P = 1`);
    check(f.thresholdLines.length > 0 && f.thresholdLines.every((n) => n > 0), `${label}: IDA plots without threshold lines: ${f.thresholdLines}`);
  }
  if (want.fractiles) {
    const q = await page.evaluate(() => ({
      ida: [...document.querySelectorAll("#sec-ida .plot")].map((p) => p.data.filter((t) => / % fractile$/.test(t.name)).map((t) => t.x)),
      spectra: [...document.querySelectorAll("#sec-spectra .plot")].flatMap((p) => p.data.filter((t) => /geometric mean/.test(t.name) ||
        (t.line && t.line.dash === "dash")).map((t) => t.y)),
    }));
    check(q.ida.length > 0 && q.ida.every((f) => f.length === 3 && f[0].every((v, k) => v <= f[1][k] && f[1][k] <= f[2][k])),
      `${label}: IDA fractiles missing or out of order: ${JSON.stringify(q.ida.map((f) => f.length))}`);
    check(q.spectra.length === 3 && q.spectra.every((y) => y.every((v) => v > 0)),
      `${label}: spectra: ${q.spectra.length} geometric-mean traces, or one not positive`);
  }
  if (want.missing) {
    const notShown = await page.evaluate(() => (document.getElementById("not-shown") || {}).textContent || "");
    check(got.titles.length === 0 && /Demands: [^.]*/.test(notShown) && notShown.match(/Demands: [^\n]*/)[0].includes(want.missing),
      `${label}: the summary should say Demands are left out with '${want.missing}': '${notShown}', ${got.titles.length} plots`);
    check(/IDA curves: /.test(notShown) && notShown.split("IDA curves: ")[1].includes(want.missing),
      `${label}: the summary should say the IDA curves are left out with '${want.missing}': '${notShown}'`);
  }
  console.log(`${label}: demands ${got.empty ? "'" + got.empty + "'" : got.values.join("/") + " values"}, ` +
    `IDA axis ${JSON.stringify([...new Set(got.idaAxes)])}, banner ${got.banner ? "shown" : "none"}`);
}

// What a reader new to the report asked for (issue 26): the fragility stage in small multiples,
// fractiles told apart, a named FRF axis within a sensible range, the config's keys in code with
// words around them, the IDA's records explained, the decision table's columns explained, the
// time histories of representative runs (--histories) and, on the paper's span, the paper's
// numbers beside vida's (--paper).
async function checkReader(page, label, want) {
  const r = await page.evaluate(() => {
    const out = {};
    const frag = document.getElementById("sec-fragility");
    if (frag) {
      const plots = [...frag.querySelectorAll(".plot")];
      const curves = plots.filter((p) => /fragility curves/.test(p.layout.title.text || p.layout.title));
      const surfaces = plots.filter((p) => p.data.length && p.data[0].type === "heatmap");
      const side = plots.filter((p) => /side by side/.test(p.layout.title.text || p.layout.title));
      const top = (p) => Math.round(p.getBoundingClientRect().top);
      out.fragility = {
        height: frag.getBoundingClientRect().height, designs: curves.length,
        // each design's curves beside its surface, and the side-by-side plots in one row
        paired: curves.every((c, i) => surfaces[i] && top(surfaces[i]) === top(c)),
        oneRow: new Set(side.map(top)).size <= 1,
        // a surface's threshold axis spans the rows that have a fit
        blankRows: surfaces.map((p) => { const z = p.data[0].z; let a = 0, b = z.length - 1;
          while (a < z.length && z[a].every((v) => v === null)) ++a; while (b >= 0 && z[b].every((v) => v === null)) --b;
          return a + (z.length - 1 - b); }),
      };
    }
    // Each response surface's axes span its data (the grid's box), and the levels of an output sit in one row.
    const surf = document.getElementById("sec-surfaces");
    if (surf) out.surfaces = [...surf.querySelectorAll(".plot")].map((p) => {
      const c = p.data[0], xs = c.x, ys = c.y, xr = p.layout.xaxis.range, yr = p.layout.yaxis.range;
      const area = p.querySelector(".nsewdrag").getBoundingClientRect(), box = p.getBoundingClientRect();
      return { fits: xr[0] === Math.min(...xs) && xr[1] === Math.max(...xs) && yr[0] === Math.min(...ys) && yr[1] === Math.max(...ys),
        top: Math.round(box.top), title: String(p.layout.title.text || p.layout.title).slice(0, 40),
        // the plot area's aspect (width / height), and the share of its cells in the lowest 5 % of
        // the colour scale (one flat colour: a surface that shows nothing there)
        aspect: area.width / area.height,
        flat: (() => { const z = c.z.flat().filter(Number.isFinite), lo = Math.min(...z), hi = Math.max(...z);
          return hi > lo ? z.filter((v) => v - lo < 0.05 * (hi - lo)).length / z.length : 0; })() };
    });
    const ida = document.getElementById("sec-ida");
    if (ida) out.fractiles = [...ida.querySelectorAll(".plot")].map((p) => ({
      dashes: p.data.filter((t) => / % fractile$/.test(t.name)).map((t) => t.line.dash),
      labels: (p.layout.annotations || []).map((a) => a.text.replace(/<[^>]+>/g, "")),
    }));
    out.idaRecords = (document.getElementById("ida-records") || {}).textContent || null;
    const frf = [...document.querySelectorAll("#sec-waves .plot")].find((p) => /^FRF/.test(p.layout.title.text || p.layout.title));
    if (frf) out.frf = { title: frf.layout.yaxis.title.text || frf.layout.yaxis.title, range: frf.layout.yaxis.range,
      low: Math.min(...frf.data[0].y), high: Math.max(...frf.data[0].y) };
    const dt = document.getElementById("decision-table");
    if (dt) out.decision = { head: [...dt.querySelectorAll("th")].map((h) => h.textContent),
      caption: (document.getElementById("decision-caption") || {}).textContent || "" };
    // A config key in running text, outside code style (the config itself is code).
    const key = /\b(?:model|records|intensity|design|integrator|execution|stages|checks|bumpers?)\.[a-z_]+/;
    const walker = document.createTreeWalker(document.querySelector("main"), NodeFilter.SHOW_TEXT);
    out.bareKeys = [];
    for (let n = walker.nextNode(); n; n = walker.nextNode())
      if (key.test(n.textContent) && !n.parentElement.closest("code, pre, .plot, script")) out.bareKeys.push(n.textContent.slice(0, 80));
    const h = document.getElementById("sec-histories");
    if (h) out.histories = [...h.querySelectorAll(".plot")].map((p) => {
      const disp = p.data[0].y, yr = p.layout.yaxis.range, gaps = (p.layout.shapes || []).filter((s) => s.yref === "y").map((s) => s.y0);
      const last = (name) => { const t = p.data.find((x) => x.name === name); return t ? t.y[t.y.length - 1] : null; };
      const imp = p.data.find((t) => /^impacts counted/.test(t.name));
      return { inRange: disp.every((v) => v >= yr[0] && v <= yr[1]), gaps, spread: Math.max(...disp) - Math.min(...disp),
        impacts: imp ? imp.y : [], counted: imp ? Number(imp.name.match(/\((\d+)\)/)[1]) : -1,
        energy: ["input", "damped", "dissipated by impacts", "kinetic + strain (held)"].map(last),
        run: p.previousElementSibling && p.previousElementSibling.classList.contains("run") ? p.previousElementSibling.textContent : "" };
    });
    out.idaLegends = [...document.querySelectorAll("#sec-ida .plot")].flatMap((p) => p.data.filter((t) => t.showlegend !== false &&
      !/fractile/.test(t.name)).map((t) => t.name));
    out.historyRuns = [...document.querySelectorAll("#sec-histories p.run")].map((x) => x.textContent);
    const pt = document.getElementById("paper-table");
    if (pt) out.paper = { head: [...pt.querySelectorAll("th")].map((x) => x.textContent),
      rows: [...pt.querySelectorAll("tbody tr")].map((tr) => [...tr.children].map((c) => c.textContent)) };
    return out;
  });
  if (r.fragility) {
    const f = r.fragility;
    check(f.paired && f.oneRow, `${label}: fragility not in small multiples (curves beside surfaces ${f.paired}, side by side in a row ${f.oneRow})`);
    check(f.height <= 480 * f.designs + 1900, `${label}: the fragility section is ${Math.round(f.height)} px tall for ${f.designs} design(s)`);
    check(f.blankRows.every((n) => n === 0), `${label}: fragility surfaces with blank threshold rows kept: ${f.blankRows}`);
    console.log(`${label}: fragility ${Math.round(f.height)} px for ${f.designs} design(s)`);
  }
  if (r.surfaces) {
    check(r.surfaces.every((x) => x.fits), `${label}: response surfaces whose axes do not span their data: ` +
      JSON.stringify(r.surfaces.filter((x) => !x.fits).map((x) => x.title)));
    check(r.surfaces.every((x) => x.aspect <= 2), `${label}: response surfaces squeezed into strips (plot area aspect ` +
      JSON.stringify(r.surfaces.map((x) => Math.round(10 * x.aspect) / 10)) + ")");
    // O1 clipped to 0 is a flat region that the page flags (o1-clipped): the counts are checked.
    const countMeans = r.surfaces.filter((x) => /^n_imp at/.test(x.title));
    check(countMeans.every((x) => x.flat <= 0.6), `${label}: count surfaces mostly one flat colour: ` +
      JSON.stringify(countMeans.map((x) => Math.round(100 * x.flat))));
    console.log(`${label}: surfaces flat ${JSON.stringify(r.surfaces.map((x) => Math.round(100 * x.flat)))} %`);
    check(new Set(r.surfaces.map((x) => x.top)).size <= 4, `${label}: the response surfaces are not in rows of small multiples`);
  }
  for (const q of r.fractiles || [])
    if (q.dashes.length)
      check(new Set(q.dashes).size === q.dashes.length && ["16 %", "50 %", "84 %"].every((t) => q.labels.includes(t)),
        `${label}: IDA fractiles not told apart: dashes ${q.dashes}, labels ${q.labels}`);
  if (r.fractiles && r.fractiles.length) {
    check(r.idaRecords && /record/.test(r.idaRecords), `${label}: the IDA does not say which records it ran: ${r.idaRecords}`);
    if (want.idaRecords)
      check((r.idaRecords || "").includes(`the ${want.idaRecords} record(s) the config names for it`), `${label}: IDA records: '${r.idaRecords}'`);
  }
  if (r.frf)
    check(/transmissibility/.test(r.frf.title) && r.frf.range[0] >= -300 && r.frf.range[1] >= r.frf.high && r.frf.range[1] <= r.frf.high + 20,
      `${label}: FRF axis '${r.frf.title}' ${JSON.stringify(r.frf.range)} for data ${r.frf.low}..${r.frf.high}`);
  if (r.decision)
    check(!r.decision.head.includes("smallest in the resamples") && /resamples/.test(r.decision.caption),
      `${label}: the decision table's columns are not explained: ${JSON.stringify(r.decision)}`);
  check(r.bareKeys.length === 0, `${label}: config keys as prose: ${JSON.stringify(r.bareKeys.slice(0, 5))}`);
  if (want.histories) {
    const hs = r.histories || [];
    check(hs.length > 0, `${label}: no time histories`);
    for (const [i, h] of hs.entries()) {
      const what = `${label}: time history ${i} (${h.run.slice(0, 60)})`;
      check(h.inRange && h.spread > 0, `${what}: displacement blank or clipped by its axis`);
      check(h.gaps.length === 2 && h.gaps[0] === -h.gaps[1] && h.gaps[0] !== 0, `${what}: gap lines ${h.gaps}`);
      // The impacts sit at the stops, and the rigid stops bound the displacement (1e-9 relative).
      check(h.impacts.every((v) => Math.abs(Math.abs(v) - Math.abs(h.gaps[0])) < 1e-9 * Math.abs(h.gaps[0])),
        `${what}: impacts off the stops`);
      check(h.counted === h.impacts.length || h.impacts.length === 3000, `${what}: ${h.impacts.length} impacts marked of ${h.counted}`);
      // The energy balance at the end of the run: input = damped + impacts + what the span holds.
      const [ein, edam, eimp, emech] = h.energy;
      check(ein > 0 && Math.abs(ein - edam - eimp - emech) <= 1e-6 * ein, `${what}: energies ${JSON.stringify(h.energy)} do not balance`);
      check(/Design \d+ \(gap [\d.]+ mm, COR [\d.]+\): .+ at .+ = [\d.]+ .+; n_imp \d+, as stored/.test(h.run),
        `${what}: the panel does not say which run it is, or the re-run's n_imp differs from the stored one`);
    }
    console.log(`${label}: ${hs.length} time histories`);
  }
  if (want.paper) {
    const p = r.paper;
    check(p && p.head.includes("paper") && p.head.some((x) => x.startsWith("vida")) && p.rows.length >= 5 &&
      p.rows.every((row) => row[1] && row[2]), `${label}: the paper comparison: ${JSON.stringify(p)}`);
    if (p) console.log(`${label}: paper comparison ${p.rows.length} rows`);
    // Real records are named by their event and magnitude (records' metadata), in the IDA's
    // legends and the time histories alike.
    check(r.idaLegends.length > 0 && r.idaLegends.every((n) => / M\d\.\d/.test(n)), `${label}: IDA legends without event and magnitude: ${JSON.stringify(r.idaLegends.slice(0, 4))}`);
    check(r.historyRuns.length > 0 && r.historyRuns.every((n) => / M\d\.\d/.test(n)), `${label}: time histories without event and magnitude`);
  } else check(!r.paper, `${label}: a paper comparison on a campaign that is not the paper's span`);
}

for (const f of files) {
  const { page, context } = await inspect(url.pathToFileURL(path.resolve(f)).href, true, path.basename(f));
  await checkDemands(page, path.basename(f), expect.get(f));
  await checkReader(page, path.basename(f), expect.get(f));
  if (shot && f === files[0]) {
    await page.screenshot({ path: shot, fullPage: false });
    console.log("screenshot: " + shot);
  }
  await context.close();
}

await browser.close();
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
