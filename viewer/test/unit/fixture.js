// A small replay as mcpc-sim writes it: a base and two revolute joints, three frames.
import { frameWidths } from '../../src/log.js';

export function smallReplay(n = 3) {
  const nj = 2;
  const frames = {};
  for (const [name, width] of Object.entries(frameWidths(nj, 0))) {
    frames[name] = Array.from({ length: n * width }, (_, k) => k * 0.01);
  }
  frames.t = Array.from({ length: n }, (_, i) => 0.5 + 0.02 * i);
  frames.base_quaternion = Array.from({ length: 4 * n }, (_, k) => (k % 4 === 0 ? 1 : 0));
  frames.zmp_measured[0] = null; // no foot contact: NaN
  const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  return {
    format: 1,
    motion: 'small',
    robot: 'two_links',
    rate: 50,
    summary: { outcome: 'performed' },
    limbs: ['left_foot', 'right_foot', 'left_hand', 'right_hand'],
    bodies: [
      { name: 'base', parent: -1, p: [0, 0, 0], R: I, axis: [0, 0, 0], joint: 'base' },
      { name: 'a', parent: 0, p: [0, 0, 1], R: I, axis: [0, 1, 0], joint: 'revolute' },
      { name: 'b', parent: 1, p: [0, 0, -0.5], R: I, axis: [0, 1, 0], joint: 'revolute' },
    ],
    joints: ['ja', 'jb'],
    limb_frames: [0, 1, 2, 2].map((b) => ({ name: `f${b}`, body: b, p: [0, 0, 0], R: I })),
    scene_bodies: [],
    contacts: [{ limb: 0, start: 0, end: 1, kind: 'surface', p: [0, 0, 0], R: I, vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0]], motion: { period: 0 } }],
    frames,
    checks: [],
  };
}
