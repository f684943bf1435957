// The review's steps table (src/data/gait-steps.ts) on hand-made complete strides: the rows in
// strike order (stance parts, other sides and a stride read twice left out), the kinetic peaks
// NaN where not measured, and per side the mean ± SD of the plausible strides, worked out by
// hand in the comments.
import { describe, expect, it } from "vitest";
import { parseStepsCsv, sideSummary, STEP_COLUMNS, stepRows, type StrideFields } from "../src/data/gait-steps.js";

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

describe("strides on a shared belt (treadmill)", () => {
  it("their kinetic peaks are NaN and out of the mean ± SD; their other values count; the flag is kept", () => {
    // S: plausible, on a shared belt (the server: kinetics not measured, NaN peaks; a value here must not count anyway).
    const S = stride(0, 7.2, { strideTime: 1.3, kineticsMeasured: false, notAttributable: true, kamFirst: 0.9, kamSecond: 0.9 });
    const rows = stepRows([R1, R4, S, L1]);
    const r = rows.find((x) => x.strike === 7.2)!;
    expect(r.notAttributable).toBe(true);
    expect(r.values[col("kamFirst")]).toBeNaN();
    expect(r.values[col("strideTime")]).toBe(1.3);
    expect(rows.filter((x) => x.notAttributable).length).toBe(1);
    // Even a shared stride said measured: no kinetics.
    expect(stepRows([{ ...S, kineticsMeasured: true }])[0].values[col("kamSecond")]).toBeNaN();
    // Right: R1, R4, S plausible. Stride 1.0, 1.2, 1.3 → 3 values; KAM: R1 0.40, R4 0.50 only → 0.45.
    const sum = sideSummary(rows, 0);
    expect(sum.strides).toBe(3);
    expect(sum.n[col("strideTime")]).toBe(3);
    expect(sum.n[col("kamFirst")]).toBe(2);
    expect(sum.mean[col("kamFirst")]).toBeCloseTo(0.45, 12);
    // A stride without the field (an older server): not on a shared belt.
    expect(stepRows([R1])[0].notAttributable).toBe(false);
  });
});

// The steps export as the server writes it (storage/gait_tables.cc): "# " provenance lines, the header, a row per stride.
const HEADER = "side,strike,foot_off,next_strike,stride_time,step_time,cadence,stance_pct,swing_pct,double_support_pct,stride_length,step_length,step_width,speed," +
  "kinetics_measured,kam_first,kam_second,knee_extensor_moment,ankle_plantarflexor_moment,ankle_power,loading_rate,hip_extension,knee_flexion_swing,implausible";
const OLD_ROWS = [
  "Left,3.5554,4.2781,4.7159,1.1605,0.5501,109.07,62.28,37.72,9.68,0.7761,0.3841,0.2008,0.6864,0,nan,nan,nan,nan,nan,nan,7.42,57.78,",
  "Right,4.1658,4.7949,5.2098,1.0441,0.4940,121.47,60.26,39.74,18.33,0.7839,0.3910,0.1916,0.7195,1,0.4556,0.4432,0.4590,1.4834,1.6408,17.153,-8.95,64.08,",
  "Right,5.2098,5.8000,8.1000,2.8902,0.5000,41.50,20.40,79.60,5.00,0.7000,0.3500,0.1900,0.3000,1,0.4000,0.3000,0.4000,1.4000,1.6000,17.000,-8.00,60.00,unlike the others",
];

describe("steps export (CSV)", () => {
  it("reads a file from before the not_attributable column: no stride on a shared belt", () => {
    const text = ["# conventions: one row per stride", "# trial: 1 e2e", HEADER, ...OLD_ROWS, ""].join("\n");
    const g = parseStepsCsv(text);
    expect(g.length).toBe(3);
    expect(g[0]).toMatchObject({ side: 1, complete: true, strike: 3.5554, footOff: 4.2781, nextStrike: 4.7159, strideTime: 1.1605, cadence: 109.07,
      stancePct: 62.28, doubleSupportPct: 9.68, stepLength: 0.3841, speed: 0.6864, kineticsMeasured: false, implausible: "", notAttributable: false });
    expect(g[0].kamFirst).toBeNaN();
    expect(g[1]).toMatchObject({ side: 0, kineticsMeasured: true, kamFirst: 0.4556, kamSecond: 0.4432, notAttributable: false });
    expect(g[2].implausible).toBe("unlike the others");
    // Into the table's rows as the frames' strides would go.
    const rows = stepRows(g);
    expect(rows.map((r) => [r.side, r.strike])).toEqual([[1, 3.5554], [0, 4.1658], [0, 5.2098]]);
    expect(rows.every((r) => !r.notAttributable)).toBe(true);
    expect(rows[1].values[col("kamFirst")]).toBe(0.4556);
  });

  it("reads the not_attributable column (0/1), wherever it stands, CRLF too", () => {
    const rows = [
      `${OLD_ROWS[1]},0`,
      "Left,4.7159,5.3445,5.7653,1.0494,0.5554,108.02,59.90,40.10,20.36,0.7682,0.3693,0.1869,0.6854,0,nan,nan,nan,nan,nan,nan,-5.92,61.30,,1",
    ];
    const g = parseStepsCsv([`${HEADER},not_attributable`, ...rows].join("\r\n"));
    expect(g.map((x) => x.notAttributable)).toEqual([false, true]);
    expect(g[1]).toMatchObject({ side: 1, kineticsMeasured: false, implausible: "", speed: 0.6854 });
    const r = stepRows(g);
    expect(r.map((x) => x.notAttributable)).toEqual([false, true]);
    expect(r[1].values[col("kamFirst")]).toBeNaN();
    // Columns in another order: by name.
    const swapped = parseStepsCsv("not_attributable,side,strike,foot_off,next_strike,stride_time,cadence,stance_pct,double_support_pct,step_length,speed,kinetics_measured,kam_first,kam_second,implausible\n" +
      "1,Right,1,1.6,2,1,120,60,10,0.7,1.2,0,nan,nan,\n0,Left,1.5,2.1,2.5,1,120,60,10,0.7,1.2,1,0.3,0.2,");
    expect(swapped.map((x) => [x.side, x.notAttributable, x.kamFirst])).toEqual([[0, true, NaN], [1, false, 0.3]]);
  });

  it("refuses a file without the header or a column it needs; no rows is none", () => {
    expect(() => parseStepsCsv("# only comments\n")).toThrow(/no header/);
    expect(() => parseStepsCsv("side,strike\nRight,1")).toThrow(/foot_off|kinetics_measured|implausible/);
    expect(parseStepsCsv(`${HEADER},not_attributable\n`)).toEqual([]);
  });
});
