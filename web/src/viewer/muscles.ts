// Muscles as wide lines (LineSegments2, on a GPU) or camera-facing ribbons shaded like tubes
// (software GL): one segment per pair of consecutive path points, coloured by activation, each
// segment's muscle kept for picking. The instanced buffers are allocated once (and doubled if a
// frame needs more) and written in place: LineSegmentsGeometry.setPositions/setColors would
// allocate new buffers on every call.
import * as THREE from "three";
import { LineSegments2 } from "three/examples/jsm/lines/LineSegments2.js";
import { LineSegmentsGeometry } from "three/examples/jsm/lines/LineSegmentsGeometry.js";
import { LineMaterial } from "three/examples/jsm/lines/LineMaterial.js";
import { buildMuscleSegments } from "./muscle-paths.js";

/** Segment capacity for paths of `counts` points: `cap`, doubled until it holds them all. */
function grownCapacity(counts: ArrayLike<number>, cap: number): number {
  let needed = 0;
  for (let i = 0; i < counts.length; i++) if (counts[i] > 1) needed += counts[i] - 1;
  while (cap < needed) cap *= 2;
  return cap;
}

export class MuscleLines {
  readonly material: LineMaterial;
  readonly group = new THREE.Group();
  private lines!: LineSegments2;
  private geometry!: LineSegmentsGeometry;
  private pos!: Float32Array;
  private col!: Float32Array;
  /** Muscle index of each drawn segment. */
  segmentMuscle = new Uint16Array(0);
  private cap = 0;
  segments = 0;
  error = "";
  grows = 0;

  /** width: in pixels, or in metres with worldUnits (one width for all: LineMaterial has no per-segment width). */
  constructor(capacitySegments: number, private readonly width = 4, private readonly worldUnits = false) {
    this.material = new LineMaterial({ linewidth: width, vertexColors: true, worldUnits });
    this.allocate(Math.max(16, capacitySegments));
  }

  /** Half the drawn width of a muscle in metres (in pixel mode: about 1 cm), for picking. */
  halfWidth(_muscle?: number): number {
    return this.worldUnits ? this.width / 2 : 0.005;
  }

  get capacity(): number {
    return this.cap;
  }

  /** Sets the line width's reference resolution (the canvas size in pixels). */
  setResolution(width: number, height: number): void {
    this.material.resolution.set(width, height);
  }

  apply(points: ArrayLike<number>, counts: ArrayLike<number>, activations: ArrayLike<number>): void {
    const cap = grownCapacity(counts, this.cap);
    if (cap > this.cap) {
      this.allocate(cap);
      this.grows++;
    }
    const r = buildMuscleSegments(points, counts, activations, this.pos, this.col, this.cap, this.segmentMuscle);
    this.segments = r.segments;
    this.error = r.error;
    this.geometry.instanceCount = r.segments;
    const start = this.geometry.attributes.instanceStart as THREE.InterleavedBufferAttribute;
    const color = this.geometry.attributes.instanceColorStart as THREE.InterleavedBufferAttribute;
    start.data.needsUpdate = true;
    color.data.needsUpdate = true;
    this.lines.visible = r.segments > 0;
  }

  /** The segment buffers (6 floats per segment: start xyz, end xyz), for tests. */
  get buffers(): { positions: Float32Array; colors: Float32Array } {
    return { positions: this.pos, colors: this.col };
  }

  beforeRender(): void {}

  private allocate(cap: number): void {
    if (this.lines) {
      this.group.remove(this.lines);
      this.geometry.dispose();
    }
    this.cap = cap;
    this.segmentMuscle = new Uint16Array(cap);
    this.geometry = new LineSegmentsGeometry();
    // One call each at full size creates the interleaved buffers we then write in place.
    this.geometry.setPositions(new Float32Array(6 * cap));
    this.geometry.setColors(new Float32Array(6 * cap));
    const start = this.geometry.attributes.instanceStart as THREE.InterleavedBufferAttribute;
    const color = this.geometry.attributes.instanceColorStart as THREE.InterleavedBufferAttribute;
    (start.data as THREE.InstancedInterleavedBuffer).setUsage(THREE.DynamicDrawUsage);
    (color.data as THREE.InstancedInterleavedBuffer).setUsage(THREE.DynamicDrawUsage);
    this.pos = start.data.array as Float32Array;
    this.col = color.data.array as Float32Array;
    this.geometry.instanceCount = 0;
    this.lines = new LineSegments2(this.geometry, this.material);
    this.lines.frustumCulled = false; // bounds were computed for the zero buffers
    this.lines.visible = false;
    this.group.add(this.lines);
  }
}

