// The skeleton from the Hello's ModelDrawing: each body's shape (capsules as a cylinder with
// two end spheres, ellipsoids as scaled spheres), joint centres as spheres, and thin links from
// an ellipsoid-shaped parent (pelvis, trunk) to its children's joints. Three instanced meshes
// (ellipsoids, small spheres, cylinders); per frame only the instance matrices change.
// Triangle counts are kept low: in software GL (SwiftShader) vertex work dominates the frame.
import * as THREE from "three";
import type { ModelDrawing } from "../gen/myolive/v1/live_pb.js";
import { Shape_Kind } from "../gen/myolive/v1/model_pb.js";
import { PALETTE } from "./palette.js";

const JOINT_RADIUS = 0.024;
const LINK_RADIUS = 0.014;
const Y = new THREE.Vector3(0, 1, 0);

interface Instance {
  body: number;
  /** Transform of the unit primitive in the body frame. */
  local: THREE.Matrix4;
}

/** Capsule radius when the model gives none: a slim bone, so that muscles around it show. */
export function defaultCapsuleRadius(length: number): number {
  return Math.min(0.024, Math.max(0.01, 0.06 * length));
}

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
  /** Capsule ends and joint centres. */
  readonly spheres: THREE.InstancedMesh;
  readonly ellipsoids: THREE.InstancedMesh;
  readonly cylinders: THREE.InstancedMesh;
  readonly bodyCount: number;
  private readonly sphereInst: Instance[] = [];
  private readonly ellInst: Instance[] = [];
  private readonly cylInst: Instance[] = [];
  private readonly world: THREE.Matrix4[];
  private readonly tmp = new THREE.Matrix4();
  private readonly pos = new THREE.Vector3();
  private readonly quat = new THREE.Quaternion();
  private readonly one = new THREE.Vector3(1, 1, 1);
  /** World positions of the body origins (joint centres) of the last applied frame. */
  readonly jointPositions: Float32Array;
  visibleBodies = 0;

  constructor(model: ModelDrawing, material?: THREE.Material) {
    const bodies = model.bodies;
    this.bodyCount = bodies.length;
    this.world = bodies.map(() => new THREE.Matrix4());
    this.jointPositions = new Float32Array(3 * bodies.length);
    const boneColor = new THREE.Color(PALETTE.bone);
    const jointColor = new THREE.Color(PALETTE.joint);
    const sphereColors: THREE.Color[] = [];
    const ellColors: THREE.Color[] = [];
    const cylColors: THREE.Color[] = [];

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
        const r = s.radius > 0 ? s.radius : defaultCapsuleRadius(from.distanceTo(to));
        this.cylInst.push({ body: i, local: segmentMatrix(from, to, r) });
        cylColors.push(boneColor);
        // End caps, except where a joint sphere (at least as wide) already closes the bone.
        for (const end of [from, to]) {
          if (r <= JOINT_RADIUS && jointsOf(i).some((j) => j.distanceTo(end) < 0.01)) continue;
          this.sphereInst.push({ body: i, local: sphereMatrix(end, new THREE.Vector3(r, r, r)) });
          sphereColors.push(boneColor);
        }
      } else if (s?.kind === Shape_Kind.ELLIPSOID) {
        this.ellInst.push({ body: i, local: sphereMatrix(vec3(s.from), vec3(s.radii, 0.05)) });
        ellColors.push(boneColor);
      }
      // The joint centre: the body's origin.
      this.sphereInst.push({ body: i, local: sphereMatrix(new THREE.Vector3(), new THREE.Vector3(JOINT_RADIUS, JOINT_RADIUS, JOINT_RADIUS)) });
      sphereColors.push(jointColor);
      // A link from the parent's origin to this joint, unless the parent's capsule already ends there.
      const p = b.parent;
      if (p >= 0 && p < bodies.length) {
        const joint = vec3(b.joint);
        const ps = bodies[p].shape;
        const coveredByCapsule = ps?.kind === Shape_Kind.CAPSULE && vec3(ps.to).distanceTo(joint) < 0.02;
        if (joint.length() > 0.02 && !coveredByCapsule) {
          this.cylInst.push({ body: p, local: segmentMatrix(new THREE.Vector3(), joint, LINK_RADIUS) });
          cylColors.push(boneColor);
        }
      }
    });

    const mat = material ?? new THREE.MeshLambertMaterial({ color: 0xffffff });
    // Pelvis, trunk and head are volumes, not bones: translucent, so the muscles on them show.
    const volume = new THREE.MeshLambertMaterial({ color: 0xffffff, transparent: true, opacity: 0.55, depthWrite: false });
    this.spheres = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 8, 6), mat, Math.max(1, this.sphereInst.length));
    this.ellipsoids = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 16, 10), volume, Math.max(1, this.ellInst.length));
    this.cylinders = new THREE.InstancedMesh(new THREE.CylinderGeometry(1, 1, 1, 8, 1, true), mat, Math.max(1, this.cylInst.length));
    for (const [mesh, colors] of [[this.spheres, sphereColors], [this.ellipsoids, ellColors], [this.cylinders, cylColors]] as const) {
      mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
      mesh.frustumCulled = false; // instances move every frame; the bounds would be stale
      mesh.count = colors.length;
      colors.forEach((c, k) => mesh.setColorAt(k, c));
      if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
      this.group.add(mesh);
    }
    this.group.visible = false;
  }

  get sphereCount(): number {
    return this.sphereInst.length;
  }

  get ellipsoidCount(): number {
    return this.ellInst.length;
  }

  get cylinderCount(): number {
    return this.cylInst.length;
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
      this.world[i].compose(this.pos, this.quat, this.one);
      this.jointPositions[3 * i] = positions[3 * i];
      this.jointPositions[3 * i + 1] = positions[3 * i + 1];
      this.jointPositions[3 * i + 2] = positions[3 * i + 2];
    }
    this.place(this.spheres, this.sphereInst);
    this.place(this.ellipsoids, this.ellInst);
    this.place(this.cylinders, this.cylInst);
    this.group.visible = true;
    this.visibleBodies = n;
  }

  private place(mesh: THREE.InstancedMesh, inst: Instance[]): void {
    for (let k = 0; k < inst.length; k++) {
      this.tmp.multiplyMatrices(this.world[inst[k].body], inst[k].local);
      mesh.setMatrixAt(k, this.tmp);
    }
    mesh.instanceMatrix.needsUpdate = true;
  }

  dispose(): void {
    this.spheres.geometry.dispose();
    this.ellipsoids.geometry.dispose();
    this.cylinders.geometry.dispose();
  }
}
