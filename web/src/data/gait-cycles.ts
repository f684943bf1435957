// Gait cycles in the page, from the frames' gait events (foot strike, foot off per side) and
// clinical variables: per side the last N complete cycles (foot strike to the next foot strike
// of that side) of every clinical variable, normalised to 0–100 % (101 points, linear
// interpolation between frames), their mean ± SD, the current cycle as it happens (its percent
// from the side's mean cycle duration), and per step the stance's first peak of the knee
// adduction moment from the server's GaitStride. Pure (no DOM; unit-tested).
//
// Whether a stride is plausible as a walking stride is the server's verdict: the complete
// GaitStride it sends in the frame of the strike that ends the stride (`implausible` empty:
// plausible; else its reason, "duration", "stance", "unlike the others"). The page judges no
// stride itself: one the server did not report is left out ("no foot off" when the page saw
// none, else "not reported"), and so is one the page's own samples do not cover ("no
// samples"). Others are counted as rejected, with their reason. The first `bandCycles` cycles
// kept also make the "own" band. Steps (the per-step bar) come from the stance parts the
// server sends at foot off; an implausible one is left out.
//
// On an instrumented treadmill a stance during which a belt under the foot also carried the
// other foot (the server's `notAttributable`: a cross-step, both feet on one belt) has no load
// of its own: its step is a "shared belt" one (no value, never "not measured"), and its stride,
// kept as a cycle if plausible, has its kinetic variables (moments, powers: `kinetic`) left out
// (NaN) so that they do not enter any mean ± SD; its kinematic ones stay.

export const CYCLE_POINTS = 101;
/** 0, 1, …, 100 (% of the gait cycle). */
export const PERCENT: readonly number[] = Array.from({ length: CYCLE_POINTS }, (_, k) => k);

/** GaitEvent.Kind / GaitStride as on the wire (only what is read here). */
export const FOOT_STRIKE = 1;
export const FOOT_OFF = 2;

export interface GaitEventLike {
  side: number;
  kind: number;
  time: number;
}

export interface GaitStrideLike {
  side: number;
  complete: boolean;
  strike: number;
  footOff: number;
  /** s, complete strides. */
  nextStrike: number;
  kineticsMeasured: boolean;
  kamFirst: number;
  /** Empty: plausible as a walking stride (or stance); else the server's reason. */
  implausible: string;
  /** A belt under the foot carried the other foot too during the stance (treadmill): no kinetics attributable. */
  notAttributable?: boolean;
}

/** What a frame brings (a decoded Frame has all of it). */
export interface CycleFrame {
  time: number;
  clinical: ArrayLike<number>;
  gaitEvents?: readonly GaitEventLike[];
  gaitStrides?: readonly GaitStrideLike[];
}

export interface CycleOptions {
  /** Complete cycles kept per side (the "last cycles"). */
  keep: number;
  /** Cycles that make the own band (the first ones kept). */
  bandCycles: number;
  /** Steps kept for the per-step bar (both sides together). */
  steps: number;
  /** The longest stride the server takes for walking (s): the samples are kept that long (+ 0.5 s), and no current cycle runs longer. */
  maxStride: number;
  /** The current cycle is drawn until the stride is this much (relative) longer than the side's mean. */
  overrun: number;
  /** The kinetic variables (indices: moments and powers), left out of a not-attributable stride's cycle. */
  kinetic: readonly number[];
}

export const DEFAULT_CYCLE_OPTIONS: CycleOptions = {
  keep: 10,
  bandCycles: 10,
  steps: 20,
  maxStride: 2.5,
  overrun: 0.3,
  kinetic: [],
};

/** Whether a clinical variable is kinetic (a moment or a power): by its `kind`, else by its Plug-in Gait name. */
export function isKineticVariable(c: { id: string; kind?: string }): boolean {
  return c.kind ? c.kind === "moment" || c.kind === "power" : /(Moment|Power)_[XYZ]$/.test(c.id);
}

/** The indices of the kinetic variables among clinical variables. */
export function kineticVariables(clinical: readonly { id: string; kind?: string }[]): number[] {
  return clinical.flatMap((c, i) => (isKineticVariable(c) ? [i] : []));
}

