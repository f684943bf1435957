// The skeleton from the Hello's ModelDrawing: each body's shape (capsules as a cylinder with
// spherical ends, ellipsoids as scaled spheres), joint centres as spheres, and thin links from
// an ellipsoid-shaped parent (pelvis, trunk) to its children's joints. Two looks: the segments'
// envelopes (the model's capsule radii), or slim bones (a fraction of them) with fainter
// volumes, so that the muscles around them are what one sees.
// All parts are merged into two meshes (solid bones and joints; translucent volumes) whose
// vertices are placed on the CPU from the body poses, into buffers sized once: about 2,400
// vertices, a few µs per frame. Not instanced meshes: software GL (SwiftShader) runs every
// instance as a separate draw, ≈ 5 ms per frame for the skeleton's ~50 parts.
import * as THREE from "three";
import type { ModelDrawing } from "../gen/myolive/v1/live_pb.js";
import { Shape_Kind } from "../gen/myolive/v1/model_pb.js";
import { PALETTE } from "./palette.js";

const JOINT_RADIUS = 0.024;
const LINK_RADIUS = 0.014;
const Y = new THREE.Vector3(0, 1, 0);

export type PartKind = "sphere" | "ellipsoid" | "cylinder";

interface Part {
  kind: PartKind;
  body: number;
  /** Transform of the unit primitive in the body frame. */
  local: THREE.Matrix4;
  color: THREE.Color;
  /** First vertex in its merged mesh. */
  vertexStart: number;
}

/** A merged mesh: per-vertex body-frame positions and normals, placed per frame. */
class MergedParts {
  readonly mesh: THREE.Mesh;
  private readonly basePos: Float32Array;
  private readonly baseNrm: Float32Array;
  private readonly vertexBody: Uint16Array;
  private readonly position: THREE.BufferAttribute;
  private readonly normal: THREE.BufferAttribute;

  constructor(parts: Part[], templates: Record<PartKind, THREE.BufferGeometry>, material: THREE.Material) {
    let nv = 0;
    let ni = 0;
    for (const p of parts) {
      p.vertexStart = nv;
      nv += templates[p.kind].getAttribute("position").count;
      ni += templates[p.kind].getIndex()!.count;
    }
    this.basePos = new Float32Array(3 * nv);
    this.baseNrm = new Float32Array(3 * nv);
    this.vertexBody = new Uint16Array(nv);
    const colors = new Float32Array(3 * nv);
    const index = nv > 65535 ? new Uint32Array(ni) : new Uint16Array(ni);
    const v = new THREE.Vector3();
    const nm = new THREE.Matrix3();
    let io = 0;
    for (const p of parts) {
      const t = templates[p.kind];
      const tp = t.getAttribute("position");
      const tn = t.getAttribute("normal");
      const ti = t.getIndex()!;
      nm.getNormalMatrix(p.local);
      for (let k = 0; k < tp.count; k++) {
        const o = 3 * (p.vertexStart + k);
        v.fromBufferAttribute(tp, k).applyMatrix4(p.local);
        this.basePos[o] = v.x; this.basePos[o + 1] = v.y; this.basePos[o + 2] = v.z;
        v.fromBufferAttribute(tn, k).applyMatrix3(nm).normalize();
        this.baseNrm[o] = v.x; this.baseNrm[o + 1] = v.y; this.baseNrm[o + 2] = v.z;
        colors[o] = p.color.r; colors[o + 1] = p.color.g; colors[o + 2] = p.color.b;
        this.vertexBody[p.vertexStart + k] = p.body;
      }
      for (let k = 0; k < ti.count; k++) index[io++] = ti.getX(k) + p.vertexStart;
    }
    const geo = new THREE.BufferGeometry();
    this.position = new THREE.BufferAttribute(new Float32Array(3 * nv), 3).setUsage(THREE.DynamicDrawUsage);
    this.normal = new THREE.BufferAttribute(new Float32Array(3 * nv), 3).setUsage(THREE.DynamicDrawUsage);
    geo.setAttribute("position", this.position);
    geo.setAttribute("normal", this.normal);
    geo.setAttribute("color", new THREE.BufferAttribute(colors, 3));
    geo.setIndex(new THREE.BufferAttribute(index, 1));
    this.mesh = new THREE.Mesh(geo, material);
    this.mesh.frustumCulled = false; // moves every frame; the bounds would be stale
  }

  get vertexCount(): number {
    return this.vertexBody.length;
  }

