// Draws a rigkit Scene in one of two ways, both fed by rigkit:
// - CPU: one three.js mesh per rigkit mesh whose vertex buffers are overwritten every frame with
//   rigkit's skinned positions and normals (any method: LBS, DQS, CoR, rigid);
// - GPU (LBS): one three.js SkinnedMesh per skinned rigkit mesh, holding the bind-pose vertices
//   and rigkit's influences, whose bone matrices are rigkit's skinning palette (bones with
//   identity inverses, bind matrix identity), so three.js's skinning shader does only the
//   weighted sum; meshes without skin follow rigkit's node matrix.
// Plus a line overlay of the skeleton. three.js's animation system is never used.
import * as THREE from 'three';
import type { Scene } from './wasm/rigkit_wasm.js';

const colours = [0xd8b48c, 0x8cb4d8, 0xb4d88c, 0xd88cb4];

/// The GPU-path object of one rigkit mesh: skinned by a palette, or following its node.
type GpuMesh = { kind: 'skinned'; mesh: THREE.SkinnedMesh; skin: number } | { kind: 'node'; mesh: THREE.Mesh };

export class CharacterView {
  readonly group = new THREE.Group();
  private cpu: { mesh: THREE.Mesh; hasNormals: boolean }[] = [];
  /// Per rigkit mesh; null where the GPU path cannot draw it (more than 4 influences).
  private gpuMeshes: (GpuMesh | null)[] = [];
  /// Per rigkit skin: bones whose world matrices are set to the palette.
  private skeletons: THREE.Skeleton[] = [];
  private bones: THREE.LineSegments;
  private pairs: [number, number][] = [];
  private onGpu = false;

  constructor(readonly scene: Scene) {
    scene.pose();
    for (let s = 0; s < scene.skin_count(); s++) {
      const n = scene.palette(s).length / 16;
      const bones = Array.from({ length: n }, () => {
        const b = new THREE.Bone();
        b.matrixAutoUpdate = false;
        b.matrixWorldAutoUpdate = false;
        return b;
      });
      this.skeletons.push(new THREE.Skeleton(bones, bones.map(() => new THREE.Matrix4())));
    }
    for (let m = 0; m < scene.mesh_count(); m++) {
      const material = new THREE.MeshStandardMaterial({ color: colours[m % colours.length], roughness: 0.7, side: THREE.DoubleSide });
      const index = new THREE.BufferAttribute(scene.mesh_indices(m), 1);
      const geometry = new THREE.BufferGeometry();
      const positions = scene.positions(m);
      const normals = scene.normals(m);
      geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3).setUsage(THREE.DynamicDrawUsage));
      const hasNormals = normals.length === positions.length;
      geometry.setAttribute('normal', new THREE.BufferAttribute(hasNormals ? normals : new Float32Array(positions.length), 3).setUsage(THREE.DynamicDrawUsage));
      geometry.setIndex(index);
      const mesh = new THREE.Mesh(geometry, material);
      mesh.frustumCulled = false;
      this.group.add(mesh);
      this.cpu.push({ mesh, hasNormals });
      this.gpuMeshes.push(this.gpuMesh(m, index, material));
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

