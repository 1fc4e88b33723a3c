import { test } from 'node:test';
import assert from 'node:assert/strict';
import { Clock, SPEEDS, frameAt, nearestFrame } from '../../src/time.js';

const times = [0.5, 0.52, 0.54, 0.6, 1.0];

test('a time on a frame maps to that frame alone', () => {
  times.forEach((t, k) => assert.deepEqual(frameAt(times, t), { i: k, j: k, alpha: 0 }));
});

test('a time between frames maps to both with the linear weight of the later one', () => {
  const { i, j, alpha } = frameAt(times, 0.57);
  assert.equal(i, 2);
  assert.equal(j, 3);
  assert.ok(Math.abs(alpha - 0.5) < 1e-12, `alpha ${alpha}`); // (0.57 - 0.54) / 0.06
  assert.ok(Math.abs((1 - alpha) * times[i] + alpha * times[j] - 0.57) < 1e-15);
  assert.equal(nearestFrame(times, 0.9), 4);
  assert.equal(nearestFrame(times, 0.61), 3);
});

test('times outside the log, and NaN, clamp to its ends', () => {
  assert.deepEqual(frameAt(times, -3), { i: 0, j: 0, alpha: 0 });
  assert.deepEqual(frameAt(times, NaN), { i: 0, j: 0, alpha: 0 });
  assert.deepEqual(frameAt(times, 7), { i: 4, j: 4, alpha: 0 });
  assert.deepEqual(frameAt([2], 1), { i: 0, j: 0, alpha: 0 });
  assert.throws(() => frameAt([], 0), /no frames/);
});

test('the bisection finds the same frame as a linear search on uneven times', () => {
  const t = [0];
  for (let k = 1; k < 500; ++k) t.push(t[k - 1] + 0.001 + ((k * 7919) % 13) * 0.001);
  for (let k = 0; k < 2000; ++k) {
    const x = (k / 2000) * t[t.length - 1];
    let lin = 0;
    while (lin + 1 < t.length && t[lin + 1] <= x) ++lin;
    const { i, alpha } = frameAt(t, x);
    assert.equal(i, lin, `t = ${x}`);
    assert.ok(alpha >= 0 && alpha < 1);
  }
});

test('the clock runs at its speed while playing and stops at the end', () => {
  const c = new Clock(1, 3);
  assert.equal(c.advance(0.5), 1, 'paused: no motion');
  c.play();
  assert.equal(c.advance(0.5), 1.5);
  c.speed = 2;
  assert.equal(c.advance(0.25), 2);
  assert.equal(c.advance(10), 3);
  assert.equal(c.playing, false, 'paused at the end');
  c.play();
  assert.equal(c.time, 1, 'playing again from the end restarts');
  assert.equal(c.seek(-5), 1);
  assert.equal(c.seek(99), 3);
  assert.equal(c.seek(NaN), 1);
  assert.throws(() => new Clock(2, 1), /before start/);
});

test('speeds step through the list and stay within it', () => {
  const c = new Clock(0, 1);
  assert.equal(c.changeSpeed(1), 2);
  for (let k = 0; k < 20; ++k) c.changeSpeed(1);
  assert.equal(c.speed, SPEEDS[SPEEDS.length - 1]);
  for (let k = 0; k < 20; ++k) c.changeSpeed(-1);
  assert.equal(c.speed, SPEEDS[0]);
});
