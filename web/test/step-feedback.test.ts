// Per-step biofeedback (src/gauge/step-feedback.ts) on hand-made strides: the stance part at
// foot off, the complete stride at the next strike, as the server sends them; every number
// expected here is worked out by hand in the comments.
import { describe, expect, it } from "vitest";
import { changePct, feedbackOn, STEP_METRICS, StepFeedback, strideValue, targetBand, type StepStride } from "../src/gauge/step-feedback.js";
import { stepGaugeScale } from "../src/gauge/step-gauge-view.js";

interface Stance {
  kam: number;
  measured?: boolean;
  implausible?: string;
  /** Knee extensor moment (N·m/kg), hip extension (deg). */
  kem?: number;
  hip?: number;
  /** On a shared belt (treadmill): the server sends it not attributable, kinetics not measured, its peaks NaN. */
  shared?: boolean;
}

/** A stance part (foot off) and, 0.5 s later, its complete stride (next strike), as two frames. */
class Walk {
  t = 0;
  strike = 0;
  constructor(readonly fb: StepFeedback) {}

  step(side: number, s: Stance, whole: { speed?: number; stancePct?: number; implausible?: string } = {}) {
    const strike = (this.strike += 0.55);
    const part: StepStride = { side, complete: false, strike, kineticsMeasured: s.shared ? false : s.measured ?? true, implausible: s.implausible ?? "",
      notAttributable: !!s.shared, kamFirst: s.shared ? NaN : s.kam, kneeExtensorMoment: s.shared ? NaN : s.kem ?? NaN, hipExtension: s.hip ?? NaN, stanceTime: 0.65 };
    const atOff = this.fb.push({ time: (this.t += 0.3), gaitStrides: [part] });
    const done: StepStride = { ...part, complete: true, implausible: whole.implausible ?? part.implausible, speed: whole.speed ?? NaN, stancePct: whole.stancePct ?? NaN };
    const atStrike = this.fb.push({ time: (this.t += 0.25), gaitStrides: [done] });
    return { atOff, atStrike };
  }
}

