// The elements of the workbench (3-D view with its tools and legend, the plot card, the
// biofeedback card), built the same way for the live and the review page.
import { PALETTE } from "../viewer/palette.js";
import type { CameraPreset } from "../viewer/viewer.js";
import { h } from "./dom.js";
import { Workbench, type WorkbenchElements } from "./workbench.js";

const hex = (c: number) => `#${c.toString(16).padStart(6, "0")}`;

export interface WorkbenchUi {
  /** The 3-D view section (canvas, camera presets, follow, legend, info overlay). */
  view: HTMLElement;
  /** Text in the view's top right corner. */
  overlay: HTMLElement;
  plotCard: HTMLElement;
  gaugeCard: HTMLElement;
  follow: HTMLInputElement;
  bench: Workbench;
}

export function buildWorkbench(): WorkbenchUi {
  const canvas = h("canvas#view3d", { "aria-label": "3-D view" });
  const presetButtons = (["front", "side", "top", "oblique"] as CameraPreset[]).map((p) =>
    h("button.preset", { type: "button", "data-preset": p }, p === "oblique" ? "3/4" : p[0].toUpperCase() + p.slice(1)));
  const follow = h("input#follow", { type: "checkbox", checked: true });
  const legend = h("div.legend", null,
    ...([["bone", "skeleton"], ["joint", "joints"], ["point", "measured"], ["ghost", "unlabeled"], ["marker", "estimated"], ["grf", "ground reaction"]] as const)
      .map(([k, label]) => h("span", null, h("i", { style: `background:${hex(PALETTE[k])}` }), label)),
    h("span", null, h("i.gradient"), "muscle 0→1"));
  const overlay = h("div.view-info");
  const view = h("section.view", null, canvas,
    h("div.view-tools", null, ...presetButtons, h("label", null, follow, "follow")),
    legend, overlay);

  const plotSelect = h("select#plot-var", { "aria-label": "plot variable" });
  const plotTitle = h("div.plot-title#plot-title");
  const perKg = h("input#per-kg", { type: "checkbox" });
  const plotBox = h("div.plot#plot");
  const plotCard = h("section.card.plot-card", null,
    h("div.row", null, h("h2", null, "Plot"), plotSelect, h("label", null, perKg, "per kg")), plotTitle, plotBox);

  const gaugeSelect = h("select#gauge-var", { "aria-label": "gauge variable" });
  const bandLo = h("input#band-lo", { type: "number", step: "any", "aria-label": "band low" });
  const bandHi = h("input#band-hi", { type: "number", step: "any", "aria-label": "band high" });
  const bandAuto = h("button#band-auto", { type: "button", title: "the middle half of the last 3 s" }, "auto");
  const tone = h("input#tone", { type: "checkbox" });
  const gaugeBox = h("div.gauge");
  const gaugeCard = h("section.card.gauge-card#gauge", { "data-band": "unknown" },
    h("div.row", null, h("h2", null, "Biofeedback"), gaugeSelect),
    h("div.row", null, h("label", null, "target ", bandLo), h("label", null, "to ", bandHi), bandAuto, h("label", null, tone, "tone")),
    gaugeBox);

  const el: WorkbenchElements = { canvas, plotBox, plotSelect, plotTitle, perKg, gaugeCard, gaugeBox, gaugeSelect, bandLo, bandHi, bandAuto, tone };
  const bench = new Workbench(el);
  presetButtons.forEach((b) => b.addEventListener("click", () => bench.viewer.setPreset(b.dataset.preset as CameraPreset)));
  follow.addEventListener("change", () => (bench.viewer.follow = follow.checked));
  return { view, overlay, plotCard, gaugeCard, follow, bench };
}
