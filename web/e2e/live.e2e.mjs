// End-to-end: the built client (web/dist) served by `myolive serve --demo`, driven in headless
// Debian Chromium with software GL (SwiftShader) through playwright-core.
// Checks: connection and ≥ 90 frames/s received in the page; a non-blank 3-D view with skeleton
// colours where the body is (muscle colours too, when the server streams muscles); switching a
// plot variable; the gauge's band colours; the Reinitialize command; a reviewer sees no operator
// controls; tablet viewports; decode+apply time per frame and render fps; the clinical
// variables (the plot's and the gauge's choosers and defaults, knee flexion in the squat), the
// muscles in the default view (their colours over the body, a tooltip naming the one under the
// pointer), the arrival-to-paint latency (reported); the gait cycles (the cycle plot's band and
// mean after ≥ 2 cycles, its canvas pixel-checked; the per-step bar's bars); the per-step
// gauge (a baseline of 2 first-peak KAM steps, then a step's bar); the review's clinical plot,
// its gait cycles and steps table (recorded while the demo walks), and exports; the demo's
// treadmill (strides on a shared belt received, drawn as such in the per-step bar, left out of
// the per-step gauge and of the cycle plot's kinetics; the steps CSV read back by the page's parser).
// Screenshots and a results.json go to build/web-e2e/.
//
// The two timing targets (decode+apply ≤ 2 ms per frame, render ≥ 50 fps) are measured and
// reported, not failed on (STYLE: a benchmark reports; it does not fail on a machine-dependent
// time — this machine is shared and software GL slows down with any other load), unless
// E2E_STRICT_PERF=1.
// Environment: MYOLIVE_BIN (default build/bin/myolive), MYOLIVE_E2E_URL (use a running server
// instead of starting one), CHROMIUM (default /usr/bin/chromium),
// E2E_MIN_RENDER_FPS (50), E2E_MAX_DECODE_APPLY_MS (2), E2E_MIN_FRAME_RATE (90), E2E_STRICT_PERF.
import { spawn, spawnSync } from "node:child_process";
import { existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const web = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const repo = resolve(web, "..");
const bin = process.env.MYOLIVE_BIN ?? join(repo, "build", "bin", "myolive");
const browserPath = process.env.CHROMIUM ?? "/usr/bin/chromium";
const outDir = join(repo, "build", "web-e2e");
const MIN_RENDER_FPS = Number(process.env.E2E_MIN_RENDER_FPS ?? 50);
const MAX_DECODE_APPLY_MS = Number(process.env.E2E_MAX_DECODE_APPLY_MS ?? 2);
const MIN_FRAME_RATE = Number(process.env.E2E_MIN_FRAME_RATE ?? 90);
const STRICT_PERF = process.env.E2E_STRICT_PERF === "1";
/** The operator's trial for the review (ms): long enough for a few strides of the demo's walk. */
const REVIEW_TRIAL_MS = 8000;
/** E2E_ONLY=review: only the login, recording and review part (while working on it). */
const ONLY = process.env.E2E_ONLY ?? "";

// The flags headless Chromium needs on a closed network, and software WebGL that does not
// depend on Chromium's automatic SwiftShader fallback (removed upstream).
const CHROMIUM_ARGS = [
  "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
  "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
];

const results = { checks: [], figures: {}, screenshots: [] };
const t0 = Date.now();
const servers = [];
let browser = null;

function log(msg) {
  console.log(`[e2e ${((Date.now() - t0) / 1000).toFixed(1)} s] ${msg}`);
}

function check(name, ok, detail) {
  results.checks.push({ name, ok, detail });
  log(`${ok ? "PASS" : "FAIL"} ${name}: ${detail}`);
  if (!ok) process.exitCode = 1;
  return ok;
}

/** A timing target: reported; a failure only with E2E_STRICT_PERF=1. */
function target(name, ok, detail) {
  results.checks.push({ name, ok, detail, target: true });
  log(`${ok ? "TARGET MET" : "TARGET MISSED"} ${name}: ${detail}`);
  if (!ok && STRICT_PERF) process.exitCode = 1;
  return ok;
}

class E2eFailure extends Error {}

/** Aborts the run (the top level reports it and exits 1); soft waits may catch it. */
function fail(msg) {
  throw new E2eFailure(msg);
}

async function waitFor(what, fn, timeoutMs, stepMs = 100) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) fail(`timed out after ${timeoutMs / 1000} s waiting for ${what}`);
    await new Promise((r) => setTimeout(r, stepMs));
  }
}

async function findBinary() {
  // The binary may be momentarily missing while it is relinked: wait a little.
  for (let i = 0; i < 60 && !existsSync(bin); i++) {
    if (i === 0) log(`waiting for ${bin} …`);
    await new Promise((r) => setTimeout(r, 1000));
  }
  if (!existsSync(bin)) fail(`no server binary at ${bin}: build it first (bash deploy/build.sh)`);
}

/** Starts `myolive serve --demo` (plus args) on a free port; resolves to the port. */
function startServer(args = []) {
  return spawnServer(["serve", "--demo", "--port", "0", "--web-root", join(web, "dist"), ...args]).then((s) => s.port);
}

/** Starts `myolive <args>` (a server on --port 0); resolves to its port (from its stderr) and process. */
function spawnServer(args) {
  return new Promise((resolvePort, reject) => {
    const p = spawn(bin, args, { stdio: ["ignore", "ignore", "pipe"] });
    servers.push(p);
    let err = "";
    const timer = setTimeout(() => reject(new Error(`server did not start in 60 s:\n${err}`)), 60000);
    p.stderr.on("data", (d) => {
      err += d.toString();
      const m = /http:\/\/127\.0\.0\.1:(\d+)\//.exec(err);
      if (m) {
        clearTimeout(timer);
        resolvePort({ port: Number(m[1]), process: p });
      }
    });
    p.on("exit", (code, signal) => {
      clearTimeout(timer);
      reject(new Error(`server exited (${signal ?? `code ${code}`}):\n${err}`));
    });
  });
}

/** A users database with a reviewer and an operator (`myolive user add`, password on stdin). */
function makeUsers(dir) {
  const db = join(dir, "users.db");
  for (const [name, role] of [["rev", "reviewer"], ["op", "operator"]]) {
    const r = spawnSync(bin, ["user", "add", name, "--role", role, "--db", db], { input: `${name}-password-1\n`, encoding: "utf8" });
    if (r.status !== 0) fail(`myolive user add ${name}: ${r.stderr || r.stdout}`);
  }
  return db;
}

/** Colour classes of a PNG (decoded in the page), overall and inside a box (CSS px). */
async function analyse(page, png, box, palette) {
  return page.evaluate(async ({ b64, box, palette }) => {
    const blob = await (await fetch(`data:image/png;base64,${b64}`)).blob();
    const bmp = await createImageBitmap(blob);
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const g = c.getContext("2d");
    g.drawImage(bmp, 0, 0);
    const { data, width, height } = g.getImageData(0, 0, bmp.width, bmp.height);
    const bg = [(palette.background >> 16) & 255, (palette.background >> 8) & 255, palette.background & 255];
    const hsv = (r, gg, b) => {
      const mx = Math.max(r, gg, b), mn = Math.min(r, gg, b), d = mx - mn;
      let hue = 0;
      if (d > 0) hue = mx === r ? ((gg - b) / d) % 6 : mx === gg ? (b - r) / d + 2 : (r - gg) / d + 4;
      hue = (hue * 60 + 360) % 360;
      return [hue, mx === 0 ? 0 : d / mx, mx / 255];
    };
    const count = { nonBackground: 0, bone: 0, joint: 0, muscle: 0, total: width * height };
    const inBox = { bone: 0, joint: 0, muscle: 0, area: 0 };
    const colours = new Set();
    const x0 = box ? Math.max(0, Math.floor(box.x0)) : 0, x1 = box ? Math.min(width, Math.ceil(box.x1)) : 0;
    const y0 = box ? Math.max(0, Math.floor(box.y0)) : 0, y1 = box ? Math.min(height, Math.ceil(box.y1)) : 0;
    inBox.area = Math.max(0, x1 - x0) * Math.max(0, y1 - y0);
    for (let y = 0; y < height; y++) {
      for (let x = 0; x < width; x++) {
        const i = 4 * (y * width + x);
        const r = data[i], gg = data[i + 1], b = data[i + 2];
        if (Math.abs(r - bg[0]) + Math.abs(gg - bg[1]) + Math.abs(b - bg[2]) > 24) count.nonBackground++;
        colours.add((r >> 3) << 10 | (gg >> 3) << 5 | (b >> 3));
        const [h, s, v] = hsv(r, gg, b);
        // Skeleton: the bone's pale beige and the joints' orange, under any shading.
        const bone = h >= 25 && h <= 60 && s >= 0.12 && s <= 0.5 && v >= 0.3;
        const joint = h >= 18 && h <= 42 && s > 0.55 && v >= 0.3;
        // Muscles: blue → purple → red, saturated (no other drawable has these hues).
        const muscle = (h >= 212 || h <= 12) && s > 0.5 && v >= 0.25;
        const inside = x >= x0 && x < x1 && y >= y0 && y < y1;
        if (bone) { count.bone++; if (inside) inBox.bone++; }
        if (joint) { count.joint++; if (inside) inBox.joint++; }
        if (muscle) { count.muscle++; if (inside) inBox.muscle++; }
      }
    }
    return { width, height, ...count, distinctColours: colours.size, inBox };
  }, { b64: png.toString("base64"), box, palette });
}

/** Freezes the view on a frame with a skeleton (the demo re-labels now and then). */
async function pauseWhenTracking(page) {
  return waitFor("a tracked frame to freeze", async () => {
    await page.evaluate(() => window.__myolive.pause(true));
    await page.waitForTimeout(60);
    const f = (await state(page)).frame;
    if (f && f.drawnBodies > 0) return f;
    await page.evaluate(() => window.__myolive.pause(false));
    await page.waitForTimeout(200);
    return null;
  }, 30000, 0);
}

