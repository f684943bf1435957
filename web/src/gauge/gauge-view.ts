// The big biofeedback gauge: a half-circle scale with the target band, a needle, the value in
// large digits; the card turns green inside the band and red outside.
import { type Band, type BandState, scaleFraction } from "./gauge-logic.js";

const NS = "http://www.w3.org/2000/svg";
const CX = 100, CY = 100, R = 80;

function svg<K extends keyof SVGElementTagNameMap>(tag: K, attrs: Record<string, string | number>): SVGElementTagNameMap[K] {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  return el;
}

/** Point on the arc at fraction f (0: left end, 1: right end). */
function arcPoint(f: number, r = R): [number, number] {
  const a = Math.PI * (1 - f);
  return [CX + r * Math.cos(a), CY - r * Math.sin(a)];
}

function arcPath(f0: number, f1: number): string {
  const [x0, y0] = arcPoint(f0);
  const [x1, y1] = arcPoint(f1);
  return `M ${x0.toFixed(2)} ${y0.toFixed(2)} A ${R} ${R} 0 0 1 ${x1.toFixed(2)} ${y1.toFixed(2)}`;
}

export class GaugeView {
  readonly el: SVGSVGElement;
  private readonly band: SVGPathElement;
  private readonly needle: SVGLineElement;
  private readonly value: SVGTSpanElement;
  private readonly unit: SVGTSpanElement;
  private readonly word: SVGTextElement;
  private readonly minLabel: SVGTextElement;
  private readonly maxLabel: SVGTextElement;
  private lastKey = "";

  constructor(private readonly card: HTMLElement) {
    this.el = svg("svg", { viewBox: "0 0 200 150", class: "gauge-svg", role: "img", "aria-label": "biofeedback gauge" });
    this.el.append(svg("path", { d: arcPath(0, 1), class: "gauge-track" }));
    this.band = svg("path", { d: arcPath(0.33, 0.67), class: "gauge-band" });
    this.needle = svg("line", { x1: CX, y1: CY, x2: CX, y2: CY - R, class: "gauge-needle" });
    // Value and unit below the hub, the band state in words inside the arc (not colour alone).
    const readout = svg("text", { x: CX, y: CY + 42, "text-anchor": "middle" });
    this.value = svg("tspan", { class: "gauge-value" });
    this.unit = svg("tspan", { class: "gauge-unit", dx: 4 });
    readout.append(this.value, this.unit);
    this.word = svg("text", { x: CX, y: CY - 30, class: "gauge-word", "text-anchor": "middle" });
    this.minLabel = svg("text", { x: CX - R, y: CY + 18, class: "gauge-limit", "text-anchor": "middle" });
    this.maxLabel = svg("text", { x: CX + R, y: CY + 18, class: "gauge-limit", "text-anchor": "middle" });
    this.el.append(this.band, this.word, this.needle, svg("circle", { cx: CX, cy: CY, r: 5, class: "gauge-hub" }), readout, this.minLabel, this.maxLabel);
  }

  /** Draws everything anew at the next update (the card was another view's). */
  invalidate(): void {
    this.lastKey = "";
  }

  update(value: number, band: Band | null, scale: { min: number; max: number }, state: BandState, unit: string): void {
    const digits = Math.abs(scale.max - scale.min) < 10 ? 2 : Math.abs(scale.max - scale.min) < 100 ? 1 : 0;
    const key = `${Number.isFinite(value) ? value.toFixed(digits) : "—"}|${band?.lo}|${band?.hi}|${scale.min.toFixed(3)}|${scale.max.toFixed(3)}|${state}|${unit}`;
    if (key === this.lastKey) return;
    this.lastKey = key;
    if (band) {
      this.band.setAttribute("d", arcPath(scaleFraction(band.lo, scale), scaleFraction(band.hi, scale)));
      this.band.style.display = "";
    } else {
      this.band.style.display = "none";
    }
    const f = scaleFraction(value, scale);
    const [x, y] = arcPoint(Number.isFinite(f) ? f : 0.5, R - 6);
    this.needle.setAttribute("x2", x.toFixed(2));
    this.needle.setAttribute("y2", y.toFixed(2));
    this.needle.style.display = Number.isFinite(f) ? "" : "none";
    this.value.textContent = Number.isFinite(value) ? value.toFixed(digits) : "—";
    this.unit.textContent = unit;
    this.minLabel.textContent = scale.min.toFixed(digits);
    this.maxLabel.textContent = scale.max.toFixed(digits);
    this.word.textContent = state === "inside" ? "IN BAND" : state === "below" ? "BELOW" : state === "above" ? "ABOVE" : band ? "" : "set a target";
    this.card.dataset.band = state;
  }
}
