// The steps table of a recorded trial: one row per complete stride the frames carry (the
// server's GaitStride with `complete`, sent at the strike that ends it), in strike order, and per
// side the mean ± SD of its plausible strides (`implausible` empty). The kinetic peaks count only
// where the whole stance was on force plates (`kinetics_measured`): elsewhere they are NaN ("not
// measured"), never zero; a stride on a shared belt (`not_attributable`: on an instrumented
// treadmill a belt under the foot carried the other foot too) has them NaN as well, and says so.
// `parseStepsCsv` reads the steps export (`what=steps`, process's steps.csv) into the same
// strides; a file from before its `not_attributable` column reads as none on a shared belt.
// Pure (no DOM; unit-tested).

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
  /** A belt under the foot carried the other foot too during the stance (treadmill): no kinetics. Absent: false. */
  notAttributable?: boolean;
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
  /** On a shared belt: loads not attributable (its kinetic values NaN). */
  notAttributable: boolean;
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
      values: STEP_COLUMNS.map((c) => (c.kinetic && (!g.kineticsMeasured || g.notAttributable) ? NaN : g[c.key])),
      kineticsMeasured: g.kineticsMeasured, notAttributable: !!g.notAttributable, implausible: g.implausible,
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

/** The steps export's columns read here (its others are ignored); `not_attributable` may be absent (older files). */
const CSV_FIELDS = {
  strike: "strike", footOff: "foot_off", nextStrike: "next_strike", strideTime: "stride_time", cadence: "cadence",
  stancePct: "stance_pct", doubleSupportPct: "double_support_pct", stepLength: "step_length", speed: "speed",
  kamFirst: "kam_first", kamSecond: "kam_second",
} as const;

/** A 0/1 (or true/false) flag of the CSV. */
const flag = (x: string | undefined) => /^\s*(1|true|yes)\s*$/i.test(x ?? "");

/**
 * The strides of a steps export (`what=steps`, steps.csv): "#" lines and blank ones skipped, the
 * header names the columns (in any order), one complete stride per row — side "Right"/"Left"
 * (or 0/1), numbers as written ("nan" → NaN), kinetics_measured and not_attributable 0/1,
 * implausible as text. Without a not_attributable column (files before it) every stride reads as
 * not on a shared belt. Throws on a file without the header or one of the columns it needs.
 */
export function parseStepsCsv(text: string): StrideFields[] {
  const lines = text.split(/\r?\n/).filter((l) => l.trim() && !l.startsWith("#"));
  if (!lines.length) throw new Error("steps CSV: no header");
  const split = (l: string) => l.split(",").map((x) => x.trim().replace(/^"(.*)"$/, "$1"));
  const header = split(lines[0]);
  const at = (name: string, required = true) => {
    const i = header.indexOf(name);
    if (i < 0 && required) throw new Error(`steps CSV: no "${name}" column`);
    return i;
  };
  const side = at("side");
  const measured = at("kinetics_measured");
  const implausible = at("implausible");
  const shared = at("not_attributable", false);
  const cols = (Object.keys(CSV_FIELDS) as (keyof typeof CSV_FIELDS)[]).map((key) => [key, at(CSV_FIELDS[key])] as const);
  return lines.slice(1).map((line) => {
    const f = split(line);
    const s = f[side] ?? "";
    const g: StrideFields = {
      side: /^r/i.test(s) ? 0 : /^l/i.test(s) ? 1 : Number.isFinite(parseFloat(s)) ? parseFloat(s) : -1,
      complete: true, strike: NaN, footOff: NaN, nextStrike: NaN, strideTime: NaN, cadence: NaN, stancePct: NaN,
      doubleSupportPct: NaN, stepLength: NaN, speed: NaN, kamFirst: NaN, kamSecond: NaN,
      kineticsMeasured: flag(f[measured]), implausible: f[implausible] ?? "", notAttributable: shared >= 0 && flag(f[shared]),
    };
    for (const [key, i] of cols) g[key] = parseFloat(f[i] ?? "");
    return g;
  });
}
