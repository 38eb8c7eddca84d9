// Draws a rigkit Scene: one three.js mesh per rigkit mesh, whose vertex buffers are overwritten
// every frame with rigkit's skinned positions and normals, and a line overlay of the skeleton.
// three.js's own skinning and animation system are never used.
import * as THREE from 'three';
import type { Scene } from './wasm/rigkit_wasm.js';

export class CharacterView {
  readonly group = new THREE.Group();
  private meshes: { geometry: THREE.BufferGeometry; hasNormals: boolean }[] = [];
  private bones: THREE.LineSegments;
  private pairs: [number, number][] = [];

  constructor(readonly scene: Scene) {
    const palette = [0xd8b48c, 0x8cb4d8, 0xb4d88c, 0xd88cb4];
    for (let m = 0; m < scene.mesh_count(); m++) {
      const geometry = new THREE.BufferGeometry();
      const positions = scene.positions(m);
      const normals = scene.normals(m);
      geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3).setUsage(THREE.DynamicDrawUsage));
      const hasNormals = normals.length === positions.length;
      geometry.setAttribute('normal', new THREE.BufferAttribute(hasNormals ? normals : new Float32Array(positions.length), 3).setUsage(THREE.DynamicDrawUsage));
      geometry.setIndex(new THREE.BufferAttribute(scene.mesh_indices(m), 1));
      const material = new THREE.MeshStandardMaterial({ color: palette[m % palette.length], roughness: 0.7, side: THREE.DoubleSide });
      const mesh = new THREE.Mesh(geometry, material);
      mesh.frustumCulled = false;
      this.group.add(mesh);
      this.meshes.push({ geometry, hasNormals });
    }
    const parents = scene.parents();
    for (let j = 0; j < parents.length; j++) {
      if (parents[j] >= 0 && scene.joint_is_bone(j) && scene.joint_is_bone(parents[j])) this.pairs.push([parents[j], j]);
    }
    const lines = new THREE.BufferGeometry();
    lines.setAttribute('position', new THREE.BufferAttribute(new Float32Array(this.pairs.length * 6), 3).setUsage(THREE.DynamicDrawUsage));
    this.bones = new THREE.LineSegments(lines, new THREE.LineBasicMaterial({ color: 0x44ff88, depthTest: false }));
    this.bones.renderOrder = 1;
    this.bones.frustumCulled = false;
    this.group.add(this.bones);
  }

  get vertexCount(): number {
    return this.scene.vertex_count();
  }

  set skeletonVisible(v: boolean) {
    this.bones.visible = v;
  }

  /// Copies the last `scene.skin()` into the GPU buffers.
  update(): void {
    this.meshes.forEach(({ geometry, hasNormals }, m) => {
      const position = geometry.getAttribute('position') as THREE.BufferAttribute;
      (position.array as Float32Array).set(this.scene.positions(m));
      position.needsUpdate = true;
      if (hasNormals) {
        const normal = geometry.getAttribute('normal') as THREE.BufferAttribute;
        (normal.array as Float32Array).set(this.scene.normals(m));
        normal.needsUpdate = true;
      } else {
        geometry.computeVertexNormals();
      }
    });
    const joints = this.scene.joint_positions();
    const line = this.bones.geometry.getAttribute('position') as THREE.BufferAttribute;
    const a = line.array as Float32Array;
    this.pairs.forEach(([p, c], k) => {
      a.set(joints.subarray(3 * p, 3 * p + 3), 6 * k);
      a.set(joints.subarray(3 * c, 3 * c + 3), 6 * k + 3);
    });
    line.needsUpdate = true;
  }

  /// Box around the drawn meshes and joints (for framing the camera).
  bounds(): THREE.Box3 {
    const box = new THREE.Box3();
    const add = (a: Float32Array) => {
      for (let i = 0; i + 2 < a.length; i += 3) box.expandByPoint(new THREE.Vector3(a[i], a[i + 1], a[i + 2]));
    };
    for (let m = 0; m < this.scene.mesh_count(); m++) add(this.scene.positions(m));
    if (this.scene.mesh_count() === 0) add(this.scene.joint_positions());
    return box;
  }

  dispose(): void {
    this.group.traverse((o) => {
      if (o instanceof THREE.Mesh || o instanceof THREE.LineSegments) {
        o.geometry.dispose();
        (o.material as THREE.Material).dispose();
      }
    });
    this.scene.free();
  }
}