/** The demo loops walking 28 s, squatting 10 s, jumping 10 s, the treadmill 20 s (drivers/virtual_lab/live_source.cc). */
const DEMO_LOOP_S = 68;
const demoPhase = (t) => { const p = ((t % DEMO_LOOP_S) + DEMO_LOOP_S) % DEMO_LOOP_S; return { p, motion: p < 28 ? "walk" : p < 38 ? "squat" : p < 48 ? "jump" : "treadmill" }; };
/** What the pixel check must not see: the view's tools, legends and overlays (the muscle list's bars are muscle-coloured). */
const OVERLAYS = ".view-tools, .legend, .view-info, .view-overlay";

const state = (page) => page.evaluate(() => window.__myolive && {
  connection: window.__myolive.connection, frame: window.__myolive.frame, render: window.__myolive.render,
  plot: window.__myolive.plot, gauge: window.__myolive.gauge, hello: window.__myolive.hello,
});

async function openPage(context, url) {
  const page = await context.newPage();
  page.on("pageerror", (e) => check("no page errors", false, e.message));
  // /api/v1/session answers 404 until login exists (the page then assumes the demo's operator).
  // /api/v1/subjects answers 404 on a server without --db (the picker then says so).
  // /reference-band.json is optional (without it the cycle plot's band is the page's own).
  page.on("response", (r) => { if (r.status() >= 400 && !/\/api\/v1\/(session|subjects)$|\/reference-band\.json$/.test(r.url())) log(`HTTP ${r.status()} ${r.url()}`); });
  page.on("console", (m) => { if (m.type() === "error" && !m.text().startsWith("Failed to load resource")) log(`console error: ${m.text()}`); });
  await page.goto(url);
  await waitFor("the page to connect and receive frames", async () => {
    const s = await state(page);
    return s && s.connection.state === "open" && s.connection.frames > 10;
  }, 20000);
  return page;
}