export interface Cycle {
  side: number;
  strike: number;
  nextStrike: number;
  footOff: number;
  duration: number;
  stancePct: number;
  /** The server's notAttributable: the kinetic variables' curves are NaN. */
  notAttributable: boolean;
  /** Every variable's normalised curve: variable v at point k is curves[v * CYCLE_POINTS + k] (NaN: no data). */
  curves: Float32Array;
}

export interface CycleStats {
  /** Cycles that went into it (with any value of the variable). */
  n: number;
  mean: Float64Array;
  /** Sample SD (n − 1); NaN with fewer than 2 cycles. */
  sd: Float64Array;
}

/** One step for the per-step bar: the stance's first knee adduction moment peak (N·m/kg), NaN when not measured or on a shared belt. */
export interface Step {
  side: number;
  strike: number;
  footOff: number;
  measured: boolean;
  /** On a shared belt (treadmill): loads not attributable; then not measured either. */
  notAttributable: boolean;
  kamFirst: number;
}

/** A stride's verdict, for diagnostics (the last few are kept). */
export interface StrideVerdict {
  side: number;
  strike: number;
  nextStrike: number;
  footOff: number;
  kept: boolean;
  /** "" (kept), the server's reason ("duration", "stance", "unlike the others"), or the page's: "no foot off", "not reported", "no samples". */
  reason: string;
}

/** How far apart (s) the page's strike and the server's stride's may be and still be the same. */
export const STRIDE_MATCH = 1e-3;

interface SideState {
  strike: number;
  footOff: number;
  kept: Cycle[];
  band: Cycle[];
  completed: number;
  rejected: number;
  lastReject: string;
}

const finite = (x: number) => Number.isFinite(x);

/** Mean ± SD per point over cycles, of one variable; null without cycles. */
export function cycleStats(cycles: readonly Cycle[], variable: number): CycleStats | null {
  if (cycles.length === 0) return null;
  const mean = new Float64Array(CYCLE_POINTS);
  const sd = new Float64Array(CYCLE_POINTS);
  const o = variable * CYCLE_POINTS;
  let used = 0;
  for (const c of cycles) {
    for (let k = 0; k < CYCLE_POINTS; k++) {
      if (finite(c.curves[o + k])) {
        used++;
        break;
      }
    }
  }
  for (let k = 0; k < CYCLE_POINTS; k++) {
    let n = 0;
    let sum = 0;
    for (const c of cycles) {
      const v = c.curves[o + k];
      if (finite(v)) {
        sum += v;
        n++;
      }
    }
    const m = n > 0 ? sum / n : NaN;
    let ss = 0;
    for (const c of cycles) {
      const v = c.curves[o + k];
      if (finite(v)) ss += (v - m) * (v - m);
    }
    mean[k] = m;
    sd[k] = n > 1 ? Math.sqrt(ss / (n - 1)) : NaN;
  }
  return { n: used, mean, sd };
}

/** How far (s) an instant may lie beyond the samples and still take the nearest one (rounding of event times). */
export const TIME_SLACK = 1e-6;

/**
 * Samples (times t[i], increasing, i < n) at the 101 instants from t0 to t1: for each point the
 * index j and weight u with value = y[j] + u (y[j+1] − y[j]); j = −1 where the samples do not
 * reach (by more than TIME_SLACK). Pure.
 */
export function cycleWeights(t: ArrayLike<number>, n: number, t0: number, t1: number, j: Int32Array, u: Float64Array): void {
  let i = 0;
  for (let k = 0; k < CYCLE_POINTS; k++) {
    const at = t0 + ((t1 - t0) * k) / (CYCLE_POINTS - 1);
    while (i + 1 < n && t[i + 1] < at) i++;
    if (n < 1 || at < t[0] - TIME_SLACK || at > t[n - 1] + TIME_SLACK) {
      j[k] = -1;
      u[k] = 0;
    } else if (n === 1 || i + 1 >= n) {
      j[k] = i;
      u[k] = 0;
    } else {
      j[k] = i;
      const dt = t[i + 1] - t[i];
      u[k] = dt > 0 ? Math.min(1, Math.max(0, (at - t[i]) / dt)) : 0;
    }
  }
}

