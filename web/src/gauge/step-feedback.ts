// Per-step biofeedback: the gauge on one metric of the server's GaitStride, once per step,
// against the subject's own baseline. Pure (no DOM; unit-tested); the view only reads it.
//
// A step is a stride of a chosen side (right, left, or both pooled); its value of the trained
// metric comes with the stance part the server sends at foot off (stance metrics) or with the
// complete stride at the next strike (whole-stride metrics). It is valid when the message that
// brings it is plausible (`implausible` empty) and, for a kinetic metric, its stance was wholly
// on force plates (`kineticsMeasured`); an invalid step is skipped (no feedback, not counted).
// A kinetic metric's step on a shared belt (`notAttributable`: on an instrumented treadmill a
// belt under the foot carried the other foot too, so its load cannot be split between the feet)
// is invalid the same way, but counted apart (`sharedBelt`, per block too), never as `skipped`.
//
// - Baseline: the mean of the first `baselineSteps` valid steps (no feedback while measured).
// - Target: baseline + |baseline| × targetPct / 100; the band: target ± |baseline| ×
//   tolerancePct / 100. A change is 100 × (value − baseline) / |baseline| (%).
// - Training steps (the valid steps after the baseline) come in blocks of `blockSteps`. Faded
//   feedback: block b (0, 1, …) gives feedback on every p-th step of it (the p-th, 2p-th, …),
//   p = schedule[min(b, schedule.length − 1)]; the other steps show nothing but are recorded.
// - Knowledge of results: at each block's end, its mean, change vs baseline and % of its steps
//   in the band (all its steps, with feedback or not), and the steps on a shared belt meanwhile.
// - Side effects: other metrics of the same steps (each valid by the same rules) as their
//   change vs their own baseline, the mean over the baseline steps.
import { classify, makeBand, type Band, type BandState } from "./gauge-logic.js";

/** The GaitStride's per-step metrics (its field names). */
export type StepMetricKey =
  | "kamFirst" | "kamSecond" | "kneeExtensorMoment" | "anklePlantarflexorMoment" | "anklePower" | "loadingRate"
  | "hipExtension" | "stanceTime"
  | "strideTime" | "stepTime" | "cadence" | "stancePct" | "swingPct" | "doubleSupportPct"
  | "strideLength" | "stepLength" | "stepWidth" | "speed" | "kneeFlexionSwing";

export interface StepMetric {
  key: StepMetricKey;
  label: string;
  unit: string;
  /** Needs the stance wholly on force plates. */
  kinetic: boolean;
  /** Comes with the complete stride (at the next strike); else with the stance part (at foot off). */
  whole: boolean;
}

const m = (key: StepMetricKey, label: string, unit: string, kinetic: boolean, whole: boolean): StepMetric => ({ key, label, unit, kinetic, whole });

/** The metrics, stance ones first (as the proto documents them). */
export const STEP_METRICS: readonly StepMetric[] = [
  m("kamFirst", "Knee adduction moment, 1st peak (external)", "N·m/kg", true, false),
  m("kamSecond", "Knee adduction moment, 2nd peak (external)", "N·m/kg", true, false),
  m("kneeExtensorMoment", "Knee extensor moment, peak", "N·m/kg", true, false),
  m("anklePlantarflexorMoment", "Ankle plantarflexor moment, peak", "N·m/kg", true, false),
  m("anklePower", "Ankle power generation, peak", "W/kg", true, false),
  m("loadingRate", "Loading rate", "BW/s", true, false),
  m("hipExtension", "Hip extension, late stance", "deg", false, false),
  m("stanceTime", "Stance time", "s", false, false),
  m("strideTime", "Stride time", "s", false, true),
  m("stepTime", "Step time", "s", false, true),
  m("cadence", "Cadence", "steps/min", false, true),
  m("stancePct", "Stance", "% cycle", false, true),
  m("swingPct", "Swing", "% cycle", false, true),
  m("doubleSupportPct", "Double support", "% cycle", false, true),
  m("strideLength", "Stride length", "m", false, true),
  m("stepLength", "Step length", "m", false, true),
  m("stepWidth", "Step width", "m", false, true),
  m("speed", "Walking speed", "m/s", false, true),
  m("kneeFlexionSwing", "Knee flexion in swing, peak", "deg", false, true),
];

export const metricOf = (key: string): StepMetric | undefined => STEP_METRICS.find((x) => x.key === key);

/** A GaitStride as decoded (only what is read here); a metric absent counts as NaN. */
export type StepStride = {
  side: number;
  complete: boolean;
  strike: number;
  kineticsMeasured: boolean;
  implausible: string;
  /** A belt under the foot carried the other foot too (treadmill): no kinetics attributable to it. */
  notAttributable?: boolean;
} & Partial<Record<StepMetricKey, number>>;