/** The live page against `serve --demo` (no login). */
async function liveChecks(context, base) {
  const page = await openPage(context, `${base}/`);
  const gl = await page.evaluate(() => {
    const g = document.createElement("canvas").getContext("webgl2");
    const ext = g && g.getExtension("WEBGL_debug_renderer_info");
    return g ? (ext ? g.getParameter(ext.UNMASKED_RENDERER_WEBGL) : "webgl2") : null;
  });
  results.figures.gl = gl;
  check("WebGL2 available", !!gl, gl ?? "none");

  // Frames received per second, counted in the page over 3 s.
  const c0 = await page.evaluate(() => ({ n: window.__myolive.connection.frames, t: performance.now() }));
  await page.waitForTimeout(3000);
  const c1 = await page.evaluate(() => ({ n: window.__myolive.connection.frames, t: performance.now() }));
  const frameRate = ((c1.n - c0.n) * 1000) / (c1.t - c0.t);
  results.figures.framesPerSecondReceived = frameRate;
  check(`≥ ${MIN_FRAME_RATE} frames/s received`, frameRate >= MIN_FRAME_RATE, `${frameRate.toFixed(1)} frames/s`);

  // Tracking: the skeleton is drawn from body poses.
  const tracking = await waitFor("the skeleton (tracking)", async () => {
    const s = await state(page);
    return s.frame && s.frame.bodies > 0 ? s : null;
  }, 30000);
  log(`model: ${JSON.stringify(tracking.hello)}; frame: ${JSON.stringify(tracking.frame)}`);

  // Render rate and per-frame costs while streaming: the median of three 2-s windows (the
  // machine is shared; one window can catch another process's burst).
  await page.evaluate(() => window.__myolive.resetStats());
  const windows = [];
  let r1;
  for (let k = 0; k < 3; k++) {
    const r0 = await page.evaluate(() => ({ n: window.__myolive.render.renders, t: performance.now() }));
    await page.waitForTimeout(2000);
    r1 = await page.evaluate(() => ({ r: window.__myolive.render, c: window.__myolive.connection, t: performance.now() }));
    windows.push(((r1.r.renders - r0.n) * 1000) / (r1.t - r0.t));
  }
  const renderFps = [...windows].sort((a, b) => a - b)[1];
  Object.assign(results.figures, {
    renderFps, renderFpsWindows: windows, renderCpuMs: r1.r.renderMs, drawCalls: r1.r.drawCalls, triangles: r1.r.triangles,
    liveDecodeMs: r1.c.decodeMs, liveApplyMs: r1.r.applyMs,
  });
  target(`render ≥ ${MIN_RENDER_FPS} fps (software GL)`, renderFps >= MIN_RENDER_FPS,
    `median ${renderFps.toFixed(1)} fps (windows ${windows.map((w) => w.toFixed(1)).join(", ")}), render() ${r1.r.renderMs.toFixed(2)} ms CPU, ${r1.r.drawCalls} draw calls, ${r1.r.triangles} triangles`);
  const b = await page.evaluate(() => window.__myolive.bench(1000));
  Object.assign(results.figures, { decodeApplyMs: b.totalMs, decodeMs: b.decodeMs, applyMs: b.applyMs, frameBytes: b.bytes });
  target(`decode + apply ≤ ${MAX_DECODE_APPLY_MS} ms per frame`, b.totalMs <= MAX_DECODE_APPLY_MS,
    `${(b.totalMs * 1000).toFixed(0)} µs (decode ${(b.decodeMs * 1000).toFixed(0)} µs, history + scene ${(b.applyMs * 1000).toFixed(0)} µs; ` +
    `${b.bytes} bytes/frame; live: decode ${(r1.c.decodeMs * 1000).toFixed(0)} µs, scene ${(r1.r.applyMs * 1000).toFixed(0)} µs)`);

  // Arrival at the server → paint, from the pings' clock offset (reported, not failed on).
  const lat = await waitFor("latency samples", async () => {
    const l = await page.evaluate(() => window.__myolive.latency);
    return l.pongs > 0 && l.paint.n > 50 ? l : null;
  }, 10000).catch(() => null);
  results.figures.latency = lat;
  if (lat) {
    const ms = (x) => Number(x).toFixed(1);
    target("arrival → paint p99 ≤ 15 ms (loopback, software GL)", lat.paint.p99 <= 15,
      `median ${ms(lat.paint.median)} ms, p99 ${ms(lat.paint.p99)} ms over ${lat.paint.n} painted frames in 5 s ` +
      `(arrival → received in the page: median ${ms(lat.receive.median)}, p99 ${ms(lat.receive.p99)} ms); ` +
      `to the next display frame median ${ms(lat.nextFrame.median)}, p99 ${ms(lat.nextFrame.p99)} ms; clock from the best of ${lat.pongs} pongs (round trip ${ms(lat.rttMs)} ms)`);
    target(`decode + apply ≤ ${MAX_DECODE_APPLY_MS} ms per painted frame (live)`, lat.cost.p99 <= MAX_DECODE_APPLY_MS,
      `median ${(lat.cost.median * 1000).toFixed(0)} µs, p99 ${(lat.cost.p99 * 1000).toFixed(0)} µs (decode + history + scene + plot and gauge)`);
  } else {
    target("arrival → paint p99 ≤ 15 ms (loopback, software GL)", false, "no pongs or painted frames with arrival_steady_ns");
  }

  // Clinical variables: the choosers name them (grouped by joint), the defaults are clinical.
  const choosers = await page.evaluate(() => {
    const opts = (sel) => [...document.querySelectorAll(`${sel} option`)].map((o) => o.textContent);
    const groups = (sel) => [...document.querySelectorAll(`${sel} optgroup`)].map((g) => g.label);
    return { plot: opts("#plot-var"), gauge: opts("#gauge-var"), groups: groups("#gauge-var"), hello: window.__myolive.hello,
      plotChannel: window.__myolive.plot.channel, gaugeChannel: window.__myolive.gauge.channel, title: window.__myolive.plot.title };
  });
  const kneeFlexion = choosers.gauge.find((t) => /^Right knee flexion/.test(t));
  const kneeMoment = choosers.gauge.find((t) => /^Right knee .*moment/.test(t));
  check("gauge chooser lists clinical variables by name", choosers.hello.clinical > 0 && !!kneeFlexion && !!kneeMoment &&
      /^clin:RKneeMoment_/.test(choosers.gaugeChannel) && choosers.groups.includes("Right knee") && choosers.groups.some((g) => /^Advanced/.test(g)),
    `${choosers.hello.clinical} clinical variables; "${kneeFlexion}", "${kneeMoment}"; default ${choosers.gaugeChannel}; ` +
    `groups ${choosers.groups.slice(0, 4).join(", ")} … ${choosers.groups.slice(-3).join(", ")}`);
  check("plot's default: clinical right knee flexion", choosers.plotChannel === "clin:RKneeAngles_X" && /^Right knee flexion \[deg, flexion \+\]/.test(choosers.title),
    `${choosers.plotChannel}: "${choosers.title}"`);

  // The default view (3/4, as the page opens) while the demo walks: the muscles cover the body.
  const walking = await waitFor("a tracked frame while walking", async () => {
    const f = (await state(page)).frame;
    return f && f.drawnBodies > 0 && demoPhase(f.time).motion === "walk" ? f : null;
  }, 60000);
  const frameDefault = await pauseWhenTracking(page);
  const boxDefault = await page.evaluate(() => window.__myolive.bodyScreenBox());
  const hideOverlays = (v) => page.evaluate(({ v, sel }) => document.querySelectorAll(sel).forEach((e) => { e.style.visibility = v; }), { v, sel: OVERLAYS });
  await hideOverlays("hidden");
  const shotDefault = await page.locator("#view3d").screenshot();
  await hideOverlays("");
  writeFileSync(join(outDir, "live-3d-default.png"), shotDefault);
  results.screenshots.push("live-3d-default.png");
  const paletteNow = await page.evaluate(() => window.__myolive.palette);
  const pxd = await analyse(page, shotDefault, boxDefault, paletteNow);
  results.figures.pixelsDefaultView = pxd;
  const muscleShare = pxd.inBox.area > 0 ? pxd.inBox.muscle / pxd.inBox.area : 0;
  results.figures.muscleShareOfBodyBox = muscleShare;
  check("default view: muscles over ≥ 10 % of the body while walking", frameDefault.muscleSegments > 0 && muscleShare >= 0.1,
    `${(100 * muscleShare).toFixed(1)} % of the body's ${pxd.inBox.area} px box muscle-coloured (${pxd.inBox.muscle} px; bones ${pxd.inBox.bone}, joints ${pxd.inBox.joint}); ` +
    `${frameDefault.muscleSegments} muscle segments; demo ${demoPhase(frameDefault.time).motion} at ${demoPhase(frameDefault.time).p.toFixed(1)} s of its loop (frame ${walking.number} seen walking)`);

  // Pointing at a muscle names it, with its activation and force.
  const names = (await page.evaluate(() => window.__myolive.muscles)).names;
  const target3d = await page.evaluate(() => window.__myolive.muscleScreenPoint());
  const canvasBox = await page.locator("#view3d").boundingBox();
  let tip = "";
  if (target3d && canvasBox) {
    await page.mouse.move(canvasBox.x + target3d.x, canvasBox.y + target3d.y, { steps: 3 });
    tip = await waitFor("the muscle tooltip", async () => (await page.evaluate(() => window.__myolive.muscles)).tip || null, 3000).catch(() => "");
    await page.screenshot({ path: join(outDir, "live-muscle-tooltip.png") });
    results.screenshots.push("live-muscle-tooltip.png");
    await page.mouse.move(canvasBox.x + 5, canvasBox.y + canvasBox.height - 5);
  }
  const named = names.find((n) => tip.includes(n));
  check("hovering a muscle names it", !!named && /activation/.test(tip),
    target3d ? `at (${target3d.x.toFixed(0)}, ${target3d.y.toFixed(0)}): "${tip}"` : "no muscle drawn on the screen");
  const topList = await page.evaluate(() => [...document.querySelectorAll("#top-muscles .top-row:not([hidden]) .top-name")].map((e) => e.textContent));
  log(`most active muscles listed: ${topList.join(", ")}`);
  await page.evaluate(() => window.__myolive.pause(false));

  // The 3-D view: a screenshot, pixel-checked where the body is.
  await page.evaluate(() => { window.__myolive.setPreset("front"); });
  await page.waitForTimeout(300);
  const frameNow = await pauseWhenTracking(page);
  const box = await page.evaluate(() => window.__myolive.bodyScreenBox());
  const overlays = (v) => page.evaluate(({ v, sel }) => document.querySelectorAll(sel).forEach((e) => { e.style.visibility = v; }), { v, sel: OVERLAYS });
  await overlays("hidden"); // the pixel check sees only the canvas
  const shot = await page.locator("#view3d").screenshot();
  await overlays("");
  writeFileSync(join(outDir, "live-3d.png"), shot);
  results.screenshots.push("live-3d.png");
  await page.screenshot({ path: join(outDir, "live-page.png") });
  results.screenshots.push("live-page.png");
  await page.evaluate(() => window.__myolive.pause(false));
  const palette = await page.evaluate(() => window.__myolive.palette);
  const px = await analyse(page, shot, box, palette);
  results.figures.pixels = px;
  check("3-D view not blank", px.nonBackground > 0.02 * px.total && px.distinctColours > 50,
    `${((100 * px.nonBackground) / px.total).toFixed(1)} % non-background pixels, ${px.distinctColours} colours`);
  const skel = px.inBox.bone + px.inBox.joint;
  check("skeleton colours where the body is", !!box && px.inBox.area > 0 && skel > 300 && skel > 0.03 * px.inBox.area,
    `${skel} skeleton pixels in the body's ${px.inBox.area} px box (${box ? box.x0.toFixed(0) + "," + box.y0.toFixed(0) + "–" + box.x1.toFixed(0) + "," + box.y1.toFixed(0) : "none"}; bone ${px.inBox.bone}, joints ${px.inBox.joint})`);
  if (frameNow.musclePoints > 0) {
    check("muscle colours where the body is", frameNow.muscleSegments > 0 && px.inBox.muscle > 100,
      `${frameNow.muscleSegments} muscle segments, ${px.inBox.muscle} muscle-coloured pixels in the body's box`);
  } else {
    results.figures.muscleCheck = "skipped: the server streams no muscle paths yet";
    log(`SKIP muscle colours: the server streams no muscle_points yet (${px.muscle} muscle-coloured pixels anywhere)`);
  }

  // Plot: switch the variable through the selector; the series and the drawn canvas change.
  const plotBefore = (await state(page)).plot;
  const plotShot0 = await page.locator("#plot canvas").first().screenshot();
  const nextVar = plotBefore.channel === "effort:knee_r_y" ? "grf:foot_r:fz" : "effort:knee_r_y";
  await page.selectOption("#plot-var", nextVar);
  await page.waitForTimeout(400);
  const plotAfter = (await state(page)).plot;
  const plotShot1 = await page.locator("#plot canvas").first().screenshot();
  writeFileSync(join(outDir, "plot-after-switch.png"), plotShot1);
  results.screenshots.push("plot-after-switch.png");
  check("plot variable switches", plotAfter.channel === nextVar && plotAfter.generation > plotBefore.generation && plotAfter.points > 50 && !plotShot0.equals(plotShot1),
    `${plotBefore.channel} (${plotBefore.points} pts) → ${plotAfter.channel} (${plotAfter.points} pts, last ${Number(plotAfter.lastValue).toFixed(2)}), canvas changed: ${!plotShot0.equals(plotShot1)}`);

  // Gauge: a band around everything is green, a band above everything is red.
  await page.selectOption("#gauge-var", "grf:foot_r:norm");
  const setBand = async (lo, hi) => {
    await page.fill("#band-lo", String(lo));
    await page.fill("#band-hi", String(hi));
    await page.waitForTimeout(250);
    return page.locator("#gauge").getAttribute("data-band");
  };
  const inside = await setBand(-1e6, 1e6);
  const outside = await setBand(1e6, 2e6);
  check("gauge: green inside, red outside", inside === "inside" && outside === "below", `band ±1e6 → ${inside}; band 1e6…2e6 → ${outside}`);
  const gaugeBg = await page.locator("#gauge").evaluate((el) => getComputedStyle(el).backgroundColor);
  log(`gauge card colour outside the band: ${gaugeBg}`);
  // The per-step gauge from here on (checked after the gait cycles, its baseline filling meanwhile):
  // first-peak KAM (the default), both sides, a baseline of 2 steps.
  await page.selectOption("#gauge-mode", "step");
  await page.fill("#step-baseline", "2");

  // The squat (28–38 s of the demo's loop; 3-s squats): the right knee flexes beyond 60°. Read
  // from 33 s of the loop over the last 4 s (all squatting), from the history the plot draws.
  await page.selectOption("#plot-var", "clin:RKneeAngles_X");
  const walkRange = await page.evaluate(() => window.__myolive.range("clin:RKneeAngles_X", 10));
  const squat = await waitFor("the demo's squat", async () => {
    const f = (await state(page)).frame;
    const ph = f ? demoPhase(f.time) : null;
    return ph && ph.p >= 33 && ph.p < 38 ? { ph, range: await page.evaluate(() => window.__myolive.range("clin:RKneeAngles_X", 4)), plot: (await state(page)).plot } : null;
  }, 60000).catch(() => null);
  results.figures.kneeFlexionSquat = squat?.range ?? null;
  check("clinical knee flexion > 60° in the squat", !!squat?.range && squat.range.max > 60 && squat.plot.channel === "clin:RKneeAngles_X" && squat.plot.points > 50,
    squat ? `right knee flexion ${squat.range.min.toFixed(1)}…${squat.range.max.toFixed(1)}° over the last 4 s at ${squat.ph.p.toFixed(1)} s of the loop (squatting); ` +
      `plot ${squat.plot.points} points, "${squat.plot.title}"; before: ${walkRange ? `${walkRange.min.toFixed(1)}…${walkRange.max.toFixed(1)}°` : "none"}` : "the squat was not reached");
  await page.screenshot({ path: join(outDir, "live-squat.png") });
  results.screenshots.push("live-squat.png");

  await gaitChecks(page);
  await stepGaugeChecks(page);
  await treadmillChecks(page);

  await page.close();

  // Reviewer: no operator controls.
  const rpage = await openPage(context, `${base}/?role=reviewer`);
  const controlsVisible = await rpage.locator("#controls").isVisible();
  const reinitVisible = await rpage.locator("#reinitialize").isVisible();
  check("reviewer sees no operator controls", !controlsVisible && !reinitVisible, `controls visible: ${controlsVisible}, Reinitialize visible: ${reinitVisible}`);
  await rpage.close();

  // Tablet viewports.
  for (const [w, h] of [[1024, 768], [768, 1024]]) {
    const ctx = await browser.newContext({ viewport: { width: w, height: h }, deviceScaleFactor: 1, hasTouch: true });
    const tp = await openPage(ctx, `${base}/`);
    await pauseWhenTracking(tp);
    const layout = await tp.evaluate(() => {
      const r = (sel) => { const e = document.querySelector(sel); const b = e.getBoundingClientRect(); return { x: b.x, y: b.y, w: b.width, h: b.height }; };
      return { canvas: r("#view3d"), gauge: r("#gauge"), status: r("#status"), plot: r("#plot"), scrollWidth: document.documentElement.scrollWidth, innerWidth: window.innerWidth };
    });
    const name = `tablet-${w}x${h}.png`;
    await tp.screenshot({ path: join(outDir, name) });
    results.screenshots.push(name);
    const tshot = await tp.locator("#view3d").screenshot();
    const tpx = await analyse(tp, tshot, await tp.evaluate(() => window.__myolive.bodyScreenBox()), palette);
    const c = layout.canvas;
    // Everything within the screen's width (a long variable name in a chooser must not widen the panel).
    const right = Math.max(c.x + c.w, layout.gauge.x + layout.gauge.w, layout.plot.x + layout.plot.w, layout.status.x + layout.status.w);
    check(`tablet ${w}×${h} renders`, c.w >= 0.45 * Math.min(w, h) && c.h >= 250 && layout.scrollWidth <= layout.innerWidth && right <= w + 1 &&
      layout.gauge.w > 200 && layout.plot.w > 200 && tpx.nonBackground > 0.02 * tpx.total && tpx.inBox.bone + tpx.inBox.joint > 100,
      `3-D view ${c.w.toFixed(0)}×${c.h.toFixed(0)}, gauge ${layout.gauge.w.toFixed(0)} px wide, plot ${layout.plot.w.toFixed(0)} px, right edge ${right.toFixed(0)}, ` +
      `page width ${layout.scrollWidth}/${layout.innerWidth}, ${((100 * tpx.nonBackground) / tpx.total).toFixed(1)} % drawn, skeleton pixels ${tpx.inBox.bone + tpx.inBox.joint}`);
    await ctx.close();
  }

}

