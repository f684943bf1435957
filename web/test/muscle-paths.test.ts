import { describe, expect, it } from "vitest";
import { decodeServerMessage } from "../src/app/connection.js";
import { activationColor, UNKNOWN_RGB } from "../src/viewer/colormap.js";
import { buildMuscleSegments, countMuscleSegments } from "../src/viewer/muscle-paths.js";
import { frame, frameBytes } from "./fixtures.js";

function decoded(extra: Parameters<typeof frame>[0] = {}) {
  const m = decodeServerMessage(frameBytes(frame(extra)));
  if (m.kind.case !== "frame") throw new Error("not a frame");
  return m.kind.value;
}

describe("muscle paths from a frame", () => {
  it("splits muscle_points by muscle_point_counts into consecutive segments", () => {
    const f = decoded(); // muscle 0: 3 points, muscle 1: 2 points
    expect(countMuscleSegments(f.musclePoints, f.musclePointCounts)).toBe(3);
    const pos = new Float32Array(6 * 8);
    const col = new Float32Array(6 * 8);
    const r = buildMuscleSegments(f.musclePoints, f.musclePointCounts, f.muscleActivations, pos, col, 8);
    expect(r).toEqual({ segments: 3, error: "" });
    expect(Array.from(pos.slice(0, 18))).toEqual([
      0, 0, 1, 0, 0, 0.5, // muscle 0, points 0→1
      0, 0, 0.5, 0, 0, 0, // muscle 0, points 1→2
      1, 0, 1, 1, 0, 0, //   muscle 1, points 0→1 (no segment across muscles)
    ]);
  });

  it("colours each segment by its muscle's activation, both ends alike", () => {
    const f = decoded({ muscleActivations: [0.25, 0.9] });
    const pos = new Float32Array(6 * 4);
    const col = new Float32Array(6 * 4);
    buildMuscleSegments(f.musclePoints, f.musclePointCounts, f.muscleActivations, pos, col, 4);
    const c0 = new Float32Array(3);
    const c1 = new Float32Array(3);
    activationColor(f.muscleActivations[0], c0); // float32 on the wire
    activationColor(f.muscleActivations[1], c1);
    for (const seg of [0, 1]) {
      expect(Array.from(col.slice(6 * seg, 6 * seg + 3))).toEqual(Array.from(c0));
      expect(Array.from(col.slice(6 * seg + 3, 6 * seg + 6))).toEqual(Array.from(c0));
    }
    expect(Array.from(col.slice(12, 15))).toEqual(Array.from(c1));
  });

  it("draws muscles without an activation in grey", () => {
    const f = decoded({ muscleActivations: [0.5] });
    const pos = new Float32Array(24);
    const col = new Float32Array(24);
    buildMuscleSegments(f.musclePoints, f.musclePointCounts, f.muscleActivations, pos, col, 4);
    expect(Array.from(col.slice(12, 15))).toEqual(Array.from(new Float32Array(UNKNOWN_RGB)));
  });

  it("handles the empty fields of today's server: nothing drawn, no error", () => {
    const f = decoded({ musclePoints: [], musclePointCounts: [], muscleActivations: [] });
    const r = buildMuscleSegments(f.musclePoints, f.musclePointCounts, f.muscleActivations, new Float32Array(6), new Float32Array(6), 1);
    expect(r).toEqual({ segments: 0, error: "" });
  });

  it("refuses counts that do not match the points, naming both", () => {
    const f = decoded({ musclePointCounts: [3, 3] });
    expect(countMuscleSegments(f.musclePoints, f.musclePointCounts)).toBe(-1);
    const r = buildMuscleSegments(f.musclePoints, f.musclePointCounts, f.muscleActivations, new Float32Array(60), new Float32Array(60), 10);
    expect(r.segments).toBe(0);
    expect(r.error).toBe("muscle_point_counts sum to 6 points, muscle_points has 5");
    const noCounts = buildMuscleSegments([0, 0, 0], [], [], new Float32Array(6), new Float32Array(6), 1);
    expect(noCounts.error).toMatch(/without muscle_point_counts/);
  });

  it("skips muscles with fewer than two points and stops at the capacity", () => {
    const pts = [0, 0, 0, /* m1 */ 1, 1, 1, 2, 2, 2, 3, 3, 3];
    const pos = new Float32Array(6);
    const col = new Float32Array(6);
    const r = buildMuscleSegments(pts, [1, 3], [0, 1], pos, col, 1);
    expect(r.segments).toBe(1);
    expect(Array.from(pos)).toEqual([1, 1, 1, 2, 2, 2]);
    expect(r.error).toMatch(/beyond capacity/);
  });
});
