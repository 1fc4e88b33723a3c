// Browser test of replays written by mcpc-sim --html (docs/viewer.md), in Debian's chromium
// headless driven by puppeteer-core:
//   node test/browser/replay.test.mjs --replay NAME=DIR [--replay ...] [--playback NAME]
//        [--screenshots DIR] [--report FILE]
// For each replay: every body's pose drawn by three.js at the check frames equals mcpc's forward
// kinematics of the logged joints (written by the C++ side into replay.js) within 1e-6 m; the
// plots have one point per frame; the contact polygons shown as held are the limbs the log says.
// --playback plays that replay at 1x to its end and reports the frame time; --screenshots saves
// NAME.png of each replay (at the check frame nearest to 45 % of the run).
// Exits 77 (ctest: skipped) with the reason when puppeteer-core or chromium cannot be had.
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, mkdirSync, writeFileSync } from 'node:fs';
import { join, resolve } from 'node:path';

const args = process.argv.slice(2);
const replays = [];
let playback = null;
let screenshots = null;
let report = null;
for (let k = 0; k < args.length; ++k) {
  const a = args[k];
  const value = () => {
    if (k + 1 >= args.length) throw new Error(`${a} needs a value`);
    return args[++k];
  };
  if (a === '--replay') {
    const [name, dir] = value().split('=');
    replays.push({ name, dir: resolve(dir) });
  } else if (a === '--playback') playback = value();
  else if (a === '--screenshots') screenshots = resolve(value());
  else if (a === '--report') report = resolve(value());
  else throw new Error(`unknown argument ${a}`);
}
if (replays.length === 0) throw new Error('no --replay NAME=DIR given');

function skip(reason) {
  console.log(`mcpc-viewer browser test skipped: ${reason}`);
  process.exit(77);
}

let puppeteer;
try {
  puppeteer = (await import('puppeteer-core')).default;
} catch (e) {
  skip(`puppeteer-core is not installed (run npm ci in viewer/): ${e.message}`);
}
const executablePath = process.env.MCPC_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(executablePath)) skip(`no chromium at ${executablePath} (apt-get install chromium)`);
let browser;
try {
  browser = await puppeteer.launch({
    executablePath,
    headless: true,
    // Software WebGL (SwiftShader): the machines have no GPU. Without vsync and the frame rate
    // limit, headless chromium draws as often as it can: the playback's frame rate is then what
    // the page costs (with them it waits for a vsync it fakes, 6 fps here where it drew 21).
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--window-size=1400,1000',
      '--disable-gpu-vsync', '--disable-frame-rate-limit'],
    timeout: 60000,
  });
} catch (e) {
  skip(`chromium did not start: ${e.message}`);
}
after(() => browser.close());

const results = { replays: {} };
const TOLERANCE = 1e-6; // [m] and for the rotation matrices' entries: 9-digit logs, double FK

async function open(dir, query = '') {
  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1000 });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(`file://${join(dir, 'index.html')}${query}`);
  await page.waitForFunction(() => window.mcpcViewer !== undefined, { timeout: 30000 });
  return { page, errors };
}