/** Counts of a plot screenshot's pixels: unlike the card's background, and near a curve's colour. */
async function plotPixels(page, png, background, colour) {
  return page.evaluate(async ({ b64, background, colour }) => {
    const bmp = await createImageBitmap(await (await fetch(`data:image/png;base64,${b64}`)).blob());
    const c = new OffscreenCanvas(bmp.width, bmp.height);
    const g = c.getContext("2d");
    g.drawImage(bmp, 0, 0);
    const { data } = g.getImageData(0, 0, bmp.width, bmp.height);
    const rgb = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
    const bg = rgb(background), fg = rgb(colour);
    let nonBackground = 0, curve = 0;
    for (let i = 0; i < data.length; i += 4) {
      const d = (ref) => Math.abs(data[i] - ref[0]) + Math.abs(data[i + 1] - ref[1]) + Math.abs(data[i + 2] - ref[2]);
      if (d(bg) > 24) nonBackground++;
      if (d(fg) <= 60) curve++;
    }
    return { width: bmp.width, height: bmp.height, total: bmp.width * bmp.height, nonBackground, curve };
  }, { b64: png.toString("base64"), background, colour });
}

/**
 * Gait cycles on the live page (the demo walks 28 s of each 48-s loop): once ≥ 2 cycles of the
 * right side completed, the cycle plot has its band (the page's own: no reference file here)
 * and the last cycles' mean, its canvas shows them; the per-step bar has bars, the steps off the
 * plates drawn as not measured.
 */
async function gaitChecks(page) {
  const w0 = Date.now();
  const gait = await waitFor("2 complete gait cycles", async () => {
    const g = await page.evaluate(() => window.__myolive.gait);
    return g.cycles >= 2 && g.band.points > 50 && g.mean.points > 50 && g.steps.bars >= 1 ? g : null;
  }, 60000, 250).catch(() => null);
  const waited = (Date.now() - w0) / 1000;
  const g = gait ?? await page.evaluate(() => window.__myolive.gait);
  const cardBg = await page.evaluate(() => {
    const m = /(\d+), (\d+), (\d+)/.exec(getComputedStyle(document.querySelector("#gait-cycles")).backgroundColor);
    return m ? `#${m.slice(1).map((x) => Number(x).toString(16).padStart(2, "0")).join("")}` : "#1b2027";
  });
  const shot = await page.locator("#cycle-plot canvas").first().screenshot();
  writeFileSync(join(outDir, "live-gait-cycles.png"), shot);
  results.screenshots.push("live-gait-cycles.png");
  await page.locator("#gait-steps").screenshot({ path: join(outDir, "live-gait-steps.png") });
  results.screenshots.push("live-gait-steps.png");
  const px = await plotPixels(page, shot, cardBg, g.colours.sides[g.side]);
  const dom = await page.evaluate(() => ({
    bars: document.querySelectorAll("#step-bars .step-bar").length,
    notMeasured: [...document.querySelectorAll("#step-bars .step-bar.not-measured")].filter((e) => e.getAttribute("aria-label") === "not measured" && !e.style.height).length,
    title: document.querySelector("#cycle-title")?.textContent ?? "", band: document.querySelector("#cycle-band-label")?.textContent ?? "",
    summary: document.querySelector("#step-summary")?.textContent ?? "",
  }));
  results.figures.gaitCycles = { waitedSeconds: waited, cycles: g.cycles, completed: g.completed, rejected: g.rejected, meanDuration: g.meanDuration,
    band: g.band, steps: g.steps, pixels: px, cost: g.cost };
  log(`gait cards' cost: a frame into the cycles ${(g.cost.ingestMs * 1000).toFixed(0)} µs (slowest ${(g.cost.maxIngestMs * 1000).toFixed(0)} µs), ` +
    `a redraw ${g.cost.renderMs.toFixed(2)} ms (slowest ${g.cost.maxRenderMs.toFixed(2)} ms), at most 10 a second`);
  check("gait cycles: band and mean after ≥ 2 cycles", !!gait && g.id === "RKneeAngles_X" && g.band.kind === "own" && /not normative/.test(dom.band) &&
      px.nonBackground > 0.05 * px.total && px.curve > 100,
    `${g.cycles} right cycles kept (${g.completed} complete, ${g.rejected} strides left out), mean ${Number(g.meanDuration).toFixed(2)} s; band ${g.band.points} points ` +
    `("${dom.band}"), mean ${g.mean.points} points; canvas ${px.width}×${px.height}: ${((100 * px.nonBackground) / px.total).toFixed(1)} % drawn, ` +
    `${px.curve} px of the mean's colour; waited ${waited.toFixed(1)} s; "${dom.title}"`);
  check("per-step bar: knee adduction moment per step", g.steps.bars >= 1 && dom.bars === g.steps.bars && dom.notMeasured === g.steps.notMeasured,
    `${g.steps.bars} bars (${g.steps.measured} measured, ${g.steps.notMeasured} drawn as not measured); "${dom.summary}"`);
}

/**
 * The per-step gauge (switched to it after the gauge's colours: first-peak KAM, both sides, a
 * baseline of 2 valid steps): once the baseline is set, a training step's value is drawn as a
 * bar (the DOM's bar, read in the same moment as the logic's state) and the card takes its state.
 */
async function stepGaugeChecks(page) {
  const w0 = Date.now();
  const seen = await waitFor("a per-step gauge bar after a baseline of 2 steps", () => page.evaluate(() => {
    const g = window.__myolive.gauge;
    const bar = document.querySelector("#step-gauge-bar");
    const width = Number(bar?.getAttribute("width") ?? 0);
    return g.mode === "step" && Number.isFinite(g.step.baseline) && bar && bar.style.display !== "none" && width > 0
      ? { ...g.step, barWidth: width, card: document.querySelector("#gauge").dataset.band, status: document.querySelector("#step-gauge-status")?.textContent ?? "",
        value: document.querySelector("#step-gauge .gauge-value")?.textContent ?? "" }
      : null;
  }), 45000, 100).catch(() => null);
  const waited = (Date.now() - w0) / 1000;
  await page.locator("#gauge").screenshot({ path: join(outDir, "live-step-gauge.png") });
  results.screenshots.push("live-step-gauge.png");
  const s = seen ?? await page.evaluate(() => ({ ...window.__myolive.gauge.step, status: document.querySelector("#step-gauge-status")?.textContent ?? "" }));
  results.figures.stepGauge = { waitedSeconds: waited, baseline: s.baseline, baselineCount: s.baselineCount, band: s.band, trained: s.trained, skipped: s.skipped, last: s.last, barWidth: s.barWidth ?? 0 };
  check("per-step gauge: a baseline of 2 KAM steps, then a step's bar", !!seen && seen.metric === "kamFirst" && seen.baselineSteps === 2 && seen.baselineCount === 2 &&
      !!seen.band && seen.trained >= 1 && seen.shown.bars >= 1 && ["inside", "below", "above"].includes(seen.card) && seen.card === seen.shown.state &&
      Number(seen.value) === Number(seen.shown.value.toFixed(2)),
    seen ? `baseline ${seen.baseline.toFixed(3)} N·m/kg over ${seen.baselineCount} steps (${seen.skipped} skipped), band ${seen.band.lo.toFixed(3)}…${seen.band.hi.toFixed(3)}; ` +
      `step ${seen.shown.value.toFixed(3)} (${seen.shown.state}) drawn ${seen.barWidth.toFixed(1)} wide, card ${seen.card}; waited ${waited.toFixed(1)} s; "${seen.status}"`
      : `no bar within 45 s: baseline ${s.baselineCount} of ${s.baselineSteps} steps, ${s.skipped} skipped; "${s.status}"`);
}

/**
 * The demo's treadmill (48–68 s of its loop: walking in place on the two plates as split belts,
 * two cross-steps per 6.6 s), right after the per-step gauge (then at ~48 s of the loop): the
 * page receives stance parts and complete strides flagged notAttributable; the per-step bar draws
 * their steps as "shared belt" stubs (never a value; as many as the bar's logic counts), a
 * screenshot of it saved; the per-step gauge (first-peak KAM) counts them apart, shows one as
 * "SHARED BELT" with no value and no band state (the tone follows that state: silent), its
 * baseline unchanged; the cycle plot, switched to the knee adduction moment, names the cycles
 * whose kinetics it left out. Waits up to 40 s.
 */
