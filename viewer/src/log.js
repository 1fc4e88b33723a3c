// The replay's data files (docs/viewer.md): replay.js sets globalThis.MCPC_REPLAY and geometry.js
// globalThis.MCPC_GEOMETRY, both written by mcpc-sim --html (src/mujoco/replay.cpp). This module
// checks them and turns their flat arrays into typed arrays; it needs no DOM.

export const LIMBS = 4;

// Numbers per frame of each per-frame array (nj: the number of joints, ns: moving scene bodies).
export function frameWidths(nj, ns) {
  return {
    t: 1,
    base_position: 3,
    base_quaternion: 4,
    joints: nj,
    com_true: 3,
    com_desired: 3,
    com_planned: 3,
    com_ref: 3,
    zmp_measured: 3,
    limb_position: 3 * LIMBS,
    force_measured: 3 * LIMBS,
    force_desired: 3 * LIMBS,
    normal_measured: LIMBS,
    normal_desired: LIMBS,
    contact_mask: 1,
    status: 1,
    tilt_deg: 1,
    update_total: 1,
    update_validation: 1,
    update_estimation: 1,
    update_controller: 1,
    update_ik: 1,
    scene_pose: 7 * ns,
  };
}

// JSON has no NaN: the writer puts null for a non-finite value, read back as NaN.
function toFloat64(name, values) {
  if (!Array.isArray(values)) throw new Error(`replay: frames.${name} is not an array`);
  const out = new Float64Array(values.length);
  for (let i = 0; i < values.length; ++i) {
    const v = values[i];
    if (v === null) out[i] = NaN;
    else if (typeof v === 'number') out[i] = v;
    else throw new Error(`replay: frames.${name}[${i}] is not a number`);
  }
  return out;
}

function vector(name, v, n) {
  if (!Array.isArray(v) || v.length !== n || !v.every((x) => typeof x === 'number' && Number.isFinite(x))) {
    throw new Error(`replay: ${name} must be ${n} finite numbers`);
  }
  return v;
}

export function parseReplay(raw) {
  if (raw === null || typeof raw !== 'object') throw new Error('replay: no data (replay.js did not load)');
  if (raw.format !== 1) throw new Error(`replay: format ${raw.format} is not 1`);
  if (!Array.isArray(raw.bodies) || raw.bodies.length < 1) throw new Error('replay: no bodies');
  const bodies = raw.bodies.map((b, i) => {
    if (!(Number.isInteger(b.parent) && b.parent < i && (i === 0) === (b.parent === -1))) {
      throw new Error(`replay: bodies[${i}].parent = ${b.parent}: must be an earlier body (-1 for the base only)`);
    }
    if (!['base', 'revolute', 'prismatic'].includes(b.joint) || (i === 0) !== (b.joint === 'base')) {
      throw new Error(`replay: bodies[${i}].joint = ${b.joint}`);
    }
    return {
      name: String(b.name),
      parent: b.parent,
      p: vector(`bodies[${i}].p`, b.p, 3),
      R: vector(`bodies[${i}].R`, b.R, 9),
      axis: vector(`bodies[${i}].axis`, b.axis, 3),
      joint: b.joint,
    };
  });
  const nj = bodies.length - 1;
  if (!Array.isArray(raw.joints) || raw.joints.length !== nj) {
    throw new Error(`replay: ${raw.joints && raw.joints.length} joint names for ${nj} joints`);
  }
  const sceneBodies = Array.isArray(raw.scene_bodies) ? raw.scene_bodies.map(String) : [];
  const frames = {};
  const widths = frameWidths(nj, sceneBodies.length);
  if (!raw.frames || !Array.isArray(raw.frames.t)) throw new Error('replay: frames.t is missing');
  const n = raw.frames.t.length;
  if (n < 1) throw new Error('replay: no frames');
  for (const [name, width] of Object.entries(widths)) {
    const values = toFloat64(name, raw.frames[name] === undefined && width === 0 ? [] : raw.frames[name]);
    if (values.length !== n * width) {
      throw new Error(`replay: frames.${name} has ${values.length} numbers, expected ${n} x ${width}`);
    }
    frames[name] = values;
  }
  const t = frames.t;
  for (let i = 0; i < n; ++i) {
    if (!Number.isFinite(t[i]) || (i > 0 && !(t[i] > t[i - 1]))) {
      throw new Error(`replay: frames.t[${i}] = ${t[i]}: times must be finite and increasing`);
    }
  }
  for (const name of ['base_position', 'base_quaternion', 'joints']) {
    const v = frames[name];
    for (let i = 0; i < v.length; ++i) {
      if (!Number.isFinite(v[i])) throw new Error(`replay: frames.${name}[${i}] is not finite`);
    }
  }
  const limbFrames = (raw.limb_frames || []).map((f, i) => ({
    name: String(f.name),
    body: f.body,
    p: vector(`limb_frames[${i}].p`, f.p, 3),
    R: vector(`limb_frames[${i}].R`, f.R, 9),
  }));
  if (limbFrames.length !== LIMBS) throw new Error(`replay: ${limbFrames.length} limb frames, expected ${LIMBS}`);
  const contacts = (raw.contacts || []).map((c, i) => {
    if (!(c.limb >= 0 && c.limb < LIMBS) || !(c.end > c.start)) {
      throw new Error(`replay: contacts[${i}]: limb ${c.limb}, [${c.start}, ${c.end})`);
    }
    return {
      limb: c.limb,
      start: c.start,
      end: c.end,
      kind: c.kind === 'grasp' ? 'grasp' : 'surface',
      p: vector(`contacts[${i}].p`, c.p, 3),
      R: vector(`contacts[${i}].R`, c.R, 9),
      vertices: (c.vertices || []).map((v, k) => vector(`contacts[${i}].vertices[${k}]`, v, 3)),
      motion: c.motion || { period: 0 },
    };
  });
  return {
    motion: String(raw.motion ?? ''),
    robot: String(raw.robot ?? ''),
    rate: Number(raw.rate),
    summary: raw.summary ?? null,
    limbs: Array.isArray(raw.limbs) ? raw.limbs.map(String) : [],
    bodies,
    joints: raw.joints.map(String),
    limbFrames,
    sceneBodies,
    contacts,
    n,
    nj,
    frames,
    checks: Array.isArray(raw.checks) ? raw.checks : [],
  };
}