for (const r of replays) {
  test(`${r.name}: the page draws the robot where mcpc's kinematics puts it`, async () => {
    const { page, errors } = await open(r.dir);
    const info = await page.evaluate(() => ({ ready: mcpcViewer.ready, error: mcpcViewer.error, frames: mcpcViewer.frames, checks: mcpcViewer.checks(), renderer: mcpcViewer.ready ? mcpcViewer.renderer() : '' }));
    assert.equal(info.ready, true, `viewer not ready: ${info.error}`);
    assert.ok(info.checks.length >= 2, 'replay.js has check poses');
    let worstP = 0;
    let worstR = 0;
    for (const c of info.checks) {
      const drawn = await page.evaluate((t) => { mcpcViewer.seek(t); return mcpcViewer.drawnPoses(); }, c.t);
      assert.equal(drawn.length, c.bodies.length, 'one drawn group per body');
      c.bodies.forEach((b, k) => {
        for (let i = 0; i < 3; ++i) worstP = Math.max(worstP, Math.abs(drawn[k].p[i] - b.p[i]));
        for (let i = 0; i < 9; ++i) worstR = Math.max(worstR, Math.abs(drawn[k].R[i] - b.R[i]));
        assert.ok(drawn[k].p.every((x, i) => Math.abs(x - b.p[i]) <= TOLERANCE), `t = ${c.t}: body ${k} at ${drawn[k].p}, kinematics ${b.p}`);
        assert.ok(drawn[k].R.every((x, i) => Math.abs(x - b.R[i]) <= TOLERANCE), `t = ${c.t}: body ${k} rotation`);
      });
    }
    // Seeking between frames and past the ends lands on the clamped time.
    const seeks = await page.evaluate(() => [mcpcViewer.start - 5, (mcpcViewer.start + mcpcViewer.end) / 2 + 0.007, mcpcViewer.end + 5].map((t) => mcpcViewer.seek(t)));
    const se = await page.evaluate(() => [mcpcViewer.start, mcpcViewer.end]);
    assert.equal(seeks[0], se[0]);
    assert.ok(Math.abs(seeks[1] - ((se[0] + se[1]) / 2 + 0.007)) < 1e-12);
    assert.equal(seeks[2], se[1]);
    results.replays[r.name] = { frames: info.frames, checks: info.checks.length, bodies: info.checks[0].bodies.length, worst_position_error_m: worstP, worst_rotation_error: worstR, renderer: info.renderer };
    console.log(`# ${r.name}: ${info.checks.length} check frames x ${info.checks[0].bodies.length} bodies, largest error ${worstP.toExponential(2)} m, ${worstR.toExponential(2)} (rotation); ${info.renderer}`);
    assert.deepEqual(errors, [], 'no page errors');
    await page.close();
  });

  test(`${r.name}: every plot has one point per frame, the held contacts are the logged ones`, async () => {
    const { page } = await open(r.dir, screenshots ? '?antialias=1' : '');
    const counts = await page.evaluate(() => mcpcViewer.plotCounts());
    const frames = await page.evaluate(() => mcpcViewer.frames);
    const expected = { com_x: 4, com_y: 4, com_z: 4, normal_force: 8, tilt: 1, update_time: 3 };
    assert.deepEqual(counts.map((c) => c.id), Object.keys(expected));
    for (const c of counts) {
      assert.equal(c.series, expected[c.id], `${c.id} series`);
      assert.ok(c.lengths.every((n) => n === frames), `${c.id}: ${c.lengths} points for ${frames} frames`);
    }
    // At the check frames (not near a phase switch, where the controller's set leads the phases
    // by one cycle) the limbs drawn as held are those of the logged contact mask.
    const mismatches = await page.evaluate(() => {
      const out = [];
      for (const c of mcpcViewer.checks()) {
        mcpcViewer.seek(c.t);
        const held = mcpcViewer.contactStates().filter((s) => s.state === 'active').map((s) => s.limb).sort();
        const mask = mcpcViewer.maskAt(c.t);
        const logged = [0, 1, 2, 3].filter((l) => (mask >> l) & 1);
        if (!mcpcViewer.nearSwitch(c.t, 0.01) && JSON.stringify(held) !== JSON.stringify(logged)) out.push({ t: c.t, held, logged });
      }
      return out;
    });
    assert.deepEqual(mismatches, []);
    if (screenshots) {
      mkdirSync(screenshots, { recursive: true });
      await page.evaluate(() => {
        const cs = mcpcViewer.checks();
        const target = mcpcViewer.start + 0.45 * (mcpcViewer.end - mcpcViewer.start);
        const best = cs.reduce((a, b) => (Math.abs(b.t - target) < Math.abs(a.t - target) ? b : a));
        mcpcViewer.seek(best.t);
      });
      await page.screenshot({ path: join(screenshots, `viewer_${r.name}.png`) });
    }
    await page.close();
  });
}

if (playback) {
  // The guards are for a hang, not a speed: on a loaded machine (ctest -j2 beside full-body runs)
  // software rendering stalls for tens of seconds and the clock's per-frame step cap then slows
  // the playback down (measured: a 12 s replay in 35-59 s of wall time).
  test(`${playback}: playback at 1x to the end, frame time`, { timeout: 600000 }, async () => {
    const r = replays.find((x) => x.name === playback);
    assert.ok(r, `--playback ${playback}: no such --replay`);
    const { page } = await open(r.dir);
    const span = await page.evaluate(() => { mcpcViewer.seek(mcpcViewer.start); mcpcViewer.startStats(); mcpcViewer.play(1); return mcpcViewer.end - mcpcViewer.start; });
    const wall0 = Date.now();
    await page.waitForFunction(() => !mcpcViewer.state().playing, { timeout: 1000 * (20 * span + 120), polling: 250 });
    const wall = (Date.now() - wall0) / 1000;
    const s = await page.evaluate(() => mcpcViewer.stopStats());
    const sorted = (a) => a.slice().sort((x, y) => x - y);
    const q = (a, p) => sorted(a)[Math.min(a.length - 1, Math.floor(p * a.length))];
    const median = q(s.intervals, 0.5);
    const m = {
      replay_seconds: span,
      wall_seconds: wall,
      frames_drawn: s.draw.length,
      fps: s.draw.length / wall,
      interval_ms: { p50: median, p95: q(s.intervals, 0.95), max: Math.max(...s.intervals) },
      draw_ms: { p50: q(s.draw, 0.5), p95: q(s.draw, 0.95), max: Math.max(...s.draw) },
    };
    results.playback = { name: playback, ...m };
    console.log(`# playback ${playback}: ${m.frames_drawn} frames in ${wall.toFixed(1)} s (${m.fps.toFixed(1)} fps), ` +
      `frame interval p50 ${median.toFixed(1)} ms p95 ${m.interval_ms.p95.toFixed(1)} ms, draw p50 ${m.draw_ms.p50.toFixed(1)} ms p95 ${m.draw_ms.p95.toFixed(1)} ms`);
    // Playback follows the wall clock (within the per-frame step cap of 0.25 s) and draws.
    assert.ok(wall >= 0.95 * span, `${span} s played in ${wall} s`);
    assert.ok(s.draw.length >= span, `only ${s.draw.length} frames drawn`);
    await page.close();
  });
}

after(() => {
  if (report) mkdirSync(join(report, '..'), { recursive: true });
  if (report) writeFileSync(report, `${JSON.stringify(results, null, 1)}\n`);
});