async function treadmillChecks(page) {
  const w0 = Date.now();
  const startPhase = demoPhase((await state(page)).frame?.time ?? 0);
  const baselineBefore = (await page.evaluate(() => window.__myolive.gauge.step)).baseline;
  await page.evaluate(() => window.__myolive.selectCycle("KneeMoment_Y", 0));
  let gaugeSeen = null;
  const poll = () => page.evaluate(() => {
    const m = window.__myolive;
    const card = document.querySelector("#gauge");
    const bars = [...document.querySelectorAll("#step-bars .step-bar.shared-belt")];
    return {
      time: m.frame?.time ?? NaN, gait: m.gait, step: m.gauge.step, gaugeState: m.gauge.state,
      card: { step: card.dataset.step ?? "", band: card.dataset.band ?? "", word: document.querySelector("#step-gauge .gauge-word")?.textContent ?? "",
        value: document.querySelector("#step-gauge .gauge-value")?.textContent ?? "", barShown: document.querySelector("#step-gauge-bar")?.style.display !== "none" },
      status: document.querySelector("#step-gauge-status")?.textContent ?? "",
      bars: bars.map((b) => ({ label: b.getAttribute("aria-label"), title: b.title, height: b.style.height, classes: b.className, px: b.getBoundingClientRect().height })),
      notMeasuredPx: document.querySelector("#step-bars .step-bar.not-measured")?.getBoundingClientRect().height ?? null,
      summary: document.querySelector("#step-summary")?.textContent ?? "", title: document.querySelector("#cycle-title")?.textContent ?? "",
    };
  });
  const seen = await waitFor("strides on a shared belt in the demo's treadmill", async () => {
    const s = await poll();
    if (!gaugeSeen && s.card.step === "shared-belt") gaugeSeen = { ...s.card, gaugeState: s.gaugeState, time: s.time };
    const r = s.gait.received.sharedBelt;
    return r.stances >= 1 && r.strides >= 1 && s.gait.steps.sharedBelt >= 1 && s.bars.length >= 1 && gaugeSeen && s.gait.sharedBelt >= 1 ? s : null;
  }, 40000, 100).catch(() => null);
  const waited = (Date.now() - w0) / 1000;
  const s = seen ?? await poll();
  const ph = demoPhase(s.time);
  await page.locator("#gait-steps").screenshot({ path: join(outDir, "live-gait-steps-treadmill.png") });
  await page.locator("#gait-cycles").screenshot({ path: join(outDir, "live-gait-cycles-treadmill.png") });
  results.screenshots.push("live-gait-steps-treadmill.png", "live-gait-cycles-treadmill.png");
  results.figures.treadmill = { waitedSeconds: waited, from: startPhase, at: ph, received: s.gait.received.sharedBelt, steps: s.gait.steps,
    gauge: { sharedBelt: s.step.sharedBelt, skipped: s.step.skipped, shown: s.step.shown, seen: gaugeSeen }, cyclesSharedBelt: s.gait.sharedBelt };
  const r = s.gait.received.sharedBelt;
  check("treadmill: strides on a shared belt received (notAttributable)", !!seen && ph.motion === "treadmill" && r.stances >= 1 && r.strides >= 1,
    `${r.stances} stance parts and ${r.strides} complete strides flagged by ${ph.p.toFixed(1)} s of the loop (${ph.motion}; from ${startPhase.p.toFixed(1)} s, waited ${waited.toFixed(1)} s)`);
  const valueLike = s.bars.filter((b) => b.height || /(^|\s)(measured|not-measured)(\s|$)/.test(b.classes));
  check("treadmill: the per-step bar draws shared-belt steps distinctly", s.bars.length >= 1 && s.bars.length === s.gait.steps.sharedBelt && valueLike.length === 0 &&
      s.bars.every((b) => b.label === "shared belt" && /not attributable/.test(b.title)) && /on a shared belt/.test(s.summary) &&
      (s.notMeasuredPx === null || s.bars.every((b) => b.px > s.notMeasuredPx + 4)),
    `${s.bars.length} shared-belt stubs (${s.gait.steps.measured} measured bars, ${s.gait.steps.notMeasured} not measured), ${s.bars[0] ? `${s.bars[0].px.toFixed(0)} px tall vs ${s.notMeasuredPx ?? "no"} px not measured, "${s.bars[0].title}"` : "none"}; ` +
      `${valueLike.length} drawn as a value; "${s.summary}"`);
  const g = gaugeSeen;
  check("treadmill: the per-step gauge leaves shared-belt steps out (no value, no band state, no tone)",
    !!g && g.band === "unknown" && g.gaugeState === "unknown" && g.word === "SHARED BELT" && g.value === "—" && !g.barShown &&
      s.step.sharedBelt >= 1 && s.step.shown.sharedBelt >= 1 && s.step.shown.sharedBeltWithState === 0 && s.step.baselineCount === 2 &&
      s.step.baseline === baselineBefore && /on a shared belt/.test(s.status),
    `${g ? `shown at ${g.time.toFixed(2)} s: "${g.word}", value "${g.value}", card ${g.band}, gauge state ${g.gaugeState}` : "never shown"}; ` +
      `${s.step.sharedBelt} shared-belt steps counted (${s.step.shown.sharedBelt} shown, ${s.step.shown.sharedBeltWithState} with a band state), ${s.step.skipped} skipped, ` +
      `baseline ${Number(s.step.baseline).toFixed(3)} of ${s.step.baselineCount} steps (before ${Number(baselineBefore).toFixed(3)}); "${s.status}"`);
  check("treadmill: the cycle plot leaves a shared-belt stride's kinetics out", s.gait.id === "RKneeMoment_Y" && s.gait.kinetic && s.gait.sharedBelt >= 1 &&
      /on a shared belt: kinetics left out/.test(s.title) && s.gait.mean.points > 50,
    `${s.gait.id}: ${s.gait.cycles} cycles, ${s.gait.sharedBelt} of them on a shared belt; mean ${s.gait.mean.points} points; "${s.title}"`);
  await page.evaluate(() => window.__myolive.selectCycle("KneeAngles_X", 0));
}

/**
 * Subjects (the operator's live page on serve --demo --db): the new-subject form refuses a
 * height in cm, creates E2E1, shows the server's 409 for it again; choosing it says "to be
 * scaled" until the server stores the tracker's calibration (calibration_stored); choosing it
 * again uses the stored calibration.
 */
async function subjectChecks(lp) {
  const events = () => lp.evaluate(() => window.__myolive.events);
  const line = () => lp.locator("#subject-status").textContent();
  const fillForm = async (code, mass, height) => {
    await lp.fill("#subject-code", code);
    await lp.fill("#subject-mass", mass);
    await lp.fill("#subject-height", height);
    await lp.fill("#subject-notes", "e2e");
    await lp.click("#create-subject");
  };
  await lp.click("#new-subject summary");
  await fillForm("E2E1", "70", "175");
  const invalid = await lp.locator("#subject-height-error").textContent();
  await fillForm("E2E1", "70", "1.75");
  const created = await waitFor("the subject created", async () => {
    const m = await lp.locator("#subject-form-message").textContent();
    return /Created|Not created/.test(m) ? m : null;
  }, 5000);
  const selected = await lp.locator("#subject-select").inputValue();
  await fillForm("E2E1", "70", "1.75");
  const duplicate = await waitFor("the server's refusal", async () => {
    const m = await lp.locator("#subject-form-message").textContent();
    return /Not created/.test(m) ? m : null;
  }, 5000).catch(() => "no refusal shown");
  check("new subject: validated, created, the server's 409 shown", /in m \(1\.75, not 175\)/.test(invalid) && /Created E2E1/.test(created) &&
    selected === "E2E1" && /exists already.*409/.test(duplicate),
    `height 175: "${invalid}"; then "${created}", selected "${selected}"; again: "${duplicate}"`);

  const t0 = Date.now();
  let n0 = (await events()).length;
  await lp.click("#choose-subject");
  const chosen = await waitFor("subject_chosen", async () => (await events()).slice(n0).find((e) => e.kind === "subject_chosen" || e.kind === "command_failed"), 5000);
  // Every status line shown until the calibration is stored (the page's state with it).
  const seen = [];
  let stored = null;
  await waitFor("calibration_stored and 'stored just now'", async () => {
    const [t, st, ev] = await lp.evaluate(() => [document.querySelector("#subject-status").textContent,
      window.__myolive.subject.calibration, window.__myolive.events]);
    if (seen.at(-1)?.t !== t) seen.push({ t, st, at: Date.now() - t0 });
    stored ??= ev.slice(n0).find((e) => e.kind === "calibration_stored") ?? null;
    return stored && /stored just now/.test(t);
  }, 30000, 50).catch(() => null);
  const storedMs = Date.now() - t0;
  const scaling = seen.find((x) => /^Subject E2E1 · being scaled/.test(x.t));
  const storedLine = seen.at(-1)?.t ?? "";
  // "being scaled" may be too short to be seen: the scaling can finish within 0.3 s of the choice.
  check("choose a new subject: to be scaled, then calibration stored", chosen.message === "E2E1: to be scaled" && stored?.message === "E2E1" && /E2E1 · calibration stored just now/.test(storedLine),
    `${chosen.kind}: ${chosen.message}; ${stored ? `${stored.kind}: ${stored.message} after ${(storedMs / 1000).toFixed(1)} s` : "no calibration_stored"}; ` +
    `${scaling ? "" : "(no 'being scaled' line seen) "}status lines: ${seen.map((x) => `"${x.t}" (${x.st}, ${(x.at / 1000).toFixed(1)} s)`).join(" → ")}`);
  results.figures.subjectScaledAndStoredSeconds = storedMs / 1000;

  n0 = (await events()).length;
  await lp.click("#choose-subject");
  const again = await waitFor("subject_chosen (again)", async () => (await events()).slice(n0).find((e) => e.kind === "subject_chosen" || e.kind === "command_failed"), 5000);
  const againLine = await waitFor("'stored calibration'", async () => { const t = await line(); return /stored calibration/.test(t) ? t : null; }, 3000).catch(async () => line());
  const recalEnabled = await lp.locator("#recalibrate").isEnabled();
  check("choose it again: its stored calibration", again.message === "E2E1: stored calibration" && againLine === "Subject E2E1 · stored calibration" && recalEnabled,
    `${again.kind}: ${again.message}; status "${againLine}"; Recalibrate enabled: ${recalEnabled}`);
  await lp.screenshot({ path: join(outDir, "operator-subject.png") });
  results.screenshots.push("operator-subject.png");
}

/**
 * Review (serve --demo --db, after the operator recorded the ~3 s trial "e2e"): the reviewer
 * logs in at /review, sees no operator controls, opens the trial, plays it (the time advances
 * at the chosen speed, the view shows the skeleton), pauses, scrubs and downloads exports.
 */