export function decodeBase64(text) {
  if (typeof text !== 'string') throw new Error('geometry: base64 data is not a string');
  const s = atob(text);
  const bytes = new Uint8Array(s.length);
  for (let i = 0; i < s.length; ++i) bytes[i] = s.charCodeAt(i);
  return bytes;
}

export function parseGeometry(raw) {
  if (raw === null || typeof raw !== 'object') throw new Error('geometry: no data (geometry.js did not load)');
  const meshes = (raw.meshes || []).map((m, i) => {
    const vb = decodeBase64(m.vertices);
    const fb = decodeBase64(m.faces);
    if (vb.length % 12 !== 0 || fb.length % 12 !== 0) {
      throw new Error(`geometry: meshes[${i}]: ${vb.length} vertex bytes, ${fb.length} face bytes`);
    }
    const vertices = new Float32Array(vb.buffer, 0, vb.length / 4);
    const faces = new Uint32Array(fb.buffer, 0, fb.length / 4);
    const nv = vertices.length / 3;
    for (let k = 0; k < faces.length; ++k) {
      if (faces[k] >= nv) throw new Error(`geometry: meshes[${i}] face index ${faces[k]} >= ${nv} vertices`);
    }
    return { vertices, faces };
  });
  const geoms = (raw.geoms || []).map((g, i) => {
    if (g.type === 'mesh' && !(g.mesh >= 0 && g.mesh < meshes.length)) {
      throw new Error(`geometry: geoms[${i}].mesh = ${g.mesh}`);
    }
    return {
      type: String(g.type),
      body: g.body,
      sceneBody: g.scene_body,
      size: vector(`geoms[${i}].size`, g.size, 3),
      p: vector(`geoms[${i}].p`, g.p, 3),
      q: vector(`geoms[${i}].q`, g.q, 4),
      rgba: vector(`geoms[${i}].rgba`, g.rgba, 4),
      mesh: g.mesh,
    };
  });
  return { geoms, meshes };
}

// The plotted series: [label, values per frame] (values may hold NaN: uPlot draws gaps).
export function column(frames, name, width, k) {
  const v = frames[name];
  const n = v.length / width;
  const out = new Float64Array(n);
  for (let i = 0; i < n; ++i) out[i] = v[i * width + k];
  return out;
}
