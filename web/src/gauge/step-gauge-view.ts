// The per-step gauge (step-feedback.ts decides what it shows): the step's value as a bar on a
// scale with the baseline (dashed), the target (solid) and its band (green), the value in large
// digits and the state in words; the card turns green inside the band and red outside, and is
// neutral on a step without feedback. A step on a shared belt (treadmill: its load not
// attributable to the foot) shows no value, the words "SHARED BELT", a neutral card and no tone.
// Under it the operator's lines: the baseline's progress or the block's (with the steps on a
// shared belt left out), the knowledge of results of the last blocks, the side-effect table.
import type { BandState } from "./gauge-logic.js";
import { metricOf, type StepFeedback } from "./step-feedback.js";
import { h, setText } from "../shared/dom.js";

const NS = "http://www.w3.org/2000/svg";
const X0 = 12, X1 = 188, Y = 68, H = 20;

function svg<K extends keyof SVGElementTagNameMap>(tag: K, attrs: Record<string, string | number>): SVGElementTagNameMap[K] {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  return el;
}

/** Digits for a metric's values from the size of its baseline. */
const digitsFor = (b: number) => (!Number.isFinite(b) || Math.abs(b) < 10 ? 2 : Math.abs(b) < 100 ? 1 : 0);
const fmt = (x: number, d: number) => (Number.isFinite(x) ? x.toFixed(d) : "—");
const pct = (x: number) => (Number.isFinite(x) ? `${x > 0 ? "+" : x < 0 ? "−" : "±"}${Math.abs(x).toFixed(1)} %` : "—");

/** The bar's scale: from min(0, lowest) to the highest of baseline × 1.4, band and value, a little beyond. Pure. */
export function stepGaugeScale(baseline: number, band: { lo: number; hi: number } | null, value: number): { min: number; max: number } {
  const xs = [baseline * 1.4, band?.hi ?? NaN, value].filter((x) => Number.isFinite(x));
  const lows = [0, band?.lo ?? NaN, value, baseline].filter((x) => Number.isFinite(x));
  const max = Math.max(...xs, 0);
  const min = Math.min(...lows);
  const span = max - min || 1;
  return { min: min < 0 ? min - 0.05 * span : min, max: max + 0.05 * span };
}

/** "3 steps on a shared belt" ("" for none). */
export const sharedText = (n: number) => (n > 0 ? `${n} step${n > 1 ? "s" : ""} on a shared belt` : "");

export class StepGaugeView {
  readonly el: HTMLElement;
  private readonly svg: SVGSVGElement;
  private readonly band: SVGRectElement;
  private readonly bar: SVGRectElement;
  private readonly baseLine: SVGLineElement;
  private readonly targetLine: SVGLineElement;
  private readonly baseLabel: SVGTextElement;
  private readonly targetLabel: SVGTextElement;
  private readonly value: SVGTSpanElement;
  private readonly unit: SVGTSpanElement;
  private readonly word: SVGTextElement;
  private readonly status: HTMLElement;
  private readonly results: HTMLElement;
  private readonly effects: HTMLTableSectionElement;
  private readonly effectsHead: HTMLElement;
  private lastKey = "";
  private lastShared: unknown = null;
  /** What is drawn (the e2e reads it): the bar's value (NaN: none) and width in the view box, bars drawn so far; shared-belt steps shown, and of them any with a state (a tone). */
  shown = { value: NaN, width: 0, bars: 0, state: "unknown" as BandState, sharedBelt: 0, sharedBeltWithState: 0 };

