// The floor (z = 0) with a 0.5 m grid and the force plates from their corners.
import * as THREE from "three";
import type { ForcePlate } from "../gen/myolive/v1/model_pb.js";
import { PALETTE } from "./palette.js";

export function makeGrid(size = 8, step = 0.5): THREE.GridHelper {
  const grid = new THREE.GridHelper(size, Math.round(size / step), PALETTE.gridCentre, PALETTE.grid);
  grid.rotation.x = Math.PI / 2; // GridHelper lies in x–z; our floor is x–y (z up)
  return grid;
}

/** A plate as a quad through its four corners (lab frame), slightly above the floor, outlined. */
export function makePlates(plates: ForcePlate[]): THREE.Group {
  const group = new THREE.Group();
  const fill = new THREE.MeshLambertMaterial({ color: PALETTE.plate, side: THREE.DoubleSide });
  const edge = new THREE.LineBasicMaterial({ color: PALETTE.plateEdge });
  for (const p of plates) {
    if (p.corners.length < 12) continue;
    const c = p.corners;
    const v = new Float32Array(12);
    for (let k = 0; k < 4; k++) {
      v[3 * k] = c[3 * k];
      v[3 * k + 1] = c[3 * k + 1];
      v[3 * k + 2] = c[3 * k + 2] + 0.002;
    }
    const geo = new THREE.BufferGeometry();
    geo.setAttribute("position", new THREE.BufferAttribute(v, 3));
    geo.setIndex([0, 1, 2, 0, 2, 3]);
    geo.computeVertexNormals();
    const mesh = new THREE.Mesh(geo, fill);
    mesh.name = p.name;
    group.add(mesh);
    const ring = new THREE.BufferGeometry();
    ring.setAttribute("position", geo.getAttribute("position"));
    const outline = new THREE.LineLoop(ring, edge);
    group.add(outline);
  }
  return group;
}
