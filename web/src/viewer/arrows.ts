// Ground-reaction arrows: one per foot, from the centre of pressure along the force, length
// proportional to the force (0.6 m per body weight — a gait peak reaches about the hip — or
// per 1000 N without a body mass). A reaction the EKF-D estimated (a foot on the ground beside
// the plates, `estimated`) is drawn cyan and translucent, a measured one opaque green.
import * as THREE from "three";
import type { FootReaction } from "../gen/myolive/v1/live_pb.js";
import { PALETTE } from "./palette.js";

const Y = new THREE.Vector3(0, 1, 0);
/** Below this force (N) no arrow is drawn: the foot is in the air (or off the plates, unestimated). */
export const MIN_ARROW_FORCE = 10;
/** Opacity of an estimated reaction's arrow (a measured one is opaque). */
export const ESTIMATED_OPACITY = 0.6;

/** Arrow length (m) of a force of `newtons` N. */
export function arrowLength(newtons: number, bodyMass: number): number {
  return bodyMass > 0 ? (0.6 * newtons) / (bodyMass * 9.81) : (0.6 * newtons) / 1000;
}

export class ForceArrows {
  readonly group = new THREE.Group();
  private readonly arrows: THREE.Group[] = [];
  private readonly dir = new THREE.Vector3();
  readonly measured = new THREE.MeshLambertMaterial({ color: PALETTE.grf });
  readonly estimated = new THREE.MeshLambertMaterial({ color: PALETTE.grfEstimated, transparent: true, opacity: ESTIMATED_OPACITY, depthWrite: false });
  bodyMass = 0;
  shown = 0;

  constructor(feet: number) {
    const mat = this.measured;
    const shaft = new THREE.CylinderGeometry(0.012, 0.012, 1, 10);
    shaft.translate(0, 0.5, 0); // base at the origin, along +y
    const head = new THREE.ConeGeometry(0.035, 0.09, 14);
    for (let i = 0; i < feet; i++) {
      const g = new THREE.Group();
      const s = new THREE.Mesh(shaft, mat);
      const h = new THREE.Mesh(head, mat);
      s.name = "shaft";
      h.name = "head";
      g.add(s, h);
      g.visible = false;
      this.arrows.push(g);
      this.group.add(g);
    }
  }

  apply(feet: FootReaction[]): void {
    let shown = 0;
    for (let i = 0; i < this.arrows.length; i++) {
      const g = this.arrows[i];
      const f = feet[i];
      if (!f || f.force.length < 3 || f.cop.length < 3) {
        g.visible = false;
        continue;
      }
      this.dir.set(f.force[0], f.force[1], f.force[2]);
      const n = this.dir.length();
      if (!(n >= MIN_ARROW_FORCE)) {
        g.visible = false;
        continue;
      }
      const len = arrowLength(n, this.bodyMass);
      g.position.set(f.cop[0], f.cop[1], f.cop[2]);
      g.quaternion.setFromUnitVectors(Y, this.dir.divideScalar(n));
      const shaft = g.children[0] as THREE.Mesh;
      const head = g.children[1] as THREE.Mesh;
      shaft.material = head.material = f.estimated ? this.estimated : this.measured;
      shaft.scale.set(1, Math.max(len - 0.09, 0.001), 1);
      head.position.set(0, Math.max(len - 0.045, 0.045), 0);
      g.visible = true;
      shown++;
    }
    this.shown = shown;
  }
}
