// The review's status card: the live page's tiles for the recorded frame at the position
// (without those of a live connection), its problems, the header's pipeline-state badge and the
// view's info text; a few times a second.
import { h, setText } from "../shared/dom.js";
import { pipelineStateBadge, showPipelineState } from "../shared/page-chrome.js";
import { assessLive } from "../shared/status-logic.js";
import { StatusTiles } from "../shared/status-tiles.js";
import type { WorkbenchUi } from "../workbench/workbench-ui.js";
import type { TrialPlayer } from "./trial-player.js";

/** Status items that describe a live connection, not a recording. */
const LIVE_ONLY = new Set(["connection", "rate", "latency"]);

export class ReviewStatus {
  readonly stateBadge = pipelineStateBadge();
  readonly card: HTMLElement;
  private readonly tiles = new StatusTiles();
  private readonly problems = h("div.note#problems");

  constructor(private readonly player: TrialPlayer, private readonly ui: WorkbenchUi) {
    this.card = h("section.card", null, h("h2", null, "Status (recorded)"), this.tiles.el, this.problems);
  }

  render(): void {
    const { player: { trial, store, clock }, ui: { bench, overlay } } = this;
    const f = bench.latest;
    const m = bench.model;
    const a = assessLive({
      connection: "open", frame: f, frameRate: trial?.cameraRate ?? 0, cameraRate: trial?.cameraRate ?? 0, sinceLastFrameMs: 0,
      markerCount: m?.markerNames.length ?? 0, bodyMass: m?.bodyMass ?? 0, sinceRebootMs: Infinity, connectedForMs: Infinity,
      feet: m?.feet,
    });
    this.tiles.update(a.items.filter((i) => !LIVE_ONLY.has(i.key)));
    this.ui.muscles.update();
    showPipelineState(this.stateBadge, f);
    const list = a.problems.filter((p) => !/server|frames\/s|latency/i.test(p.text)).map((p) => p.text);
    if (store?.lastError) list.push(`frames: ${store.lastError}`);
    setText(this.problems, f ? (list.length ? list.join(" · ") : "no problems in this frame") : "");
    if (f && clock) setText(overlay, `frame ${f.number} · t ${f.time.toFixed(2)} s · ${bench.viewer.stats.renderFps.toFixed(0)} fps render`);
    else if (!trial) setText(overlay, "open a trial from the list");
  }
}