  constructor(private readonly card: HTMLElement) {
    this.svg = svg("svg", { viewBox: "0 0 200 128", class: "gauge-svg step-gauge-svg", role: "img", "aria-label": "per-step biofeedback" });
    this.word = svg("text", { x: 100, y: 18, class: "gauge-word", "text-anchor": "middle" });
    const readout = svg("text", { x: 100, y: 52, "text-anchor": "middle" });
    this.value = svg("tspan", { class: "gauge-value" });
    this.unit = svg("tspan", { class: "gauge-unit", dx: 4 });
    readout.append(this.value, this.unit);
    this.band = svg("rect", { x: 0, y: Y - 4, width: 0, height: H + 8, class: "step-gauge-band" });
    this.bar = svg("rect", { x: X0, y: Y + 4, width: 0, height: H - 8, class: "step-gauge-bar", id: "step-gauge-bar" });
    this.baseLine = svg("line", { x1: 0, x2: 0, y1: Y - 8, y2: Y + H + 8, class: "step-gauge-baseline" });
    this.targetLine = svg("line", { x1: 0, x2: 0, y1: Y - 8, y2: Y + H + 8, class: "step-gauge-target" });
    this.baseLabel = svg("text", { x: 0, y: Y + H + 20, class: "gauge-limit", "text-anchor": "middle" });
    this.targetLabel = svg("text", { x: 0, y: Y + H + 32, class: "gauge-limit", "text-anchor": "middle" });
    this.svg.append(this.word, readout, svg("rect", { x: X0, y: Y, width: X1 - X0, height: H, class: "step-gauge-track" }),
      this.band, this.bar, this.baseLine, this.targetLine, this.baseLabel, this.targetLabel);
    this.status = h("div.step-status#step-gauge-status");
    this.results = h("div.step-results#step-gauge-results");
    this.effectsHead = h("caption");
    this.effects = h("tbody");
    const table = h("table.step-effects#step-gauge-effects", null, this.effectsHead,
      h("thead", null, h("tr", null, h("th", null, "side effect"), h("th", null, "baseline"), h("th", null, "now"), h("th", null, "change"))), this.effects);
    this.el = h("div.step-gauge#step-gauge", null, this.svg, this.status, this.results, table);
  }

  /** Draws everything anew at the next update (the card was another view's). */
  invalidate(): void {
    this.lastKey = "";
  }

