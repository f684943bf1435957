// The per-step gauge's controls, beside the gauge's variable chooser: the metric (the server's
// GaitStride, stance metrics at foot off, whole-stride ones at the strike), the side(s), the
// baseline's steps N, the target change and tolerance (% of baseline), the feedback schedule,
// the block length M, "new baseline", and the side effects watched. Like the gauge's variable
// and band they last as long as the page (not stored).
import { h } from "../shared/dom.js";
import { SCHEDULES, STEP_METRICS, type StepFeedback, type StepMetricKey, type StepSides } from "../gauge/step-feedback.js";
import { StepGaugeView } from "../gauge/step-gauge-view.js";

export class StepGaugePanel {
  /** The controls (shown in per-step mode). */
  readonly controls: HTMLElement;
  readonly view: StepGaugeView;
  readonly metric: HTMLSelectElement;
  readonly sides: HTMLSelectElement;
  readonly baseline: HTMLInputElement;
  readonly target: HTMLInputElement;
  readonly tolerance: HTMLInputElement;
  readonly schedule: HTMLSelectElement;
  readonly block: HTMLInputElement;

  constructor(readonly feedback: StepFeedback, card: HTMLElement) {
    const o = feedback.options;
    const group = (label: string, whole: boolean) => h("optgroup", { label }, ...STEP_METRICS.filter((m) => m.whole === whole)
      .map((m) => h("option", { value: m.key, selected: m.key === o.metric }, `${m.label} (${m.unit})`)));
    this.metric = h("select#step-metric", { "aria-label": "per-step metric" },
      group("Stance, fed back at foot off", false), group("Whole stride, fed back at the next strike", true));
    this.sides = h("select#step-side", { "aria-label": "steps of which side" },
      ...(["both", "right", "left"] as const).map((s) => h("option", { value: s, selected: s === o.sides }, s === "both" ? "both sides" : s)));
    const num = (id: `input#${string}`, value: number, label: string, attrs: Record<string, string | number> = {}) =>
      h(id, { type: "number", step: "any", value, "aria-label": label, ...attrs });
    this.baseline = num("input#step-baseline", o.baselineSteps, "baseline steps", { min: 1, step: 1 });
    this.target = num("input#step-target", o.targetPct, "target change, % of baseline");
    this.tolerance = num("input#step-tol", o.tolerancePct, "tolerance, ± % of baseline", { min: 0 });
    this.block = num("input#step-block", o.blockSteps, "steps per block", { min: 1, step: 1 });
    this.schedule = h("select#step-schedule", { "aria-label": "feedback schedule" },
      ...SCHEDULES.map(([label, periods], i) => h("option", { value: i, selected: periods.join() === o.schedule.join() }, label)));
    const reset = h("button#step-reset", { type: "button", title: "forget the baseline and the blocks; measure a new baseline" }, "new baseline");
    const effects = STEP_METRICS.map((m) => {
      const box = h("input", { type: "checkbox", "data-effect": m.key, checked: o.sideEffects.includes(m.key) });
      box.addEventListener("change", () => feedback.configure({
        sideEffects: STEP_METRICS.filter((x) => effects.find((e) => e.dataset.effect === x.key)?.checked).map((x) => x.key) }));
      return box;
    });
    const effectList = h("details.step-effect-choice", null, h("summary", null, "side effects shown"),
      ...STEP_METRICS.map((m, i) => h("label", null, effects[i], m.label)));
    this.controls = h("div.step-controls#step-controls", null,
      h("div.row", null, this.metric, this.sides),
      h("div.row", null,
        h("label", { title: "valid steps (plausible; measured kinetics for a kinetic metric) whose mean is the baseline" }, "baseline ", this.baseline, " steps"),
        h("label", { title: "target: baseline + this % of |baseline|" }, "target ", this.target, " %"),
        h("label", { title: "band: target ± this % of |baseline|" }, "± ", this.tolerance, " %")),
      h("div.row", null, this.schedule,
        h("label", { title: "knowledge of results after each block of this many training steps" }, "block ", this.block, " steps"), reset),
      effectList);
    this.view = new StepGaugeView(card);

    const whole = (x: string) => {
      const n = Math.round(parseFloat(x));
      return Number.isFinite(n) && n >= 1 ? n : null;
    };
    const real = (x: string) => (Number.isFinite(parseFloat(x)) ? parseFloat(x) : null);
    this.metric.addEventListener("change", () => feedback.configure({ metric: this.metric.value as StepMetricKey }));
    this.sides.addEventListener("change", () => feedback.configure({ sides: this.sides.value as StepSides }));
    this.schedule.addEventListener("change", () => feedback.configure({ schedule: SCHEDULES[Number(this.schedule.value)]?.[1] ?? [1] }));
    const onNumber = (el: HTMLInputElement, parse: (x: string) => number | null, apply: (v: number) => void) =>
      el.addEventListener("input", () => {
        const v = parse(el.value);
        if (v !== null) apply(v);
      });
    onNumber(this.baseline, whole, (v) => v !== feedback.options.baselineSteps && feedback.configure({ baselineSteps: v }));
    onNumber(this.target, real, (v) => feedback.configure({ targetPct: v }));
    onNumber(this.tolerance, real, (v) => feedback.configure({ tolerancePct: Math.abs(v) }));
    onNumber(this.block, whole, (v) => feedback.configure({ blockSteps: v }));
    reset.addEventListener("click", () => feedback.reset());
  }
}
