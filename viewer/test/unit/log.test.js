import { test } from 'node:test';
import assert from 'node:assert/strict';
import { column, decodeBase64, parseGeometry, parseReplay } from '../../src/log.js';
import { smallReplay } from './fixture.js';

test('a replay as written parses into typed arrays of the stated widths', () => {
  const r = parseReplay(smallReplay(3));
  assert.equal(r.n, 3);
  assert.equal(r.nj, 2);
  assert.equal(r.frames.joints.length, 6);
  assert.equal(r.frames.force_measured.length, 36);
  assert.ok(r.frames.t instanceof Float64Array);
  assert.ok(Number.isNaN(r.frames.zmp_measured[0]), 'null is read as NaN');
  assert.equal(r.frames.zmp_measured[1], 0.01);
  assert.equal(r.contacts[0].kind, 'surface');
  assert.deepEqual(Array.from(column(r.frames, 'com_true', 3, 1)), [0.01, 0.04, 0.07]);
});

test('a replay whose arrays do not match the frame count is rejected, naming the array', () => {
  const raw = smallReplay(3);
  raw.frames.joints.pop();
  assert.throws(() => parseReplay(raw), /frames\.joints has 5 numbers, expected 3 x 2/);
});

test('times must increase and be finite', () => {
  const raw = smallReplay(3);
  raw.frames.t[2] = raw.frames.t[1];
  assert.throws(() => parseReplay(raw), /frames\.t\[2\]/);
  const nan = smallReplay(3);
  nan.frames.t[0] = null;
  assert.throws(() => parseReplay(nan), /frames\.t\[0\]/);
});

test('a joint position that is not finite is rejected (the pose could not be drawn)', () => {
  const raw = smallReplay(3);
  raw.frames.joints[3] = null;
  assert.throws(() => parseReplay(raw), /frames\.joints\[3\] is not finite/);
});

test('the tree must list parents before children', () => {
  const raw = smallReplay(3);
  raw.bodies[1].parent = 2;
  assert.throws(() => parseReplay(raw), /bodies\[1\]\.parent = 2/);
  const noData = () => parseReplay(undefined);
  assert.throws(noData, /replay\.js did not load/);
  const format = smallReplay(3);
  format.format = 2;
  assert.throws(() => parseReplay(format), /format 2/);
});

test('meshes decode from base64 float32 vertices and int32 faces', () => {
  const vertices = new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0.25]);
  const faces = new Int32Array([0, 1, 2]);
  const b64 = (a) => Buffer.from(a.buffer).toString('base64');
  const g = parseGeometry({
    geoms: [{ type: 'mesh', body: 1, scene_body: -1, size: [0, 0, 0], p: [0, 0, 0], q: [1, 0, 0, 0], rgba: [1, 1, 1, 1], mesh: 0 }],
    meshes: [{ vertices: b64(vertices), faces: b64(faces) }],
  });
  assert.deepEqual(Array.from(g.meshes[0].vertices), Array.from(vertices));
  assert.deepEqual(Array.from(g.meshes[0].faces), [0, 1, 2]);
  assert.deepEqual(Array.from(decodeBase64('AAEC')), [0, 1, 2]);
  const bad = { meshes: [{ vertices: b64(vertices), faces: b64(new Int32Array([0, 1, 3])) }], geoms: [] };
  assert.throws(() => parseGeometry(bad), /face index 3 >= 3 vertices/);
  const missing = { meshes: [], geoms: [{ type: 'mesh', mesh: 0, size: [0, 0, 0], p: [0, 0, 0], q: [1, 0, 0, 0], rgba: [1, 1, 1, 1] }] };
  assert.throws(() => parseGeometry(missing), /geoms\[0\]\.mesh = 0/);
});