async function reviewChecks(authBase) {
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1, acceptDownloads: true });
  const rp = await ctx.newPage();
  rp.on("pageerror", (e) => check("no page errors (review)", false, e.message));
  rp.on("response", (r) => { if (r.status() >= 400 && !r.url().endsWith("/api/v1/session")) log(`HTTP ${r.status()} ${r.url()}`); });
  await rp.goto(`${authBase}/review`);
  await rp.waitForSelector("#login-name", { timeout: 10000 });
  await rp.fill("#login-name", "rev");
  await rp.fill("#login-password", "rev-password-1");
  await rp.click("#login-submit");
  await rp.waitForSelector("#trial-list", { timeout: 10000 });
  const ops = await rp.evaluate(() => ({
    path: location.pathname,
    user: document.querySelector("#user")?.textContent ?? "",
    visibleOperatorControls: [...document.querySelectorAll('[data-role="operator"], #start-recording, #stop-recording, #reinitialize')]
      .filter((e) => e.getClientRects().length > 0).length,
  }));
  check("reviewer at /review: logged in, no operator controls", ops.path === "/review" && ops.user.includes("rev · reviewer") && ops.visibleOperatorControls === 0,
    `path ${ops.path}, header "${ops.user}", visible operator controls: ${ops.visibleOperatorControls}`);

  // The list: the operator's trial, then open it.
  const item = rp.locator("button.trial", { hasText: "e2e" }).first();
  await item.waitFor({ timeout: 10000 });
  const listed = await rp.locator("button.trial").count();
  const t0 = Date.now();
  await item.click();
  const opened = await waitFor("the trial's first frames", async () => {
    const s = await rp.evaluate(() => ({ r: window.__myolive.review, f: window.__myolive.frame }));
    return s.r && !s.r.loading && s.f && s.f.bodies > 0 ? s : null;
  }, 15000);
  const openMs = Date.now() - t0;
  const dur = opened.r.end - opened.r.start;
  check("trial listed and opened", listed >= 1 && dur > REVIEW_TRIAL_MS / 1000 - 1 && dur < REVIEW_TRIAL_MS / 1000 + 3 && opened.f.bodies > 0,
    `${listed} trial(s) listed; "e2e" #${opened.r.trialId}: ${dur.toFixed(2)} s, ${opened.r.chunks} chunks, first frame ${opened.f.number} ` +
    `with ${opened.f.bodies} bodies, ${opened.f.musclePoints} muscle points, drawn in ${openMs} ms`);

  // Play at 1×: the position advances with the wall clock; measure the render rate meanwhile.
  await rp.evaluate(() => { window.__myolive.setPreset("front"); window.__myolive.resetStats(); });
  const p0 = await rp.evaluate(() => ({ t: window.__myolive.review.time, n: window.__myolive.render.renders, w: performance.now(), f: window.__myolive.frame.number }));
  await rp.click("#play");
  await rp.waitForTimeout(1500);
  const p1 = await rp.evaluate(() => ({ t: window.__myolive.review.time, n: window.__myolive.render.renders, w: performance.now(),
    f: window.__myolive.frame.number, playing: window.__myolive.review.playing, text: document.querySelector("#time").textContent,
    button: document.querySelector("#play").textContent, plot: window.__myolive.plot, render: window.__myolive.render }));
  const advanced = p1.t - p0.t, wall = (p1.w - p0.w) / 1000;
  const playFps = (p1.n - p0.n) / wall;
  results.figures.reviewRenderFps = playFps;
  check("play advances the time (1×)", p1.playing && advanced > 0.6 * wall && advanced < 1.2 * wall && p1.f > p0.f && /Pause/.test(p1.button) && p1.plot.points > 50,
    `${advanced.toFixed(2)} s of trial in ${wall.toFixed(2)} s wall; frame ${p0.f} → ${p1.f}; shows "${p1.text}"; plot ${p1.plot.points} points`);
  target(`review render ≥ ${MIN_RENDER_FPS} fps while playing (software GL)`, playFps >= MIN_RENDER_FPS,
    `${playFps.toFixed(1)} fps, render() ${p1.render.renderMs.toFixed(2)} ms CPU`);
  // A screenshot of the playing trial, pixel-checked for the skeleton where the body is.
  const box = await rp.evaluate(() => window.__myolive.bodyScreenBox());
  await rp.evaluate((sel) => document.querySelectorAll(sel).forEach((e) => { e.style.visibility = "hidden"; }), OVERLAYS);
  const shot = await rp.locator("#view3d").screenshot();
  await rp.evaluate((sel) => document.querySelectorAll(sel).forEach((e) => { e.style.visibility = ""; }), OVERLAYS);
  writeFileSync(join(outDir, "review-3d.png"), shot);
  results.screenshots.push("review-3d.png");
  const palette = await rp.evaluate(() => window.__myolive.palette);
  const px = await analyse(rp, shot, box, palette);
  const skel = px.inBox.bone + px.inBox.joint;
  results.figures.reviewPixels = px;
  check("review: skeleton colours where the body is", px.nonBackground > 0.02 * px.total && !!box && skel > 300 && skel > 0.03 * px.inBox.area,
    `${((100 * px.nonBackground) / px.total).toFixed(1)} % drawn; ${skel} skeleton pixels in the body's ${px.inBox.area} px box; ${px.inBox.muscle} muscle-coloured`);

  // Pause (unless the trial already ended): the position stays.
  if ((await rp.evaluate(() => window.__myolive.review)).playing) await rp.click("#play");
  const q0 = await rp.evaluate(() => window.__myolive.review);
  await rp.waitForTimeout(300);
  const q1 = await rp.evaluate(() => ({ ...window.__myolive.review, button: document.querySelector("#play").textContent }));
  check("pause holds the position", !q1.playing && q1.time === q0.time && /Play/.test(q1.button),
    `paused at ${(q1.time - q1.start).toFixed(2)} s, after 300 ms at ${(q1.time - q1.start).toFixed(2)} s, button "${q1.button}"`);

  // The plot shows the clinical variables (its default: right knee flexion) from the recorded frames.
  const rc = await rp.evaluate(() => ({ clinical: window.__myolive.clinical, plot: window.__myolive.plot,
    range: window.__myolive.range("clin:RKneeAngles_X", 5), options: [...document.querySelectorAll("#plot-var option")].map((o) => o.textContent) }));
  check("review: clinical variables plotted", rc.clinical.length > 0 && rc.plot.channel === "clin:RKneeAngles_X" && rc.plot.points > 50 && !!rc.range &&
      rc.options.some((t) => /^Right knee flexion \(deg, flexion \+\)/.test(t)),
    `${rc.clinical.length} clinical variables; plot ${rc.plot.channel}, ${rc.plot.points} points, last ${Number(rc.plot.lastValue).toFixed(1)}; ` +
    `range ${rc.range ? `${rc.range.min.toFixed(1)}…${rc.range.max.toFixed(1)}` : "none"}`);

  // Scrub to 1.0 s with the slider: the position and the drawn frame follow.
  await rp.evaluate(() => { const el = document.querySelector("#scrub"); el.value = "1.00"; el.dispatchEvent(new Event("input", { bubbles: true })); });
  const sc = await waitFor("the scrubbed frame", async () => {
    const s = await rp.evaluate(() => ({ r: window.__myolive.review, f: window.__myolive.frame, text: document.querySelector("#time").textContent }));
    return !s.r.loading && Math.abs(s.f.time - (s.r.start + 1)) < 0.02 ? s : null;
  }, 5000).catch(() => null);
  check("scrub moves to the chosen time", !!sc && Math.abs(sc.r.time - sc.r.start - 1) < 1e-6,
    sc ? `at ${(sc.r.time - sc.r.start).toFixed(2)} s, frame ${sc.f.number} at ${sc.f.time.toFixed(2)} s, shows "${sc.text}"` : "frame did not follow");

  // Speed 2× from there for 0.5 s (1 s of trial; ≥ 1.3 s remain), then pause.
  await rp.selectOption("#speed", "2");
  await rp.click("#play");
  const s0 = await rp.evaluate(() => ({ t: window.__myolive.review.time, w: performance.now() }));
  await rp.waitForTimeout(500);
  const s1 = await rp.evaluate(() => ({ t: window.__myolive.review.time, w: performance.now(), r: window.__myolive.review }));
  if (s1.r.playing) await rp.click("#play");
  const ratio = (s1.t - s0.t) / ((s1.w - s0.w) / 1000);
  check("speed 2×", s1.r.speed === 2 && ratio > 1.5 && ratio < 2.3,
    `${ratio.toFixed(2)} s of trial per s of wall time at 2× (from ${(s0.t - s1.r.start).toFixed(2)} to ${(s1.t - s1.r.start).toFixed(2)} s)`);
  await rp.screenshot({ path: join(outDir, "review-page.png") });
  results.screenshots.push("review-page.png");
  const fetched = (await rp.evaluate(() => window.__myolive.review)).fetch;
  results.figures.reviewFetch = fetched;
  log(`frames fetched: ${fetched.requests} requests, ${fetched.frames} frames, ${(fetched.bytes / 1024).toFixed(0)} KiB, ` +
    `${(fetched.ms / Math.max(1, fetched.requests)).toFixed(0)} ms per request from sending to decoded (decoding ${(fetched.decodeMs / Math.max(1, fetched.requests)).toFixed(0)} ms), last ${fetched.lastFrames} frames ${(fetched.lastBytes / 1024).toFixed(0)} KiB in ${fetched.lastMs.toFixed(0)} ms`);

  await reviewGaitChecks(rp);

  // Exports: downloads with the formats' headers.
  const download = async (what, format, perKg) => {
    if (perKg !== undefined) await rp.setChecked("#export-per-kg", perKg);
    const [dl] = await Promise.all([rp.waitForEvent("download", { timeout: 10000 }), rp.click(`a.export[data-what="${what}"][data-format="${format}"]`)]);
    const path = join(outDir, `review-export-${dl.suggestedFilename()}`);
    await dl.saveAs(path);
    return { name: dl.suggestedFilename(), text: readFileSync(path, "utf8") };
  };
  const sto = await download("torques", "sto", true);
  const trc = await download("markers", "trc");
  const clin = await download("clinical", "csv");
  const clinHeader = clin.text.split("\n").find((l) => /RKneeAngles_X/.test(l)) ?? clin.text.split("\n")[0];
  const clinRows = clin.text.split("\n").filter((l) => /^\s*-?\d/.test(l)).length;
  check("export: clinical variables as CSV", /\.csv$/.test(clin.name) && /(^|[,;\t])RKneeAngles_X([,;\t]|$)/.test(clinHeader) && clinRows > 50,
    `${clin.name}: ${clin.text.length} bytes, ${clinRows} rows, header "${clinHeader.slice(0, 80)}…"`);
  const stoLines = sto.text.split("\n");
  check("export: joint moments per kg as STO", /\.sto$/.test(sto.name) && stoLines.some((l) => l.trim() === "endheader") && sto.text.length > 1000,
    `${sto.name}: ${sto.text.length} bytes, first line "${stoLines[0]}", endheader at line ${stoLines.findIndex((l) => l.trim() === "endheader") + 1}`);
  check("export: markers as TRC", /\.trc$/.test(trc.name) && trc.text.startsWith("PathFileType"),
    `${trc.name}: ${trc.text.length} bytes, starts "${trc.text.split("\n")[0].slice(0, 40)}"`);
  // The gait tables: the steps (one row per complete stride, after the "# " provenance lines).
  const steps = await download("steps", "csv");
  const stepLines = steps.text.split("\n").filter((l) => l && !l.startsWith("#"));
  const shownRows = (await rp.evaluate(() => window.__myolive.gait)).strides;
  check("export: gait steps as CSV", steps.name.endsWith("-steps.csv") && stepLines[0]?.startsWith("side,strike,foot_off") && stepLines.length - 1 === shownRows,
    `${steps.name}: ${steps.text.length} bytes, header "${(stepLines[0] ?? "").slice(0, 60)}…", ${stepLines.length - 1} strides (the table: ${shownRows})`);
  // Read back by the page's parser (data/gait-steps.ts): the same strides as the table, its not_attributable flags too.
  const back = await rp.evaluate((text) => {
    const parsed = window.__myolive.parseStepsCsv(text);
    const rows = window.__myolive.gait.rows;
    const unmatched = parsed.filter((p) => !rows.some((r) => r.side === p.side && Math.abs(r.strike - p.strike) < 1e-3 && r.notAttributable === p.notAttributable));
    return { n: parsed.length, rows: rows.length, unmatched: unmatched.length, shared: parsed.filter((p) => p.notAttributable).length };
  }, steps.text).catch((e) => ({ error: String(e) }));
  const hasColumn = (stepLines[0] ?? "").split(",").includes("not_attributable");
  check("export: the steps CSV read back (not_attributable column) agrees with the table", !back.error && hasColumn && back.n === back.rows && back.unmatched === 0,
    back.error ?? `${back.n} strides parsed (the table: ${back.rows}), ${back.unmatched} unlike the table's rows, ${back.shared} on a shared belt; not_attributable column: ${hasColumn}`);
  const cycles = await download("cycles", "csv");
  const cycleLines = cycles.text.split("\n").filter((l) => l && !l.startsWith("#"));
  check("export: gait cycles as CSV", cycles.name.endsWith("-cycles.csv") && /^side,stride,percent,.*KneeAngles_X/.test(cycleLines[0] ?? ""),
    `${cycles.name}: ${cycles.text.length} bytes, ${cycleLines.length - 1} rows (${(cycleLines.length - 1) / 101} cycles), header "${(cycleLines[0] ?? "").slice(0, 50)}…"`);
  await ctx.close();
}