export type StepSides = "right" | "left" | "both";

export interface StepFeedbackOptions {
  metric: StepMetricKey;
  sides: StepSides;
  /** N: valid steps that make the baseline. */
  baselineSteps: number;
  /** The target's change vs baseline, % of |baseline|. */
  targetPct: number;
  /** The band's half width, % of |baseline|. */
  tolerancePct: number;
  /** Feedback on every p-th step, p per block (the last repeats): [1] every step, [1, 2, 3] fading 100 → 50 → 33 %. */
  schedule: readonly number[];
  /** M: training steps per block (knowledge of results after each). */
  blockSteps: number;
  /** The metrics watched for side effects. */
  sideEffects: readonly StepMetricKey[];
  /** A step's feedback is shown at most this long (s of the frames' clock), or until the next step. */
  holdSeconds: number;
}

export const DEFAULT_STEP_FEEDBACK: StepFeedbackOptions = {
  metric: "kamFirst",
  sides: "both",
  baselineSteps: 10,
  targetPct: -20,
  tolerancePct: 5,
  schedule: [1],
  blockSteps: 10,
  sideEffects: ["kneeExtensorMoment", "hipExtension", "speed", "stancePct"],
  holdSeconds: 2.5,
};

/** The feedback schedules offered: [label, periods per block]. */
export const SCHEDULES: readonly (readonly [string, readonly number[]])[] = [
  ["every step", [1]],
  ["every 2nd step", [2]],
  ["every 3rd step", [3]],
  ["every 4th step", [4]],
  ["fading: 100 → 50 → 33 % of steps by block", [1, 2, 3]],
  ["fading: 100 → 50 → 33 → 25 % of steps by block", [1, 2, 3, 4]],
];

/** One step's values of every metric it brought (NaN: invalid or not yet arrived). */
interface StepRecord {
  side: number;
  strike: number;
  values: Partial<Record<StepMetricKey, number>>;
}

/** A step of the trained metric. */
export interface StepResult {
  side: number;
  strike: number;
  /** The frame's time (s) it arrived in. */
  at: number;
  /** The metric's value (its unit); NaN for an invalid step. */
  value: number;
  /** invalid: skipped (not plausible, or a kinetic metric off the plates or on a shared belt). */
  phase: "baseline" | "training" | "invalid";
  /** Invalid because the step was on a shared belt (a kinetic metric, the step otherwise plausible). */
  sharedBelt: boolean;
  /** Training: the value against the band. */
  state: BandState;
  /** Training: whether the schedule gave feedback on it. */
  feedback: boolean;
  /** Training: change vs baseline, %. */
  changePct: number;
  /** Training: block (0, 1, …) and index in it (0 …). */
  block: number;
  index: number;
}

/** Knowledge of results for one block. */
export interface BlockSummary {
  block: number;
  steps: number;
  /** Mean value (the metric's unit). */
  mean: number;
  /** Change of the mean vs baseline, %. */
  changePct: number;
  /** Steps within the band, % of the block's steps. */
  withinPct: number;
  /** Steps with feedback. */
  feedbackSteps: number;
  /** Steps on a shared belt while the block ran (not among its steps). */
  sharedBelt: number;
}

/** A side-effect metric: its baseline, its mean over some steps, the change (%); NaN where it has no valid value. */
export interface SideEffect {
  key: StepMetricKey;
  baseline: number;
  mean: number;
  changePct: number;
  /** Steps with a valid value (of those asked). */
  n: number;
}

/** What the gauge shows now: the step's value and state, or nothing. */
export interface StepDisplay {
  value: number;
  state: BandState;
  /** The last step was on a shared belt (no value, no state): said so, in training. */
  sharedBelt?: true;
}

const finite = (x: number) => Number.isFinite(x);

/** The mean of the finite values (NaN: none) and how many. */
function meanOf(xs: readonly number[]): { mean: number; n: number } {
  let s = 0;
  let n = 0;
  for (const x of xs) if (finite(x)) (s += x), n++;
  return { mean: n ? s / n : NaN, n };
}

/** 100 × (value − baseline) / |baseline| (NaN for a zero or missing baseline). */
export function changePct(value: number, baseline: number): number {
  return finite(value) && finite(baseline) && baseline !== 0 ? (100 * (value - baseline)) / Math.abs(baseline) : NaN;
}

