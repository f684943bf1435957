// Gait cycles in the page (src/data/gait-cycles.ts) against a synthetic stream of known cycle
// timing: variable 0 is the sine of the right cycle's phase, variable 1 the cosine of the left
// one's, variable 2 a constant; strikes and foot offs fall between frames (as plate events,
// interpolated) and are reported in the frame at or after them, some 80 ms late (as kinematic ones).
// The server's complete strides come with the strikes that end them (as the server sends them:
// one for each stride with a foot off, its verdict from a stand-in judge).
import { describe, expect, it } from "vitest";
import { CYCLE_POINTS, FOOT_OFF, FOOT_STRIKE, GaitCycleTracker, cycleStats, isKineticVariable, kineticVariables, type CycleFrame, type GaitEventLike, type GaitStrideLike } from "../src/data/gait-cycles.js";
import { bandFor, parseReferenceBand, resampleToPercent } from "../src/data/reference-band.js";
import { stepScale } from "../src/plots/step-bars.js";

const RATE = 100;
const STANCE = 0.62;

interface Timing {
  stride: number;
  /** First right strike (s); the left one half a stride later. */
  t0: number;
  /** How late events are reported (s). */
  delay: number;
}

const phase = (t: number, t0: number, stride: number) => ((((t - t0) / stride) % 1) + 1) % 1;

/** A complete stride as the server reports it. */
const complete = (side: number, strike: number, footOff: number, nextStrike: number, implausible = ""): GaitStrideLike =>
  ({ side, complete: true, strike, footOff, nextStrike, kineticsMeasured: false, kamFirst: NaN, implausible });

interface WalkChanges {
  /** Drops events (side, strike index, kind). */
  skip?: (e: GaitEventLike, n: number) => boolean;
  /** Adds events. */
  extra?: GaitEventLike[];
  /** The server's verdict on a stride ("": plausible). */
  judge?: (g: GaitStrideLike) => string;
  /** The server reports this stride (default: all). */
  reported?: (g: GaitStrideLike) => boolean;
  /** The server flags this stride not attributable (a shared belt). */
  shared?: (g: GaitStrideLike) => boolean;
}

/** Frames from 0 to `seconds` with the events of a steady walk and the server's complete strides. */
function walk(seconds: number, { stride, t0, delay }: Timing, { skip = () => false, extra = [], judge = () => "", reported = () => true, shared = () => false }: WalkChanges = {}): CycleFrame[] {
  const events: GaitEventLike[] = [...extra];
  for (const [side, start] of [[0, t0], [1, t0 + stride / 2]] as const) {
    for (let n = 0; start + n * stride < seconds; n++) {
      for (const e of [{ side, kind: FOOT_STRIKE, time: start + n * stride }, { side, kind: FOOT_OFF, time: start + (n + STANCE) * stride }])
        if (!skip(e, n)) events.push(e);
    }
  }
  events.sort((a, b) => a.time - b.time);
  // The server: a stride (strike, foot off, strike) is reported at its second strike.
  const last = [{ strike: NaN, off: NaN }, { strike: NaN, off: NaN }];
  const strides = new Map<GaitEventLike, GaitStrideLike>();
  for (const e of events) {
    const l = last[e.side];
    if (e.kind === FOOT_OFF) l.off = l.off > l.strike ? l.off : e.time;
    else {
      if (l.off > l.strike) {
        const g = complete(e.side, l.strike, l.off, e.time);
        g.implausible = judge(g);
        g.notAttributable = shared(g);
        if (reported(g)) strides.set(e, g);
      }
      l.strike = e.time;
      l.off = NaN;
    }
  }
  const frames: CycleFrame[] = [];
  let e = 0;
  for (let i = 0; i <= seconds * RATE; i++) {
    const t = i / RATE;
    const gaitEvents: GaitEventLike[] = [];
    const gaitStrides: GaitStrideLike[] = [];
    while (e < events.length && events[e].time + delay <= t + 1e-12) {
      const ev = events[e++];
      gaitEvents.push(ev);
      const g = strides.get(ev);
      if (g) gaitStrides.push(g);
    }
    const clinical = [Math.sin(2 * Math.PI * phase(t, t0, stride)), Math.cos(2 * Math.PI * phase(t, t0 + stride / 2, stride)), 7];
    frames.push({ time: t, clinical, gaitEvents, gaitStrides });
  }
  return frames;
}

function feed(tracker: GaitCycleTracker, frames: CycleFrame[]): void {
  for (const f of frames) tracker.push(f);
}

