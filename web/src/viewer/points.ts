// Measured points (labeled in one colour, unlabeled/ghost in another) and the model's
// estimated markers, as round point sprites (GL_POINTS: one vertex per marker, one draw call)
// sized in world units. Instanced spheres would cost far more in software GL, where every
// instance is a separate draw. Capacity grows by doubling when a frame brings more points than
// ever before (rare); otherwise a frame only rewrites the position and colour buffers.
import * as THREE from "three";
import { PALETTE } from "./palette.js";

/** A shaded disc (brighter in the middle, like a small ball), its outside transparent. */
function discTexture(size = 32): THREE.DataTexture {
  const data = new Uint8Array(4 * size * size);
  for (let y = 0; y < size; y++) {
    for (let x = 0; x < size; x++) {
      const u = (2 * (x + 0.5)) / size - 1;
      const v = (2 * (y + 0.5)) / size - 1;
      const r2 = u * u + v * v;
      const shade = Math.round(255 * (1 - 0.45 * r2 + 0.15 * Math.max(0, v)));
      const i = 4 * (y * size + x);
      data[i] = data[i + 1] = data[i + 2] = Math.max(0, Math.min(255, shade));
      data[i + 3] = r2 <= 1 ? 255 : 0;
    }
  }
  const t = new THREE.DataTexture(data, size, size);
  t.needsUpdate = true;
  return t;
}

let sharedDisc: THREE.DataTexture | null = null;

export class PointCloud {
  readonly group = new THREE.Group();
  points!: THREE.Points;
  private position!: THREE.BufferAttribute;
  private color!: THREE.BufferAttribute;
  private readonly material: THREE.PointsMaterial;
  private readonly colorA: THREE.Color;
  private readonly colorB: THREE.Color;
  private cap = 0;
  /** Last frame's counts. */
  shown = 0;
  labeled = 0;
  unlabeled = 0;
  /** How often the buffers had to grow (0 after the first frames is the steady state). */
  grows = 0;

  /** colorA: points with label ≥ 0 (or all, without labels); colorB: label −1. radius in m. */
  constructor(capacity: number, radius: number, colorA: number, colorB: number = colorA) {
    this.colorA = new THREE.Color(colorA);
    this.colorB = new THREE.Color(colorB);
    sharedDisc ??= discTexture();
    this.material = new THREE.PointsMaterial({
      size: 2 * radius, sizeAttenuation: true, vertexColors: true, map: sharedDisc, alphaTest: 0.5,
    });
    this.allocate(Math.max(1, capacity));
  }

  get capacity(): number {
    return this.cap;
  }

  /** The drawn points' positions and colours (3 floats each), for tests. */
  get buffers(): { positions: Float32Array; colors: Float32Array } {
    return { positions: this.position.array as Float32Array, colors: this.color.array as Float32Array };
  }

  /**
   * xyz: 3 per point; labels: one per point (−1: unlabeled), or empty for "all labeled".
   * Points that are not finite (unseen) are left out; the rest are drawn in order.
   */
  apply(xyz: ArrayLike<number>, labels: ArrayLike<number> = []): void {
    const n = Math.floor(xyz.length / 3);
    if (n > this.cap) this.grow(n);
    const pos = this.position.array as Float32Array;
    const col = this.color.array as Float32Array;
    let shown = 0;
    let labeled = 0;
    for (let i = 0; i < n; i++) {
      const x = xyz[3 * i];
      const y = xyz[3 * i + 1];
      const z = xyz[3 * i + 2];
      if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z))) continue;
      const isLabeled = labels.length !== n || labels[i] >= 0;
      if (isLabeled) labeled++;
      const c = isLabeled ? this.colorA : this.colorB;
      const o = 3 * shown;
      pos[o] = x;
      pos[o + 1] = y;
      pos[o + 2] = z;
      col[o] = c.r;
      col[o + 1] = c.g;
      col[o + 2] = c.b;
      shown++;
    }
    this.points.geometry.setDrawRange(0, shown);
    this.position.needsUpdate = true;
    this.color.needsUpdate = true;
    this.shown = shown;
    this.labeled = labeled;
    this.unlabeled = shown - labeled;
  }

  private allocate(cap: number): void {
    if (this.points) {
      this.group.remove(this.points);
      this.points.geometry.dispose();
    }
    this.cap = cap;
    const geo = new THREE.BufferGeometry();
    this.position = new THREE.BufferAttribute(new Float32Array(3 * cap), 3).setUsage(THREE.DynamicDrawUsage);
    this.color = new THREE.BufferAttribute(new Float32Array(3 * cap), 3).setUsage(THREE.DynamicDrawUsage);
    geo.setAttribute("position", this.position);
    geo.setAttribute("color", this.color);
    geo.setDrawRange(0, 0);
    this.points = new THREE.Points(geo, this.material);
    this.points.frustumCulled = false; // the bounds would be stale
    this.group.add(this.points);
  }

  private grow(n: number): void {
    let cap = this.cap;
    while (cap < n) cap *= 2;
    this.allocate(cap);
    this.grows++;
  }
}

export function measuredPoints(capacity = 64): PointCloud {
  return new PointCloud(capacity, 0.012, PALETTE.point, PALETTE.ghost);
}

export function estimatedMarkers(capacity: number): PointCloud {
  return new PointCloud(capacity, 0.009, PALETTE.marker);
}
