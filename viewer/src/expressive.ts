// The expressive tools of the viewer, both computed by rigkit (WebAssembly):
// - line of action: with "draw a stroke" on, the camera looks along the view axis (front: -z,
//   side: +x) and a stroke drawn with the mouse becomes a curve in the view plane (model units:
//   front u = x, v = y; side u = z, v = y), the plane through the orbit target facing the camera,
//   where the perspective projection is a similarity, so the stroke keeps its shape. rigkit
//   poses the chain to it every frame (`Scene.solve_line_of_action`), on top of the playing clip;
// - principles: sliders for exaggeration, anticipation (the cartoon filter), squash & stretch and
//   follow-through (a spring chain), applied to the clips by rigkit (`Scene.set_principles`).
import * as THREE from 'three';
import type { Scene } from './wasm/rigkit_wasm.js';

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

export type View = 'front' | 'side';

/// The report of the last solve: distances in model units, the worst limit violation in radians.
export type LineFit = { joint: number; bone: number; violation: number };

/// The principle amounts as the sliders hold them.
export type Amounts = { exaggeration: number; anticipation: number; squash: number; spring: number; springRoot: number; springEnd: number };

export class ExpressiveTools {
  /// The stroke drawn in the view plane (u, v pairs) and the chain rigkit poses to it.
  points: number[] = [];
  chain: number[] = [];
  fit: LineFit | null = null;
  drawing = false;
  private readonly stroke: THREE.Line;
  private readonly placed: THREE.Line;
  private readonly ray = new THREE.Raycaster();
  private readonly plane = new THREE.Plane();