const maxAbs = (xs: ArrayLike<number>) => Array.from(xs).reduce((m, x) => Math.max(m, Math.abs(x)), 0);

describe("gait cycles", () => {
  for (const delay of [0, 0.08]) {
    it(`normalises each cycle to 101 points: the sine of its phase within 1e-3 (events ${delay * 1000} ms late)`, () => {
      const timing = { stride: 1.137, t0: 0.2034, delay };
      const tr = new GaitCycleTracker(3);
      feed(tr, walk(12, timing));
      const right = tr.cycles(0);
      const left = tr.cycles(1);
      const strides = Math.floor((12 - delay - timing.t0) / timing.stride);
      expect(strides).toBe(10);
      expect(right.length).toBe(strides);
      expect(left.length).toBe(9);
      for (const c of right) {
        expect(c.duration).toBeCloseTo(timing.stride, 9);
        expect(c.stancePct).toBeCloseTo(100 * STANCE, 6);
        expect(c.curves.length).toBe(3 * CYCLE_POINTS);
        for (let k = 0; k < CYCLE_POINTS; k++) {
          const expected = Math.sin((2 * Math.PI * k) / 100);
          // Exactly at 100 % the phase wraps: the sine of 2π is that of 0.
          expect(Math.abs(c.curves[k] - expected)).toBeLessThan(1e-3);
          expect(c.curves[2 * CYCLE_POINTS + k]).toBe(7);
        }
      }
      for (const c of left) for (let k = 0; k < CYCLE_POINTS; k++) expect(Math.abs(c.curves[CYCLE_POINTS + k] - Math.cos((2 * Math.PI * k) / 100))).toBeLessThan(1e-3);
      expect(tr.counts(0)).toMatchObject({ kept: 10, completed: 10, rejected: 0 });
    });
  }

  it("mean ± SD of identical cycles: the curve, SD 0", () => {
    // A stride of a whole number of frames and strikes on frames: every cycle samples the same phases.
    const tr = new GaitCycleTracker(3);
    feed(tr, walk(14, { stride: 1.1, t0: 0.3, delay: 0 }));
    const s = tr.stats(0, 0)!;
    expect(s.n).toBe(10);
    for (let k = 0; k < CYCLE_POINTS; k++) expect(Math.abs(s.mean[k] - Math.sin((2 * Math.PI * k) / 100))).toBeLessThan(1e-3);
    expect(maxAbs(s.sd)).toBeLessThan(1e-6);
    expect(maxAbs(tr.stats(0, 2)!.sd)).toBe(0);
    expect(tr.meanDuration(0)).toBeCloseTo(1.1, 9);
  });

  it("keeps the last N cycles; the own band is the first N, then fixed", () => {
    const tr = new GaitCycleTracker(3, { keep: 4, bandCycles: 3 });
    const timing = { stride: 1.05, t0: 0.11, delay: 0.03 };
    feed(tr, walk(10, timing));
    const kept = tr.cycles(0);
    expect(tr.counts(0).completed).toBe(9);
    expect(kept.length).toBe(4);
    expect(kept[0].strike).toBeCloseTo(0.11 + 5 * 1.05, 9);
    expect(kept[3].nextStrike).toBeCloseTo(0.11 + 9 * 1.05, 9);
    const band = tr.bandCycles(0);
    expect(band.map((c) => c.strike)).toEqual([0, 1, 2].map((n) => expect.closeTo(0.11 + n * 1.05, 9)));
    expect(tr.ownBand(0, 0)!.n).toBe(3);
    expect(cycleStats([], 0)).toBeNull();
  });

  it("follows the server's verdict: a missed foot off, a missed strike, a spurious strike", () => {
    const timing = { stride: 1.1, t0: 0.25, delay: 0 };
    // Right: no foot off in stride 3, no strike 6 (strides 5–6 merge: 2.2 s, unlike the others).
    const skip = (e: GaitEventLike, n: number) => e.side === 0 && ((n === 3 && e.kind === FOOT_OFF) || (n === 6 && e.kind === FOOT_STRIKE));
    // Left: a spurious strike in mid-stance of stride 4 (0.5 s without a foot off, then 0.6 s with a stance of 30 %).
    const t4 = 0.25 + 0.55 + 4 * 1.1;
    const extra = [{ side: 1, kind: FOOT_STRIKE, time: t4 + 0.5 }];
    // The server's judge (a stand-in for its criteria).
    const judge = (g: GaitStrideLike) => {
      const d = g.nextStrike - g.strike;
      return d > 1.5 ? "unlike the others" : (g.footOff - g.strike) / d < 0.45 ? "stance" : "";
    };
    const tr = new GaitCycleTracker(3);
    feed(tr, walk(12, timing, { skip, extra, judge }));
    const r = tr.counts(0);
    expect(r.rejected).toBe(2);
    expect(r.completed).toBe(7); // of 10: stride 3, and strides 5 and 6 as one
    expect(tr.verdicts.filter((v) => v.side === 0 && !v.kept).map((v) => v.reason)).toEqual(["no foot off", "unlike the others"]);
    for (const c of tr.cycles(0)) expect(c.duration).toBeCloseTo(1.1, 9);
    const l = tr.counts(1);
    expect(l).toMatchObject({ rejected: 2, lastReject: "stance" });
    expect(tr.verdicts.filter((v) => v.side === 1 && !v.kept).map((v) => v.reason)).toEqual(["no foot off", "stance"]);
    for (const c of tr.cycles(1)) {
      expect(c.duration).toBeCloseTo(1.1, 9);
      for (let k = 0; k < CYCLE_POINTS; k++) expect(Math.abs(c.curves[CYCLE_POINTS + k] - Math.cos((2 * Math.PI * k) / 100))).toBeLessThan(1e-3);
    }
  });

  it("leaves out a stride the server calls implausible or did not report, however regular", () => {
    const timing = { stride: 1.1, t0: 0.25, delay: 0.08 };
    const n = (g: GaitStrideLike) => Math.round((g.strike - 0.25) / 1.1);
    const judge = (g: GaitStrideLike) => (g.side === 0 && n(g) === 2 ? "unlike the others" : "");
    const reported = (g: GaitStrideLike) => !(g.side === 0 && n(g) === 4);
    const tr = new GaitCycleTracker(3);
    feed(tr, walk(8, timing, { judge, reported }));
    expect(tr.counts(0)).toMatchObject({ completed: 4, rejected: 2, lastReject: "not reported" });
    expect(tr.cycles(0).map((c) => Math.round((c.strike - 0.25) / 1.1))).toEqual([0, 1, 3, 5]);
    expect(tr.counts(1)).toMatchObject({ rejected: 0 });
    // A stride without any server report: the page keeps none of it.
    const bare = new GaitCycleTracker(3);
    feed(bare, walk(5, timing).map((f) => ({ ...f, gaitStrides: [] })));
    expect(bare.counts(0)).toMatchObject({ kept: 0, lastReject: "not reported" });
  });

  it("draws the current cycle as it happens, its percent from the mean duration", () => {
    const timing = { stride: 1.2, t0: 0.2, delay: 0 };
    const frames = walk(9, timing);
    const tr = new GaitCycleTracker(3);
    const out = new Float64Array(CYCLE_POINTS);
    expect(tr.current(0, 0, out)).toBeNaN(); // nothing yet
    // Up to 6 strides and 40 % of the next: 0.2 + 6 × 1.2 + 0.48 = 7.88 s.
    feed(tr, frames.filter((f) => f.time <= 7.88 + 1e-9));
    const pct = tr.current(0, 0, out);
    expect(pct).toBeCloseTo(40, 6);
    for (let k = 0; k <= 40; k++) expect(Math.abs(out[k] - Math.sin((2 * Math.PI * k) / 100))).toBeLessThan(1e-3);
    for (let k = 41; k < CYCLE_POINTS; k++) expect(out[k]).toBeNaN();
    // Standing still: the current cycle reaches 100 %, then is none once 30 % longer than the mean.
    let next = 789;
    const still = (until: number) => { for (; next <= Math.round(until * 100); next++) tr.push({ time: next / 100, clinical: [0, 0, 0] }); };
    still(7.4 + 1.2 * 1.25);
    expect(tr.current(0, 0, out)).toBe(100);
    expect(out[100]).toBe(0);
    still(7.4 + 1.2 * 1.35);
    expect(tr.current(0, 0, out)).toBeNaN();
    expect(out.every((v) => Number.isNaN(v))).toBe(true);
    expect(tr.counts(0).kept).toBe(6); // (not a restart: the cycles are there)
    expect(tr.meanDuration(0)).toBeCloseTo(1.2, 9);
  });

  it("forgets the strides in progress when the clock restarts; the cycles stay", () => {
    const tr = new GaitCycleTracker(3);
    feed(tr, walk(6, { stride: 1.1, t0: 0.2, delay: 0 }));
    const kept = tr.cycles(0).length;
    expect(kept).toBeGreaterThan(2);
    // The source restarts at 0: its first strike must not close a stride that began at ~5.7 s.
    feed(tr, walk(3, { stride: 1.1, t0: 0.2, delay: 0 }));
    expect(tr.counts(0).rejected).toBe(0);
    expect(tr.cycles(0).length).toBe(kept + 2);
  });

  it("a stride on a shared belt: its kinetic variables left out of the mean ± SD, its kinematic ones kept", () => {
    // Variable 2 is kinetic (a moment): 7 where attributable; inside the right strides 2 and 4 (on
    // a shared belt) it reads 100 (as a whole load put on one foot would).
    const timing = { stride: 1.1, t0: 0.3, delay: 0 };
    const n = (g: GaitStrideLike) => Math.round((g.strike - 0.3) / 1.1);
    const shared = (g: GaitStrideLike) => g.side === 0 && (n(g) === 2 || n(g) === 4);
    const frames = walk(14, timing, { shared }).map((f) => {
      const x = (f.time - 0.3) / 1.1;
      const k = Math.floor(x);
      return (k === 2 || k === 4) && x - k > 0.1 && x - k < 0.9 ? { ...f, clinical: [f.clinical[0], f.clinical[1], 100] } : f;
    });
    const tr = new GaitCycleTracker(3, { kinetic: [2] });
    feed(tr, frames);
    expect(tr.counts(0)).toMatchObject({ kept: 10, sharedBelt: 2, rejected: 0 });
    const cycles = tr.cycles(0);
    expect(cycles.filter((c) => c.notAttributable).map((c) => n(c as unknown as GaitStrideLike))).toEqual([2, 4]);
    for (const c of cycles) {
      const kinetic = Array.from(c.curves.subarray(2 * CYCLE_POINTS, 3 * CYCLE_POINTS));
      expect(c.notAttributable ? kinetic.every(Number.isNaN) : kinetic.every((v) => v === 7)).toBe(true);
    }
    // The moment's mean ± SD: the 8 attributable cycles (7 ± 0); the sine's: all 10.
    const kin = tr.stats(0, 2)!;
    expect(kin.n).toBe(8);
    expect(Array.from(kin.mean).every((v) => v === 7)).toBe(true);
    expect(maxAbs(kin.sd)).toBe(0);
    expect(tr.stats(0, 0)!.n).toBe(10);
    expect(tr.ownBand(0, 2)!.n).toBe(8);
    // The left side (none on a shared belt) keeps everything; without kinetic variables nothing is left out.
    expect(tr.counts(1).sharedBelt).toBe(0);
    const plain = new GaitCycleTracker(3);
    feed(plain, frames);
    expect(plain.stats(0, 2)!.n).toBe(10);
    expect(plain.stats(0, 2)!.mean[50]).toBeCloseTo((8 * 7 + 2 * 100) / 10, 4);
  });

  it("the kinetic variables: moments and powers, by kind or by name", () => {
    expect(kineticVariables([
      { id: "RKneeAngles_X", kind: "angle" }, { id: "RKneeMoment_Y", kind: "moment" }, { id: "LAnklePower_Z", kind: "power" },
      { id: "LHipMoment_X" }, { id: "LHipAngles_X" },
    ])).toEqual([1, 2, 3]);
    expect(isKineticVariable({ id: "RKneeMoment_Y" })).toBe(true);
    expect(isKineticVariable({ id: "RFootProgressAngles_Z", kind: "" })).toBe(false);
  });

  it("a step on a shared belt is one, neither measured nor a value; the flagged messages are counted", () => {
    const tr = new GaitCycleTracker(1);
    const part = (side: number, n: number, shared: boolean): GaitStrideLike =>
      ({ side, complete: false, strike: n, footOff: n + 0.6, nextStrike: 0, kineticsMeasured: !shared, kamFirst: shared ? NaN : 0.4, implausible: "", notAttributable: shared });
    tr.push({ time: 1, clinical: [0], gaitStrides: [part(0, 1, true)] });
    tr.push({ time: 2, clinical: [0], gaitStrides: [part(1, 2, false), { ...part(0, 1, true), complete: true }] });
    // Even with kinetics said measured and a value (it never comes so): not a value.
    tr.push({ time: 3, clinical: [0], gaitStrides: [{ ...part(0, 3, true), kineticsMeasured: true, kamFirst: 0.8 }] });
    // An implausible one is no step, shared or not.
    tr.push({ time: 4, clinical: [0], gaitStrides: [{ ...part(1, 4, true), implausible: "stance" }] });
    expect(tr.steps.map((s) => [s.side, s.measured, s.notAttributable, s.kamFirst])).toEqual([[0, false, true, NaN], [1, true, false, 0.4], [0, false, true, NaN]]);
    expect(tr.sharedBelt).toEqual({ stances: 3, strides: 1 });
  });

  it("keeps the last steps' first knee adduction moment peaks; not measured is not zero", () => {
    const tr = new GaitCycleTracker(1, { steps: 3 });
    const stride = (side: number, n: number, measured: boolean): GaitStrideLike =>
      ({ side, complete: false, strike: n, footOff: n + 0.6, nextStrike: 0, kineticsMeasured: measured, kamFirst: measured ? n / 10 : 0, implausible: "" });
    tr.push({ time: 1, clinical: [0], gaitStrides: [stride(0, 1, true), { ...stride(1, 1, true), complete: true }] });
    tr.push({ time: 2, clinical: [0], gaitStrides: [stride(1, 2, false)] });
    tr.push({ time: 3, clinical: [0], gaitStrides: [stride(0, 3, true), stride(1, 4, true)] });
    expect(tr.steps.map((s) => [s.side, s.measured, s.kamFirst])).toEqual([[1, false, NaN], [0, true, 0.3], [1, true, 0.4]]);
    tr.push({ time: 4, clinical: [0], gaitStrides: [{ ...stride(0, 5, true), kamFirst: NaN }] });
    expect(tr.steps.at(-1)).toMatchObject({ measured: false });
    // An implausible stance part (the server's "stance") is no step.
    tr.push({ time: 5, clinical: [0], gaitStrides: [{ ...stride(1, 6, true), implausible: "stance" }] });
    expect(tr.steps.at(-1)).toMatchObject({ strike: 5 });
  });
});