  /// The bind-pose geometry of mesh `m` for the GPU path, or null if three.js cannot skin it.
  private gpuMesh(m: number, index: THREE.BufferAttribute, material: THREE.Material): GpuMesh | null {
    const scene = this.scene;
    const skin = scene.mesh_skin(m);
    if (skin >= 0 && scene.influence_width(m) !== 4) return null;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(scene.rest_positions(m), 3));
    const normals = scene.rest_normals(m);
    geometry.setIndex(index);
    if (normals.length === 3 * geometry.getAttribute('position').count) geometry.setAttribute('normal', new THREE.BufferAttribute(normals, 3));
    else geometry.computeVertexNormals();
    let gpu: GpuMesh;
    if (skin >= 0) {
      geometry.setAttribute('skinIndex', new THREE.Uint16BufferAttribute(scene.influence_joints(m), 4));
      geometry.setAttribute('skinWeight', new THREE.Float32BufferAttribute(scene.influence_weights(m), 4));
      const mesh = new THREE.SkinnedMesh(geometry, material);
      mesh.bindMode = THREE.DetachedBindMode;
      mesh.bind(this.skeletons[skin], new THREE.Matrix4());
      gpu = { kind: 'skinned', mesh, skin };
    } else {
      const mesh = new THREE.Mesh(geometry, material);
      mesh.matrixAutoUpdate = false;
      gpu = { kind: 'node', mesh };
    }
    gpu.mesh.frustumCulled = false;
    gpu.mesh.visible = false;
    this.group.add(gpu.mesh);
    return gpu;
  }

  get vertexCount(): number {
    return this.scene.vertex_count();
  }

  set skeletonVisible(v: boolean) {
    this.bones.visible = v;
  }

  /// Whether some mesh needs rigkit's CPU skinning even when drawing on the GPU.
  get gpuNeedsCpu(): boolean {
    return this.gpuMeshes.some((g) => g === null);
  }

  /// Rigkit meshes three.js skins on the GPU (with a palette), and those drawn from rigkit's
  /// CPU output on the GPU path.
  get gpuCounts(): { skinned: number; node: number; cpu: number } {
    const n = (k: string) => this.gpuMeshes.filter((g) => (g?.kind ?? 'cpu') === k).length;
    return { skinned: n('skinned'), node: n('node'), cpu: n('cpu') };
  }

  /// Shows the GPU path (true) or the CPU path.
  set gpu(on: boolean) {
    this.onGpu = on;
    this.cpu.forEach(({ mesh }, m) => {
      const g = this.gpuMeshes[m];
      mesh.visible = !on || g === null;
      if (g) g.mesh.visible = on;
    });
  }

  get gpu(): boolean {
    return this.onGpu;
  }

  /// The SkinnedMesh of rigkit mesh `m` (for the cross-check), or null.
  skinnedMesh(m: number): THREE.SkinnedMesh | null {
    const g = this.gpuMeshes[m];
    return g?.kind === 'skinned' ? g.mesh : null;
  }

  /// Copies what rigkit computed last into three.js: palettes and node matrices on the GPU path
  /// (after `scene.pose()` or `scene.skin()`), skinned vertices on the CPU path (after
  /// `scene.skin()`).
  update(): void {
    if (this.onGpu) this.updatePalettes();
    this.cpu.forEach(({ mesh, hasNormals }, m) => {
      if (!mesh.visible) return;
      const geometry = mesh.geometry;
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

  /// rigkit's palettes into the bones' world matrices (three.js's Skeleton.update then uploads
  /// bone × identity inverse = the palette), and node matrices into the meshes without skin.
  updatePalettes(): void {
    this.skeletons.forEach((skeleton, s) => {
      const palette = this.scene.palette(s);
      skeleton.bones.forEach((b, i) => b.matrixWorld.fromArray(palette, 16 * i));
    });
    this.gpuMeshes.forEach((g, m) => {
      if (g?.kind === 'node') g.mesh.matrix.fromArray(this.scene.mesh_node_matrix(m));
    });
  }

  /// Colours every mesh by the weight skeleton joint `joint` has on its vertices (blue 0, green
  /// 0.5, red 1; `scene.bone_weights`), or back to its plain colour when `joint` is negative.
  showWeights(joint: number): void {
    this.cpu.forEach(({ mesh }, m) => {
      const material = mesh.material as THREE.MeshStandardMaterial;
      const gpu = this.gpuMeshes[m]?.mesh.geometry;
      if (joint < 0) {
        mesh.geometry.deleteAttribute('color');
        gpu?.deleteAttribute('color');
        material.vertexColors = false;
        material.color.set(colours[m % colours.length]);
      } else {
        const w = this.scene.bone_weights(m, joint);
        const c = new Float32Array(3 * w.length);
        for (let i = 0; i < w.length; i++) {
          const x = Math.min(Math.max(w[i], 0), 1);
          c.set([Math.min(1, 2 * x), 1 - Math.abs(2 * x - 1), Math.min(1, 2 - 2 * x)], 3 * i);
        }
        const colour = new THREE.BufferAttribute(c, 3);
        mesh.geometry.setAttribute('color', colour);
        gpu?.setAttribute('color', colour);
        material.vertexColors = true;
        material.color.set(0xffffff);
      }
      material.needsUpdate = true;
    });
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
    for (const s of this.skeletons) s.dispose();
    this.scene.free();
  }
}
