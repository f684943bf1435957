// Muscles named on the view: a tooltip for the muscle under the pointer (its activation and
// force = activation × max isometric force, in N and body weights) and the list of the most
// active muscles beside the body (a row click plots that muscle). DOM only; the picking is
// the viewer's, the ranking data/muscle-ranking.ts.
import type { ModelDrawing } from "../gen/myolive/v1/live_pb.js";
import { activationColor } from "../viewer/colormap.js";
import type { Viewer } from "../viewer/viewer.js";
import { muscleForce, topActive } from "../data/muscle-ranking.js";
import { displayScale } from "../data/units.js";
import { h, setText } from "../shared/dom.js";

const TOP_N = 8;

export interface MuscleSource {
  model: ModelDrawing | null;
  /** Activations of the drawn frame, in muscle_names order (empty: none). */
  activations: ArrayLike<number>;
}

/** "786 N · 115 %BW" (without a mass: "786 N"). */
export function forceText(newtons: number, bodyMass: number): string {
  if (!Number.isFinite(newtons)) return "";
  const bw = displayScale("force", "N", false, "bw", bodyMass);
  return bw.unit === "%BW" ? `${newtons.toFixed(0)} N · ${(newtons * bw.factor).toFixed(0)} %BW` : `${newtons.toFixed(0)} N`;
}

export class MusclePanel {
  readonly list: HTMLElement;
  readonly tip: HTMLElement;
  private readonly rows: { row: HTMLElement; name: HTMLElement; bar: HTMLElement; value: HTMLElement }[] = [];
  private readonly order = new Int32Array(TOP_N);
  private readonly rgb = new Float32Array(3);
  private readonly maxForce = new Map<string, number>();
  private forModel: ModelDrawing | null = null;
  private pointer: { x: number; y: number } | null = null;
  /** The muscle the tooltip names (−1: none), for tests. */
  hovered = -1;

  constructor(private readonly canvas: HTMLCanvasElement, private readonly viewer: Viewer,
    private readonly source: () => MuscleSource, onChoose?: (muscle: string) => void) {
    this.tip = h("div.muscle-tip.view-overlay#muscle-tip", { role: "tooltip", hidden: true });
    const body = h("div.top-rows");
    for (let k = 0; k < TOP_N; k++) {
      const name = h("span.top-name");
      const bar = h("i.top-bar");
      const value = h("span.top-value");
      const row = h("button.top-row", { type: "button", hidden: true, title: "plot this muscle" }, name, h("span.top-track", null, bar), value);
      row.addEventListener("click", () => { if (row.dataset.muscle) onChoose?.(row.dataset.muscle); });
      this.rows.push({ row, name, bar, value });
      body.append(row);
    }
    this.list = h("div.top-muscles.view-overlay#top-muscles", { "aria-label": "most active muscles" },
      h("div.top-title", null, "Most active muscles"), body);
    // A mouse names what it hovers; a touch (tablets) what it taps.
    const point = (e: PointerEvent) => {
      this.pointer = { x: e.offsetX, y: e.offsetY };
      this.updateTip();
    };
    canvas.addEventListener("pointermove", point);
    canvas.addEventListener("pointerdown", point);
    canvas.addEventListener("pointerleave", () => {
      this.pointer = null;
      this.updateTip();
    });
  }

  /** Refreshes the list and the tooltip (the body moves under a still pointer); a few times a second. */
  update(): void {
    const { model, activations } = this.source();
    this.indexModel(model);
    const n = model ? topActive(activations, TOP_N, this.order) : 0;
    this.list.hidden = n === 0;
    for (let k = 0; k < TOP_N; k++) {
      const r = this.rows[k];
      if (k >= n || !model) {
        r.row.hidden = true;
        continue;
      }
      const i = this.order[k];
      const name = model.muscleNames[i] ?? `muscle ${i}`;
      const a = activations[i];
      r.row.hidden = false;
      r.row.dataset.muscle = name;
      setText(r.name, name);
      setText(r.value, a.toFixed(2));
      const pct = Math.round(100 * Math.min(Math.max(a, 0), 1));
      if (r.bar.dataset.pct !== String(pct)) { // style writes only when the bar changes
        r.bar.dataset.pct = String(pct);
        activationColor(a, this.rgb);
        r.bar.style.width = `${pct}%`;
        r.bar.style.background = `rgb(${(255 * this.rgb[0]) | 0}, ${(255 * this.rgb[1]) | 0}, ${(255 * this.rgb[2]) | 0})`;
      }
    }
    this.updateTip();
  }

  /** Names the muscle under the pointer, if any. */
  private updateTip(): void {
    const { model, activations } = this.source();
    const i = this.pointer && model ? this.viewer.pickMuscle(this.pointer.x, this.pointer.y) : -1;
    this.hovered = i;
    if (i < 0 || !model || !this.pointer) {
      this.tip.hidden = true;
      return;
    }
    this.indexModel(model);
    const name = model.muscleNames[i] ?? `muscle ${i}`;
    const a = i < activations.length ? activations[i] : NaN;
    const fmax = this.maxForce.get(name) ?? 0;
    const force = forceText(muscleForce(a, fmax), model.bodyMass);
    const act = Number.isFinite(a) ? a.toFixed(2) : "not estimated";
    setText(this.tip, `${name} · activation ${act}${force ? ` · force ${force}` : ""}${fmax > 0 ? ` (max ${fmax.toFixed(0)} N)` : ""}`);
    this.tip.hidden = false;
    // Beside the pointer, kept inside the view.
    const w = this.canvas.clientWidth;
    const left = Math.min(this.pointer.x + 14, Math.max(0, w - this.tip.offsetWidth - 4));
    this.tip.style.left = `${left}px`;
    this.tip.style.top = `${Math.max(0, this.pointer.y + 16)}px`;
  }

  private indexModel(model: ModelDrawing | null): void {
    if (model === this.forModel) return;
    this.forModel = model;
    this.maxForce.clear();
    for (const m of model?.muscles ?? []) this.maxForce.set(m.name, m.maxIsometricForce);
  }
}
