// The report of a variants campaign (report/variants.js) in headless Chromium, offline from
// file://: the decision first, the regret heat map drawn with one row per variant and a worst
// case, the table of the candidates, no console error, nothing wider than the page.
// Usage: node tests/variants_report_test.mjs REPORT.html VARIANTS [--shot FILE.png]
import { createRequire } from "node:module";
import path from "node:path";
import url from "node:url";

const here = path.dirname(url.fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, "..", "report", "package.json"));
const { chromium } = require("playwright-core");

const [file, count, flag, shot] = process.argv.slice(2);
const variants = Number(count);
let failed = 0;
function check(cond, what) {
  if (!cond) {
    ++failed;
    console.log("FAIL: " + what);
  }
}
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
});
const context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
await context.setOffline(true);
const page = await context.newPage();
const errors = [];
page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
page.on("pageerror", (e) => errors.push(String(e)));
await page.goto(url.pathToFileURL(path.resolve(file)).href, { waitUntil: "load" });
await page.waitForSelector("#sec-variants", { timeout: 30000 });
await page.waitForTimeout(1000);
const got = await page.evaluate(() => {
  const first = document.querySelector("main > section");
  const plot = document.getElementById("plot-regret");
  const trace = plot && plot.data ? plot.data[0] : null;
  const svg = plot ? plot.querySelector(".main-svg") : null;
  const heat = plot ? plot.querySelectorAll(".hm image, .heatmaplayer image").length : 0;
  const title = [...document.querySelectorAll("section h2")].map((h) => h.textContent);
  const widest = Math.max(...[...document.querySelectorAll("section")].map((s) => s.scrollWidth - s.clientWidth));
  return {
    first: first ? first.id : null,
    decision: (document.querySelector("#sec-summary p.decision") || {}).textContent || "",
    y: trace ? trace.y : [], x: trace ? trace.x : [], heat, svg: !!svg,
    cells: document.querySelectorAll("#sec-regret table tr").length,
    variantRows: document.querySelectorAll("#sec-variants table tr").length,
    title, widest,
    // Each table cell's score against the data it was drawn from (relative difference).
    worst: (() => {
      const d = window.VIDA_DATA, trs = [...document.querySelectorAll("#sec-regret table tr")].slice(1);
      let w = 0;
      d.variants.forEach((v, i) => d.candidates.forEach((c, j) => {
        const cell = c.cells.find((x) => x.variant === v.name);
        if (!cell || cell.score === null) return;
        const shown = parseFloat(trs[i].children[j + 1].textContent);
        w = Math.max(w, Math.abs(shown - cell.score) / Math.abs(cell.score));
      }));
      return w;
    })(),
  };
});
check(got.first === "sec-summary", `the first section is ${got.first}`);
check(/^Robust choice: /.test(got.decision), `the decision reads '${got.decision}'`);
check(got.svg && got.heat > 0, `the regret heat map is drawn (${got.heat} heat map images)`);
check(got.y.length === variants + 1 && got.y[got.y.length - 1] === "worst case",
  `the heat map has a row per variant and the worst case: ${JSON.stringify(got.y)}`);
check(got.x.length > 0 && got.x.some((x) => x.includes("★ robust")) === /: gap/.test(got.decision),
  `a candidate is marked robust exactly when the decision names one: ${JSON.stringify(got.x)}`);
check(got.cells === variants + 3, `the candidates' table has ${got.cells} rows, not ${variants + 3}`);
check(got.variantRows === variants + 1, `the variants' table has ${got.variantRows} rows`);
check(got.worst < 1e-3, `a table cell's score differs from its data by ${got.worst} (relative)`);
check(got.widest <= 24, `a section is ${got.widest} px wider than the page`);
check(errors.length === 0, "console errors: " + errors.join(" | "));
if (flag === "--shot" && shot) await page.screenshot({ path: shot, fullPage: true });
await browser.close();
console.log(failed ? `${failed} check(s) failed` : "variants report: every check passed");
process.exit(failed ? 1 : 0);
