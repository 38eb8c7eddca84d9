// Motion matching in the viewer: a `.rkm` database (`rigkit motion db`) drives a skeleton in real
// time. rigkit's MotionMatcher (crates/rigkit-wasm/src/motion.rs) is stepped once per database
// frame (1/60 s) with the stick's desired world velocity, the one controller `rigkit motion match`
// steps over a whole script, and writes the joints and the features of the last query and of its
// best match into this module's buffers. The stick is the keyboard (WASD or the arrows, relative
// to the camera; Shift runs) or a stick script (`{"dt": 0.1, "velocity": [[vx, vz], ...]}`, as the
// CLI reads), played a number of steps per animation frame. Drawn: the skeleton, the query's
// trajectory points and facing directions (cyan) and the best match's (orange), the feet of each,
// and the root's path.
import * as THREE from 'three';
import { MotionMatcher } from './wasm/rigkit_wasm.js';

export type StickScript = { dt: number; velocity: [number, number][] };

const QUERY = 0x33ddff;
const BEST = 0xff9933;
const WALK = 1.3, RUN = 3.5;

/// One feature buffer drawn: a sphere per trajectory point and foot, a line per direction.
class FeatureMarks {
  readonly group = new THREE.Group();
  private points: THREE.Mesh[] = [];
  private feet: THREE.Mesh[] = [];
  private arrows: THREE.LineSegments;

  constructor(color: number, private trajectory: number, feet: number, size: number) {
    const material = new THREE.MeshBasicMaterial({ color, depthTest: false, transparent: true, opacity: 0.9 });
    const ball = new THREE.SphereGeometry(size, 12, 8);
    const foot = new THREE.BoxGeometry(size * 1.4, size * 1.4, size * 1.4);
    for (let i = 0; i < trajectory; i++) this.points.push(new THREE.Mesh(ball, material));
    for (let i = 0; i < feet; i++) this.feet.push(new THREE.Mesh(foot, material));
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6 * trajectory), 3));
    this.arrows = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color, depthTest: false }));
    this.arrows.frustumCulled = false;
    for (const m of [...this.points, ...this.feet, this.arrows]) {
      m.renderOrder = 3;
      this.group.add(m);
    }
  }

  /// `f`: the trajectory's points, its directions, then the feet, 3 floats each (world).
  update(f: Float32Array, length: number): void {
    const t = this.trajectory;
    const line = this.arrows.geometry.getAttribute('position') as THREE.BufferAttribute;
    for (let i = 0; i < t; i++) {
      const [x, y, z] = [f[3 * i], f[3 * i + 1], f[3 * i + 2]];
      this.points[i].position.set(x, y + 0.02, z);
      const d = 3 * (t + i);
      line.setXYZ(2 * i, x, y + 0.02, z);
      line.setXYZ(2 * i + 1, x + length * f[d], y + 0.02 + length * f[d + 1], z + length * f[d + 2]);
    }
    line.needsUpdate = true;
    this.feet.forEach((m, k) => m.position.fromArray(f, 3 * (2 * t + k)));
  }

  dispose(): void {
    this.points[0]?.geometry.dispose();
    this.feet[0]?.geometry.dispose();
    (this.points[0]?.material as THREE.Material | undefined)?.dispose();
    this.arrows.geometry.dispose();
    (this.arrows.material as THREE.Material).dispose();
  }
}

export class MotionView {
  readonly group = new THREE.Group();
  readonly joints: Float32Array;
  readonly query: Float32Array;
  readonly best: Float32Array;
  /// Root (x, z) after every step since the last reset.
  readonly roots: number[] = [];
  /// Database frame played after every step since the last reset.
  readonly played: number[] = [];
  searches = 0;
  transitions = 0;
  mismatches = 0;
  /// The stick script being played (null: the keyboard), its steps per animation frame.
  script: { script: StickScript; steps: number; perFrame: number; gain: number } | null = null;
  private keys = new Set<string>();
  private bones: THREE.LineSegments;
  private pairs: [number, number][] = [];
  private trail: THREE.Line;
  private trailPoints = new Float32Array(3 * 2000);
  private queryMarks: FeatureMarks;
  private bestMarks: FeatureMarks;
  private clock = 0;
  private readonly dt: number;

