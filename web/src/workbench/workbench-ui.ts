// The elements of the workbench (3-D view with its tools, the muscles' colour scale, legend,
// tooltip and most-active list, the plot card, the biofeedback card), built the same way for
// the live and the review page.
import { UNIT_MODES } from "../data/units.js";
import { ESTIMATED_OPACITY } from "../viewer/arrows.js";
import { ACTIVE_RGB, INACTIVE_RGB, UNKNOWN_RGB } from "../viewer/colormap.js";
import { PALETTE } from "../viewer/palette.js";
import type { CameraPreset } from "../viewer/viewer.js";
import { h } from "../shared/dom.js";
import { MusclePanel } from "./muscle-panel.js";
import { Workbench, type WorkbenchElements } from "./workbench.js";

const hex = (c: number) => `#${c.toString(16).padStart(6, "0")}`;
const rgb = (c: readonly number[]) => `rgb(${c.map((x) => Math.round(255 * x)).join(", ")})`;

/** The activation scale (the colour map is linear in RGB, so is a CSS gradient). */
function activationScale(): HTMLElement {
  const bar = h("span.act-bar", { style: `background: linear-gradient(90deg, ${rgb(INACTIVE_RGB)}, ${rgb(ACTIVE_RGB)})` });
  return h("span.act-scale#activation-scale", { title: "muscle activation: blue inactive, red fully active; grey: not estimated" },
    h("b", null, "muscle activation"), h("span.act-end", null, "0"), bar, h("span.act-end", null, "1"),
    h("i", { style: `background:${rgb(UNKNOWN_RGB)}` }), "none");
}

export interface WorkbenchUi {
  /** The 3-D view section (canvas, camera presets, follow, legend, info overlay). */
  view: HTMLElement;
  /** Text in the view's top right corner. */
  overlay: HTMLElement;
  plotCard: HTMLElement;
  gaugeCard: HTMLElement;
  follow: HTMLInputElement;
  bones: HTMLInputElement;
  /** The muscle tooltip and the most-active list: update() a few times a second. */
  muscles: MusclePanel;
  bench: Workbench;
}

export function buildWorkbench(): WorkbenchUi {
  const canvas = h("canvas#view3d", { "aria-label": "3-D view" });
  const presetButtons = (["front", "side", "top", "oblique"] as CameraPreset[]).map((p) =>
    h("button.preset", { type: "button", "data-preset": p }, p === "oblique" ? "3/4" : p[0].toUpperCase() + p.slice(1)));
  const follow = h("input#follow", { type: "checkbox", checked: true });
  const bones = h("input#bones", { type: "checkbox", checked: true });
  const legend = h("div.legend", null, activationScale(),
    ...([["bone", "bones"], ["joint", "joints"], ["point", "measured"], ["ghost", "unlabeled"], ["marker", "estimated"], ["grf", "ground reaction"]] as const)
      .map(([k, label]) => h("span", null, h("i", { style: `background:${hex(PALETTE[k])}` }), label)),
    h("span", { title: "ground reaction estimated by the EKF-D, not measured: a foot on the ground beside the plates" },
      h("i", { style: `background:${hex(PALETTE.grfEstimated)}; opacity:${ESTIMATED_OPACITY}` }), "estimated reaction"));
  const overlay = h("div.view-info");

  const plotSelect = h("select#plot-var", { "aria-label": "plot variable" });
  const plotTitle = h("div.plot-title#plot-title");
  const units = h("select#units", { "aria-label": "units of forces and moments", title: "units of forces and moments" },
    ...UNIT_MODES.map((u) => h("option", { value: u.mode }, u.label)));
  const plotBox = h("div.plot#plot");
  const plotCard = h("section.card.plot-card", null,
    h("div.row", null, h("h2", null, "Plot"), plotSelect, units), plotTitle, plotBox);

  const gaugeMode = h("select#gauge-mode", { "aria-label": "gauge mode", title: "a variable continuously, or a metric once per step" },
    h("option", { value: "variable" }, "continuous"), h("option", { value: "step" }, "per step"));
  const gaugeSelect = h("select#gauge-var", { "aria-label": "gauge variable", class: "variable-only" });
  const bandLo = h("input#band-lo", { type: "number", step: "any", "aria-label": "band low" });
  const bandHi = h("input#band-hi", { type: "number", step: "any", "aria-label": "band high" });
  const bandAuto = h("button#band-auto", { type: "button", title: "the middle half of the last 3 s" }, "auto");
  const tone = h("input#tone", { type: "checkbox" });
  const gaugeBox = h("div.gauge");
  const stepBox = h("div.step-only");
  const gaugeCard = h("section.card.gauge-card#gauge", { "data-band": "unknown", "data-mode": "variable" },
    h("div.row", null, h("h2", null, "Biofeedback"), gaugeMode, gaugeSelect),
    stepBox,
    h("div.row", null, h("label.variable-only", null, "target ", bandLo), h("label.variable-only", null, "to ", bandHi), h("span.variable-only", null, bandAuto),
      h("label", null, tone, "tone")),
    gaugeBox);

  const el: WorkbenchElements = { canvas, plotBox, plotSelect, plotTitle, units, gaugeCard, gaugeBox, gaugeMode, gaugeSelect, stepBox, bandLo, bandHi, bandAuto, tone };
  const bench = new Workbench(el);
  const muscles = new MusclePanel(canvas, bench.viewer,
    () => ({ model: bench.model, activations: bench.drawn?.muscleActivations ?? [] }),
    (name) => bench.selectPlot(`act:${name}`));
  const view = h("section.view", null, canvas,
    h("div.view-tools", null, ...presetButtons, h("label", null, follow, "follow"), h("label", { title: "show the bones" }, bones, "bones")),
    legend, overlay, muscles.list, muscles.tip);
  presetButtons.forEach((b) => b.addEventListener("click", () => bench.viewer.setPreset(b.dataset.preset as CameraPreset)));
  follow.addEventListener("change", () => (bench.viewer.follow = follow.checked));
  bones.addEventListener("change", () => (bench.viewer.bones = bones.checked));
  return { view, overlay, plotCard, gaugeCard, follow, bones, muscles, bench };
}