/** Brightness across a ribbon: dark edges, a bright middle, so that a flat ribbon reads as a tube. */
function tubeTexture(size = 32): THREE.DataTexture {
  const data = new Uint8Array(4 * size);
  for (let i = 0; i < size; i++) {
    const u = (2 * (i + 0.5)) / size - 1;
    const shade = Math.round(255 * (0.5 + 0.5 * Math.sqrt(Math.max(0, 1 - u * u))));
    data[4 * i] = data[4 * i + 1] = data[4 * i + 2] = shade;
    data[4 * i + 3] = 255;
  }
  const t = new THREE.DataTexture(data, size, 1);
  t.magFilter = THREE.LinearFilter;
  t.minFilter = THREE.LinearFilter;
  t.needsUpdate = true;
  return t;
}

/**
 * Muscles as camera-facing ribbons in metres (one width, or one per muscle), shaded across
 * their width like tubes: one non-instanced triangle list rebuilt on the CPU for each render
 * (6 vertices per segment). Used in software GL, where each LineSegments2 instance costs about
 * as much as a draw call (≈ 6 ms per frame for 200 muscle segments in SwiftShader); on a GPU
 * the wide lines above are used.
 */
export class MuscleRibbons {
  readonly group = new THREE.Group();
  private mesh!: THREE.Mesh;
  private position!: THREE.BufferAttribute;
  private color!: THREE.BufferAttribute;
  private seg!: Float32Array; // segment ends, 6 per segment
  private segCol!: Float32Array;
  /** Muscle index of each drawn segment. */
  segmentMuscle = new Uint16Array(0);
  private cap = 0;
  private readonly material: THREE.MeshBasicMaterial;
  private readonly d = new THREE.Vector3();
  private readonly v = new THREE.Vector3();
  private readonly side = new THREE.Vector3();
  private dirty = false;
  private readonly lastCamera = new THREE.Vector3(NaN, NaN, NaN);
  segments = 0;
  error = "";
  grows = 0;