  constructor(readonly matcher: MotionMatcher, readonly name: string) {
    this.dt = 1 / matcher.frame_rate();
    const n = matcher.joint_names().length;
    this.joints = new Float32Array(3 * n);
    this.query = new Float32Array(matcher.feature_floats());
    this.best = new Float32Array(matcher.feature_floats());
    const parents = matcher.parents();
    // Joint 0 is the simulation bone on the ground: its children are not drawn as bones to it.
    for (let j = 0; j < n; j++) if (parents[j] > 0) this.pairs.push([parents[j], j]);
    const lines = new THREE.BufferGeometry();
    lines.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6 * this.pairs.length), 3).setUsage(THREE.DynamicDrawUsage));
    this.bones = new THREE.LineSegments(lines, new THREE.LineBasicMaterial({ color: 0xffffff }));
    this.bones.frustumCulled = false;
    const trail = new THREE.BufferGeometry();
    trail.setAttribute('position', new THREE.BufferAttribute(this.trailPoints, 3).setUsage(THREE.DynamicDrawUsage));
    trail.setDrawRange(0, 0);
    this.trail = new THREE.Line(trail, new THREE.LineBasicMaterial({ color: 0xcc4444 }));
    this.trail.frustumCulled = false;
    const t = matcher.trajectory_points();
    const feet = matcher.feature_floats() / 3 - 2 * t;
    this.queryMarks = new FeatureMarks(QUERY, t, feet, 0.045);
    this.bestMarks = new FeatureMarks(BEST, t, feet, 0.035);
    this.group.add(this.bones, this.trail, this.queryMarks.group, this.bestMarks.group);
    this.reset();
  }

  /// Back to the origin facing `facing` (x, z), with the position gain `rigkit motion match`
  /// uses for a stick (or `gain`).
  reset(facing: [number, number] = [0, 1], gain = MotionMatcher.default_position_gain()): void {
    this.matcher.reset(0, 0, facing[0], facing[1], gain, true);
    this.roots.length = 0;
    this.played.length = 0;
    this.searches = this.transitions = this.mismatches = 0;
    this.clock = 0;
    this.script = null;
  }

  /// Plays a stick script from the start, `perFrame` steps per animation frame, as
  /// `rigkit motion match --input` runs it (start facing the first non-zero velocity).
  play(script: StickScript, perFrame: number): void {
    const first = script.velocity.find(([x, z]) => Math.hypot(x, z) > 1e-3) ?? [0, 1];
    this.reset(first);
    this.script = { script, steps: 0, perFrame, gain: MotionMatcher.default_position_gain() };
  }

  /// The script's velocity at step `k`, chosen as rigkit's `Input::desired_velocity` does in f32:
  /// index `(k * dt) / script.dt` rounded down (Math.fround keeps every operation in f32).
  private scriptVelocity(s: StickScript, k: number): [number, number] {
    const f = Math.fround;
    const t = f(k * f(this.dt));
    const i = Math.min(Math.floor(f(t / f(s.dt))), s.velocity.length - 1);
    return s.velocity[i];
  }

  /// The keyboard's stick: WASD or arrows relative to the camera's view on the ground.
  private keyboard(camera: THREE.Camera): [number, number] {
    const k = this.keys;
    const fwd = Number(k.has('w') || k.has('arrowup')) - Number(k.has('s') || k.has('arrowdown'));
    const right = Number(k.has('d') || k.has('arrowright')) - Number(k.has('a') || k.has('arrowleft'));
    if (fwd === 0 && right === 0) return [0, 0];
    const view = camera.getWorldDirection(new THREE.Vector3());
    const ahead = new THREE.Vector2(view.x, view.z);
    if (ahead.lengthSq() < 1e-8) ahead.set(0, -1);
    ahead.normalize();
    const side = new THREE.Vector2(-ahead.y, ahead.x);
    const v = ahead.multiplyScalar(fwd).add(side.multiplyScalar(right)).normalize().multiplyScalar(k.has('shift') ? RUN : WALK);
    return [v.x, v.y];
  }

  key(e: KeyboardEvent, down: boolean): boolean {
    const k = e.key.toLowerCase();
    if (!['w', 'a', 's', 'd', 'arrowup', 'arrowdown', 'arrowleft', 'arrowright', 'shift'].includes(k)) return false;
    if (down) this.keys.add(k);
    else this.keys.delete(k);
    return true;
  }

  private stepOnce(vx: number, vz: number): void {
    const flags = this.matcher.step(vx, vz, this.joints, this.query, this.best);
    if (flags & 1) this.searches++;
    if (flags & 2) this.transitions++;
    if (flags & 4) this.mismatches++;
    const r = this.matcher.root();
    this.roots.push(r[0], r[1]);
    this.played.push(this.matcher.frame());
  }

  /// Advances by `dt` seconds of real time at the database's rate (the keyboard), or by the
  /// script's steps for this frame; then redraws.
  update(dt: number, camera: THREE.Camera, playing: boolean): void {
    if (this.script) {
      const s = this.script;
      const total = Math.round(s.script.velocity.length * s.script.dt / this.dt);
      for (let k = 0; k < s.perFrame && s.steps < total; k++, s.steps++) this.stepOnce(...this.scriptVelocity(s.script, s.steps));
    } else if (playing) {
      this.clock += dt;
      const stick = this.keyboard(camera);
      for (; this.clock >= this.dt; this.clock -= this.dt) this.stepOnce(...stick);
    }
    this.draw();
  }

  /// Whether a script is playing and has steps left.
  scriptPlaying(): boolean {
    const s = this.script;
    return s !== null && s.steps < Math.round(s.script.velocity.length * s.script.dt / this.dt);
  }

  private draw(): void {
    const p = this.bones.geometry.getAttribute('position') as THREE.BufferAttribute;
    const j = this.joints;
    this.pairs.forEach(([a, b], i) => {
      p.setXYZ(2 * i, j[3 * a], j[3 * a + 1], j[3 * a + 2]);
      p.setXYZ(2 * i + 1, j[3 * b], j[3 * b + 1], j[3 * b + 2]);
    });
    p.needsUpdate = true;
    this.queryMarks.update(this.query, 0.25);
    this.bestMarks.update(this.best, 0.2);
    // The last 2,000 roots.
    const n = Math.min(this.roots.length / 2, this.trailPoints.length / 3);
    const from = this.roots.length / 2 - n;
    for (let i = 0; i < n; i++) this.trailPoints.set([this.roots[2 * (from + i)], 0.005, this.roots[2 * (from + i) + 1]], 3 * i);
    this.trail.geometry.getAttribute('position').needsUpdate = true;
    this.trail.geometry.setDrawRange(0, n);
  }

  /// The root joint's world position (for the camera to follow).
  rootPosition(): THREE.Vector3 {
    return new THREE.Vector3(this.joints[0], this.joints[1], this.joints[2]);
  }

  bounds(): THREE.Box3 {
    const box = new THREE.Box3();
    for (let i = 0; i < this.joints.length; i += 3) box.expandByPoint(new THREE.Vector3().fromArray(this.joints, i));
    return box;
  }

  /// The frame playing, its range and tags, the best match's: the panel's label.
  label(): string {
    const m = this.matcher;
    const f = m.frame(), r = m.range_of(f), b = Number(m.best_frame());
    const tags = r >= 0 ? m.range_tags(r).join(', ') : '';
    const best = b >= 0 ? `best ${b} (${m.range_name(m.range_of(b))}), cost ${m.best_cost().toFixed(3)}` : 'no search yet';
    return `frame ${f}: ${m.range_name(r)}${tags ? ` [${tags}]` : ''}\n${best}\n${this.searches} searches, ${this.transitions} transitions`;
  }

  dispose(): void {
    this.bones.geometry.dispose();
    (this.bones.material as THREE.Material).dispose();
    this.trail.geometry.dispose();
    (this.trail.material as THREE.Material).dispose();
    this.queryMarks.dispose();
    this.bestMarks.dispose();
    this.matcher.free();
  }
}
