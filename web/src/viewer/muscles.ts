// Muscles as wide lines (LineSegments2): one segment per pair of consecutive path points,
// coloured by activation. The instanced buffers are allocated once (and doubled if a frame
// needs more) and written in place: LineSegmentsGeometry.setPositions/setColors would allocate
// new buffers on every call.
import * as THREE from "three";
import { LineSegments2 } from "three/examples/jsm/lines/LineSegments2.js";
import { LineSegmentsGeometry } from "three/examples/jsm/lines/LineSegmentsGeometry.js";
import { LineMaterial } from "three/examples/jsm/lines/LineMaterial.js";
import { buildMuscleSegments } from "./muscle-paths.js";

export class MuscleLines {
  readonly material: LineMaterial;
  readonly group = new THREE.Group();
  private lines!: LineSegments2;
  private geometry!: LineSegmentsGeometry;
  private pos!: Float32Array;
  private col!: Float32Array;
  private cap = 0;
  segments = 0;
  error = "";
  grows = 0;

  constructor(capacitySegments: number, widthPx = 4) {
    this.material = new LineMaterial({ linewidth: widthPx, vertexColors: true, worldUnits: false });
    this.allocate(Math.max(16, capacitySegments));
  }

  get capacity(): number {
    return this.cap;
  }

  /** Sets the line width's reference resolution (the canvas size in pixels). */
  setResolution(width: number, height: number): void {
    this.material.resolution.set(width, height);
  }

  apply(points: ArrayLike<number>, counts: ArrayLike<number>, activations: ArrayLike<number>): void {
    let needed = 0;
    for (let i = 0; i < counts.length; i++) if (counts[i] > 1) needed += counts[i] - 1;
    if (needed > this.cap) {
      let cap = this.cap;
      while (cap < needed) cap *= 2;
      this.allocate(cap);
      this.grows++;
    }
    const r = buildMuscleSegments(points, counts, activations, this.pos, this.col, this.cap);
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

  private allocate(cap: number): void {
    if (this.lines) {
      this.group.remove(this.lines);
      this.geometry.dispose();
    }
    this.cap = cap;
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
