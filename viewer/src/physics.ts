// Pushing the simulated character (issue 19). `rigkit view MODEL --physics ragdoll|track` simulates
// MODEL's ragdoll on the server and opens the page on the motion (`?file=...physics.glb&physics=1`).
// Here a click on a body (a short press without dragging) sends a push to that server: the body's
// bone, a horizontal direction away from the camera, the playhead's time, 600 N for 0.2 s (the
// issue's active-ragdoll push). The server simulates again with every push made so far
// (`POST /physics/push`) and answers the new motion as a GLB, which the page opens at the same
// playhead and camera. rapier runs natively on the server; the page does no physics itself.
import * as THREE from 'three';
import type { Scene } from './wasm/rigkit_wasm.js';

/// One push as the server reads it.
export type PagePush = { bone: string; direction: number[]; at: number; newtons: number; seconds: number };

/// The push a click sends.
const NEWTONS = 600;
const SECONDS = 0.2;
/// A press that moves less than this (pixels) and is let go within `CLICK_MS` is a click.
const CLICK_PX = 5;
const CLICK_MS = 500;
/// A click farther than this (pixels) from every body's bone pushes nothing.
const PICK_PX = 60;

export class PhysicsPushes {
  /// Whether the page was opened by `rigkit view --physics`.
  readonly on = new URLSearchParams(location.search).has('physics');
  /// The bones that have a body.
  bones: string[] = [];
  pushes: PagePush[] = [];
  /// A request is under way; the last error from the server; motions received so far.
  busy = false;
  error: string | null = null;
  received = 0;
  private status: HTMLElement | null = null;
  private press: { x: number; y: number; t: number } | null = null;

  constructor(
    private canvas: HTMLCanvasElement,
    private camera: THREE.Camera,
    private scene: () => Scene | null,
    private open: (name: string, bytes: Uint8Array, time: number) => void,
  ) {
    if (!this.on) return;
    this.status = document.createElement('div');
    this.status.id = 'physics-status';
    this.status.className = 'hint';
    document.getElementById('panel')?.prepend(this.status);
    this.say('physics: loading the bodies…');
    void fetch('/physics/bones')
      .then((r) => (r.ok ? r.json() : Promise.reject(new Error(`HTTP ${r.status}`))))
      .then((j: { bones: string[] }) => {
        this.bones = j.bones;
        this.say(`physics: click the character to push it (${NEWTONS} N, ${SECONDS} s, away from the view)`);
      })
      .catch((e) => this.say(`physics: the server gave no bodies (${e})`));
    canvas.addEventListener('pointerdown', (e) => (this.press = { x: e.clientX, y: e.clientY, t: performance.now() }));
    canvas.addEventListener('pointerup', (e) => {
      const p = this.press;
      this.press = null;
      if (!p || Math.hypot(e.clientX - p.x, e.clientY - p.y) > CLICK_PX || performance.now() - p.t > CLICK_MS) return;
      const bone = this.pick(e.clientX, e.clientY);
      const scene = this.scene();
      if (bone && scene) void this.push(bone, scene.time());
    });
  }

  private say(text: string): void {
    if (this.status) this.status.textContent = text;
  }

  /// Page coordinates of a world point.
  private screen(p: THREE.Vector3): THREE.Vector2 {
    const v = p.clone().project(this.camera);
    const r = this.canvas.getBoundingClientRect();
    return new THREE.Vector2(r.left + ((v.x + 1) / 2) * r.width, r.top + ((1 - v.y) / 2) * r.height);
  }

  /// The body bone nearest a page point: over each body's bone drawn from its joint to its
  /// parent's (the root's as its joint alone), within `PICK_PX`; null if none is that near.
  pick(x: number, y: number): string | null {
    const scene = this.scene();
    if (!scene) return null;
    const names = scene.joint_names(), parents = scene.parents(), pos = scene.joint_positions();
    const at = (j: number) => this.screen(new THREE.Vector3(pos[3 * j], pos[3 * j + 1], pos[3 * j + 2]));
    const click = new THREE.Vector2(x, y);
    let best: { bone: string; d: number } | null = null;
    for (const bone of this.bones) {
      const j = names.indexOf(bone);
      if (j < 0) continue;
      const a = at(j);
      const b = parents[j] >= 0 ? at(parents[j]) : a;
      const ab = b.clone().sub(a);
      const t = ab.lengthSq() > 0 ? THREE.MathUtils.clamp(click.clone().sub(a).dot(ab) / ab.lengthSq(), 0, 1) : 0;
      const d = a.clone().addScaledVector(ab, t).distanceTo(click);
      if (d < PICK_PX && (!best || d < best.d)) best = { bone, d };
    }
    return best?.bone ?? null;
  }

  /// Horizontal direction from the camera into the view (the push's direction).
  private direction(): number[] {
    const d = this.camera.getWorldDirection(new THREE.Vector3());
    d.y = 0;
    if (d.lengthSq() < 1e-8) d.set(0, 0, -1);
    return d.normalize().toArray();
  }

  /// Adds a push on `bone` at time `at` and opens the motion the server simulates with all of
  /// them; the server's error (which names the push) is shown instead when it refuses.
  async push(bone: string, at: number): Promise<void> {
    if (this.busy) return;
    const push: PagePush = { bone, direction: this.direction(), at, newtons: NEWTONS, seconds: SECONDS };
    this.busy = true;
    this.say(`physics: pushing ${bone} at ${at.toFixed(2)} s…`);
    try {
      const response = await fetch('/physics/push', {
        method: 'POST',
        // Without this header the server refuses; a page of another site cannot send it.
        headers: { 'X-Rigkit-Physics': 'push', 'Content-Type': 'application/json' },
        body: JSON.stringify({ pushes: [...this.pushes, push] }),
      });
      if (!response.ok) throw new Error(await response.text());
      const bytes = new Uint8Array(await response.arrayBuffer());
      this.pushes.push(push);
      this.received++;
      this.error = null;
      this.open(`pushed-${this.pushes.length}.physics.glb`, bytes, at);
      this.say(`physics: ${this.pushes.length} push(es), last on ${bone} at ${at.toFixed(2)} s`);
    } catch (e) {
      this.error = e instanceof Error ? e.message : String(e);
      this.say(`physics: ${this.error}`);
    } finally {
      this.busy = false;
    }
  }

  /// What the browser tests read and drive.
  hooks() {
    return {
      on: this.on,
      bones: () => this.bones,
      pushes: () => this.pushes,
      busy: () => this.busy,
      error: () => this.error,
      received: () => this.received,
      pick: (x: number, y: number) => this.pick(x, y),
      push: (bone: string, at: number) => this.push(bone, at),
      /// Moves the playhead to `t` and poses the character there (paused, for comparing poses).
      seek: (t: number) => {
        const scene = this.scene();
        if (!scene) return;
        scene.set_time(t);
        scene.evaluate();
        scene.pose();
      },
    };
  }
}