/**
 * The review's gait (the trial recorded while the demo walks): the whole trial read, a steps
 * table with ≥ 1 row whose row click seeks to its strike, the cycle plot's mean drawn (its canvas
 * pixel-checked for the side's colour), the per-step bar's bars.
 */
async function reviewGaitChecks(rp) {
  const w0 = Date.now();
  const g0 = await waitFor("the trial's gait cycles read", async () => {
    const g = await rp.evaluate(() => window.__myolive.gait);
    return g.state === "done" || g.state === "failed" ? g : null;
  }, 15000, 100).catch(() => null);
  const readMs = Date.now() - w0;
  // The side with cycles (right unless the trial has none of it).
  const side = g0 && g0.kept[0] === 0 && g0.kept[1] > 0 ? 1 : 0;
  if (side === 1) await rp.evaluate(() => window.__myolive.selectCycle("KneeAngles_X", 1));
  const g = await waitFor("the cycle plot drawn", async () => {
    const x = await rp.evaluate(() => window.__myolive.gait);
    return x.mean.points > 50 ? x : null;
  }, 3000, 100).catch(() => rp.evaluate(() => window.__myolive.gait));
  const dom = await rp.evaluate(() => ({
    rows: document.querySelectorAll("#steps-table tbody tr.stride-row").length,
    foot: [...document.querySelectorAll("#steps-table tfoot tr")].map((r) => r.textContent),
    title: document.querySelector("#cycle-title")?.textContent ?? "", status: document.querySelector("#gait-status")?.textContent ?? "",
    bars: document.querySelectorAll("#step-bars .step-bar").length,
  }));
  await rp.locator("#gait-table").screenshot({ path: join(outDir, "review-gait-steps.png") });
  await rp.locator("#gait-steps").screenshot({ path: join(outDir, "review-gait-bar.png") });
  results.screenshots.push("review-gait-steps.png", "review-gait-bar.png");
  const shot = await rp.locator("#cycle-plot canvas").first().screenshot();
  writeFileSync(join(outDir, "review-gait-cycles.png"), shot);
  results.screenshots.push("review-gait-cycles.png");
  const cardBg = await rp.evaluate(() => {
    const m = /(\d+), (\d+), (\d+)/.exec(getComputedStyle(document.querySelector("#gait-cycles")).backgroundColor);
    return m ? `#${m.slice(1).map((x) => Number(x).toString(16).padStart(2, "0")).join("")}` : "#1b2027";
  });
  const px = await plotPixels(rp, shot, cardBg, g.colours.sides[g.side]);
  results.figures.reviewGait = { readMs: g.readMs, frames: g.frames, strides: g.strides, kept: g.kept, side: g.side, rejected: g.rejected, mean: g.mean, steps: g.steps, pixels: px };
  check("review: the trial's steps table", g.state === "done" && g.strides >= 1 && dom.rows === g.strides && dom.foot.length === 2,
    `${g.strides} strides; the trial's ${g.frames} frames read in ${Number(g.readMs).toFixed(0)} ms (waited ${readMs} ms more): "${dom.status}"; ${dom.rows} rows; per side: ${dom.foot.map((t) => `"${t.slice(0, 60)}"`).join(", ")}`);
  check("review: the trial's cycle plot drawn", g.mean.points > 50 && px.curve > 100,
    `${g.side ? "left" : "right"} ${g.cycles} cycles (kept right ${g.kept[0]}, left ${g.kept[1]}; ${g.rejected} left out), mean ${g.mean.points} points; ` +
    `canvas ${px.width}×${px.height}: ${px.curve} px of the mean's colour; "${dom.title}"`);
  check("review: the per-step bar", g.steps.bars >= 1 && dom.bars === g.steps.bars, `${g.steps.bars} steps (${g.steps.measured} measured)`);
  // A row's click seeks to its stride's strike (the first row inside the trial).
  const span = await rp.evaluate(() => window.__myolive.review);
  const row = Math.max(0, g.rows.findIndex((r) => r.strike > span.start && r.strike < span.end && Math.abs(r.strike - span.time) > 0.1));
  if (g.rows.length) {
    const r = g.rows[row];
    await rp.locator(`#steps-table tr[data-row="${row}"]`).click();
    const at = await rp.evaluate(() => window.__myolive.review);
    const want = Math.min(at.end, Math.max(at.start, r.strike));
    check("review: a steps-table row seeks to its strike", Math.abs(at.time - want) < 1e-6,
      `row ${row}: ${r.side ? "left" : "right"} strike at ${(r.strike - at.start).toFixed(2)} s → position ${(at.time - at.start).toFixed(2)} s`);
  }
}

/**
 * A review server (`serve --review --config` with {"database": the lab server's SQLite file}):
 * the reviewer logs in at `/`, lands on /review (the header names the review server, no Live
 * link), finds the trial the operator recorded, plays it (a screenshot pixel-checked for the
 * skeleton), and the page never tried the live stream (no WebSocket, no live error). Stopped
 * at the end.
 */
async function reviewServerChecks(dir, db) {
  const config = join(dir, "review-server.json");
  writeFileSync(config, JSON.stringify({ database: db }));
  const srv = await spawnServer(["serve", "--review", "--config", config, "--port", "0", "--web-root", join(web, "dist")]);
  const rsBase = `http://127.0.0.1:${srv.port}`;
  log(`review server on ${rsBase} (${db})`);
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1 });
  const rp = await ctx.newPage();
  const sockets = [];
  const liveRequests = [];
  rp.on("websocket", (ws) => sockets.push(ws.url()));
  rp.on("request", (r) => { if (/\/ws\/live/.test(r.url())) liveRequests.push(r.url()); });
  rp.on("pageerror", (e) => check("no page errors (review server)", false, e.message));
  rp.on("response", (r) => { if (r.status() >= 400 && !r.url().endsWith("/api/v1/session")) log(`HTTP ${r.status()} ${r.url()} (review server)`); });
  await rp.goto(`${rsBase}/`);
  await rp.waitForSelector("#login-name", { timeout: 10000 });
  await rp.fill("#login-name", "rev");
  await rp.fill("#login-password", "rev-password-1");
  await rp.click("#login-submit");
  await rp.waitForSelector("#trial-list", { timeout: 15000 });
  const landed = await rp.evaluate(async () => ({
    path: location.pathname,
    badge: document.querySelector("#review-server")?.textContent ?? "",
    nav: [...document.querySelectorAll(".topbar nav a")].map((a) => a.textContent),
    user: document.querySelector("#user")?.textContent ?? "",
    liveParts: ["#connection", "#controls", "#reinitialize", "#server-status"].filter((sel) => document.querySelector(sel)),
    status: await (await fetch("/api/v1/status", { cache: "no-store" })).json(),
  }));
  check("review server: / lands on /review, named in the header, no Live link", landed.path === "/review" && /^Review server/.test(landed.badge) &&
      !landed.nav.includes("Live") && landed.nav.includes("Review") && landed.user.includes("rev · reviewer") && landed.liveParts.length === 0 &&
      landed.status.review === true,
    `path ${landed.path}; badge "${landed.badge}"; nav ${landed.nav.join(", ")}; header "${landed.user}"; live parts ${landed.liveParts.join(", ") || "none"}; ` +
    `status review ${landed.status.review}, source "${landed.status.source}"`);

  // The trial the operator recorded on the lab server, listed here and played.
  const item = rp.locator("button.trial", { hasText: "e2e" }).first();
  const listed = await item.waitFor({ timeout: 10000 }).then(() => true, () => false);
  const count = await rp.locator("button.trial").count();
  let opened = null;
  if (listed) {
    await item.click();
    opened = await waitFor("the trial's first frames (review server)", async () => {
      const s = await rp.evaluate(() => ({ r: window.__myolive.review, f: window.__myolive.frame }));
      return s.r && !s.r.loading && s.f && s.f.bodies > 0 ? s : null;
    }, 15000).catch(() => null);
  }
  check("review server: the recorded trial listed and opened", listed && !!opened,
    opened ? `${count} trial(s) listed; "e2e" #${opened.r.trialId}: ${(opened.r.end - opened.r.start).toFixed(2)} s, first frame ${opened.f.number} with ${opened.f.bodies} bodies`
      : `${count} trial(s) listed, "e2e" ${listed ? "listed but not opened" : "not listed"}`);
  if (opened) {
    await rp.evaluate(() => window.__myolive.setPreset("front"));
    const t0 = await rp.evaluate(() => window.__myolive.review.time);
    await rp.click("#play");
    await rp.waitForTimeout(1000);
    const playing = await rp.evaluate(() => ({ ...window.__myolive.review, f: window.__myolive.frame }));
    const box = await rp.evaluate(() => window.__myolive.bodyScreenBox());
    await rp.evaluate((sel) => document.querySelectorAll(sel).forEach((e) => { e.style.visibility = "hidden"; }), OVERLAYS);
    const shot = await rp.locator("#view3d").screenshot();
    await rp.evaluate((sel) => document.querySelectorAll(sel).forEach((e) => { e.style.visibility = ""; }), OVERLAYS);
    writeFileSync(join(outDir, "review-server-3d.png"), shot);
    await rp.screenshot({ path: join(outDir, "review-server-page.png") });
    results.screenshots.push("review-server-3d.png", "review-server-page.png");
    const px = await analyse(rp, shot, box, await rp.evaluate(() => window.__myolive.palette));
    const skel = px.inBox.bone + px.inBox.joint;
    results.figures.reviewServerPixels = px;
    check("review server: playing the trial draws the skeleton", playing.time > t0 && px.nonBackground > 0.02 * px.total && !!box && skel > 300 && skel > 0.03 * px.inBox.area,
      `${(playing.time - t0).toFixed(2)} s played, frame ${playing.f.number}; ${((100 * px.nonBackground) / px.total).toFixed(1)} % drawn; ` +
      `${skel} skeleton pixels in the body's ${px.inBox.area} px box`);
  }
  const shown = await rp.evaluate(() => ({
    problems: document.querySelector("#problems")?.textContent ?? "",
    overlay: document.querySelector(".view-info")?.textContent ?? "",
  }));
  const liveError = /connect|disconnected|\/ws\/live|closed/i.test(`${shown.problems} ${shown.overlay}`);
  check("review server: no live stream tried, no live error", sockets.length === 0 && liveRequests.length === 0 && !liveError,
    `WebSockets opened: ${sockets.length ? sockets.join(", ") : "none"}; /ws/live requests: ${liveRequests.length}; ` +
    `problems "${shown.problems}"; view "${shown.overlay}"`);
  await ctx.close();

  // Stopped like the others (SIGINT), here already: the lab server goes on.
  const code = await new Promise((res) => {
    if (srv.process.exitCode !== null || srv.process.signalCode !== null) return res(srv.process.exitCode ?? srv.process.signalCode);
    const timer = setTimeout(() => res("still running after 10 s"), 10000);
    srv.process.once("exit", (c, sig) => { clearTimeout(timer); res(sig ?? c); });
    srv.process.kill("SIGINT");
  });
  log(`review server stopped (${code})`);
}

