// The 3D view (three.js): the robot posed by forward kinematics of the logged joints, the scene,
// the contact polygons coloured by phase, the wrench arrows, the CoM with its ground projection and
// the planned CoM trail.
import {
  AmbientLight, ArrowHelper, BoxGeometry, BufferAttribute, BufferGeometry, CapsuleGeometry, Color,
  CylinderGeometry, DirectionalLight, DoubleSide, Group, HemisphereLight, Line, LineBasicMaterial,
  LineLoop, Matrix4, Mesh, MeshBasicMaterial, MeshLambertMaterial, PerspectiveCamera, PlaneGeometry,
  Scene, SphereGeometry, Vector3, WebGLRenderer, GridHelper, CircleGeometry,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { compose, forwardKinematics, configurationAt, quatToMatrix } from './kinematics.js';

// Contact phase colours: held now, the limb's next contact, one already left.
export const PHASE_COLOURS = { active: 0x2ca02c, next: 0x1f77b4, past: 0x999999 };
const MEASURED = 0xff7f0e;
const DESIRED = 0x9467bd;
const FORCE_SCALE = 1 / 1000; // [m/N]: 1000 N is a 1 m arrow

function matrixOf(p, R, out = new Matrix4()) {
  return out.set(R[0], R[1], R[2], p[0], R[3], R[4], R[5], p[1], R[6], R[7], R[8], p[2], 0, 0, 0, 1);
}

function geomObject(g, meshes) {
  const s = g.size;
  let geometry;
  switch (g.type) {
    case 'box':
      geometry = new BoxGeometry(2 * s[0], 2 * s[1], 2 * s[2]);
      break;
    case 'sphere':
      geometry = new SphereGeometry(s[0], 16, 12);
      break;
    case 'ellipsoid':
      geometry = new SphereGeometry(1, 16, 12).scale(s[0], s[1], s[2]);
      break;
    case 'capsule': // MuJoCo: along z, three.js: along y
      geometry = new CapsuleGeometry(s[0], 2 * s[1], 4, 12).rotateX(Math.PI / 2);
      break;
    case 'cylinder':
      geometry = new CylinderGeometry(s[0], s[0], 2 * s[1], 16).rotateX(Math.PI / 2);
      break;
    case 'plane': // size 0: infinite in MuJoCo; drawn 20 m wide
      geometry = new PlaneGeometry(s[0] > 0 ? 2 * s[0] : 20, s[1] > 0 ? 2 * s[1] : 20);
      break;
    case 'mesh': {
      const m = meshes[g.mesh];
      geometry = new BufferGeometry();
      geometry.setAttribute('position', new BufferAttribute(m.vertices, 3));
      geometry.setIndex(new BufferAttribute(m.faces, 1));
      geometry.computeVertexNormals();
      break;
    }
    default:
      return null;
  }
  const [r, gr, b, a] = g.rgba;
  const material = new MeshLambertMaterial({ color: new Color(r, gr, b), transparent: a < 1, opacity: a });
  if (g.type === 'plane') material.side = DoubleSide;
  const mesh = new Mesh(geometry, material);
  mesh.matrixAutoUpdate = false;
  matrixOf(g.p, quatToMatrix(g.q[0], g.q[1], g.q[2], g.q[3]), mesh.matrix);
  return mesh;
}

// Pose of a contact frame at time t (PeriodicMotion of mcpc/motion/contact_spec.hpp).
function contactPose(c, t) {
  const m = c.motion;
  if (!(m.period > 0)) return { p: c.p, R: c.R };
  const s = Math.sin((2 * Math.PI * t) / m.period + m.phase);
  const p = c.p.map((x, k) => x + s * m.translation[k]);
  const w = m.rotation.map((x) => s * x);
  const angle = Math.hypot(w[0], w[1], w[2]);
  if (angle === 0) return { p, R: c.R };
  const h = Math.sin(angle / 2) / angle;
  const dR = quatToMatrix(Math.cos(angle / 2), w[0] * h, w[1] * h, w[2] * h);
  const R = [];
  for (let r = 0; r < 3; ++r) {
    for (let k = 0; k < 3; ++k) R.push(dR[3 * r] * c.R[k] + dR[3 * r + 1] * c.R[3 + k] + dR[3 * r + 2] * c.R[6 + k]);
  }
  return { p, R };
}

export class ReplayScene {
  constructor(canvasParent, replay, geometry, { antialias = false } = {}) {
    this.replay = replay;
    // Multisampling costs most of a software-rendered frame: off unless asked (?antialias=1).
    this.renderer = new WebGLRenderer({ antialias, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    canvasParent.appendChild(this.renderer.domElement);
    this.scene = new Scene();
    this.scene.background = new Color(0xeef1f5);
    this.camera = new PerspectiveCamera(45, 1, 0.05, 100);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.scene.add(new HemisphereLight(0xffffff, 0x808080, 1.6));
    this.scene.add(new AmbientLight(0xffffff, 0.3));
    const sun = new DirectionalLight(0xffffff, 1.4);
    sun.position.set(3, -4, 6);
    this.scene.add(sun);
    const grid = new GridHelper(20, 40, 0xb0b8c0, 0xd0d6dc);
    grid.rotateX(Math.PI / 2);
    grid.position.z = 0.001;
    this.scene.add(grid);

    // Robot bodies: one group per mcpc body, posed by forward kinematics.
    this.bodyGroups = replay.bodies.map(() => {
      const grp = new Group();
      grp.matrixAutoUpdate = false;
      this.scene.add(grp);
      return grp;
    });
    this.sceneGroups = replay.sceneBodies.map(() => {
      const grp = new Group();
      grp.matrixAutoUpdate = false;
      this.scene.add(grp);
      return grp;
    });
    for (const g of geometry.geoms) {
      const obj = geomObject(g, geometry.meshes);
      if (!obj) continue;
      if (g.body >= 0) this.bodyGroups[g.body].add(obj);
      else if (g.sceneBody >= 0) this.sceneGroups[g.sceneBody].add(obj);
      else this.scene.add(obj);
    }

    // Contact polygons (a triangle fan and its outline) or grasp points, in their contact frame.
    this.contacts = replay.contacts.map((c) => {
      const grp = new Group();
      grp.matrixAutoUpdate = false;
      const material = new MeshBasicMaterial({ color: PHASE_COLOURS.active, transparent: true, opacity: 0.55, side: DoubleSide, depthWrite: false });
      const lineMaterial = new LineBasicMaterial({ color: PHASE_COLOURS.active });
      const lift = 0.003; // above the surface it lies on
      if (c.kind === 'surface' && c.vertices.length >= 3) {
        const pos = [];
        const v0 = c.vertices[0];
        for (let k = 1; k + 1 < c.vertices.length; ++k) {
          for (const v of [v0, c.vertices[k], c.vertices[k + 1]]) pos.push(v[0], v[1], v[2] + lift);
        }
        const fan = new BufferGeometry();
        fan.setAttribute('position', new BufferAttribute(new Float32Array(pos), 3));
        grp.add(new Mesh(fan, material));
        const outline = new BufferGeometry();
        outline.setAttribute('position', new BufferAttribute(new Float32Array(c.vertices.flatMap((v) => [v[0], v[1], v[2] + lift])), 3));
        grp.add(new LineLoop(outline, lineMaterial));
      } else {
        for (const v of c.vertices) {
          const dot = new Mesh(new SphereGeometry(0.012, 8, 6), material);
          dot.position.set(v[0], v[1], v[2]);
          grp.add(dot);
        }
      }
      this.scene.add(grp);
      return { c, grp, material, lineMaterial };
    });

    // Wrench arrows per limb, the CoM, its ground projection and the planned CoM trail.
    const origin = new Vector3();
    const up = new Vector3(0, 0, 1);
    this.arrows = replay.limbs.map(() => ({
      measured: new ArrowHelper(up, origin, 0.1, MEASURED, 0.06, 0.03),
      desired: new ArrowHelper(up, origin, 0.1, DESIRED, 0.06, 0.03),
    }));
    for (const a of this.arrows) this.scene.add(a.measured, a.desired);
    this.com = new Mesh(new SphereGeometry(0.035, 16, 12), new MeshLambertMaterial({ color: 0xd62728 }));
    this.comDesired = new Mesh(new SphereGeometry(0.02, 12, 8), new MeshLambertMaterial({ color: 0xffbf00 }));
    this.comGround = new Mesh(new CircleGeometry(0.04, 24), new MeshBasicMaterial({ color: 0xd62728, transparent: true, opacity: 0.7, side: DoubleSide }));
    const drop = new BufferGeometry();
    drop.setAttribute('position', new BufferAttribute(new Float32Array(6), 3));
    this.comDrop = new Line(drop, new LineBasicMaterial({ color: 0xd62728 }));
    this.scene.add(this.com, this.comDesired, this.comGround, this.comDrop);
    const trail = new BufferGeometry();
    trail.setAttribute('position', new BufferAttribute(new Float32Array(replay.frames.com_planned), 3));
    this.trail = new Line(trail, new LineBasicMaterial({ color: 0x6a3d9a }));
    this.scene.add(this.trail);

    this.seqStart = Math.min(...replay.contacts.map((c) => c.start));
    this.seqEnd = Math.max(...replay.contacts.map((c) => c.end));
    this.poses = null;
    const c0 = replay.frames.com_true;
    this.camera.position.set(c0[0] + 1.9, c0[1] - 2.5, c0[2] + 0.7);
    this.controls.target.set(c0[0], c0[1], c0[2] - 0.2);
    this.controls.update();
    this.follow = true;
  }

  resize(width, height) {
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / Math.max(1, height);
    this.camera.updateProjectionMatrix();
  }

  // Poses everything at replay time t, frames i, j with weight alpha of j (time.js frameAt).
  update(t, i, j, alpha) {
    const r = this.replay;
    const f = r.frames;
    const cfg = configurationAt(f, r.nj, i, j, alpha);
    this.poses = forwardKinematics(r.bodies, cfg.p, cfg.R, cfg.q);
    this.poses.forEach((pose, b) => matrixOf(pose.p, pose.R, this.bodyGroups[b].matrix));
    const lerp = (name, width, k) => (1 - alpha) * f[name][width * i + k] + alpha * f[name][width * j + k];
    r.sceneBodies.forEach((_, s) => {
      const w = 7 * r.sceneBodies.length;
      const at = (k) => f.scene_pose[w * i + 7 * s + k];
      matrixOf([at(0), at(1), at(2)], quatToMatrix(at(3), at(4), at(5), at(6)), this.sceneGroups[s].matrix);
    });
    // Contact phases: held (t in [start, end); the first ones are held before the motion, the
    // last ones after it, as ContactSequence does), the limb's next one, or one already left.
    const nextStart = new Array(r.limbs.length).fill(Infinity);
    for (const c of r.contacts) if (c.start > t) nextStart[c.limb] = Math.min(nextStart[c.limb], c.start);
    let ground = Infinity;
    for (const k of this.contacts) {
      const { c } = k;
      const held = (t >= c.start || c.start <= this.seqStart) && (t < c.end || c.end >= this.seqEnd);
      const state = held ? 'active' : c.start === nextStart[c.limb] ? 'next' : c.end <= t ? 'past' : null;
      k.grp.visible = state === 'active' || state === 'next';
      if (!k.grp.visible) continue;
      k.material.color.setHex(PHASE_COLOURS[state]);
      k.lineMaterial.color.setHex(PHASE_COLOURS[state]);
      k.material.opacity = state === 'active' ? 0.6 : 0.3;
      const pose = contactPose(c, t);
      matrixOf(pose.p, pose.R, k.grp.matrix);
      if (state === 'active' && c.kind === 'surface' && c.limb < 2) ground = Math.min(ground, pose.p[2]);
      k.state = state;
    }
    // Arrows at the limb ends, the measured and the desired force.
    const dir = new Vector3();
    this.arrows.forEach((a, l) => {
      const limb = compose(this.poses[r.limbFrames[l].body], r.limbFrames[l]);
      for (const [arrow, name] of [[a.measured, 'force_measured'], [a.desired, 'force_desired']]) {
        dir.set(lerp(name, 12, 3 * l), lerp(name, 12, 3 * l + 1), lerp(name, 12, 3 * l + 2));
        const len = dir.length();
        arrow.visible = len > 5 && Number.isFinite(len);
        if (!arrow.visible) continue;
        arrow.position.set(limb.p[0], limb.p[1], limb.p[2]);
        arrow.setDirection(dir.divideScalar(len));
        const L = len * FORCE_SCALE;
        arrow.setLength(L, Math.min(0.08, 0.3 * L), Math.min(0.04, 0.15 * L));
      }
    });
    const c = [0, 1, 2].map((k) => lerp('com_true', 3, k));
    this.com.position.set(c[0], c[1], c[2]);
    this.comDesired.position.set(lerp('com_desired', 3, 0), lerp('com_desired', 3, 1), lerp('com_desired', 3, 2));
    const gz = Number.isFinite(ground) ? ground : 0;
    this.comGround.position.set(c[0], c[1], gz + 0.004);
    const d = this.comDrop.geometry.attributes.position;
    d.setXYZ(0, c[0], c[1], c[2]);
    d.setXYZ(1, c[0], c[1], gz);
    d.needsUpdate = true;
    if (this.follow) {
      const dx = c[0] - this.controls.target.x;
      const dy = c[1] - this.controls.target.y;
      const dz = c[2] - 0.2 - this.controls.target.z;
      this.controls.target.set(c[0], c[1], c[2] - 0.2);
      this.camera.position.x += dx;
      this.camera.position.y += dy;
      this.camera.position.z += dz;
      this.controls.update();
    }
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }

  // World poses of the drawn body groups as three.js holds them ({p, R} row-major).
  drawnPoses() {
    this.scene.updateMatrixWorld(true);
    return this.bodyGroups.map((g) => {
      const e = g.matrixWorld.elements; // column-major
      return { p: [e[12], e[13], e[14]], R: [e[0], e[4], e[8], e[1], e[5], e[9], e[2], e[6], e[10]] };
    });
  }
}