/**
 * The frames' samples (time and every clinical variable) of the last seconds, in a ring that
 * grows when a stride needs more.
 */
class SampleBuffer {
  times = new Float64Array(0);
  values = new Float32Array(0);
  head = 0; // index of the oldest
  length = 0;

  constructor(readonly nVars: number, capacity = 512) {
    this.resize(capacity);
  }

  get capacity(): number {
    return this.times.length;
  }

  private resize(capacity: number): void {
    const t = new Float64Array(capacity);
    const v = new Float32Array(capacity * this.nVars);
    for (let i = 0; i < this.length; i++) {
      const p = this.slot(i);
      t[i] = this.times[p];
      v.set(this.values.subarray(p * this.nVars, (p + 1) * this.nVars), i * this.nVars);
    }
    this.times = t;
    this.values = v;
    this.head = 0;
  }

  slot(i: number): number {
    return (this.head + i) % this.capacity;
  }

  time(i: number): number {
    return this.times[this.slot(i)];
  }

  value(i: number, v: number): number {
    return this.values[this.slot(i) * this.nVars + v];
  }

  push(time: number, clinical: ArrayLike<number>): void {
    if (this.length === this.capacity) this.resize(2 * this.capacity);
    const p = this.slot(this.length);
    this.times[p] = time;
    const o = p * this.nVars;
    const m = Math.min(clinical.length, this.nVars);
    for (let v = 0; v < m; v++) this.values[o + v] = clinical[v];
    for (let v = m; v < this.nVars; v++) this.values[o + v] = NaN;
    this.length++;
  }

  /** Drops the samples before `t` but the last one before it (it interpolates to t). */
  dropBefore(t: number): void {
    while (this.length >= 2 && this.time(1) <= t) {
      this.head = (this.head + 1) % this.capacity;
      this.length--;
    }
  }

  clear(): void {
    this.head = this.length = 0;
  }

  /** Index of the last sample at or before t (−1: none). */
  lastAtOrBefore(t: number): number {
    let lo = 0;
    let hi = this.length - 1;
    let best = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (this.time(mid) <= t) {
        best = mid;
        lo = mid + 1;
      } else hi = mid - 1;
    }
    return best;
  }
}

export class GaitCycleTracker {
  readonly options: CycleOptions;
  private readonly buf: SampleBuffer;
  private readonly sides: [SideState, SideState];
  private steps_: Step[] = [];
  /** The last strides' verdicts (both sides, oldest first). */
  readonly verdicts: StrideVerdict[] = [];
  private lastTime = -Infinity;
  /** Increments whenever a cycle is kept or a step added (redraw cues). */
  generation = 0;
  /** The server's messages flagged notAttributable so far: stance parts (at foot off) and complete strides. */
  readonly sharedBelt = { stances: 0, strides: 0 };
  private readonly wj = new Int32Array(CYCLE_POINTS);
  private readonly wu = new Float64Array(CYCLE_POINTS);
  private readonly tScratch: number[] = [];

  constructor(readonly nVars: number, options: Partial<CycleOptions> = {}) {
    this.options = { ...DEFAULT_CYCLE_OPTIONS, ...options };
    this.buf = new SampleBuffer(nVars);
    const side = (): SideState => ({ strike: NaN, footOff: NaN, kept: [], band: [], completed: 0, rejected: 0, lastReject: "" });
    this.sides = [side(), side()];
  }

  /** Forgets the strides in progress (the source restarted its clock); the cycles stay. */
  restart(): void {
    this.buf.clear();
    for (const s of this.sides) s.strike = s.footOff = NaN;
    this.lastTime = -Infinity;
  }

