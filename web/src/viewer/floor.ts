// The floor (z = 0) with a 0.5 m grid and the force plates from their corners.
import * as THREE from "three";
import type { ForcePlate } from "../gen/myolive/v1/model_pb.js";
import { PALETTE } from "./palette.js";

/**
 * A floor grid in the x–y plane as thin quads (triangles) rather than GL lines: software GL
 * (SwiftShader) rasterizes long lines several times slower than the same pixels as triangles.
 */
export function makeGrid(size = 8, step = 1, width = 0.008): THREE.Object3D {
  const n = Math.round(size / step);
  const h = size / 2;
  const w = width / 2;
  const pos: number[] = [];
  const col: number[] = [];
  const minor = new THREE.Color(PALETTE.grid);
  const major = new THREE.Color(PALETTE.gridCentre);
  const quad = (x0: number, y0: number, x1: number, y1: number, c: THREE.Color) => {
    pos.push(x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y0, 0, x1, y1, 0, x0, y1, 0);
    for (let k = 0; k < 6; k++) col.push(c.r, c.g, c.b);
  };
  for (let i = 0; i <= n; i++) {
    const t = -h + i * step;
    const c = Math.abs(t) < 1e-9 ? major : minor;
    quad(-h, t - w, h, t + w, c); // along x
    quad(t - w, -h, t + w, h, c); // along y
  }
  const geo = new THREE.BufferGeometry();
  geo.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
  geo.setAttribute("color", new THREE.Float32BufferAttribute(col, 3));
  const mesh = new THREE.Mesh(geo, new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.DoubleSide }));
  mesh.name = "grid";
  return mesh;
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