async function main() {
  mkdirSync(outDir, { recursive: true });
  if (!existsSync(browserPath)) fail(`no Chromium at ${browserPath} (Debian package chromium; deploy/setup.sh --tests)`);
  let base = process.env.MYOLIVE_E2E_URL;
  if (!base) {
    await findBinary();
    if (!existsSync(join(web, "dist", "index.html"))) fail("no web/dist/index.html: run bash deploy/web.sh first");
    base = `http://127.0.0.1:${await startServer()}`;
  }
  log(`server on ${base}`);

  browser = await chromium.launch({ executablePath: browserPath, headless: true, args: CHROMIUM_ARGS });
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1 });
  if (ONLY !== "review") await liveChecks(context, base);

  // Login and roles against a server with users (serve --demo --db): the page asks for a login;
  // a reviewer gets the live view without operator controls, an operator with them.
  const tmp = mkdtempSync(join(tmpdir(), "myolive-e2e-"));
  try {
    const labDb = makeUsers(tmp);
    const authBase = `http://127.0.0.1:${await startServer(["--db", labDb])}`;
    const loginAs = async (name, password) => {
      const ctx = await browser.newContext({ viewport: { width: 1024, height: 768 } });
      const lp = await ctx.newPage();
      await lp.goto(`${authBase}/`);
      await lp.waitForSelector("#login-name", { timeout: 10000 });
      await lp.fill("#login-name", name);
      await lp.fill("#login-password", password);
      await lp.click("#login-submit");
      return { ctx, lp };
    };
    const bad = await loginAs("rev", "not-the-password");
    await bad.lp.waitForFunction(() => /Wrong/.test(document.querySelector("#login-message")?.textContent ?? ""), null, { timeout: 15000 });
    check("login refuses a wrong password", true, await bad.lp.locator("#login-message").textContent());
    await bad.ctx.close();
    // The operator first (records a trial, creates and chooses a subject), then the reviewer
    // (sees the subject's state, no controls).
    for (const [name, role, controls] of [["op", "operator", true], ["rev", "reviewer", false]]) {
      const { ctx, lp } = await loginAs(name, `${name}-password-1`);
      await waitFor(`the ${role}'s live view`, async () => {
        // (the page reloads after the login: an evaluate during the navigation is retried)
        const s = await lp.evaluate(() => window.__myolive && window.__myolive.connection).catch(() => null);
        return s && s.state === "open" && s.frames > 10;
      }, 20000);
      const who = await lp.locator("#user").textContent();
      const visible = await lp.locator("#reinitialize").isVisible();
      if (role === "reviewer") {
        await lp.screenshot({ path: join(outDir, "reviewer.png") });
        results.screenshots.push("reviewer.png");
      }
      check(`${role} logged in: ${controls ? "with" : "without"} operator controls`, who.includes(`${name} · ${role}`) && visible === controls,
        `header "${who}", Reinitialize visible: ${visible}`);
      if (role === "operator") {
        // Recording through the WebSocket: events and the server status say so.
        const n0 = (await lp.evaluate(() => window.__myolive.events)).length;
        await lp.fill("#trial-name", "e2e");
        await lp.click("#start-recording");
        const started = await waitFor("recording_started", async () =>
          (await lp.evaluate(() => window.__myolive.events)).slice(n0).find((e) => e.kind === "recording_started" || e.kind === "command_failed") ?? null, 5000);
        // GET /api/v1/status (polled each second) says recording; the header shows REC.
        const badge = await waitFor("the REC badge", () => lp.locator("#recording").isVisible(), 4000).catch(() => false);
        // A ~8 s trial for the review below, while the demo walks (its first 28 s after the
        // server started: this is some 5 s in), so that it has strides and gait cycles.
        await lp.waitForTimeout(REVIEW_TRIAL_MS);
        await lp.click("#stop-recording");
        const stopped = await waitFor("recording_stopped", async () =>
          (await lp.evaluate(() => window.__myolive.events)).slice(n0).find((e) => e.kind === "recording_stopped" || (e.kind === "command_failed" && e !== started)) ?? null, 5000);
        check("operator records a trial", started.kind === "recording_started" && badge && stopped.kind === "recording_stopped",
          `${started.kind}: ${started.message}; REC badge shown: ${badge}; ${stopped.kind}: ${stopped.message}`);
        await subjectChecks(lp);
      }
      if (role === "reviewer") {
        const seen = await lp.evaluate(() => ({
          controls: ["#subject-select", "#choose-subject", "#recalibrate", "#new-subject", "#subject-code"]
            .filter((sel) => document.querySelector(sel)?.getClientRects().length > 0),
          line: document.querySelector("#subject-status")?.textContent ?? "",
        }));
        const line = await waitFor("the subject in the reviewer's status", async () => {
          const t = await lp.locator("#subject-status").textContent();
          return /E2E1/.test(t) ? t : null;
        }, 3000).catch(() => seen.line);
        check("reviewer: no subject controls, the subject in the status", seen.controls.length === 0 && /E2E1 · stored calibration/.test(line),
          `visible subject controls: ${seen.controls.length ? seen.controls.join(", ") : "none"}; status "${line}"`);
      }
      if (role === "reviewer") {
        await lp.click("#logout");
        await lp.waitForSelector("#login-name", { timeout: 10000 });
        check("logout returns to the login form", true, "login form shown");
      }
      await ctx.close();
    }
    await reviewChecks(authBase);
    // A review server on the same SQLite file (shared safely: WAL), the lab server still running.
    await reviewServerChecks(tmp, labDb);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }

  if (ONLY === "review") return;
  // Last, as the pipeline may need a while to track again afterwards.
  const opage = await openPage(context, `${base}/`);
  // Operator control: Reinitialize goes over the WebSocket; the server confirms with an event
  // and starts a new tracker.
  const before = (await state(opage)).frame;
  const nEvents = (await opage.evaluate(() => window.__myolive.events)).length;
  await opage.click("#reinitialize");
  const note = await opage.locator("#controls-note").textContent();
  const ev = await waitFor("the server's \"reinitialized\" event", async () => {
    const e = await opage.evaluate(() => window.__myolive.events);
    return e.slice(nEvents).find((x) => x.kind === "reinitialized") ?? null;
  }, 5000).catch(() => null);
  await opage.waitForTimeout(300);
  const after = (await state(opage)).frame;
  check("Reinitialize sent and acted on", /sent|reinitialized/.test(note) && !!ev,
    `note "${note}"; event ${ev ? `${ev.kind}: ${ev.message}` : "none"}; ` +
    `a non-tracking frame since: ${after.lastNotTracking > before.number ? after.lastNotTracking : "none (relabelled at once)"}`);
  await opage.close();
}

try {
  await main();
} catch (e) {
  process.exitCode = 1;
  console.error(`e2e: ${e instanceof E2eFailure ? e.message : e instanceof Error ? e.stack : e}`);
} finally {
  if (browser) await browser.close().catch(() => {});
  for (const p of servers) if (p.exitCode === null && p.signalCode === null) p.kill("SIGINT");
  results.seconds = (Date.now() - t0) / 1000;
  results.ok = process.exitCode !== 1;
  try {
    mkdirSync(outDir, { recursive: true });
    writeFileSync(join(outDir, "results.json"), JSON.stringify(results, null, 2));
  } catch { /* the report is best effort */ }
  const checks = results.checks.filter((c) => !c.target);
  const targets = results.checks.filter((c) => c.target);
  const failed = checks.filter((c) => !c.ok).length;
  log(`${checks.length - failed}/${checks.length} checks passed, ${targets.filter((c) => c.ok).length}/${targets.length} timing targets met, ` +
    `in ${results.seconds.toFixed(1)} s; artefacts in ${outDir}`);
}
