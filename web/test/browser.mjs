// The browser test of tankdyn's HTML report (.ci/run runs it; docs/report.md).
//
//   node test/browser.mjs --screenshots DIR KIND=REPORT.html ...
//
// KIND is ride, armament, multibody or study. Debian's Chromium (/usr/bin/chromium, or
// $CHROMIUM) opens each report from the file system, headless, through playwright-core
// (no downloaded browser). Checks: no console error and no page error; the page's script
// finished without error; the interactive bundle is in (no "static report" note); every plot
// holds data (finite points in every plot of window.tdReport.plots, as many uPlot canvases as
// plots); for a multibody report, the 3D view renders a frame that is not blank, and moving
// the timeline to a frame's time t puts the hull at the pose poses.bin (beside the report)
// recorded for t. Screenshots go to DIR. Prints one line per check and closes with
// "N passed, N failed"; exits 1 when a check failed.
import { chromium } from "playwright-core";
import { mkdtempSync, mkdirSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { basename, dirname, join, resolve } from "node:path";
import { pathToFileURL } from "node:url";

const args = process.argv.slice(2);
let shots = "screenshots";
const reports = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--screenshots") shots = args[++i];
  else {
    const m = args[i].match(/^(ride|armament|multibody|study)=(.+)$/);
    if (!m) {
      console.error(`usage: node test/browser.mjs --screenshots DIR KIND=REPORT.html ... (KIND: ride, armament, multibody, study); got ${args[i]}`);
      process.exit(2);
    }
    reports.push({ kind: m[1], path: resolve(m[2]) });
  }
}
if (reports.length === 0) {
  console.error("no report given");
  process.exit(2);
}
mkdirSync(shots, { recursive: true });