/** The target band: target = baseline + |baseline| × targetPct / 100, ± |baseline| × tolerancePct / 100; null without a baseline. */
export function targetBand(baseline: number, targetPct: number, tolerancePct: number): Band | null {
  if (!finite(baseline) || !finite(targetPct) || !finite(tolerancePct)) return null;
  const target = baseline + (Math.abs(baseline) * targetPct) / 100;
  const half = (Math.abs(baseline) * Math.abs(tolerancePct)) / 100;
  return makeBand(target - half, target + half);
}

/** Whether step `index` (0 …) of block `block` gets feedback under a schedule of periods per block. */
export function feedbackOn(schedule: readonly number[], block: number, index: number): boolean {
  const p = Math.max(1, Math.round(schedule[Math.min(block, schedule.length - 1)] ?? 1));
  return (index + 1) % p === 0;
}

/** A metric's valid value in a stride message: NaN if not plausible, a kinetic one off the plates or on a shared belt, or absent. */
export function strideValue(g: StepStride, metric: StepMetric): number {
  if (g.implausible || metric.whole !== g.complete || (metric.kinetic && (!g.kineticsMeasured || g.notAttributable))) return NaN;
  const v = g[metric.key];
  return typeof v === "number" && finite(v) ? v : NaN;
}

const SIDE_SETS: Record<StepSides, readonly number[]> = { right: [0], left: [1], both: [0, 1] };

export class StepFeedback {
  options: StepFeedbackOptions;
  /** The baseline steps' records (at most baselineSteps). */
  private baselineSteps: StepRecord[] = [];
  /** The steps in progress (their whole-stride values still to come), newest last. */
  private recent: StepRecord[] = [];
  /** The current block's results and records. */
  private block: StepResult[] = [];
  private blockRecords: StepRecord[] = [];
  /** The last blockSteps training steps' records (the side-effect window). */
  private window: StepRecord[] = [];
  /** Knowledge of results, oldest first, and each block's records (for its side effects). */
  readonly blocks: BlockSummary[] = [];
  private readonly blockSets: StepRecord[][] = [];
  /** The last step of the trained metric (any phase), or null. */
  last: StepResult | null = null;
  /** Training steps so far (all blocks). */
  trained = 0;
  /** Invalid steps skipped (implausible, a kinetic metric off the plates), those on a shared belt apart. */
  skipped = 0;
  /** A kinetic metric's steps on a shared belt (invalid, not counted in `skipped`). */
  sharedBelt = 0;
  /** Of them, those since the current block began (training). */
  private blockShared = 0;
  /** Increments on every step of the trained metric and on every change of settings. */
  generation = 0;
  private lastTime = -Infinity;

  constructor(options: Partial<StepFeedbackOptions> = {}) {
    this.options = { ...DEFAULT_STEP_FEEDBACK, ...options };
  }

  get metric(): StepMetric {
    return metricOf(this.options.metric) ?? STEP_METRICS[0];
  }

  /** The mean of the baseline steps; NaN until all baselineSteps are in. */
  get baseline(): number {
    if (this.baselineSteps.length < this.options.baselineSteps) return NaN;
    return meanOf(this.baselineSteps.map((r) => r.values[this.options.metric] ?? NaN)).mean;
  }

  /** Valid steps in the baseline so far. */
  get baselineCount(): number {
    return this.baselineSteps.length;
  }

  /** The band from baseline, target and tolerance; null without a baseline. */
  band(): Band | null {
    return targetBand(this.baseline, this.options.targetPct, this.options.tolerancePct);
  }

  /** The target value; NaN without a baseline. */
  get target(): number {
    const b = this.baseline;
    return finite(b) ? b + (Math.abs(b) * this.options.targetPct) / 100 : NaN;
  }

  /** Steps so far in the current block. */
  get blockProgress(): number {
    return this.block.length;
  }

  /**
   * New settings. A new metric, side or baseline length starts anew (a new baseline); the
   * target, tolerance, schedule, block length and side effects apply from the next step.
   */
  configure(o: Partial<StepFeedbackOptions>): void {
    const before = this.options;
    this.options = { ...before, ...o };
    if (this.options.metric !== before.metric || this.options.sides !== before.sides || this.options.baselineSteps !== before.baselineSteps) this.reset();
    this.generation++;
  }

  /** Starts anew: baseline, blocks and steps forgotten. */
  reset(): void {
    this.baselineSteps = [];
    this.block = [];
    this.blockRecords = [];
    this.window = [];
    this.blocks.length = 0;
    this.blockSets.length = 0;
    this.trained = this.skipped = this.sharedBelt = this.blockShared = 0;
    this.restart();
  }