  /** Redraws what changed at time `now` (the frames' clock); returns the state shown. */
  update(fb: StepFeedback, now: number): BandState {
    const d = fb.display(now);
    const key = `${fb.generation}|${d.value}|${d.state}|${d.sharedBelt ? 1 : 0}`;
    if (key === this.lastKey) return d.state;
    this.lastKey = key;
    const o = fb.options;
    const metric = fb.metric;
    const baseline = fb.baseline;
    const band = fb.band();
    const digits = digitsFor(baseline);
    const scale = stepGaugeScale(baseline, band, d.value);
    const x = (v: number) => X0 + ((X1 - X0) * Math.min(1, Math.max(0, (v - scale.min) / (scale.max - scale.min))));
    const visible = (el: SVGElement, on: boolean) => (el.style.display = on ? "" : "none");
    visible(this.band, !!band);
    visible(this.baseLine, Number.isFinite(baseline));
    visible(this.targetLine, Number.isFinite(baseline));
    visible(this.baseLabel, Number.isFinite(baseline));
    visible(this.targetLabel, Number.isFinite(baseline));
    if (band) {
      this.band.setAttribute("x", x(band.lo).toFixed(2));
      this.band.setAttribute("width", Math.max(1, x(band.hi) - x(band.lo)).toFixed(2));
    }
    if (Number.isFinite(baseline)) {
      for (const [line, label, v, name] of [[this.baseLine, this.baseLabel, baseline, "baseline"], [this.targetLine, this.targetLabel, fb.target, "target"]] as const) {
        line.setAttribute("x1", x(v).toFixed(2));
        line.setAttribute("x2", x(v).toFixed(2));
        label.setAttribute("x", Math.min(X1 - 20, Math.max(X0 + 20, x(v))).toFixed(2));
        label.textContent = `${name} ${fmt(v, digits)}`;
      }
    }
    // The step's bar: from the scale's zero (or its low end) to the value.
    const from = x(Math.max(scale.min, Math.min(0, scale.max)));
    const to = Number.isFinite(d.value) ? x(d.value) : from;
    const width = Math.abs(to - from);
    this.bar.setAttribute("x", Math.min(from, to).toFixed(2));
    this.bar.setAttribute("width", width.toFixed(2));
    visible(this.bar, Number.isFinite(d.value));
    this.value.textContent = Number.isFinite(d.value) ? d.value.toFixed(digits) : "—";
    this.unit.textContent = metric.unit;
    this.word.textContent = d.state === "inside" ? "IN BAND" : d.state === "below" ? "BELOW" : d.state === "above" ? "ABOVE"
      : d.sharedBelt ? "SHARED BELT" : Number.isFinite(baseline) ? "" : `BASELINE ${fb.baselineCount}/${o.baselineSteps}`;
    this.word.classList.toggle("shared-belt", !!d.sharedBelt);
    this.card.dataset.band = d.state;
    if (d.sharedBelt) this.card.dataset.step = "shared-belt";
    else delete this.card.dataset.step;
    if (Number.isFinite(d.value) && !(this.shown.value === d.value && this.shown.state === d.state)) this.shown.bars++;
    const newShared = d.sharedBelt && !(this.lastShared === fb.last);
    if (newShared) this.lastShared = fb.last;
    this.shown = { ...this.shown, value: d.value, width, state: d.state,
      sharedBelt: this.shown.sharedBelt + (newShared ? 1 : 0), sharedBeltWithState: this.shown.sharedBeltWithState + (newShared && d.state !== "unknown" ? 1 : 0) };

    const sides = o.sides === "both" ? "both sides" : `${o.sides} side`;
    const last = fb.last;
    const lastText = !last ? "" : last.sharedBelt ? " · last step on a shared belt (both feet on one belt: loads not attributable)"
      : last.phase === "invalid" ? ` · last step skipped (${metric.kinetic ? "off the plates or " : ""}implausible)`
      : last.phase === "training" && !last.feedback ? " · no feedback on this step" : "";
    const shared = sharedText(fb.sharedBelt);
    setText(this.status, !Number.isFinite(baseline)
      ? `measuring the baseline: ${fb.baselineCount} of ${o.baselineSteps} valid steps (${sides})${fb.skipped ? `, ${fb.skipped} skipped` : ""}${shared ? `, ${shared}` : ""}${lastText}`
      : `baseline ${fmt(baseline, digits)} ${metric.unit} (${o.baselineSteps} steps, ${sides}) · target ${pct(o.targetPct)} ± ${o.tolerancePct} % · ` +
        `block ${fb.blocks.length + 1}, step ${fb.blockProgress} of ${o.blockSteps}${shared ? ` · ${shared} so far, left out` : ""}${lastText}`);
    this.results.replaceChildren(...fb.blocks.slice(-3).map((b) =>
      h("div", { "data-block": b.block }, `Block ${b.block + 1}: mean ${fmt(b.mean, digits)} ${metric.unit}, ${pct(b.changePct)} vs baseline, ` +
        `${b.withinPct.toFixed(0)} % of ${b.steps} steps in the band (feedback on ${b.feedbackSteps})${b.sharedBelt ? `; ${sharedText(b.sharedBelt)} left out` : ""}`)));
    setText(this.effectsHead, fb.trained ? `side effects: the last ${Math.min(fb.trained, o.blockSteps)} steps vs the baseline steps` : "side effects (from the first training steps on)");
    this.effects.replaceChildren(...fb.sideEffects().map((e) => {
      const em = metricOf(e.key);
      const dd = digitsFor(e.baseline);
      return h("tr", { "data-effect": e.key, class: Math.abs(e.changePct) >= 10 ? "large" : undefined },
        h("td", null, `${em?.label ?? e.key} (${em?.unit ?? ""})`), h("td", null, fmt(e.baseline, dd)), h("td", null, fmt(e.mean, dd)), h("td", null, pct(e.changePct)));
    }));
    return d.state;
  }
}
