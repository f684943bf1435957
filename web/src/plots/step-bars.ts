// The per-step bar: one bar per step (the last ~20, oldest left) of the stance's first peak of
// the external knee adduction moment (N·m/kg), in the side's colour; a step whose stance was
// not wholly on force plates is drawn as "not measured" (an outlined stub), never as zero; one
// on a shared belt (treadmill: a belt under the foot carried the other foot too, so its load is
// not attributable) as a grey cross-hatched stub, taller, marked "shared belt", never a value.
import type { Step } from "../data/gait-cycles.js";
import { h, setText } from "../shared/dom.js";
import { SIDE_COLOURS } from "./cycle-plot.js";

const SIDE_NAMES = ["Right", "Left"];

/** The bar scale: from min(0, lowest) to the highest rounded up to 0.1 (at least 0.1). Pure. */
export function stepScale(values: readonly number[]): { lo: number; hi: number } {
  const v = values.filter((x) => Number.isFinite(x));
  const hi = Math.max(0.1, Math.ceil(Math.max(0, ...v) * 10 - 1e-9) / 10);
  const lo = Math.min(0, Math.floor(Math.min(0, ...v) * 10 + 1e-9) / 10);
  return { lo, hi };
}

export class StepBars {
  readonly el: HTMLElement;
  private readonly track: HTMLElement;
  private readonly top: HTMLElement;
  private readonly bottom: HTMLElement;
  readonly summary: HTMLElement;
  /** What is drawn: bars, of which measured, not measured, on a shared belt (for the e2e check). */
  shown = { bars: 0, measured: 0, notMeasured: 0, sharedBelt: 0 };

  constructor() {
    this.top = h("span.step-scale-top");
    this.bottom = h("span.step-scale-bottom");
    this.track = h("div.step-track");
    this.summary = h("div.step-summary#step-summary", null, "no steps yet");
    this.el = h("div.step-bars#step-bars", { role: "img", "aria-label": "first peak of the knee adduction moment per step" },
      h("div.step-scale", null, this.top, this.bottom), this.track);
  }

  update(steps: readonly Step[]): void {
    const { lo, hi } = stepScale(steps.map((s) => s.kamFirst));
    setText(this.top, hi.toFixed(1));
    setText(this.bottom, lo.toFixed(1));
    const span = hi - lo;
    const zero = (100 * -lo) / span;
    const cols = steps.map((s) => {
      const side = SIDE_NAMES[s.side] ?? "?";
      const when = `${side} step, foot off at ${s.footOff.toFixed(2)} s`;
      if (s.notAttributable) {
        return h("div.step", { "data-side": s.side },
          h("div.step-bar.shared-belt", { style: `bottom:${zero.toFixed(1)}%; border-top-color:${SIDE_COLOURS[s.side] ?? "#888"}`,
            title: `${when}: shared belt — both feet on one belt: loads not attributable`, "aria-label": "shared belt" }));
      }
      if (!s.measured) {
        return h("div.step", { "data-side": s.side },
          h("div.step-bar.not-measured", { style: `bottom:${zero.toFixed(1)}%; border-color:${SIDE_COLOURS[s.side] ?? "#888"}`,
            title: `${when}: not measured (the stance was not wholly on force plates)`, "aria-label": "not measured" }));
      }
      const v = s.kamFirst;
      const height = (100 * Math.abs(v)) / span;
      const bottom = v >= 0 ? zero : zero - height;
      return h("div.step", { "data-side": s.side },
        h("div.step-bar.measured", { style: `bottom:${bottom.toFixed(1)}%; height:${height.toFixed(1)}%; background:${SIDE_COLOURS[s.side] ?? "#888"}`,
          title: `${when}: ${v.toFixed(2)} N·m/kg` }));
    });
    this.track.replaceChildren(h("div.step-zero", { style: `bottom:${zero.toFixed(1)}%` }), ...cols);
    const measured = steps.filter((s) => s.measured).length;
    const shared = steps.filter((s) => s.notAttributable).length;
    this.shown = { bars: steps.length, measured, notMeasured: steps.length - measured - shared, sharedBelt: shared };
    const last = (side: number) => {
      const s = [...steps].reverse().find((x) => x.side === side);
      return s ? `${SIDE_NAMES[side][0]} ${s.notAttributable ? "shared belt" : s.measured ? `${s.kamFirst.toFixed(2)}` : "not measured"}` : "";
    };
    setText(this.summary, steps.length
      ? `last: ${[last(0), last(1)].filter((x) => x).join(" · ")} · ${measured} of ${steps.length} steps measured` +
        (shared ? ` · ${shared} on a shared belt (loads not attributable)` : "")
      : "no steps yet");
  }
}
