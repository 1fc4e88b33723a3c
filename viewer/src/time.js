// Time mapping of the replay: from a replay time to the frames around it, and the playback clock
// (wall time to replay time at a speed). No DOM.

// The frames around time t of increasing `times`: i <= j = i + 1 (or i at the ends) and the
// weight alpha of frame j, so that t = (1 - alpha) times[i] + alpha times[j] inside the log.
export function frameAt(times, t) {
  const n = times.length;
  if (n === 0) throw new Error('frameAt: no frames');
  if (!(t > times[0])) return { i: 0, j: 0, alpha: 0 }; // also NaN
  if (t >= times[n - 1]) return { i: n - 1, j: n - 1, alpha: 0 };
  let lo = 0;
  let hi = n - 1; // times[lo] < t < times[hi] or t == times[lo]
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  const alpha = (t - times[lo]) / (times[hi] - times[lo]);
  return alpha === 0 ? { i: lo, j: lo, alpha: 0 } : { i: lo, j: hi, alpha };
}

// The nearest frame to t.
export function nearestFrame(times, t) {
  const { i, j, alpha } = frameAt(times, t);
  return alpha < 0.5 ? i : j;
}

export const SPEEDS = [0.0625, 0.125, 0.25, 0.5, 1, 2, 4, 8, 16];

// Playback: `time` runs from start to end at `speed` replay seconds per wall second while
// playing, and stops (pauses) at the end.
export class Clock {
  constructor(start, end) {
    if (!(end >= start)) throw new Error(`Clock: end ${end} before start ${start}`);
    this.start = start;
    this.end = end;
    this.time = start;
    this.speed = 1;
    this.playing = false;
  }

  // Wall seconds elapsed since the last call; returns the new time.
  advance(wallSeconds) {
    if (this.playing && wallSeconds > 0) {
      this.time = Math.min(this.end, this.time + this.speed * wallSeconds);
      if (this.time >= this.end) this.playing = false;
    }
    return this.time;
  }

  seek(t) {
    this.time = Number.isFinite(t) ? Math.min(this.end, Math.max(this.start, t)) : this.start;
    return this.time;
  }

  play() {
    if (this.time >= this.end) this.time = this.start; // play again from the start
    this.playing = true;
  }

  pause() {
    this.playing = false;
  }

  toggle() {
    if (this.playing) this.pause();
    else this.play();
  }

  // One step up (+1) or down (-1) the list of speeds.
  changeSpeed(step) {
    let k = SPEEDS.indexOf(this.speed);
    if (k < 0) k = SPEEDS.indexOf(1);
    this.speed = SPEEDS[Math.min(SPEEDS.length - 1, Math.max(0, k + step))];
    return this.speed;
  }
}

export function formatTime(t) {
  return Number.isFinite(t) ? `${t.toFixed(2)} s` : '-';
}
