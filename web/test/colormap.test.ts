import { describe, expect, it } from "vitest";
import { activationColor, ACTIVE_RGB, INACTIVE_RGB, UNKNOWN_RGB } from "../src/viewer/colormap.js";

const rgb = (a: number) => {
  const out = new Float32Array(3);
  activationColor(a, out);
  return Array.from(out);
};

describe("activation colour map", () => {
  it("is blue at 0 and red at 1", () => {
    expect(rgb(0)).toEqual(Array.from(new Float32Array(INACTIVE_RGB)));
    expect(rgb(1)).toEqual(Array.from(new Float32Array(ACTIVE_RGB)));
    const [r0, , b0] = rgb(0);
    const [r1, , b1] = rgb(1);
    expect(b0).toBeGreaterThan(r0);
    expect(r1).toBeGreaterThan(b1);
  });

  it("is linear in between and monotonic in red and blue", () => {
    const mid = rgb(0.5);
    for (let k = 0; k < 3; k++) expect(mid[k]).toBeCloseTo((INACTIVE_RGB[k] + ACTIVE_RGB[k]) / 2, 6);
    let prev = rgb(0);
    for (let a = 0.1; a <= 1.0001; a += 0.1) {
      const c = rgb(a);
      expect(c[0]).toBeGreaterThan(prev[0]);
      expect(c[2]).toBeLessThan(prev[2]);
      prev = c;
    }
  });

  it("clamps out-of-range activations and greys out missing ones", () => {
    expect(rgb(-0.5)).toEqual(rgb(0));
    expect(rgb(7)).toEqual(rgb(1));
    expect(rgb(NaN)).toEqual(Array.from(new Float32Array(UNKNOWN_RGB)));
    expect(rgb(Infinity)).toEqual(Array.from(new Float32Array(UNKNOWN_RGB)));
  });

  it("writes at an offset without touching the rest", () => {
    const out = new Float32Array(9).fill(-1);
    activationColor(1, out, 3);
    expect(Array.from(out.slice(0, 3))).toEqual([-1, -1, -1]);
    expect(Array.from(out.slice(6))).toEqual([-1, -1, -1]);
    expect(out[3]).toBeCloseTo(ACTIVE_RGB[0], 6);
  });
});
