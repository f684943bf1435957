import { describe, expect, it } from "vitest";
import * as THREE from "three";
import { decodeServerMessage } from "../src/app/connection.js";
import { forceText } from "../src/workbench/muscle-panel.js";
import { muscleForce, topActive } from "../src/data/muscle-ranking.js";
import { PICK_STRIDE, pickSegment } from "../src/viewer/muscle-pick.js";
import { MuscleRibbons, muscleWidth } from "../src/viewer/muscles.js";
import { slimBoneRadius } from "../src/viewer/skeleton.js";
import { ModelScene, MUSCLE_SCENE, muscleWidths } from "../src/viewer/viewer.js";
import { frame, frameBytes, model } from "./fixtures.js";

function screen(segs: number[][]): Float32Array {
  const out = new Float32Array(PICK_STRIDE * segs.length);
  segs.forEach((s, k) => out.set(s, PICK_STRIDE * k));
  return out;
}

describe("muscle under the pointer", () => {
  // x0, y0, x1, y1, depth0, depth1, half width (px)
  const segs = screen([
    [0, 0, 100, 0, 0.5, 0.5, 4], // horizontal, far
    [50, -50, 50, 50, 0.2, 0.2, 4], // vertical, nearer, crossing the first at (50, 0)
    [200, 0, 300, 0, 2, 2, 10], // behind the far plane
  ]);

  it("finds the segment whose width covers the point, the nearest where they cross", () => {
    expect(pickSegment(segs, 3, 20, 2)).toBe(0);
    expect(pickSegment(segs, 3, 20, 9)).toBe(-1); // 9 px away: beyond 4 + 3
    expect(pickSegment(segs, 3, 20, 6, 3)).toBe(0);
    expect(pickSegment(segs, 3, 50, 1)).toBe(1); // both cover it: the nearer
    expect(pickSegment(segs, 3, 50, 40)).toBe(1);
    expect(pickSegment(segs, 3, 250, 0)).toBe(-1); // not drawn
    expect(pickSegment(segs, 3, 105, 0)).toBe(0); // past the end, within the width
    expect(pickSegment(segs, 0, 20, 2)).toBe(-1);
  });

  it("ranks muscles by activation and gives their force", () => {
    const out = new Int32Array(3);
    expect(topActive([0.1, NaN, 0.9, 0.3, 0.9, 0.05], 3, out)).toBe(3);
    expect(Array.from(out)).toEqual([2, 4, 3]);
    expect(topActive([0.2], 3, out)).toBe(1);
    expect(out[0]).toBe(0);
    expect(topActive([], 3, out)).toBe(0);
    expect(muscleForce(0.5, 1000)).toBe(500);
    expect(muscleForce(NaN, 1000)).toBeNaN();
    expect(muscleForce(0.5, 0)).toBeNaN();
    expect(forceText(686.7, 70)).toBe("687 N · 100 %BW");
    expect(forceText(500, 0)).toBe("500 N");
  });
});

describe("muscles in front of slim bones", () => {
  const withForces = model({ muscles: [{ name: "vas_int_r", maxIsometricForce: 1400 }, { name: "rect_fem_r", maxIsometricForce: 0 }] });
  const decoded = () => {
    const m = decodeServerMessage(frameBytes(frame()));
    if (m.kind.case !== "frame") throw new Error("not a frame");
    return m.kind.value;
  };

  it("sizes tubes by force and bones as a fraction of the segment", () => {
    expect(muscleWidth(1400)).toBeCloseTo(0.0007 * Math.sqrt(1400), 9);
    expect(muscleWidth(10)).toBe(0.008);
    expect(muscleWidth(1e6)).toBe(0.03);
    expect(muscleWidth(0)).toBe(0.014);
    expect(Array.from(muscleWidths(withForces))).toEqual([muscleWidth(1400), muscleWidth(0)].map(Math.fround));
    expect(slimBoneRadius(0.07)).toBe(0.015);
    expect(slimBoneRadius(0.035)).toBeCloseTo(0.0105, 9);
    expect(slimBoneRadius(0.01)).toBe(0.009);
  });

  it("draws each muscle's ribbons at its width and knows each segment's muscle", () => {
    const s = new ModelScene(withForces, "ribbons", MUSCLE_SCENE);
    s.apply(decoded());
    const mus = s.muscles as MuscleRibbons;
    expect(Array.from(mus.segmentMuscle.slice(0, 3))).toEqual([0, 0, 1]);
    expect(mus.halfWidth(0)).toBeCloseTo(muscleWidth(1400) / 2, 6);
    const cam = new THREE.PerspectiveCamera();
    cam.position.set(3, 0, 0.5);
    mus.beforeRender(cam);
    const mesh = mus.group.children[0] as THREE.Mesh;
    const pos = mesh.geometry.getAttribute("position");
    const ys = [0, 1, 2, 3, 4, 5].map((k) => pos.getY(k));
    expect(Math.max(...ys) - Math.min(...ys)).toBeCloseTo(muscleWidth(1400), 6);
    expect(mesh.geometry.getAttribute("uv").getX(1)).toBe(1); // shaded across the width
    // The slim look: the shank bone (model radius 0.05) thinner than its envelope.
    const scale = new THREE.Vector3().setFromMatrixScale(s.skeleton.partMatrix("cylinder", 2));
    expect(scale.x).toBeCloseTo(slimBoneRadius(0.05), 6);
    // The bones toggle hides the skeleton, not the muscles.
    s.bones.visible = false;
    expect(s.skeleton.group.visible).toBe(true);
    expect(mus.group.visible).toBe(true);
  });
});