  /** p = R_WB p_B + p_WB for every vertex; rot: 9 per body (row-major), pos: 3 per body. */
  place(rot: Float32Array, pos: Float32Array): void {
    const out = this.position.array as Float32Array;
    const nrm = this.normal.array as Float32Array;
    const bp = this.basePos;
    const bn = this.baseNrm;
    for (let k = 0, o = 0; k < this.vertexBody.length; k++, o += 3) {
      const b = this.vertexBody[k];
      const r = 9 * b;
      const x = bp[o], y = bp[o + 1], z = bp[o + 2];
      out[o] = rot[r] * x + rot[r + 1] * y + rot[r + 2] * z + pos[3 * b];
      out[o + 1] = rot[r + 3] * x + rot[r + 4] * y + rot[r + 5] * z + pos[3 * b + 1];
      out[o + 2] = rot[r + 6] * x + rot[r + 7] * y + rot[r + 8] * z + pos[3 * b + 2];
      const nx = bn[o], ny = bn[o + 1], nz = bn[o + 2];
      nrm[o] = rot[r] * nx + rot[r + 1] * ny + rot[r + 2] * nz;
      nrm[o + 1] = rot[r + 3] * nx + rot[r + 4] * ny + rot[r + 5] * nz;
      nrm[o + 2] = rot[r + 6] * nx + rot[r + 7] * ny + rot[r + 8] * nz;
    }
    this.position.needsUpdate = true;
    this.normal.needsUpdate = true;
  }

  dispose(): void {
    this.mesh.geometry.dispose();
  }
}

/** Capsule radius when the model gives none: a slim bone, so that muscles around it show. */
export function defaultCapsuleRadius(length: number): number {
  return Math.min(0.024, Math.max(0.01, 0.06 * length));
}

/** A slim bone's radius from the segment's envelope radius: the bone inside the muscles. */
export function slimBoneRadius(envelope: number): number {
  return Math.min(0.015, Math.max(0.009, 0.3 * envelope));
}

export interface SkeletonLook {
  /** Bones a fraction of the model's capsules (slimBoneRadius), smaller joints and links. */
  slim: boolean;
  /** Opacity of the pelvis, trunk and head volumes. */
  volumeOpacity: number;
}

/** The segments' envelopes, as the model gives them. */
export const ENVELOPE_LOOK: SkeletonLook = { slim: false, volumeOpacity: 0.55 };
/** Slim bones and faint volumes: the muscles in front. */
export const SLIM_LOOK: SkeletonLook = { slim: true, volumeOpacity: 0.2 };

function vec3(a: ArrayLike<number> | undefined, fallback = 0): THREE.Vector3 {
  return new THREE.Vector3(a?.[0] ?? fallback, a?.[1] ?? fallback, a?.[2] ?? fallback);
}

/** Unit cylinder (radius 1, height 1 along y, centred) mapped onto segment a→b with radius r. */
function segmentMatrix(a: THREE.Vector3, b: THREE.Vector3, r: number): THREE.Matrix4 {
  const d = new THREE.Vector3().subVectors(b, a);
  const len = d.length();
  const q = new THREE.Quaternion();
  if (len > 1e-9) q.setFromUnitVectors(Y, d.clone().divideScalar(len));
  return new THREE.Matrix4().compose(a.clone().add(b).multiplyScalar(0.5), q, new THREE.Vector3(r, len, r));
}

function sphereMatrix(c: THREE.Vector3, radii: THREE.Vector3): THREE.Matrix4 {
  return new THREE.Matrix4().compose(c, new THREE.Quaternion(), radii);
}

export class Skeleton {
  readonly group = new THREE.Group();
  /** Bones, capsule ends and joint centres. */
  readonly solid: MergedParts;
  /** Pelvis, trunk and head volumes (translucent). */
  readonly volumes: MergedParts;
  readonly bodyCount: number;
  readonly parts: readonly Part[];
  private readonly templates: Record<PartKind, THREE.BufferGeometry>;
  private readonly world: THREE.Matrix4[];
  private readonly rot: Float32Array; // R_WB per body, row-major
  private readonly quat = new THREE.Quaternion();
  private readonly pos = new THREE.Vector3();
  private readonly one = new THREE.Vector3(1, 1, 1);
  /** World positions of the body origins (joint centres) of the last applied frame. */
  readonly jointPositions: Float32Array;
  visibleBodies = 0;

