// The steps table of a recorded trial: one row per complete stride the frames carry (the
// server's GaitStride with `complete`, sent at the strike that ends it), in strike order, and per
// side the mean ± SD of its plausible strides (`implausible` empty). The kinetic peaks count only
// where the whole stance was on force plates (`kinetics_measured`): elsewhere they are NaN ("not
// measured"), never zero. Pure (no DOM; unit-tested).

/** A complete GaitStride as on the wire (only what the table reads; a decoded GaitStride has all of it). */
export interface StrideFields {
  side: number;
  complete: boolean;
  strike: number;
  footOff: number;
  nextStrike: number;
  strideTime: number;
  cadence: number;
  stancePct: number;
  doubleSupportPct: number;
  stepLength: number;
  speed: number;
  kineticsMeasured: boolean;
  kamFirst: number;
  kamSecond: number;
  implausible: string;
}

type MetricKey = "strideTime" | "cadence" | "stancePct" | "doubleSupportPct" | "stepLength" | "speed" | "kamFirst" | "kamSecond";

export interface StepColumn {
  key: MetricKey;
  label: string;
  unit: string;
  digits: number;
  /** A stance peak: NaN unless the kinetics were measured. */
  kinetic?: boolean;
}

/** The table's metric columns, in the server's units. */
export const STEP_COLUMNS: readonly StepColumn[] = [
  { key: "strideTime", label: "stride", unit: "s", digits: 2 },
  { key: "cadence", label: "cadence", unit: "steps/min", digits: 0 },
  { key: "stancePct", label: "stance", unit: "%", digits: 1 },
  { key: "doubleSupportPct", label: "double support", unit: "%", digits: 1 },
  { key: "stepLength", label: "step length", unit: "m", digits: 2 },
  { key: "speed", label: "speed", unit: "m/s", digits: 2 },
  { key: "kamFirst", label: "KAM 1st peak", unit: "N·m/kg", digits: 2, kinetic: true },
  { key: "kamSecond", label: "KAM 2nd peak", unit: "N·m/kg", digits: 2, kinetic: true },
];

export interface StepRow {
  side: number;
  strike: number;
  footOff: number;
  nextStrike: number;
  /** Per STEP_COLUMNS (NaN: none; the kinetic ones when not measured). */
  values: number[];
  kineticsMeasured: boolean;
  /** "" plausible, else the server's reason. */
  implausible: string;
}

export interface SideSummary {
  side: number;
  /** Plausible strides of the side. */
  strides: number;
  /** Per column: how many values went in, their mean and sample SD (NaN with fewer than 1 and 2). */
  n: number[];
  mean: number[];
  sd: number[];
}

/** Strides closer than this (s) at both strikes are the same (a frame read twice). */
const SAME = 1e-6;

/** The rows: the complete strides of sides 0 and 1, by strike (then side), each once. */
export function stepRows(strides: Iterable<StrideFields>): StepRow[] {
  const rows: StepRow[] = [];
  for (const g of strides) {
    if (!g.complete || (g.side !== 0 && g.side !== 1)) continue;
    rows.push({
      side: g.side, strike: g.strike, footOff: g.footOff, nextStrike: g.nextStrike,
      values: STEP_COLUMNS.map((c) => (c.kinetic && !g.kineticsMeasured ? NaN : g[c.key])),
      kineticsMeasured: g.kineticsMeasured, implausible: g.implausible,
    });
  }
  rows.sort((a, b) => a.strike - b.strike || a.side - b.side);
  return rows.filter((r, i) => {
    const p = rows[i - 1];
    return !p || p.side !== r.side || Math.abs(p.strike - r.strike) > SAME || Math.abs(p.nextStrike - r.nextStrike) > SAME;
  });
}

/** Mean ± SD per column over a side's plausible rows (the finite values of each column). */
export function sideSummary(rows: readonly StepRow[], side: number): SideSummary {
  const mine = rows.filter((r) => r.side === side && !r.implausible);
  const n: number[] = [], mean: number[] = [], sd: number[] = [];
  STEP_COLUMNS.forEach((_, c) => {
    const v = mine.map((r) => r.values[c]).filter((x) => Number.isFinite(x));
    const m = v.length ? v.reduce((a, x) => a + x, 0) / v.length : NaN;
    n.push(v.length);
    mean.push(m);
    sd.push(v.length > 1 ? Math.sqrt(v.reduce((a, x) => a + (x - m) * (x - m), 0) / (v.length - 1)) : NaN);
  });
  return { side, strides: mine.length, n, mean, sd };
}