  /** The source restarted its clock (or the review jumped): the steps in progress are forgotten; baseline and blocks stay. */
  restart(): void {
    this.recent = [];
    this.last = null;
    this.lastTime = -Infinity;
    this.generation++;
  }

  /** One frame's strides. Returns the step of the trained metric it brought, or null. */
  push(f: { time: number; gaitStrides?: readonly StepStride[] }): StepResult | null {
    if (f.time < this.lastTime) this.restart();
    this.lastTime = f.time;
    let result: StepResult | null = null;
    for (const g of f.gaitStrides ?? []) result = this.stride(g, f.time) ?? result;
    return result;
  }

  /** What the gauge shows at time `now` (the frames' clock): the last step's value if it had feedback, and not for longer than holdSeconds. */
  display(now: number): StepDisplay {
    const s = this.last;
    if (s && s.sharedBelt && Number.isFinite(this.baseline) && now - s.at <= this.options.holdSeconds) return { value: NaN, state: "unknown", sharedBelt: true };
    if (!s || s.phase !== "training" || !s.feedback || !(now - s.at <= this.options.holdSeconds)) return { value: NaN, state: "unknown" };
    return { value: s.value, state: s.state };
  }

  /** The side effects over the last blockSteps training steps (before training: none, the baselines only). */
  sideEffects(): SideEffect[] {
    return this.effectsOver(this.window);
  }

  /** The side effects over a finished block (0 …). */
  blockSideEffects(block: number): SideEffect[] {
    return this.effectsOver(this.blockSets[block] ?? []);
  }

  private effectsOver(records: readonly StepRecord[]): SideEffect[] {
    return this.options.sideEffects.map((key) => {
      const baseline = meanOf(this.baselineSteps.map((r) => r.values[key] ?? NaN)).mean;
      const { mean, n } = meanOf(records.map((r) => r.values[key] ?? NaN));
      return { key, baseline, mean, changePct: changePct(mean, baseline), n };
    });
  }

  private stride(g: StepStride, at: number): StepResult | null {
    if (!SIDE_SETS[this.options.sides].includes(g.side)) return null;
    let rec = this.recent.find((r) => r.side === g.side && Math.abs(r.strike - g.strike) < 1e-6);
    if (!rec) {
      rec = { side: g.side, strike: g.strike, values: {} };
      this.recent.push(rec);
      if (this.recent.length > 8) this.recent.shift();
    }
    for (const metric of STEP_METRICS) if (metric.whole === g.complete) rec.values[metric.key] = strideValue(g, metric);
    const metric = this.metric;
    if (metric.whole !== g.complete) return null;
    const value = rec.values[metric.key] ?? NaN;
    const base: StepResult = { side: g.side, strike: g.strike, at, value, phase: "invalid", sharedBelt: false, state: "unknown", feedback: false, changePct: NaN, block: -1, index: -1 };
    if (!finite(value) && metric.kinetic && g.notAttributable && !g.implausible) {
      base.sharedBelt = true;
      this.sharedBelt++;
      if (this.baselineSteps.length >= this.options.baselineSteps) this.blockShared++;
    } else if (!finite(value)) {
      this.skipped++;
    } else if (this.baselineSteps.length < this.options.baselineSteps) {
      this.baselineSteps.push(rec);
      base.phase = "baseline";
    } else {
      this.train(base, rec);
    }
    this.last = base;
    this.generation++;
    return base;
  }

  private train(s: StepResult, rec: StepRecord): void {
    const o = this.options;
    s.phase = "training";
    s.block = this.blocks.length;
    s.index = this.block.length;
    s.state = classify(s.value, this.band());
    s.feedback = feedbackOn(o.schedule, s.block, s.index);
    s.changePct = changePct(s.value, this.baseline);
    this.block.push(s);
    this.blockRecords.push(rec);
    this.window.push(rec);
    while (this.window.length > Math.max(1, o.blockSteps)) this.window.shift();
    this.trained++;
    if (this.block.length >= Math.max(1, o.blockSteps)) this.closeBlock();
  }

  private closeBlock(): void {
    const steps = this.block;
    const mean = meanOf(steps.map((s) => s.value)).mean;
    this.blocks.push({
      block: this.blocks.length,
      steps: steps.length,
      mean,
      changePct: changePct(mean, this.baseline),
      withinPct: (100 * steps.filter((s) => s.state === "inside").length) / steps.length,
      feedbackSteps: steps.filter((s) => s.feedback).length,
      sharedBelt: this.blockShared,
    });
    this.blockShared = 0;
    this.blockSets.push(this.blockRecords);
    this.block = [];
    this.blockRecords = [];
  }
}