describe("per-step feedback", () => {
  it("target band and change from the baseline; a schedule's feedback steps", () => {
    expect(targetBand(0.5, -20, 5)).toEqual({ lo: expect.closeTo(0.375, 12), hi: expect.closeTo(0.425, 12) });
    expect(targetBand(-2, -20, 5)).toEqual({ lo: expect.closeTo(-2.5, 12), hi: expect.closeTo(-2.3, 12) });
    expect(targetBand(NaN, -20, 5)).toBeNull();
    expect(changePct(0.4, 0.5)).toBeCloseTo(-20, 12);
    expect(changePct(1, 0)).toBeNaN();
    const on = (schedule: number[], block: number, n: number) => Array.from({ length: n }, (_, i) => i).filter((i) => feedbackOn(schedule, block, i));
    expect(on([1], 7, 4)).toEqual([0, 1, 2, 3]);
    expect(on([1, 2, 3], 0, 10)).toEqual([0, 1, 2, 3, 4, 5, 6, 7, 8, 9]); // 100 %
    expect(on([1, 2, 3], 1, 10)).toEqual([1, 3, 5, 7, 9]); // 50 %
    expect(on([1, 2, 3], 2, 10)).toEqual([2, 5, 8]); // every 3rd
    expect(on([1, 2, 3], 6, 6)).toEqual([2, 5]); // the last period repeats
  });

  it("a metric's value is valid only when plausible, from its own message, and on the plates if kinetic", () => {
    const kam = STEP_METRICS.find((x) => x.key === "kamFirst")!;
    const speed = STEP_METRICS.find((x) => x.key === "speed")!;
    const hip = STEP_METRICS.find((x) => x.key === "hipExtension")!;
    const g: StepStride = { side: 0, complete: false, strike: 1, kineticsMeasured: true, implausible: "", kamFirst: 0.4, hipExtension: 12, speed: 1.2 };
    expect(strideValue(g, kam)).toBe(0.4);
    expect(strideValue({ ...g, kineticsMeasured: false }, kam)).toBeNaN();
    expect(strideValue({ ...g, kineticsMeasured: false }, hip)).toBe(12);
    expect(strideValue({ ...g, implausible: "stance" }, hip)).toBeNaN();
    expect(strideValue(g, speed)).toBeNaN(); // a whole-stride metric comes with the complete stride
    expect(strideValue({ ...g, complete: true }, speed)).toBe(1.2);
    expect(strideValue({ ...g, kamFirst: NaN }, kam)).toBeNaN();
  });

  it("baseline over the first N valid steps, invalid ones skipped; blocks' knowledge of results; faded feedback; side effects", () => {
    const fb = new StepFeedback({ baselineSteps: 3, targetPct: -20, tolerancePct: 5, blockSteps: 4, schedule: [1, 2] });
    const w = new Walk(fb);
    // Baseline: 0.50, 0.40, 0.60 (mean 0.50); skipped: one off the plates, one implausible stance.
    expect(w.step(0, { kam: 0.5, kem: 1.0, hip: 10 }, { speed: 1.2, stancePct: 60 }).atOff?.phase).toBe("baseline");
    expect(w.step(1, { kam: 0.9, measured: false, kem: 9, hip: 99 }, { speed: 9 }).atOff?.phase).toBe("invalid");
    expect(w.step(1, { kam: 0.9, implausible: "stance", kem: 9 }).atOff?.phase).toBe("invalid");
    w.step(1, { kam: 0.4, kem: 1.2, hip: 12 }, { speed: 1.4, stancePct: 62 });
    expect(fb.baseline).toBeNaN();
    expect(fb.band()).toBeNull();
    w.step(0, { kam: 0.6, kem: 1.1, hip: 14 }, { speed: 1.3, stancePct: 64 });
    expect(fb.baselineCount).toBe(3);
    expect(fb.skipped).toBe(2);
    expect(fb.baseline).toBeCloseTo(0.5, 12);
    expect(fb.target).toBeCloseTo(0.4, 12);
    const band = fb.band()!;
    expect(band.lo).toBeCloseTo(0.375, 12);
    expect(band.hi).toBeCloseTo(0.425, 12);
    // Nothing shown while the baseline is measured.
    expect(fb.display(w.t)).toEqual({ value: NaN, state: "unknown" });

    // Block 0 (feedback on every step): 0.41 in, 0.30 below, 0.45 above, 0.38 in; an off-plate step between is skipped.
    const states: string[] = [];
    for (const [side, kam] of [[0, 0.41], [1, 0.3], [0, 0.45], [1, 0.38]] as const) {
      const s = w.step(side, { kam, kem: 1.21, hip: 15.6 }, { speed: 1.17, stancePct: 63 }).atOff!;
      expect(s.feedback).toBe(true);
      expect(fb.display(w.t)).toEqual({ value: kam, state: s.state });
      states.push(s.state);
      if (side === 0) w.step(1, { kam: 0.1, measured: false });
    }
    expect(states).toEqual(["inside", "below", "above", "inside"]);
    expect(fb.blocks.length).toBe(1);
    // Mean (0.41 + 0.30 + 0.45 + 0.38) / 4 = 0.385: −23 % of 0.5; 2 of 4 in the band.
    expect(fb.blocks[0]).toEqual({ block: 0, steps: 4, mean: expect.closeTo(0.385, 12), changePct: expect.closeTo(-23, 9), withinPct: 50, feedbackSteps: 4, sharedBelt: 0 });
    // Side effects: knee extensor 1.0, 1.2, 1.1 → 1.1 then 1.21 (+10 %); hip 10, 12, 14 → 12 then 15.6 (+30 %);
    // speed 1.2, 1.4, 1.3 → 1.3 then 1.17 (−10 %); stance 60, 62, 64 → 62 then 63 (+1.6129 %).
    const effects = fb.blockSideEffects(0);
    expect(effects.map((e) => e.key)).toEqual(["kneeExtensorMoment", "hipExtension", "speed", "stancePct"]);
    expect(effects.map((e) => e.baseline)).toEqual([1.1, 12, 1.3, 62].map((x) => expect.closeTo(x, 9)));
    expect(effects.map((e) => e.changePct)).toEqual([10, 30, -10, 100 / 62].map((x) => expect.closeTo(x, 6)));
    expect(effects.every((e) => e.n === 4)).toBe(true);

    // Block 1 (every 2nd step): 0.40, 0.40, 0.50, 0.39; feedback on the 2nd and 4th only.
    const shown: number[] = [];
    for (const kam of [0.4, 0.4, 0.5, 0.39]) {
      const { atOff } = w.step(0, { kam, kem: 1.32 }, { speed: 1.3 });
      shown.push(fb.display(w.t).value);
      expect(atOff!.feedback).toBe(atOff!.index % 2 === 1);
    }
    expect(shown).toEqual([NaN, 0.4, NaN, 0.39]);
    // Mean 1.69 / 4 = 0.4225: −15.5 %; 3 of 4 in the band (0.50 above); 2 with feedback.
    expect(fb.blocks[1]).toEqual({ block: 1, steps: 4, mean: expect.closeTo(0.4225, 12), changePct: expect.closeTo(-15.5, 9), withinPct: 75, feedbackSteps: 2, sharedBelt: 0 });
    expect(fb.trained).toBe(8);
    // The side-effect window: the last 4 training steps (knee extensor 1.32: +20 %; hip none in them).
    const now = fb.sideEffects();
    expect(now[0].changePct).toBeCloseTo(20, 9);
    expect(now[1]).toMatchObject({ n: 0, mean: NaN, changePct: NaN, baseline: 12 });
    expect(now[2].changePct).toBeCloseTo(0, 9);
  });

  it("a kinetic metric is not attributable on a shared belt, a kinematic one still is", () => {
    const kam = STEP_METRICS.find((x) => x.key === "kamFirst")!;
    const hip = STEP_METRICS.find((x) => x.key === "hipExtension")!;
    const speed = STEP_METRICS.find((x) => x.key === "speed")!;
    const g: StepStride = { side: 0, complete: false, strike: 1, kineticsMeasured: true, implausible: "", notAttributable: true, kamFirst: 0.4, hipExtension: 12, speed: 1.2 };
    // (the server sends such a stance with kinetics_measured false and NaN peaks; a value is not taken even if it came)
    expect(strideValue(g, kam)).toBeNaN();
    expect(strideValue(g, hip)).toBe(12);
    expect(strideValue({ ...g, complete: true }, speed)).toBe(1.2);
    expect(strideValue({ ...g, notAttributable: undefined }, kam)).toBe(0.4); // older servers: no such field
  });

  it("steps on a shared belt: no baseline, schedule, band or block; no value shown, no tone; counted apart", () => {
    const fb = new StepFeedback({ baselineSteps: 2, targetPct: -20, tolerancePct: 5, blockSteps: 2, schedule: [2], holdSeconds: 2 });
    const w = new Walk(fb);
    // During the baseline: not one of its steps, not "skipped".
    const first = w.step(0, { kam: 0.9, shared: true, kem: 9, hip: 99 }, { speed: 1.0 }).atOff!;
    expect(first).toMatchObject({ phase: "invalid", sharedBelt: true, state: "unknown", feedback: false });
    expect(fb.display(w.t)).toEqual({ value: NaN, state: "unknown" }); // no baseline yet: nothing to say
    expect([fb.baselineCount, fb.skipped, fb.sharedBelt]).toEqual([0, 0, 1]);
    // An off-plate step is skipped as before, apart from the shared-belt ones.
    expect(w.step(1, { kam: 0.9, measured: false }).atOff).toMatchObject({ phase: "invalid", sharedBelt: false });
    // Implausible and on a shared belt: implausible first (skipped).
    expect(w.step(1, { kam: 0.9, shared: true, implausible: "stance" }).atOff).toMatchObject({ phase: "invalid", sharedBelt: false });
    expect([fb.skipped, fb.sharedBelt]).toEqual([2, 1]);
    // Baseline 0.5, 0.5 (knee extensor 1.0, hip 10): the shared step's 0.9 / 9 / 99 are in none of it.
    w.step(0, { kam: 0.5, kem: 1.0, hip: 10 }, { speed: 1.2 });
    w.step(1, { kam: 0.5, kem: 1.0, hip: 10 }, { speed: 1.2 });
    expect(fb.baseline).toBeCloseTo(0.5, 12);
    expect(fb.band()!.lo).toBeCloseTo(0.375, 12);
    expect(fb.sideEffects().map((e) => e.baseline)).toEqual([1.0, 10, 1.2, NaN].map((x) => (Number.isNaN(x) ? NaN : expect.closeTo(x, 12))));
    // Training, feedback on every 2nd step: 0.40 (1st, none), a shared step (does not advance the schedule), 0.40 (2nd: feedback).
    const a = w.step(0, { kam: 0.4, kem: 1.1, hip: 11 }).atOff!;
    expect(a).toMatchObject({ phase: "training", index: 0, feedback: false, state: "inside" });
    const shared = w.step(1, { kam: 0.9, shared: true, kem: 9, hip: 99 }).atOff!;
    expect(shared).toMatchObject({ phase: "invalid", sharedBelt: true, state: "unknown", feedback: false, block: -1, index: -1 });
    // Shown as a shared-belt step: no value, no state (the tone follows the state: silent), for the hold at most.
    expect(fb.display(w.t)).toEqual({ value: NaN, state: "unknown", sharedBelt: true });
    expect(fb.display(w.t + 2.01)).toEqual({ value: NaN, state: "unknown" });
    expect(fb.blockProgress).toBe(1);
    const b = w.step(0, { kam: 0.4, kem: 1.1, hip: 11 }).atOff!;
    expect(b).toMatchObject({ phase: "training", index: 1, feedback: true, state: "inside" });
    expect(fb.display(w.t)).toEqual({ value: 0.4, state: "inside" });
    // The block: its two steps only; the shared one counted beside them.
    expect(fb.trained).toBe(2);
    expect(fb.blocks).toEqual([{ block: 0, steps: 2, mean: expect.closeTo(0.4, 12), changePct: expect.closeTo(-20, 9), withinPct: 100, feedbackSteps: 1, sharedBelt: 1 }]);
    // Side effects over the block's steps: knee extensor 1.1 (+10 %), hip 11 (+10 %): the shared step's 9 and 99 not in them.
    const fx = fb.blockSideEffects(0);
    expect(fx[0]).toMatchObject({ n: 2, mean: expect.closeTo(1.1, 12), changePct: expect.closeTo(10, 9) });
    expect(fx[1]).toMatchObject({ n: 2, mean: expect.closeTo(11, 12), changePct: expect.closeTo(10, 9) });
    expect(fb.sharedBelt).toBe(2);
    // The next block starts its count anew; reset forgets them.
    w.step(1, { kam: 0.4 });
    w.step(1, { kam: 0.4 });
    expect(fb.blocks[1].sharedBelt).toBe(0);
    fb.reset();
    expect([fb.skipped, fb.sharedBelt]).toEqual([0, 0]);
  });

  it("a whole-stride metric is fed back at the strike, one side only, and not longer than the hold", () => {
    const fb = new StepFeedback({ metric: "speed", sides: "left", baselineSteps: 2, targetPct: 10, tolerancePct: 5, holdSeconds: 1 });
    const w = new Walk(fb);
    w.step(1, { kam: NaN }, { speed: 1.0 });
    w.step(0, { kam: NaN }, { speed: 5.0 }); // right: not this gauge's
    w.step(1, { kam: NaN }, { speed: 1.2 });
    expect(fb.baseline).toBeCloseTo(1.1, 12);
    const r = w.step(1, { kam: NaN, measured: false }, { speed: 1.2 });
    expect(r.atOff).toBeNull();
    expect(r.atStrike).toMatchObject({ phase: "training", state: "inside", feedback: true }); // band 1.155…1.265
    expect(fb.display(w.t).value).toBe(1.2);
    expect(fb.display(w.t + 0.99).state).toBe("inside");
    expect(fb.display(w.t + 1.01)).toEqual({ value: NaN, state: "unknown" });
    // An implausible whole stride is skipped, and shows nothing.
    expect(w.step(1, { kam: NaN }, { speed: 1.2, implausible: "unlike the others" }).atStrike?.phase).toBe("invalid");
    expect(fb.display(w.t).state).toBe("unknown");
    expect(fb.trained).toBe(1);
  });

  it("restart keeps the baseline; reset and a new metric start anew; a new target keeps it", () => {
    const fb = new StepFeedback({ baselineSteps: 2 });
    const w = new Walk(fb);
    w.step(0, { kam: 0.5 });
    w.step(1, { kam: 0.5 });
    w.step(0, { kam: 0.4 });
    expect(fb.display(w.t).state).toBe("inside");
    // The source's clock restarts: the step in progress and the display go, the baseline stays.
    fb.push({ time: 0.1 });
    expect(fb.display(0.1).state).toBe("unknown");
    expect(fb.baseline).toBeCloseTo(0.5, 12);
    expect(fb.trained).toBe(1);
    fb.configure({ targetPct: -10 });
    expect(fb.baseline).toBeCloseTo(0.5, 12);
    expect(fb.band()!.lo).toBeCloseTo(0.425, 12);
    fb.configure({ metric: "kamSecond" });
    expect(fb.baselineCount).toBe(0);
    expect(fb.baseline).toBeNaN();
    fb.configure({ metric: "kamFirst" });
    w.t = 1;
    w.step(0, { kam: 0.6 });
    w.step(0, { kam: 0.6 });
    expect(fb.baseline).toBeCloseTo(0.6, 12);
    fb.reset();
    expect([fb.baselineCount, fb.trained, fb.skipped, fb.blocks.length, fb.last]).toEqual([0, 0, 0, 0, null]);
  });

  it("the bar's scale spans zero, the band and the value, with the baseline × 1.4 at least", () => {
    const a = stepGaugeScale(0.5, { lo: 0.375, hi: 0.425 }, 0.41);
    expect(a.min).toBe(0);
    expect(a.max).toBeCloseTo(0.7 * 1.05, 12);
    const b = stepGaugeScale(0.5, { lo: 0.375, hi: 0.425 }, 0.9);
    expect(b.max).toBeCloseTo(0.9 + 0.045, 12);
    const c = stepGaugeScale(NaN, null, NaN);
    expect(c.max).toBeGreaterThan(c.min);
  });
});