  constructor(model: ModelDrawing, look: SkeletonLook = ENVELOPE_LOOK) {
    const bodies = model.bodies;
    const jointRadius = look.slim ? 0.017 : JOINT_RADIUS;
    const linkRadius = look.slim ? 0.008 : LINK_RADIUS;
    this.bodyCount = bodies.length;
    this.world = bodies.map(() => new THREE.Matrix4());
    this.rot = new Float32Array(9 * bodies.length);
    this.jointPositions = new Float32Array(3 * bodies.length);
    const boneColor = new THREE.Color(PALETTE.bone);
    const jointColor = new THREE.Color(PALETTE.joint);
    const parts: Part[] = [];
    const add = (kind: PartKind, body: number, local: THREE.Matrix4, color: THREE.Color) =>
      parts.push({ kind, body, local, color, vertexStart: 0 });

    // Joint centres in body i's frame: its own origin and its children's joints.
    const jointsOf = (i: number): THREE.Vector3[] => [
      new THREE.Vector3(),
      ...bodies.filter((c) => c.parent === i).map((c) => vec3(c.joint)),
    ];
    bodies.forEach((b, i) => {
      const s = b.shape;
      if (s?.kind === Shape_Kind.CAPSULE) {
        const from = vec3(s.from);
        const to = vec3(s.to);
        const envelope = s.radius > 0 ? s.radius : defaultCapsuleRadius(from.distanceTo(to));
        const r = look.slim ? slimBoneRadius(envelope) : envelope;
        add("cylinder", i, segmentMatrix(from, to, r), boneColor);
        // End caps, except where a joint sphere (at least as wide) already closes the bone.
        for (const end of [from, to]) {
          if (r <= jointRadius && jointsOf(i).some((j) => j.distanceTo(end) < 0.01)) continue;
          add("sphere", i, sphereMatrix(end, new THREE.Vector3(r, r, r)), boneColor);
        }
      } else if (s?.kind === Shape_Kind.ELLIPSOID) {
        add("ellipsoid", i, sphereMatrix(vec3(s.from), vec3(s.radii, 0.05)), boneColor);
      }
      // The joint centre: the body's origin.
      add("sphere", i, sphereMatrix(new THREE.Vector3(), new THREE.Vector3(jointRadius, jointRadius, jointRadius)), jointColor);
      // A link from the parent's origin to this joint, unless the parent's capsule already ends there.
      const p = b.parent;
      if (p >= 0 && p < bodies.length) {
        const joint = vec3(b.joint);
        const ps = bodies[p].shape;
        const coveredByCapsule = ps?.kind === Shape_Kind.CAPSULE && vec3(ps.to).distanceTo(joint) < 0.02;
        if (joint.length() > 0.02 && !coveredByCapsule) add("cylinder", p, segmentMatrix(new THREE.Vector3(), joint, linkRadius), boneColor);
      }
    });
    this.parts = parts;
    this.templates = {
      sphere: new THREE.SphereGeometry(1, 8, 6),
      ellipsoid: new THREE.SphereGeometry(1, 16, 10),
      cylinder: new THREE.CylinderGeometry(1, 1, 1, 8, 1, true),
    };
    const solidMat = new THREE.MeshLambertMaterial({ vertexColors: true });
    // Pelvis, trunk and head are volumes, not bones: translucent, so the muscles on them show.
    const volumeMat = new THREE.MeshLambertMaterial({ vertexColors: true, transparent: true, opacity: look.volumeOpacity, depthWrite: false });
    this.solid = new MergedParts(parts.filter((q) => q.kind !== "ellipsoid"), this.templates, solidMat);
    this.volumes = new MergedParts(parts.filter((q) => q.kind === "ellipsoid"), this.templates, volumeMat);
    this.group.add(this.solid.mesh, this.volumes.mesh);
    this.group.visible = false;
  }

  get sphereCount(): number {
    return this.parts.filter((p) => p.kind === "sphere").length;
  }

  get ellipsoidCount(): number {
    return this.parts.filter((p) => p.kind === "ellipsoid").length;
  }

  get cylinderCount(): number {
    return this.parts.filter((p) => p.kind === "cylinder").length;
  }

  /** The template geometry of a part kind (unit sphere, unit cylinder along y). */
  template(kind: PartKind): THREE.BufferGeometry {
    return this.templates[kind];
  }

  /** World transform of the k-th part of a kind in the last applied frame (R_WB · local). */
  partMatrix(kind: PartKind, k: number, out = new THREE.Matrix4()): THREE.Matrix4 {
    const p = this.parts.filter((q) => q.kind === kind)[k];
    return out.multiplyMatrices(this.world[p.body], p.local);
  }

  /**
   * Places the bodies from p_WB (3 per body) and R_WB as quaternions w x y z (4 per body).
   * Hides the skeleton when the frame carries no (or too few) poses, e.g. while labeling.
   */
  apply(positions: ArrayLike<number>, rotations: ArrayLike<number>): void {
    const n = this.bodyCount;
    if (positions.length < 3 * n || rotations.length < 4 * n || n === 0) {
      this.group.visible = false;
      this.visibleBodies = 0;
      return;
    }
    for (let i = 0; i < n; i++) {
      this.pos.set(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
      // Wire order w x y z; three.js takes x y z w.
      this.quat.set(rotations[4 * i + 1], rotations[4 * i + 2], rotations[4 * i + 3], rotations[4 * i]);
      const len = this.quat.length();
      if (len > 0) this.quat.set(this.quat.x / len, this.quat.y / len, this.quat.z / len, this.quat.w / len);
      const w = this.world[i].compose(this.pos, this.quat, this.one).elements; // column-major
      const r = 9 * i;
      this.rot[r] = w[0]; this.rot[r + 1] = w[4]; this.rot[r + 2] = w[8];
      this.rot[r + 3] = w[1]; this.rot[r + 4] = w[5]; this.rot[r + 5] = w[9];
      this.rot[r + 6] = w[2]; this.rot[r + 7] = w[6]; this.rot[r + 8] = w[10];
      this.jointPositions[3 * i] = positions[3 * i];
      this.jointPositions[3 * i + 1] = positions[3 * i + 1];
      this.jointPositions[3 * i + 2] = positions[3 * i + 2];
    }
    this.solid.place(this.rot, this.jointPositions);
    this.volumes.place(this.rot, this.jointPositions);
    this.group.visible = true;
    this.visibleBodies = n;
  }

  dispose(): void {
    this.solid.dispose();
    this.volumes.dispose();
    for (const t of Object.values(this.templates)) t.dispose();
  }
}