  constructor(
    world: THREE.Scene,
    private readonly camera: THREE.PerspectiveCamera,
    private readonly canvas: HTMLCanvasElement,
    private readonly orbit: { target: THREE.Vector3; enabled: boolean; update(): void },
    private readonly scene: () => Scene | null,
  ) {
    const line = (color: number) => {
      const l = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color, depthTest: false }));
      l.renderOrder = 3;
      l.frustumCulled = false;
      world.add(l);
      return l;
    };
    this.stroke = line(0xffaa22);
    this.placed = line(0xff4466);
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', () => (this.drawing = false));
  }

  get on(): boolean {
    return $<HTMLInputElement>('loa-on').checked;
  }

  get view(): View {
    return $<HTMLSelectElement>('loa-view').value as View;
  }

  /// The unit vector from the orbit target toward the camera for the view.
  private axis(): THREE.Vector3 {
    return this.view === 'front' ? new THREE.Vector3(0, 0, 1) : new THREE.Vector3(-1, 0, 0);
  }

  /// Turns the camera to look along the view axis at the orbit target, at the same distance.
  snapCamera(): void {
    const distance = this.camera.position.distanceTo(this.orbit.target);
    this.camera.position.copy(this.orbit.target).addScaledVector(this.axis(), distance);
    this.camera.up.set(0, 1, 0);
    this.camera.lookAt(this.orbit.target);
    this.orbit.update();
  }

  /// Draw mode on or off: the orbit controls are off while drawing is possible.
  setOn(on: boolean): void {
    $<HTMLInputElement>('loa-on').checked = on;
    this.orbit.enabled = !on;
    if (on) this.snapCamera();
  }

  /// The stroke's view-plane point under the pointer, or null.
  private uv(e: PointerEvent): [number, number] | null {
    const r = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    this.ray.setFromCamera(ndc, this.camera);
    this.plane.setFromNormalAndCoplanarPoint(this.axis(), this.orbit.target);
    const p = this.ray.ray.intersectPlane(this.plane, new THREE.Vector3());
    if (!p) return null;
    return this.view === 'front' ? [p.x, p.y] : [p.z, p.y];
  }

  private down(e: PointerEvent): void {
    if (!this.on || !this.scene()) return;
    const p = this.uv(e);
    if (!p) return;
    this.drawing = true;
    this.points = [...p];
    this.canvas.setPointerCapture(e.pointerId);
  }

  private move(e: PointerEvent): void {
    if (!this.drawing) return;
    const p = this.uv(e);
    if (!p) return;
    this.points.push(...p);
    this.apply();
  }

  /// Hands the stroke to rigkit (at least two distinct points); rigkit's error is shown.
  apply(): void {
    const scene = this.scene();
    if (!scene || this.points.length < 4) return;
    try {
      this.chain = Array.from(scene.set_line_of_action(new Float32Array(this.points), this.view, $<HTMLInputElement>('loa-chain').value.trim()));
      $('loa-report').textContent = '';
    } catch (err) {
      // Repeated points only: wait for the next one.
      if (!(err instanceof Error && /distinct/.test(err.message))) $('loa-report').textContent = err instanceof Error ? err.message : String(err);
    }
  }

  clear(): void {
    this.points = [];
    this.chain = [];
    this.fit = null;
    this.scene()?.clear_line_of_action();
    $('loa-report').textContent = '';
  }

  /// Poses the chain to the stroke (after `evaluate`), and shows the stroke and where the chain aims.
  solve(scene: Scene): void {
    const r = scene.solve_line_of_action();
    this.fit = r.length === 3 ? { joint: r[0], bone: r[1], violation: r[2] } : null;
    const depth = this.orbit.target.clone();
    const at = (u: number, v: number) => (this.view === 'front' ? new THREE.Vector3(u, v, depth.z) : new THREE.Vector3(depth.x, v, u));
    const show = (line: THREE.Line, uv: ArrayLike<number>) => {
      const pts: THREE.Vector3[] = [];
      for (let i = 0; i + 1 < uv.length; i += 2) pts.push(at(uv[i], uv[i + 1]));
      // A new attribute each time: setFromPoints keeps the first size it was given.
      line.geometry.setAttribute('position', new THREE.Float32BufferAttribute(pts.flatMap((p) => p.toArray()), 3));
      line.visible = pts.length > 1;
    };
    show(this.stroke, this.fit ? this.points : []);
    show(this.placed, this.fit ? scene.line_of_action_targets() : []);
    if (this.fit) {
      const names = scene.joint_names();
      const chain = `${names[this.chain[0]]}..${names[this.chain[this.chain.length - 1]]}`;
      $('loa-report').textContent = `${chain}: joints ${this.fit.joint.toFixed(4)}, bones ${this.fit.bone.toFixed(4)} from the stroke`;
    }
  }

  /// The slider values.
  amounts(springRoot: number, springEnd: number): Amounts {
    const v = (id: string) => Number($<HTMLInputElement>(id).value);
    return { exaggeration: v('pr-exaggeration'), anticipation: v('pr-anticipation'), squash: v('pr-squash'), spring: v('pr-spring'), springRoot, springEnd };
  }

  /// Hands the slider values to rigkit and shows them.
  applyPrinciples(scene: Scene, a: Amounts): void {
    try {
      scene.set_principles(a.exaggeration, a.anticipation, a.squash, a.spring, a.springRoot, a.springEnd);
      const names = scene.joint_names();
      $('pr-report').textContent = `exaggeration ×${a.exaggeration.toFixed(2)}, anticipation A ${a.anticipation.toFixed(2)}, squash ×${a.squash.toFixed(1)}, `
        + (a.spring > 0 ? `spring ${a.spring.toFixed(1)} Hz on ${names[a.springRoot]}..${names[a.springEnd]}` : 'no spring');
    } catch (err) {
      $('pr-report').textContent = err instanceof Error ? err.message : String(err);
    }
  }

  /// Back to neutral sliders and no stroke (a new scene).
  reset(): void {
    for (const [id, v] of [['pr-exaggeration', '1'], ['pr-anticipation', '0'], ['pr-squash', '0'], ['pr-spring', '0']]) $<HTMLInputElement>(id).value = v;
    $('pr-report').textContent = '';
    this.points = [];
    this.chain = [];
    this.fit = null;
    this.stroke.visible = false;
    this.placed.visible = false;
    $('loa-report').textContent = '';
  }
}