  /** One frame: its sample, then its events (with the server's strides) and its steps. Returns the cycles kept in it. */
  push(f: CycleFrame): number {
    if (f.time < this.lastTime) this.restart();
    this.lastTime = f.time;
    this.buf.push(f.time, f.clinical);
    let kept = 0;
    const strides = f.gaitStrides ?? [];
    for (const e of f.gaitEvents ?? []) {
      if (e.side !== 0 && e.side !== 1) continue;
      if (e.kind === FOOT_STRIKE) kept += this.strike(e.side, e.time, strides) ? 1 : 0;
      else if (e.kind === FOOT_OFF) this.footOff(e.side, e.time);
    }
    for (const g of strides) {
      if (g.notAttributable && g.complete) this.sharedBelt.strides++;
      else if (g.notAttributable) this.sharedBelt.stances++;
      if (!g.complete && !g.implausible) this.addStep(g);
    }
    this.trim(f.time);
    return kept;
  }

  /** The last complete cycles of a side (oldest first, at most `keep`). */
  cycles(side: number): readonly Cycle[] {
    return this.sides[side]?.kept ?? [];
  }

  /** The first cycles kept of a side (at most `bandCycles`): the own band's. */
  bandCycles(side: number): readonly Cycle[] {
    return this.sides[side]?.band ?? [];
  }

  /** Mean ± SD of the last cycles of a side, one variable. */
  stats(side: number, variable: number): CycleStats | null {
    return cycleStats(this.cycles(side), variable);
  }

  /** Mean ± SD of the first cycles (the own band), one variable. */
  ownBand(side: number, variable: number): CycleStats | null {
    return cycleStats(this.bandCycles(side), variable);
  }

  /** Per side: cycles kept (and of them on a shared belt: kinetics left out), completed, rejected and the last reason. */
  counts(side: number): { kept: number; sharedBelt: number; completed: number; rejected: number; lastReject: string } {
    const s = this.sides[side];
    return { kept: s.kept.length, sharedBelt: s.kept.filter((c) => c.notAttributable).length, completed: s.completed, rejected: s.rejected, lastReject: s.lastReject };
  }

  /** Mean duration of the side's last cycles (s); NaN without any. */
  meanDuration(side: number): number {
    const k = this.cycles(side);
    return k.length ? k.reduce((a, c) => a + c.duration, 0) / k.length : NaN;
  }

  /**
   * The current cycle of a side so far, on the 101-point grid (NaN beyond what has happened):
   * its percent is the time since the strike over the mean cycle duration, drawn up to 100 %.
   * Writes `out` and returns the percent reached (NaN: no cycle running, none for longer than
   * the mean × (1 + overrun), or no mean duration yet).
   */
  current(side: number, variable: number, out: Float64Array): number {
    out.fill(NaN);
    const s = this.sides[side];
    const mean = this.meanDuration(side);
    if (!s || !finite(s.strike) || !finite(mean) || this.buf.length === 0) return NaN;
    const elapsed = this.lastTime - s.strike;
    // A stride this much longer than the mean is no walking stride (standing, a missed strike): none shown.
    if (elapsed < 0 || elapsed > Math.min(this.options.maxStride, (1 + this.options.overrun) * mean)) return NaN;
    const reached = Math.min(100, (100 * elapsed) / mean);
    const last = Math.floor(reached + 1e-9);
    // The samples from the last one at or before the strike on.
    const from = Math.max(0, this.buf.lastAtOrBefore(s.strike));
    let i = from;
    for (let k = 0; k <= last; k++) {
      const at = s.strike + (mean * k) / 100;
      while (i + 1 < this.buf.length && this.buf.time(i + 1) < at) i++;
      const t0 = this.buf.time(i);
      if (at < t0 - TIME_SLACK) continue;
      if (i + 1 >= this.buf.length) {
        out[k] = at - t0 <= TIME_SLACK ? this.buf.value(i, variable) : NaN;
        continue;
      }
      const t1 = this.buf.time(i + 1);
      const u = t1 > t0 ? Math.min(1, (at - t0) / (t1 - t0)) : 0;
      const a = this.buf.value(i, variable);
      out[k] = a + u * (this.buf.value(i + 1, variable) - a);
    }
    return reached;
  }

  /** The steps for the per-step bar, oldest first (both sides). */
  get steps(): readonly Step[] {
    return this.steps_;
  }

