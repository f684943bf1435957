import { describe, expect, it } from "vitest";
import { SampleRing } from "../src/data/ring.js";

describe("sample ring", () => {
  it("keeps the newest rows in time order once full", () => {
    const r = new SampleRing(4, 2);
    for (let i = 0; i < 6; i++) r.push(i, [10 * i, -i]);
    expect(r.length).toBe(4);
    expect(r.lastTime).toBe(5);
    const t = new Float64Array(4);
    const v = new Float64Array(4);
    expect(r.copySeries(0, t, v)).toBe(4);
    expect(Array.from(t)).toEqual([2, 3, 4, 5]);
    expect(Array.from(v)).toEqual([20, 30, 40, 50]);
    expect(r.copySeries(1, t, v, 2)).toBe(4);
    expect(Array.from(v)).toEqual([-4, -6, -8, -10]);
  });

  it("selects a time window, shifts times and skips non-finite values", () => {
    const r = new SampleRing(8, 1);
    [1, NaN, 3, 4, 5].forEach((x, i) => r.push(i * 0.5, [x]));
    const t = new Float64Array(8);
    const v = new Float64Array(8);
    const n = r.copySeries(0, t, v, 1, 0.5, 2);
    expect(n).toBe(3); // t = 1.0, 1.5, 2.0 (0.5 is NaN)
    expect(Array.from(t.subarray(0, n))).toEqual([-1, -0.5, 0]);
    expect(Array.from(v.subarray(0, n))).toEqual([3, 4, 5]);
    expect(r.range(0)).toEqual({ min: 1, max: 5 });
    expect(r.range(0, -1, 1.5)).toEqual({ min: -5, max: -4 });
    expect(r.latest(0)).toBe(5);
  });

  it("fills rows in place (row + commit) and pads short pushes with NaN", () => {
    const r = new SampleRing(3, 3);
    const row = r.row();
    row[0] = 1; row[1] = 2; row[2] = 3;
    r.commit(0.1);
    r.push(0.2, [7]);
    const t = new Float64Array(3);
    const v = new Float64Array(3);
    expect(r.copySeries(2, t, v)).toBe(1);
    expect(v[0]).toBe(3);
    expect(r.latest(1)).toBeNaN();
  });

  it("clears, rejects bad sizes and unknown channels", () => {
    const r = new SampleRing(2, 1);
    r.push(1, [1]);
    r.clear();
    expect(r.length).toBe(0);
    expect(r.lastTime).toBeNaN();
    expect(r.range(0)).toBeNull();
    expect(r.copySeries(5, new Float64Array(2), new Float64Array(2))).toBe(0);
    expect(() => new SampleRing(1, 1)).toThrow(/capacity/);
  });

  it("allocates nothing per push: the same row storage is reused", () => {
    const r = new SampleRing(2, 2);
    const a = r.row();
    r.commit(0);
    r.row();
    r.commit(1);
    const c = r.row();
    expect(c.buffer).toBe(a.buffer);
    expect(c.byteOffset).toBe(a.byteOffset);
  });
});
