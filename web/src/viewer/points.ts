// Measured points (labeled in one colour, unlabeled/ghost in another) and the model's
// estimated markers, as instanced spheres. Capacity grows by doubling when a frame brings more
// points than ever before (rare); otherwise a frame only rewrites matrices and colours.
import * as THREE from "three";
import { PALETTE } from "./palette.js";

const ZERO = new THREE.Matrix4().makeScale(0, 0, 0);

export class PointCloud {
  mesh: THREE.InstancedMesh;
  readonly group = new THREE.Group();
  private readonly radius: number;
  private readonly geometry: THREE.BufferGeometry;
  private readonly material: THREE.Material;
  private readonly m = new THREE.Matrix4();
  private readonly colorA: THREE.Color;
  private readonly colorB: THREE.Color;
  /** Last frame's counts. */
  shown = 0;
  labeled = 0;
  unlabeled = 0;
  /** How often the buffers had to grow (0 after the first frames is the steady state). */
  grows = 0;

  /** colorA: points with label ≥ 0 (or all, without labels); colorB: label −1. */
  constructor(capacity: number, radius: number, colorA: number, colorB: number = colorA) {
    this.radius = radius;
    this.colorA = new THREE.Color(colorA);
    this.colorB = new THREE.Color(colorB);
    this.geometry = new THREE.IcosahedronGeometry(1, 0); // 20 triangles: a few pixels on screen
    this.material = new THREE.MeshLambertMaterial({ color: 0xffffff });
    this.mesh = this.makeMesh(Math.max(1, capacity));
    this.group.add(this.mesh);
  }

  get capacity(): number {
    return this.mesh.instanceMatrix.count;
  }

  /** xyz: 3 per point; labels: one per point (−1: unlabeled), or empty for "all labeled". */
  apply(xyz: ArrayLike<number>, labels: ArrayLike<number> = []): void {
    const n = Math.floor(xyz.length / 3);
    if (n > this.capacity) this.grow(n);
    const mesh = this.mesh;
    let labeled = 0;
    let shown = 0;
    for (let i = 0; i < n; i++) {
      const x = xyz[3 * i];
      const y = xyz[3 * i + 1];
      const z = xyz[3 * i + 2];
      if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z))) {
        mesh.setMatrixAt(i, ZERO); // unseen (NaN): not drawn
        continue;
      }
      shown++;
      this.m.makeScale(this.radius, this.radius, this.radius).setPosition(x, y, z);
      mesh.setMatrixAt(i, this.m);
      const isLabeled = labels.length !== n || labels[i] >= 0;
      if (isLabeled) labeled++;
      mesh.setColorAt(i, isLabeled ? this.colorA : this.colorB);
    }
    mesh.count = n;
    mesh.instanceMatrix.needsUpdate = true;
    if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
    this.shown = shown;
    this.labeled = labeled;
    this.unlabeled = shown - labeled;
  }

  private makeMesh(capacity: number): THREE.InstancedMesh {
    const mesh = new THREE.InstancedMesh(this.geometry, this.material, capacity);
    mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    mesh.setColorAt(0, this.colorA); // creates instanceColor for `capacity` instances
    mesh.instanceColor!.setUsage(THREE.DynamicDrawUsage);
    mesh.frustumCulled = false;
    mesh.count = 0;
    return mesh;
  }

  private grow(n: number): void {
    let cap = this.capacity;
    while (cap < n) cap *= 2;
    this.group.remove(this.mesh);
    this.mesh.dispose();
    this.mesh = this.makeMesh(cap);
    this.group.add(this.mesh);
    this.grows++;
  }
}

export function measuredPoints(capacity = 64): PointCloud {
  return new PointCloud(capacity, 0.012, PALETTE.point, PALETTE.ghost);
}

export function estimatedMarkers(capacity: number): PointCloud {
  return new PointCloud(capacity, 0.009, PALETTE.marker);
}