  /** width: of every muscle (m), unless `widths` gives one per muscle (m). */
  constructor(capacitySegments: number, readonly width = 0.01, private readonly widths: Float32Array | null = null, tube = false) {
    this.material = new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.DoubleSide, ...(tube ? { map: tubeTexture() } : {}) });
    this.allocate(Math.max(16, capacitySegments));
  }

  /** Half the drawn width of muscle m (m). */
  halfWidth(m: number): number {
    return (this.widths && m < this.widths.length ? this.widths[m] : this.width) / 2;
  }

  get capacity(): number {
    return this.cap;
  }

  setResolution(): void {}

  get buffers(): { positions: Float32Array; colors: Float32Array } {
    return { positions: this.seg, colors: this.segCol };
  }

  apply(points: ArrayLike<number>, counts: ArrayLike<number>, activations: ArrayLike<number>): void {
    const cap = grownCapacity(counts, this.cap);
    if (cap > this.cap) {
      this.allocate(cap);
      this.grows++;
    }
    const r = buildMuscleSegments(points, counts, activations, this.seg, this.segCol, this.cap, this.segmentMuscle);
    this.segments = r.segments;
    this.error = r.error;
    this.mesh.visible = r.segments > 0;
    this.dirty = true;
  }

  /** Turns the ribbons to face the camera; cheap to call every render. */
  beforeRender(camera: THREE.Camera): void {
    if (!this.dirty && camera.position.equals(this.lastCamera)) return;
    this.dirty = false;
    this.lastCamera.copy(camera.position);
    const pos = this.position.array as Float32Array;
    const col = this.color.array as Float32Array;
    const cam = camera.position;
    for (let k = 0; k < this.segments; k++) {
      const h = this.halfWidth(this.segmentMuscle[k]);
      const o = 6 * k;
      const ax = this.seg[o], ay = this.seg[o + 1], az = this.seg[o + 2];
      const bx = this.seg[o + 3], by = this.seg[o + 4], bz = this.seg[o + 5];
      this.d.set(bx - ax, by - ay, bz - az);
      const len = this.d.length();
      if (len > 1e-9) this.d.divideScalar(len);
      this.v.set(cam.x - ax, cam.y - ay, cam.z - az);
      this.side.crossVectors(this.d, this.v).normalize().multiplyScalar(h);
      // Each end pushed out by half the width, so that consecutive segments overlap at bends.
      const ex = this.d.x * h, ey = this.d.y * h, ez = this.d.z * h;
      const a0x = ax - ex - this.side.x, a0y = ay - ey - this.side.y, a0z = az - ez - this.side.z;
      const a1x = ax - ex + this.side.x, a1y = ay - ey + this.side.y, a1z = az - ez + this.side.z;
      const b0x = bx + ex - this.side.x, b0y = by + ey - this.side.y, b0z = bz + ez - this.side.z;
      const b1x = bx + ex + this.side.x, b1y = by + ey + this.side.y, b1z = bz + ez + this.side.z;
      const p = 18 * k;
      pos[p] = a0x; pos[p + 1] = a0y; pos[p + 2] = a0z;
      pos[p + 3] = a1x; pos[p + 4] = a1y; pos[p + 5] = a1z;
      pos[p + 6] = b1x; pos[p + 7] = b1y; pos[p + 8] = b1z;
      pos[p + 9] = a0x; pos[p + 10] = a0y; pos[p + 11] = a0z;
      pos[p + 12] = b1x; pos[p + 13] = b1y; pos[p + 14] = b1z;
      pos[p + 15] = b0x; pos[p + 16] = b0y; pos[p + 17] = b0z;
      for (let q = 0; q < 6; q++) {
        col[p + 3 * q] = this.segCol[o];
        col[p + 3 * q + 1] = this.segCol[o + 1];
        col[p + 3 * q + 2] = this.segCol[o + 2];
      }
    }
    this.mesh.geometry.setDrawRange(0, 6 * this.segments);
    this.position.needsUpdate = true;
    this.color.needsUpdate = true;
  }

  private allocate(cap: number): void {
    if (this.mesh) {
      this.group.remove(this.mesh);
      this.mesh.geometry.dispose();
    }
    this.cap = cap;
    this.seg = new Float32Array(6 * cap);
    this.segCol = new Float32Array(6 * cap);
    this.segmentMuscle = new Uint16Array(cap);
    const geo = new THREE.BufferGeometry();
    this.position = new THREE.BufferAttribute(new Float32Array(18 * cap), 3).setUsage(THREE.DynamicDrawUsage);
    this.color = new THREE.BufferAttribute(new Float32Array(18 * cap), 3).setUsage(THREE.DynamicDrawUsage);
    // Across the ribbon: u = 0 on the −side edge, 1 on the +side (the vertex order is fixed).
    const uv = new Float32Array(12 * cap);
    const U = [0, 1, 1, 0, 1, 0];
    for (let k = 0; k < cap; k++) for (let q = 0; q < 6; q++) uv[12 * k + 2 * q] = U[q];
    geo.setAttribute("position", this.position);
    geo.setAttribute("color", this.color);
    geo.setAttribute("uv", new THREE.BufferAttribute(uv, 2));
    geo.setDrawRange(0, 0);
    this.mesh = new THREE.Mesh(geo, this.material);
    this.mesh.frustumCulled = false;
    this.mesh.visible = false;
    this.group.add(this.mesh);
    this.dirty = true;
  }
}

export type MuscleStyle = "lines" | "ribbons";
export type MuscleDrawable = MuscleLines | MuscleRibbons;

/**
 * A muscle's drawn width (m) from its maximum isometric force: its cross-section grows with the
 * force, its diameter with the root (about half the anatomical one, as muscles overlap);
 * 1.4 cm when the model gives no force.
 */
export function muscleWidth(maxIsometricForce: number): number {
  if (!(maxIsometricForce > 0)) return 0.014;
  return Math.min(0.03, Math.max(0.008, 0.0007 * Math.sqrt(maxIsometricForce)));
}
