// Frames decoded from bytes and written into the scene's buffers (three.js objects, no WebGL).
import { describe, expect, it } from "vitest";
import * as THREE from "three";
import { decodeServerMessage } from "../src/app/connection.js";
import { arrowLength, ESTIMATED_OPACITY } from "../src/viewer/arrows.js";
import { PALETTE } from "../src/viewer/palette.js";
import { defaultCapsuleRadius, Skeleton, type PartKind } from "../src/viewer/skeleton.js";
import { MuscleRibbons } from "../src/viewer/muscles.js";
import { ModelScene } from "../src/viewer/viewer.js";
import { frame, frameBytes, model } from "./fixtures.js";

function decode(f = frame()) {
  const m = decodeServerMessage(frameBytes(f));
  if (m.kind.case !== "frame") throw new Error("not a frame");
  return m.kind.value;
}

const origin = (sk: Skeleton, kind: PartKind, k: number) => new THREE.Vector3().setFromMatrixPosition(sk.partMatrix(kind, k));

describe("scene from a frame", () => {
  it("builds the skeleton from the model: shapes, joints, links", () => {
    const s = new ModelScene(model());
    // Spheres: the three joints, and the caps of the shank (radius 0.05, wider than a joint
    // sphere); the thigh's ends sit in joint spheres. One ellipsoid (pelvis).
    expect(s.skeleton.sphereCount).toBe(5);
    expect(s.skeleton.ellipsoidCount).toBe(1);
    // Cylinders: 2 capsule shafts + the pelvis→hip link (the thigh's capsule already ends at the knee).
    expect(s.skeleton.cylinderCount).toBe(3);
    expect(s.skeleton.group.visible).toBe(false); // nothing until a frame has poses
  });

  it("places bodies from p_WB and quaternions in w x y z order", () => {
    const s = new ModelScene(model());
    s.apply(decode());
    const sk = s.skeleton;
    expect(sk.group.visible).toBe(true);
    // Sphere order: pelvis joint (0), thigh joint (1), shank caps (2, 3), shank joint (4).
    expect(origin(sk, "sphere", 0).toArray()).toEqual([1, 2, 0.9].map((x) => Math.fround(x)));
    const ell = origin(sk, "ellipsoid", 0); // pelvis ellipsoid centred at (0, 0, −0.1), identity rotation
    expect(ell.z).toBeCloseTo(0.8, 6);
    const ankle = origin(sk, "sphere", 3); // the shank capsule's far end, (0, 0, −0.38) in the shank
    expect(ankle.x).toBeCloseTo(1, 5);
    expect(ankle.y).toBeCloseTo(1.92, 5);
    expect(ankle.z).toBeCloseTo(0.3 - 0.38, 5);
    // The thigh's quaternion (w, x, y, z) = (√½, 0, 0, √½) is 90° about z: its x axis points along world y.
    const m = sk.partMatrix("sphere", 1);
    const x = new THREE.Vector3(1, 0, 0).applyMatrix4(m).sub(origin(sk, "sphere", 1)).normalize();
    expect(x.x).toBeCloseTo(0, 5);
    expect(x.y).toBeCloseTo(1, 5);
  });

  it("writes every part's vertices into the merged buffers, placed by its body", () => {
    const s = new ModelScene(model());
    s.apply(decode());
    const sk = s.skeleton;
    const pos = sk.solid.mesh.geometry.getAttribute("position");
    const nrm = sk.solid.mesh.geometry.getAttribute("normal");
    expect(pos.count).toBe(sk.solid.vertexCount);
    const kinds: PartKind[] = ["sphere", "cylinder"];
    for (const kind of kinds) {
      const t = sk.template(kind).getAttribute("position");
      const tn = sk.template(kind).getAttribute("normal");
      const parts = sk.parts.filter((p) => p.kind === kind);
      parts.forEach((p, k) => {
        const m = sk.partMatrix(kind, k);
        const nm = new THREE.Matrix3().getNormalMatrix(m);
        for (const v of [0, 7, t.count - 1]) {
          const want = new THREE.Vector3().fromBufferAttribute(t, v).applyMatrix4(m);
          const got = new THREE.Vector3().fromBufferAttribute(pos, p.vertexStart + v);
          expect(got.distanceTo(want)).toBeLessThan(1e-5);
          const wantN = new THREE.Vector3().fromBufferAttribute(tn, v).applyMatrix3(nm).normalize();
          const gotN = new THREE.Vector3().fromBufferAttribute(nrm, p.vertexStart + v);
          expect(gotN.distanceTo(wantN)).toBeLessThan(1e-5);
        }
      });
    }
    expect((pos as THREE.BufferAttribute).version).toBeGreaterThan(0); // flagged for upload
    // Colours: joint spheres orange, bones beige.
    const col = sk.solid.mesh.geometry.getAttribute("color");
    const joint = sk.parts.find((p) => p.kind === "sphere" && p.color.getHex() === PALETTE.joint)!;
    expect(new THREE.Color(col.getX(joint.vertexStart), col.getY(joint.vertexStart), col.getZ(joint.vertexStart)).getHex()).toBe(PALETTE.joint);
    // In place: the same arrays after another frame.
    const array = pos.array;
    s.apply(decode());
    expect(pos.array).toBe(array);
  });

  it("sizes capsules from the model, or from their length when the radius is 0", () => {
    const s = new ModelScene(model());
    s.apply(decode());
    const scaleOf = (k: number) => new THREE.Vector3().setFromMatrixScale(s.skeleton.partMatrix("cylinder", k));
    // Cylinder order: thigh shaft (radius 0 in the model), pelvis→hip link, shank shaft.
    expect(scaleOf(0).x).toBeCloseTo(defaultCapsuleRadius(0.4), 6);
    expect(scaleOf(0).y).toBeCloseTo(0.4, 6);
    expect(scaleOf(2).x).toBeCloseTo(0.05, 6);
  });

  it("hides the skeleton when a frame has no poses (labeling)", () => {
    const s = new ModelScene(model());
    s.apply(decode());
    s.apply(decode(frame({ bodyPositions: [], bodyRotations: [] })));
    expect(s.skeleton.group.visible).toBe(false);
    expect(s.rootPosition(new THREE.Vector3())).toBeNull();
  });

  it("colours measured points by label, leaves out NaN points, shows estimated markers", () => {
    const s = new ModelScene(model());
    s.apply(decode());
    const p = s.points;
    expect(p.shown).toBe(3); // the third point is NaN
    expect(p.points.geometry.drawRange.count).toBe(3);
    expect(p.labeled).toBe(2);
    expect(p.unlabeled).toBe(1);
    const { positions, colors } = p.buffers;
    expect(Array.from(positions.slice(0, 9))).toEqual([0.1, 0.2, 0.3, 1, 1, 1, 2, 2, 2].map(Math.fround));
    const hexAt = (k: number) => new THREE.Color(colors[3 * k], colors[3 * k + 1], colors[3 * k + 2]).getHex();
    expect(hexAt(0)).toBe(PALETTE.point); // label 0
    expect(hexAt(1)).toBe(PALETTE.ghost); // label −1
    expect(hexAt(2)).toBe(PALETTE.point); // label 2 (after the NaN one)
    expect(s.markers.shown).toBe(3);
    expect(new THREE.Color(...Array.from(s.markers.buffers.colors.slice(0, 3))).getHex()).toBe(PALETTE.marker);
  });

  it("grows the point buffers when a frame brings more points, then reuses them", () => {
    const s = new ModelScene(model());
    const many = Array.from({ length: 3 * 200 }, (_, i) => i * 0.001);
    s.apply(decode(frame({ points: many, pointLabels: [] })));
    expect(s.points.capacity).toBeGreaterThanOrEqual(200);
    const buffer = s.points.buffers.positions;
    s.apply(decode(frame({ points: many, pointLabels: [] })));
    expect(s.points.buffers.positions).toBe(buffer);
    expect(s.points.grows).toBe(1);
    expect(s.points.labeled).toBe(200); // no labels: all in the labeled colour
  });

  it("writes muscle segments into the line geometry in place", () => {
    const s = new ModelScene(model());
    s.apply(decode());
    const mus = s.muscles;
    expect(mus.segments).toBe(3);
    expect(mus.error).toBe("");
    const { positions, colors } = mus.buffers;
    expect(Array.from(positions.slice(0, 6))).toEqual([0, 0, 1, 0, 0, 0.5]);
    expect(colors[0]).toBeLessThan(colors[2]); // activation 0: blue
    expect(colors[12]).toBeGreaterThan(colors[14]); // activation 1: red
    const before = mus.buffers.positions;
    s.apply(decode(frame({ muscleActivations: [0.5, 0.5] })));
    expect(mus.buffers.positions).toBe(before); // no new buffers per frame
    expect(mus.grows).toBe(0);
  });

  it("turns muscle ribbons (software GL) to the camera, width in metres, in place", () => {
    const s = new ModelScene(model(), "ribbons");
    expect(s.muscles).toBeInstanceOf(MuscleRibbons);
    s.apply(decode());
    const cam = new THREE.PerspectiveCamera();
    cam.position.set(3, 0, 0.5); // in front (+x): a vertical segment's ribbon spans y
    s.muscles.beforeRender(cam);
    const mesh = s.muscles.group.children[0] as THREE.Mesh;
    expect(mesh.geometry.drawRange.count).toBe(18); // 3 segments × 6 vertices
    const pos = mesh.geometry.getAttribute("position");
    // Segment 0 runs (0,0,1) → (0,0,0.5): its ribbon is 0.01 m wide across y, ends pushed out by 5 mm.
    const ys = [0, 1, 2, 3, 4, 5].map((k) => pos.getY(k));
    expect(Math.max(...ys) - Math.min(...ys)).toBeCloseTo(0.01, 6);
    const zs = [0, 1, 2, 3, 4, 5].map((k) => pos.getZ(k));
    expect(Math.max(...zs)).toBeCloseTo(1.005, 6);
    expect(Math.min(...zs)).toBeCloseTo(0.495, 6);
    for (let k = 0; k < 6; k++) expect(pos.getX(k)).toBeCloseTo(0, 6);
    const col = mesh.geometry.getAttribute("color");
    expect(col.getX(0)).toBeLessThan(col.getZ(0)); // muscle 0 inactive: blue
    expect(col.getX(12)).toBeGreaterThan(col.getZ(12)); // muscle 1 fully active: red
    const array = pos.array;
    s.apply(decode(frame({ muscleActivations: [1, 1] })));
    s.muscles.beforeRender(cam);
    expect(pos.array).toBe(array); // rewritten in place
    expect(s.muscles.grows).toBe(0);
  });

  it("draws no muscles for today's frames without muscle fields", () => {
    const s = new ModelScene(model({ muscleNames: [] }));
    s.apply(decode(frame({ musclePoints: [], musclePointCounts: [], muscleActivations: [] })));
    expect(s.muscles.segments).toBe(0);
    expect(s.muscles.error).toBe("");
  });

  it("grows the muscle buffers for long paths", () => {
    const s = new ModelScene(model());
    const cap = s.muscles.capacity;
    const n = cap + 10; // points of one long muscle
    s.apply(decode(frame({ musclePoints: Array.from({ length: 3 * n }, (_, i) => i), musclePointCounts: [n], muscleActivations: [1] })));
    expect(s.muscles.segments).toBe(n - 1);
    expect(s.muscles.capacity).toBeGreaterThanOrEqual(n - 1);
    expect(s.muscles.grows).toBe(1);
  });

  it("puts the ground-reaction arrow at the centre of pressure, scaled by force", () => {
    const s = new ModelScene(model());
    s.apply(decode());
    const g = s.arrows.group.children[0];
    expect(g.visible).toBe(true);
    expect(g.position.toArray().map((x) => +x.toFixed(5))).toEqual([1, 1.9, 0]);
    const dir = new THREE.Vector3(0, 1, 0).applyQuaternion(g.quaternion);
    const f = new THREE.Vector3(30, 40, 700).normalize();
    expect(dir.distanceTo(f)).toBeLessThan(1e-5);
    const len = arrowLength(Math.hypot(30, 40, 700), 70);
    expect(len).toBeCloseTo((0.6 * Math.hypot(30, 40, 700)) / (70 * 9.81), 9);
    expect(g.children[1].position.y).toBeCloseTo(len - 0.045, 5);
    // No centre of pressure (foot off the plates) or a tiny force: no arrow.
    s.apply(decode(frame({ feet: [{ body: 2, force: [0, 0, 700], cop: [], plate: -1 }] })));
    expect(g.visible).toBe(false);
    s.apply(decode(frame({ feet: [{ body: 2, force: [0, 0, 3], cop: [0, 0, 0], plate: 0 }] })));
    expect(g.visible).toBe(false);
  });

  it("draws a reaction the EKF-D estimated cyan and translucent, a measured one as before", () => {
    const s = new ModelScene(model({ feet: ["foot_r", "foot_l"] }));
    const mats = (k: number) => s.arrows.group.children[k].children.map((c) => (c as THREE.Mesh).material as THREE.MeshLambertMaterial);
    const left = { body: 2, force: [0, 0, 400], cop: [1, 2.1, 0], plate: -1 };
    s.apply(decode(frame({ feet: [{ body: 2, force: [30, 40, 700], cop: [1, 1.9, 0], plate: 0 }, { ...left, estimated: true }] })));
    expect(s.arrows.shown).toBe(2);
    for (const m of mats(0)) {
      expect(m.color.getHex()).toBe(PALETTE.grf); // the plate's foot: opaque green, as before
      expect(m.transparent).toBe(false);
      expect(m.opacity).toBe(1);
    }
    for (const m of mats(1)) {
      expect(m.color.getHex()).toBe(PALETTE.grfEstimated);
      expect(m.transparent).toBe(true);
      expect(m.opacity).toBe(ESTIMATED_OPACITY);
    }
    // The field absent (a server without it) or false: measured; the same arrow switches back.
    s.apply(decode(frame({ feet: [{ body: 2, force: [30, 40, 700], cop: [1, 1.9, 0], plate: 0 }, left] })));
    for (const m of [...mats(0), ...mats(1)]) expect(m).toBe(s.arrows.measured);
    s.apply(decode(frame({ feet: [{ body: 2, force: [30, 40, 700], cop: [1, 1.9, 0], plate: 0, estimated: false }, { ...left, estimated: true }] })));
    expect(mats(0)).toEqual([s.arrows.measured, s.arrows.measured]);
    expect(mats(1)).toEqual([s.arrows.estimated, s.arrows.estimated]);
  });
});
