import { test } from 'node:test';
import assert from 'node:assert/strict';
import { axisRotation, configurationAt, forwardKinematics, matMul, quatToMatrix } from '../../src/kinematics.js';
import { parseReplay } from '../../src/log.js';
import { smallReplay } from './fixture.js';

const close = (a, b, tol, what) => a.forEach((x, k) => assert.ok(Math.abs(x - b[k]) <= tol, `${what}[${k}]: ${x} vs ${b[k]}`));

test('a two-link pendulum about y lands where its closed form says', () => {
  const r = parseReplay(smallReplay(3));
  const q = [0.3, -0.8];
  const poses = forwardKinematics(r.bodies, [0.1, 0.2, 0.3], quatToMatrix(1, 0, 0, 0), q);
  // Link a hangs at z = 1.3 above the base; b 0.5 below a's joint, rotated by q0 about y:
  // a rotation about y by q maps (0, 0, -0.5) to (-0.5 sin q, 0, -0.5 cos q).
  close(poses[1].p, [0.1, 0.2, 1.3], 1e-15, 'a');
  close(poses[2].p, [0.1 - 0.5 * Math.sin(0.3), 0.2, 1.3 - 0.5 * Math.cos(0.3)], 1e-15, 'b');
  close(poses[2].R, axisRotation([0, 1, 0], q[0] + q[1]), 1e-15, 'R_b');
});

test('rotations: the quaternion of an axis-angle gives the same matrix, orthonormal', () => {
  const axis = [2, -1, 0.5].map((x, _, a) => x / Math.hypot(...a));
  const angle = 1.1;
  const s = Math.sin(angle / 2);
  const R = quatToMatrix(Math.cos(angle / 2), s * axis[0], s * axis[1], s * axis[2]);
  close(R, axisRotation(axis, angle), 1e-15, 'R');
  const RtR = matMul([R[0], R[3], R[6], R[1], R[4], R[7], R[2], R[5], R[8]], R);
  close(RtR, [1, 0, 0, 0, 1, 0, 0, 0, 1], 1e-15, 'RtR');
  close(quatToMatrix(2, 0, 0, 0), [1, 0, 0, 0, 1, 0, 0, 0, 1], 0, 'unnormalized identity');
});

test('a prismatic joint translates along its axis in the parent frame', () => {
  const I = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const bodies = [
    { parent: -1, p: [0, 0, 0], R: I, axis: [0, 0, 0], joint: 'base' },
    { parent: 0, p: [1, 0, 0], R: axisRotation([0, 0, 1], Math.PI / 2), axis: [1, 0, 0], joint: 'prismatic' },
  ];
  const poses = forwardKinematics(bodies, [0, 0, 0], I, [0.25]);
  close(poses[1].p, [1, 0.25, 0], 1e-15, 'p'); // x of the rotated frame is world y
});

test('configurations between frames interpolate; on a frame they are the logged values', () => {
  const r = parseReplay(smallReplay(3));
  const f = r.frames;
  const on = configurationAt(f, r.nj, 1, 1, 0);
  assert.deepEqual(on.q, [f.joints[2], f.joints[3]]);
  assert.deepEqual(on.p, [f.base_position[3], f.base_position[4], f.base_position[5]]);
  const mid = configurationAt(f, r.nj, 1, 2, 0.5);
  close(mid.q, [(f.joints[2] + f.joints[4]) / 2, (f.joints[3] + f.joints[5]) / 2], 1e-15, 'q');
  // Quaternions q and -q are one rotation: interpolation takes the short way.
  const flipped = { ...f, base_quaternion: new Float64Array([1, 0, 0, 0, -1, 0, 0, 0]) };
  close(configurationAt(flipped, r.nj, 0, 1, 0.5).R, [1, 0, 0, 0, 1, 0, 0, 0, 1], 1e-15, 'R');
});
