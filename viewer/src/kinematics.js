// Forward kinematics of the logged joints, the same tree and conventions as mcpc's
// robot::Kinematics (include/mcpc/robot/kinematics.hpp): body b's pose is its parent's pose times
// its placement times the joint's motion (a rotation about `axis` for a revolute joint, a
// translation along it for a prismatic one). Rotations are row-major 3x3 arrays. No DOM.

export function matMul(a, b) {
  const o = new Array(9);
  for (let r = 0; r < 3; ++r) {
    for (let c = 0; c < 3; ++c) {
      o[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
    }
  }
  return o;
}

export function matVec(a, v) {
  return [
    a[0] * v[0] + a[1] * v[1] + a[2] * v[2],
    a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
    a[6] * v[0] + a[7] * v[1] + a[8] * v[2],
  ];
}

// Rotation by angle q about the unit axis k (Rodrigues).
export function axisRotation(k, q) {
  const s = Math.sin(q);
  const c = Math.cos(q);
  const t = 1 - c;
  const [x, y, z] = k;
  return [
    c + t * x * x, t * x * y - s * z, t * x * z + s * y,
    t * x * y + s * z, c + t * y * y, t * y * z - s * x,
    t * x * z - s * y, t * y * z + s * x, c + t * z * z,
  ];
}

// The rotation of the quaternion (w, x, y, z), normalized first.
export function quatToMatrix(w, x, y, z) {
  const n = Math.hypot(w, x, y, z);
  w /= n; x /= n; y /= n; z /= n;
  return [
    1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
    2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
    2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
  ];
}

// World poses {p, R} of every body at the base pose (p, R) and the joint positions q.
export function forwardKinematics(bodies, baseP, baseR, q) {
  const poses = new Array(bodies.length);
  poses[0] = { p: [baseP[0], baseP[1], baseP[2]], R: baseR.slice() };
  for (let b = 1; b < bodies.length; ++b) {
    const body = bodies[b];
    const parent = poses[body.parent];
    const pp = matVec(parent.R, body.p);
    const p = [parent.p[0] + pp[0], parent.p[1] + pp[1], parent.p[2] + pp[2]];
    const rj = matMul(parent.R, body.R);
    let R = rj;
    if (body.joint === 'revolute') {
      R = matMul(rj, axisRotation(body.axis, q[b - 1]));
    } else {
      const a = matVec(rj, body.axis);
      for (let k = 0; k < 3; ++k) p[k] += q[b - 1] * a[k];
    }
    poses[b] = { p, R };
  }
  return poses;
}

// The world pose of a frame at `placement` ({p, R}) on a body posed at `pose`.
export function compose(pose, placement) {
  const d = matVec(pose.R, placement.p);
  return { p: [pose.p[0] + d[0], pose.p[1] + d[1], pose.p[2] + d[2]], R: matMul(pose.R, placement.R) };
}

// The replay's configuration at frames i, j with weight alpha of j: joints and base position
// interpolated linearly, the base rotation by normalized linear quaternion interpolation (the
// frames are 20 ms apart: it differs from slerp by far less than a drawn pixel).
export function configurationAt(frames, nj, i, j, alpha) {
  const bp = frames.base_position;
  const bq = frames.base_quaternion;
  const jq = frames.joints;
  const a = alpha;
  const b = 1 - alpha;
  const p = [0, 1, 2].map((k) => b * bp[3 * i + k] + a * bp[3 * j + k]);
  let dot = 0;
  for (let k = 0; k < 4; ++k) dot += bq[4 * i + k] * bq[4 * j + k];
  const sign = dot < 0 ? -1 : 1;
  const quat = [0, 1, 2, 3].map((k) => b * bq[4 * i + k] + a * sign * bq[4 * j + k]);
  const q = new Array(nj);
  for (let k = 0; k < nj; ++k) q[k] = b * jq[nj * i + k] + a * jq[nj * j + k];
  return { p, R: quatToMatrix(quat[0], quat[1], quat[2], quat[3]), q };
}