  private footOff(side: number, t: number): void {
    const s = this.sides[side];
    if (finite(s.strike) && t > s.strike) s.footOff = t;
  }

  /**
   * A foot strike: the stride since the last one ends — kept if the server reported it (a
   * complete stride of this frame with these strikes) as plausible and the samples cover it —
   * and the next begins.
   */
  private strike(side: number, t: number, strides: readonly GaitStrideLike[]): boolean {
    const s = this.sides[side];
    let kept = false;
    if (finite(s.strike) && t > s.strike) {
      const o = this.options;
      const duration = t - s.strike;
      const reported = strides.find((g) => g.complete && g.side === side &&
        Math.abs(g.strike - s.strike) <= STRIDE_MATCH && Math.abs(g.nextStrike - t) <= STRIDE_MATCH);
      const footOff = reported ? reported.footOff : s.footOff;
      const reason = reported ? reported.implausible : finite(s.footOff) ? "not reported" : "no foot off";
      const stancePct = (100 * (footOff - s.strike)) / duration;
      const curves = reason ? null : this.normalise(s.strike, t);
      const notAttributable = !!reported?.notAttributable;
      if (curves && notAttributable) for (const v of o.kinetic) if (v >= 0 && v < this.nVars) curves.fill(NaN, v * CYCLE_POINTS, (v + 1) * CYCLE_POINTS);
      this.verdicts.push({ side, strike: s.strike, nextStrike: t, footOff, kept: !!curves, reason: curves ? "" : reason || "no samples" });
      if (this.verdicts.length > 40) this.verdicts.shift();
      if (curves) {
        const c: Cycle = { side, strike: s.strike, nextStrike: t, footOff, duration, stancePct, notAttributable, curves };
        s.kept.push(c);
        if (s.kept.length > o.keep) s.kept.shift();
        if (s.band.length < o.bandCycles) s.band.push(c);
        s.completed++;
        this.generation++;
        kept = true;
      } else {
        s.rejected++;
        s.lastReject = reason || "no samples";
      }
    }
    s.strike = t;
    s.footOff = NaN;
    return kept;
  }

  /** Every variable over [t0, t1] at the 101 points; null when the samples do not cover it. */
  private normalise(t0: number, t1: number): Float32Array | null {
    const b = this.buf;
    const from = Math.max(b.lastAtOrBefore(t0), b.length > 0 && b.time(0) <= t0 + TIME_SLACK ? 0 : -1);
    if (from < 0) return null;
    const t = this.tScratch;
    t.length = 0;
    for (let i = from; i < b.length; i++) t.push(b.time(i));
    if (t.length < 4 || t[t.length - 1] < t1 - TIME_SLACK) return null;
    cycleWeights(t, t.length, t0, t1, this.wj, this.wu);
    const out = new Float32Array(this.nVars * CYCLE_POINTS);
    for (let k = 0; k < CYCLE_POINTS; k++) {
      const j = this.wj[k];
      const u = this.wu[k];
      for (let v = 0; v < this.nVars; v++) {
        if (j < 0) {
          out[v * CYCLE_POINTS + k] = NaN;
          continue;
        }
        const a = b.value(from + j, v);
        out[v * CYCLE_POINTS + k] = u > 0 ? a + u * (b.value(from + j + 1, v) - a) : a;
      }
    }
    return out;
  }

  private addStep(g: GaitStrideLike): void {
    if (g.side !== 0 && g.side !== 1) return;
    const notAttributable = !!g.notAttributable;
    const measured = g.kineticsMeasured && !notAttributable && finite(g.kamFirst);
    this.steps_.push({ side: g.side, strike: g.strike, footOff: g.footOff, measured, notAttributable, kamFirst: measured ? g.kamFirst : NaN });
    if (this.steps_.length > this.options.steps) this.steps_.shift();
    this.generation++;
  }

  /** Keeps the samples a stride may need: the server rejects one longer than maxStride. */
  private trim(now: number): void {
    this.buf.dropBefore(now - this.options.maxStride - 0.5);
  }
}
