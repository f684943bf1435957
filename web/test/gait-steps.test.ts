// The review's steps table (src/data/gait-steps.ts) on hand-made complete strides: the rows in
// strike order (stance parts, other sides and a stride read twice left out), the kinetic peaks
// NaN where not measured, and per side the mean ± SD of the plausible strides, worked out by
// hand in the comments.
import { describe, expect, it } from "vitest";
import { sideSummary, STEP_COLUMNS, stepRows, type StrideFields } from "../src/data/gait-steps.js";

const col = (key: string) => STEP_COLUMNS.findIndex((c) => c.key === key);

function stride(side: number, strike: number, m: Partial<StrideFields>): StrideFields {
  return {
    side, complete: true, strike, footOff: strike + 0.6, nextStrike: strike + (m.strideTime ?? 1),
    strideTime: 1, cadence: 100, stancePct: 60, doubleSupportPct: 10, stepLength: 0.7, speed: 1.3,
    kineticsMeasured: true, kamFirst: 0.4, kamSecond: 0.3, implausible: "", ...m,
  };
}

const R1 = stride(0, 1.0, { strideTime: 1.0, cadence: 110, stancePct: 62, doubleSupportPct: 12, stepLength: 0.70, speed: 1.30, kamFirst: 0.40, kamSecond: 0.30 });
// Not measured: the wire's zeros must not count.
const R2 = stride(0, 2.0, { strideTime: 1.1, cadence: 100, stancePct: 60, doubleSupportPct: 10, stepLength: 0.74, speed: 1.34, kineticsMeasured: false, kamFirst: 0, kamSecond: 0 });
const R3 = stride(0, 3.1, { strideTime: 2.8, cadence: 40, stancePct: 85, doubleSupportPct: 30, stepLength: 0.2, speed: 0.3, kamFirst: 0.9, kamSecond: 0.8, implausible: "duration" });
const R4 = stride(0, 6.0, { strideTime: 1.2, cadence: 90, stancePct: 64, doubleSupportPct: 14, stepLength: 0.72, speed: 1.26, kamFirst: 0.50, kamSecond: 0.36 });
const L1 = stride(1, 1.5, { strideTime: 1.05, cadence: 104, stancePct: 61, doubleSupportPct: 11, stepLength: 0.68, speed: 1.28, kamFirst: 0.35, kamSecond: 0.25 });

describe("steps table rows", () => {
  const rows = stepRows([R4, R2, { ...R1, complete: false }, R3, L1, R1, { ...R1 }, stride(2, 0.5, {})]);

  it("one row per complete stride of either side, by strike, each once", () => {
    expect(rows.map((r) => [r.side, r.strike])).toEqual([[0, 1.0], [1, 1.5], [0, 2.0], [0, 3.1], [0, 6.0]]);
    expect(rows[0].values).toEqual([1.0, 110, 62, 12, 0.70, 1.30, 0.40, 0.30]);
    expect(rows[0].footOff).toBeCloseTo(1.6, 12);
    expect(rows[0].nextStrike).toBeCloseTo(2.0, 12);
  });

  it("the kinetic peaks are NaN where not measured, the server's verdict is kept", () => {
    const r2 = rows[2];
    expect(r2.kineticsMeasured).toBe(false);
    expect(r2.values[col("kamFirst")]).toBeNaN();
    expect(r2.values[col("kamSecond")]).toBeNaN();
    expect(r2.values[col("speed")]).toBe(1.34);
    expect(rows[3].implausible).toBe("duration");
    expect(rows.filter((r) => r.implausible).length).toBe(1);
  });

  it("same strike on both sides: right first", () => {
    const r = stepRows([stride(1, 1, {}), stride(0, 1, {})]);
    expect(r.map((x) => x.side)).toEqual([0, 1]);
  });

  it("per side mean ± SD of the plausible strides (hand-computed)", () => {
    const s = sideSummary(rows, 0);
    // R1, R2, R4 (R3 is implausible).
    expect(s.strides).toBe(3);
    const is = (key: string, n: number, mean: number, sd: number) => {
      const k = col(key);
      expect(s.n[k], key).toBe(n);
      expect(s.mean[k], key).toBeCloseTo(mean, 10);
      expect(s.sd[k], key).toBeCloseTo(sd, 10);
    };
    // 1.0, 1.1, 1.2: mean 1.1; deviations −0.1, 0, 0.1 → Σ² 0.02 / (3 − 1) = 0.01 → SD 0.1.
    is("strideTime", 3, 1.1, 0.1);
    // 110, 100, 90 → 100 ± 10.
    is("cadence", 3, 100, 10);
    // 62, 60, 64 → 62; Σ² 0 + 4 + 4 = 8 / 2 = 4 → SD 2.
    is("stancePct", 3, 62, 2);
    is("doubleSupportPct", 3, 12, 2);
    // 0.70, 0.74, 0.72 → 0.72; Σ² 0.0004 + 0.0004 = 0.0008 / 2 → SD 0.02.
    is("stepLength", 3, 0.72, 0.02);
    // 1.30, 1.34, 1.26 → 1.30 ± 0.04.
    is("speed", 3, 1.30, 0.04);
    // Measured only: R1 0.40, R4 0.50 → 0.45; Σ² 2 × 0.05² = 0.005 / 1 → SD √0.005 = 0.0707107.
    is("kamFirst", 2, 0.45, Math.sqrt(0.005));
    // 0.30, 0.36 → 0.33; Σ² 2 × 0.03² = 0.0018 → SD 0.0424264.
    is("kamSecond", 2, 0.33, Math.sqrt(0.0018));
  });

  it("one stride: its values as the mean, no SD; no stride: NaN", () => {
    const l = sideSummary(rows, 1);
    expect(l.strides).toBe(1);
    expect(l.n.every((n) => n === 1)).toBe(true);
    expect(l.mean[col("cadence")]).toBe(104);
    expect(l.sd.every((x) => Number.isNaN(x))).toBe(true);
    const none = sideSummary(stepRows([R3]), 0);
    expect(none.strides).toBe(0);
    expect(none.n.every((n) => n === 0)).toBe(true);
    expect(none.mean.every((x) => Number.isNaN(x))).toBe(true);
  });
});
