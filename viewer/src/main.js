// The replay page: wires the data files, the 3D view, the plots, the timeline and the keys.
// window.mcpcViewer is the page's interface for the browser test (test/browser/).
import uplotCss from 'uplot/dist/uPlot.min.css';
import { parseGeometry, parseReplay } from './log.js';
import { Clock, formatTime, frameAt, nearestFrame } from './time.js';
import { ReplayScene } from './scene.js';
import { Plots } from './plots.js';

const STATUS = ['ok', 'degraded', 'holding', 'not initialized'];

function $(id) {
  return document.getElementById(id);
}

function fail(message) {
  const box = $('error');
  box.textContent = `This replay cannot be shown: ${message}`;
  box.hidden = false;
  window.mcpcViewer = { ready: false, error: message };
}

function start() {
  const style = document.createElement('style');
  style.textContent = uplotCss;
  document.head.appendChild(style);
  let replay;
  let geometry;
  try {
    replay = parseReplay(globalThis.MCPC_REPLAY);
    geometry = parseGeometry(globalThis.MCPC_GEOMETRY);
  } catch (e) {
    fail(e.message);
    return;
  }
  const f = replay.frames;
  const t0 = f.t[0];
  const t1 = f.t[replay.n - 1];
  const summary = replay.summary || {};
  $('title').textContent = `${replay.motion} on ${replay.robot}`;
  const outcome = $('outcome');
  outcome.textContent = summary.outcome ?? '';
  outcome.className = `outcome ${summary.outcome ?? ''}`;
  $('summary-json').textContent = JSON.stringify(summary, null, 1);
  $('facts').textContent = `${replay.n} frames at ${replay.rate.toFixed(0)} Hz, ${formatTime(t0)} to ${formatTime(t1)}, ` +
    `${replay.nj} joints, ${geometry.geoms.length} geoms`;

  const clock = new Clock(t0, t1);
  const query = new URLSearchParams(window.location.search);
  const view = new ReplayScene($('view'), replay, geometry, { antialias: query.get('antialias') === '1' });
  let dirty = true;
  const seek = (t) => {
    clock.seek(t);
    dirty = true;
  };
  const plots = new Plots($('plots'), replay, (t) => {
    clock.pause();
    seek(t);
  });
  view.controls.addEventListener('change', () => { dirty = true; });

  const scrub = $('scrub');
  scrub.min = String(t0);
  scrub.max = String(t1);
  scrub.step = String(1 / replay.rate);
  scrub.addEventListener('input', () => {
    clock.pause();
    seek(Number(scrub.value));
  });
  const showSpeed = () => { $('speed').textContent = `${clock.speed}x`; };
  $('play').addEventListener('click', () => { clock.toggle(); });
  $('slower').addEventListener('click', () => { clock.changeSpeed(-1); showSpeed(); });
  $('faster').addEventListener('click', () => { clock.changeSpeed(1); showSpeed(); });
  $('follow').addEventListener('change', (e) => { view.follow = e.target.checked; dirty = true; });
  $('help-button').addEventListener('click', () => { $('help').hidden = !$('help').hidden; });

  const step = (frames) => {
    clock.pause();
    const i = nearestFrame(f.t, clock.time);
    seek(f.t[Math.min(replay.n - 1, Math.max(0, i + frames))]);
  };
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== 'range') return;
    const big = e.shiftKey ? Math.round(replay.rate) : 1;
    switch (e.key) {
      case ' ': clock.toggle(); break;
      case 'ArrowRight': step(big); break;
      case 'ArrowLeft': step(-big); break;
      case 'ArrowUp': case '+': case '=': clock.changeSpeed(1); showSpeed(); break;
      case 'ArrowDown': case '-': clock.changeSpeed(-1); showSpeed(); break;
      case 'Home': clock.pause(); seek(t0); break;
      case 'End': clock.pause(); seek(t1); break;
      case 'f': $('follow').checked = !$('follow').checked; view.follow = $('follow').checked; dirty = true; break;
      case '?': case 'h': $('help').hidden = !$('help').hidden; break;
      default: return;
    }
    e.preventDefault();
  });

  const layout = () => {
    const box = $('view');
    view.resize(box.clientWidth, box.clientHeight);
    const plotsBox = $('plots');
    const columns = plotsBox.clientWidth > 1100 ? 3 : plotsBox.clientWidth > 700 ? 2 : 1;
    plots.resize(Math.floor((plotsBox.clientWidth - 8) / columns) - 14);
    dirty = true;
  };
  window.addEventListener('resize', layout);
  layout();

  // Frame statistics (the browser test's frame time): rAF intervals and the time spent drawing.
  const stats = { on: false, intervals: [], draw: [], last: 0 };
  let shown = NaN;
  const draw = (t) => {
    const { i, j, alpha } = frameAt(f.t, t);
    view.update(t, i, j, alpha);
    view.render();
    plots.setTime(t);
    scrub.value = String(t);
    $('time').textContent = `${formatTime(t)} / ${formatTime(t1)}`;
    const k = alpha < 0.5 ? i : j;
    const mask = f.contact_mask[k];
    const held = replay.limbs.filter((_, l) => (mask >> l) & 1).join(', ') || 'none';
    $('state').textContent = `contacts: ${held} | status: ${STATUS[f.status[k]] ?? f.status[k]} | ` +
      `tilt ${f.tilt_deg[k].toFixed(1)} deg | update ${f.update_total[k].toFixed(0)} us`;
    $('play').textContent = clock.playing ? 'Pause' : 'Play';
    shown = t;
  };
  let last = performance.now();
  const frame = (now) => {
    const dt = Math.min(0.25, (now - last) / 1000);
    last = now;
    clock.advance(dt);
    if (dirty || clock.playing || clock.time !== shown) {
      const a = performance.now();
      draw(clock.time);
      dirty = false;
      if (stats.on) {
        stats.draw.push(performance.now() - a);
        if (stats.last > 0) stats.intervals.push(now - stats.last);
        stats.last = now;
      }
    }
    requestAnimationFrame(frame);
  };
  draw(t0);
  requestAnimationFrame(frame);

  window.mcpcViewer = {
    ready: true,
    frames: replay.n,
    start: t0,
    end: t1,
    rate: replay.rate,
    times: () => Array.from(f.t),
    checks: () => replay.checks,
    // Seeks (paused) and draws at once.
    seek: (t) => { clock.pause(); seek(t); draw(clock.time); dirty = false; return clock.time; },
    play: (speed = 1) => { clock.speed = speed; showSpeed(); clock.play(); },
    pause: () => clock.pause(),
    state: () => ({ time: clock.time, playing: clock.playing, speed: clock.speed }),
    drawnPoses: () => view.drawnPoses(),
    contactStates: () => view.contacts.filter((k) => k.grp.visible).map((k) => ({ limb: k.c.limb, start: k.c.start, state: k.state })),
    plotCounts: () => plots.counts(),
    maskAt: (t) => f.contact_mask[nearestFrame(f.t, t)],
    // Whether a contact phase starts or ends within `window` seconds of t.
    nearSwitch: (t, window) => replay.contacts.some((c) => Math.abs(c.start - t) < window || Math.abs(c.end - t) < window),
    startStats: () => { stats.on = true; stats.intervals = []; stats.draw = []; stats.last = 0; },
    stopStats: () => { stats.on = false; return { intervals: stats.intervals.slice(), draw: stats.draw.slice() }; },
    renderer: () => {
      const gl = view.renderer.getContext();
      const info = gl.getExtension('WEBGL_debug_renderer_info');
      return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
    },
  };
}

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', start);
else start();
