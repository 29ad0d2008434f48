// The HTML report and the live status page in a real headless Chromium (Debian's chromium,
// driven by playwright-core from the npm registry): every plot section draws a non-empty plot
// or says it has no data, no console error, from file:// with the network off.
// Usage: node tests/report_test.mjs REPORT.html [more.html ...] [--live URL] [--shot FILE.png]
import { createRequire } from "node:module";
import path from "node:path";
import url from "node:url";

const here = path.dirname(url.fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, "..", "report", "package.json"));
const { chromium } = require("playwright-core");

const args = process.argv.slice(2);
const files = [], lives = [];
let shot = null;
for (let i = 0; i < args.length; ++i) {
  if (args[i] === "--live") lives.push(args[++i]);
  else if (args[i] === "--shot") shot = args[++i];
  else files.push(args[i]);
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
  await page.waitForTimeout(1500);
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
  const plotSections = ["design", "surfaces", "fronts", "ida", "fragility", "spectra", "waves", "bifurcation"];
  for (const id of plotSections) {
    const s = sections.find((x) => x.id === "sec-" + id);
    check(!!s, `${label}: section ${id} is missing`);
    if (!s) continue;
    check(!s.error, `${label}: section ${id}: ${s.error}`);
    check(s.empty || (s.plots > 0 && s.drawn === s.plots),
      `${label}: section ${id}: ${s.drawn} of ${s.plots} plots drawn and no 'no data' note`);
  }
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
  await page.waitForTimeout(2500);
  const later = await page.textContent("p.counts");
  check(first !== later || /0 running, 0 pending/.test(later), `live page did not refresh: '${first}'`);
  await context.close();
}

for (const f of files) {
  const { page, context } = await inspect(url.pathToFileURL(path.resolve(f)).href, true, path.basename(f));
  if (shot && f === files[0]) {
    await page.screenshot({ path: shot, fullPage: false });
    console.log("screenshot: " + shot);
  }
  await context.close();
}

await browser.close();
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
