// Draws a rigkit Crowd: one instanced cylinder per agent, moved every step to rigkit's positions,
// and the obstacles as lines. Crowd x, y map to three.js x, z.
import * as THREE from 'three';
import type { Crowd } from './wasm/rigkit_wasm.js';

export class CrowdView {
  readonly group = new THREE.Group();
  private agents: THREE.InstancedMesh;
  private radii: Float32Array;
  private matrix = new THREE.Matrix4();

  constructor(readonly crowd: Crowd) {
    const n = crowd.len();
    this.radii = crowd.radii();
    const body = new THREE.CylinderGeometry(1, 1, 1.7, 12);
    body.translate(0, 0.85, 0);
    this.agents = new THREE.InstancedMesh(body, new THREE.MeshStandardMaterial({ color: 0xffffff }), n);
    this.agents.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.agents.frustumCulled = false;
    const color = new THREE.Color();
    for (let i = 0; i < n; i++) this.agents.setColorAt(i, color.setHSL((i / n) % 1, 0.6, 0.55));
    this.group.add(this.agents);
    const seg = crowd.obstacle_segments();
    if (seg.length > 0) {
      const p = new Float32Array((seg.length / 4) * 6);
      for (let k = 0; k < seg.length / 4; k++) p.set([seg[4 * k], 0.05, seg[4 * k + 1], seg[4 * k + 2], 0.05, seg[4 * k + 3]], 6 * k);
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(p, 3));
      this.group.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0xff6644 })));
    }
    this.update();
  }

  update(): void {
    const p = this.crowd.positions();
    for (let i = 0; i < this.radii.length; i++) {
      const r = this.radii[i];
      this.matrix.makeScale(r, Math.max(r, 0.3), r).setPosition(p[2 * i], 0, p[2 * i + 1]);
      this.agents.setMatrixAt(i, this.matrix);
    }
    this.agents.instanceMatrix.needsUpdate = true;
  }

  bounds(): THREE.Box3 {
    const p = this.crowd.positions();
    const box = new THREE.Box3();
    for (let i = 0; i < p.length; i += 2) box.expandByPoint(new THREE.Vector3(p[i], 0, p[i + 1]));
    return box;
  }

  dispose(): void {
    this.agents.geometry.dispose();
    (this.agents.material as THREE.Material).dispose();
    this.crowd.free();
  }
}