describe("reference band", () => {
  it("resamples a band to 0…100 % and finds a variable by its side-less name", () => {
    const band = parseReferenceBand({
      source: "test", licence: "CC0",
      variables: {
        KneeAngles_X: { percent: [0, 50, 100], mean: [0, 50, 0], sd: [2, 4, 2] },
        RHipAngles_X: { percent: [10, 20], mean: [1, 2], sd: [0, 0] },
        LHipAngles_X: { percent: [0, 100], mean: [1], sd: [1, 1] },
      },
    });
    expect(band.source).toBe("test");
    expect(band.problems).toEqual(["LHipAngles_X: percent, mean and sd differ in length"]);
    const knee = bandFor(band, "LKneeAngles_X")!;
    expect(knee.mean.length).toBe(CYCLE_POINTS);
    expect(knee.mean[25]).toBeCloseTo(25, 12);
    expect(knee.mean[75]).toBeCloseTo(25, 12);
    expect(knee.sd[50]).toBe(4);
    expect(bandFor(band, "RKneeAngles_X")).toBe(knee);
    const hip = bandFor(band, "RHipAngles_X")!;
    expect(hip.mean[9]).toBeNaN();
    expect(hip.mean[15]).toBeCloseTo(1.5, 12);
    expect(hip.mean[21]).toBeNaN();
    expect(bandFor(band, "LHipAngles_X")).toBeNull();
    expect(bandFor(null, "RKneeAngles_X")).toBeNull();
    expect(Array.from(resampleToPercent([0, 100], [0, 1])).every((v, k) => Math.abs(v - k / 100) < 1e-12)).toBe(true);
  });

  it("refuses a file that is not a band", () => {
    expect(() => parseReferenceBand([])).toThrow(/object/);
    expect(() => parseReferenceBand({ source: "x" })).toThrow(/variables/);
    expect(() => parseReferenceBand({ variables: { A: { percent: [0, 0], mean: [1, 1], sd: [1, 1] } } })).toThrow(/not increasing/);
  });
});

describe("per-step bar scale", () => {
  it("spans zero to the highest step rounded up; not-measured steps do not count", () => {
    expect(stepScale([0.23, NaN, 0.41])).toEqual({ lo: 0, hi: 0.5 });
    expect(stepScale([NaN])).toEqual({ lo: 0, hi: 0.1 });
    expect(stepScale([0.5, -0.12])).toEqual({ lo: -0.2, hi: 0.5 });
  });
});