let passed = 0, failed = 0;
function check(name, ok, detail = "") {
  if (ok) passed++; else failed++;
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${detail ? ": " + detail : ""}`);
}

/** poses.bin (crates/tankdyn-sim/src/poses.rs): header JSON, then per frame t (f64) and per body 7 f32. */
function readPoses(path) {
  const b = readFileSync(path);
  if (b.toString("latin1", 0, 8) !== "TDPOSES1") throw new Error(`${path}: not a pose file`);
  const h = b.readUInt32LE(8);
  const header = JSON.parse(b.toString("utf8", 12, 12 + h));
  const n = header.bodies.length;
  const frame = 8 + 28 * n;
  const start = 12 + h;
  const frames = Math.floor((b.length - start) / frame);
  const at = (k, body) => {
    const o = start + k * frame;
    const p = o + 8 + 28 * body;
    return { t: b.readDoubleLE(o), x: [0, 1, 2].map((i) => b.readFloatLE(p + 4 * i)), q: [3, 4, 5, 6].map((i) => b.readFloatLE(p + 4 * i)) };
  };
  return { header, frames, at };
}

const profile = mkdtempSync(join(tmpdir(), "tankdyn-chromium-"));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  viewport: { width: 1200, height: 900 },
  args: [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
  ],
});
// no network: every request that is not the report file itself is refused
await context.route("**/*", (route) => {
  const u = route.request().url();
  if (u.startsWith("file://") || u.startsWith("data:")) route.continue();
  else { console.log(`refused request to ${u}`); route.abort(); }
});

try {
  for (const r of reports) {
    const page = await context.newPage();
    const errors = [];
    page.on("console", (m) => { if (m.type() === "error") errors.push(`console: ${m.text()}`); });
    page.on("pageerror", (e) => errors.push(`page error: ${e.message}`));
    const t0 = Date.now();
    await page.goto(pathToFileURL(r.path).href, { waitUntil: "load" });
    await page.waitForSelector("body[data-td-ready='1']", { timeout: 60000 });
    // the first frame drawn after the script finished
    await page.evaluate(() => new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok))));
    const drawn = Date.now() - t0;
    const name = `${r.kind} (${basename(dirname(r.path))})`;
    console.log(`# ${name}: ${r.path}, drawn ${drawn} ms after navigation`);
    const st = await page.evaluate(() => ({
      errors: window.tdReport.errors,
      plots: window.tdReport.plots,
      canvases: document.querySelectorAll(".td-plot canvas").length,
      staticNote: !!document.getElementById("td-no-bundle"),
      player: !!window.tdReport.player,
    }));
    check(`${name}: the interactive bundle is in the page`, !st.staticNote);
    check(`${name}: the page's script ran without error`, st.errors.length === 0, st.errors.join(" | "));
    check(`${name}: has plots`, st.plots.length > 0, `${st.plots.length} plots`);
    const empty = st.plots.filter((p) => !(p.points > 0));
    check(`${name}: every plot holds data`, empty.length === 0 && st.plots.length > 0, empty.length ? `empty: ${empty.map((p) => p.id).join(", ")}` : `${st.plots.reduce((a, p) => a + p.points, 0)} points`);
    check(`${name}: one uPlot canvas per plot`, st.canvases === st.plots.length, `${st.canvases} canvases, ${st.plots.length} plots`);
    if (r.kind === "armament") {
      const arm = st.plots.filter((p) => /error_mrad|ratio/.test(p.id));
      check(`${name}: stabilisation error plots`, arm.length >= 2, arm.map((p) => p.id).join(", "));
    }
    if (r.kind === "study") {
      const sp = st.plots.filter((p) => p.id.startsWith("td-study"));
      check(`${name}: metric-against-parameter plots`, sp.length > 0, `${sp.length}`);
    }
    if (r.kind === "multibody") {
      check(`${name}: the 3D player is there`, st.player);
      if (st.player) {
        const px = await page.evaluate(() => window.tdReport.player.pixelStats());
        const share = px.differ / (px.width * px.height);
        check(`${name}: the 3D view renders a non-blank frame`, share > 0.02 && px.colours > 8, `${(100 * share).toFixed(1)} % of ${px.width}×${px.height} pixels drawn, ${px.colours} colours`);
        const poses = readPoses(join(dirname(r.path), "poses.bin"));
        const hull = poses.header.bodies.findIndex((b) => b.kind === "hull");
        const frames = await page.evaluate(() => window.tdReport.player.frames);
        check(`${name}: the player has every frame of poses.bin`, frames === poses.frames, `${frames} / ${poses.frames}`);
        for (const k of [0, Math.floor(poses.frames / 2), poses.frames - 1]) {
          const want = poses.at(k, hull);
          const got = await page.evaluate((t) => { window.tdReport.player.setTime(t); return window.tdReport.player.state(); }, want.t);
          const dx = Math.max(...want.x.map((v, i) => Math.abs(v - got.hull.position[i])));
          // q and −q are one rotation
          const dot = want.q.reduce((a, v, i) => a + v * got.hull.quaternion[i], 0);
          check(`${name}: timeline at t = ${want.t.toFixed(3)} s puts the hull at the recorded pose`, got.time === want.t && dx < 1e-5 && Math.abs(Math.abs(dot) - 1) < 1e-6,
            `position off by ${dx.toExponential(2)} m, |q·q_rec| = ${Math.abs(dot).toFixed(9)}, page time ${got.time}`);
        }
        // half-way between two frames the hull is between their positions
        if (poses.frames > 2) {
          const a = poses.at(1, hull), b = poses.at(2, hull);
          const got = await page.evaluate((t) => { window.tdReport.player.setTime(t); return window.tdReport.player.state(); }, 0.5 * (a.t + b.t));
          const mid = a.x.map((v, i) => 0.5 * (v + b.x[i]));
          const d = Math.max(...mid.map((v, i) => Math.abs(v - got.hull.position[i])));
          check(`${name}: between two frames the hull is interpolated`, d < 1e-5, `off the mid-point by ${d.toExponential(2)} m`);
        }
        // the same poses through the fallback decoder (atob and a byte loop) of a browser
        // without Uint8Array.fromBase64
        {
          const old = await context.newPage();
          const oldErrors = [];
          old.on("pageerror", (e) => oldErrors.push(e.message));
          await old.addInitScript(() => { delete Uint8Array.fromBase64; });
          await old.goto(pathToFileURL(r.path).href, { waitUntil: "load" });
          await old.waitForSelector("body[data-td-ready='1']", { timeout: 60000 });
          const k = Math.floor(poses.frames / 2);
          const want = poses.at(k, hull);
          const got = await old.evaluate((t) => ({ native: typeof Uint8Array.fromBase64, errors: window.tdReport.errors, s: (window.tdReport.player.setTime(t), window.tdReport.player.state()) }), want.t);
          const dx = Math.max(...want.x.map((v, i) => Math.abs(v - got.s.hull.position[i])));
          check(`${name}: without Uint8Array.fromBase64 the page decodes the same poses`, got.native === "undefined" && got.errors.length === 0 && oldErrors.length === 0 && dx < 1e-5,
            `fromBase64 ${got.native}, position at t = ${want.t.toFixed(3)} s off by ${dx.toExponential(2)} m${got.errors.concat(oldErrors).map((e) => "; " + e).join("")}`);
          await old.close();
        }
        await page.evaluate(() => window.tdReport.player.setTime(window.tdReport.player.state().time));
        await page.locator("#td-player-canvas").screenshot({ path: join(shots, `${r.kind}-3d.png`) });
      }
    }
    check(`${name}: no console errors`, errors.length === 0, errors.join(" | "));
    await page.screenshot({ path: join(shots, `${r.kind}.png`) });
    await page.close();
  }
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
}
console.log(`screenshots: ${resolve(shots)}`);
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
