// The live page's status at a glance, redrawn a few times a second (DOM text is not free): the
// tiles (status-logic's assessment and the arrival → paint latency), the chosen subject, the
// header's badges (the archive's among them), the banner naming every problem, the server line from GET /api/v1/status and
// the view's info text.
import { h, setLevel, setText } from "../shared/dom.js";
import { archiveBadge, pipelineStateBadge, showArchive, showPipelineState } from "../shared/page-chrome.js";
import { assessLive, type Level, type Problem } from "../shared/status-logic.js";
import { StatusTiles } from "../shared/status-tiles.js";
import type { WorkbenchUi } from "../workbench/workbench-ui.js";
import type { LiveStream } from "./live-stream.js";
import type { ServerStatusView } from "../shared/server-status.js";
import type { SubjectPanel } from "./subject-panel.js";

export class LiveStatus {
  readonly stateBadge = pipelineStateBadge();
  readonly recBadge = h("span.badge.rec#recording", { hidden: true }, "● REC");
  readonly connBadge = h("span.badge#connection", null, "—");
  /** The archive's pushes (a lab server with an archive; hidden otherwise). */
  readonly archiveBadge = archiveBadge();
  readonly problems = h("div.problems#problems", { role: "status", "aria-live": "polite" });
  readonly serverLine = h("div.server#server-status", null, "server: …");
  readonly card: HTMLElement;
  /** The newest GET /api/v1/status poll. */
  server: ServerStatusView | null = null;
  private readonly tiles = new StatusTiles();

  constructor(private readonly stream: LiveStream, private readonly ui: WorkbenchUi, private readonly subject: SubjectPanel) {
    this.card = h("section.card", null, h("h2", null, "Status"), subject.line, this.tiles.el);
  }

  render(now: number): void {
    const { stream, ui: { bench } } = this;
    const f = bench.latest;
    const hello = stream.hello;
    const model = hello?.model;
    const a = assessLive({
      connection: stream.connState,
      frame: f,
      frameRate: stream.conn.stats.frameRate,
      cameraRate: hello?.cameraRate ?? 0,
      sinceLastFrameMs: f ? now - stream.lastFrameAt : Infinity,
      markerCount: model?.markerNames.length ?? 0,
      bodyMass: model?.bodyMass ?? 0,
      sinceRebootMs: now - stream.rebootAt,
      connectedForMs: now - stream.connectedAt,
      bodyLabels: model?.bodies.map((b) => b.name),
      feet: model?.feet,
    });
    this.tiles.update([...a.items, stream.latency.statusItem(now)]);
    this.ui.muscles.update();
    const sub = this.subject.render(now);
    showPipelineState(this.stateBadge, f);
    setText(this.connBadge, stream.connState === "open" ? `${stream.conn.stats.frameRate.toFixed(0)} fps` : stream.connState);
    setLevel(this.connBadge, a.items[0]?.level ?? "idle");
    const list = [...a.problems];
    const musclesError = bench.viewer.model?.muscles.error;
    if (musclesError) list.push({ level: "warn", text: `Muscles not drawn: ${musclesError}` });
    if (sub.level === "error") list.push({ level: "error", text: sub.text });
    if (stream.conn.stats.decodeErrors > 0) list.push({ level: "warn", text: `${stream.conn.stats.decodeErrors} messages could not be decoded` });
    this.renderServer(list);
    const level: Level = list.some((p) => p.level === "error") ? "error" : list.length ? "warn" : "ok";
    setLevel(this.problems, level);
    setText(this.problems, list.length ? list.map((p) => p.text).join(" · ") : "No problems");
    if (f) setText(this.ui.overlay, `frame ${f.number} · t ${f.time.toFixed(2)} s · ${bench.viewer.stats.renderFps.toFixed(0)} fps render`);
  }

  /** Server-level problems from REST into the list; the server line and the REC badge. */
  private renderServer(list: Problem[]): void {
    const v = this.server;
    if (!v) return;
    const s = v.status;
    if (v.error) list.push({ level: "warn", text: `GET /api/v1/status: ${v.error}` });
    if (v.newDrops > 0) list.push({ level: "error", text: `Pipeline dropped ${v.newDrops} input frames in the last second` });
    if (!s) return;
    setText(this.serverLine, `server ${s.serverVersion} · ${s.source}${s.demo ? " (demo)" : ""} · up ${fmtDuration(s.uptime)} · ` +
      `${s.frames} frames, ${s.framesDropped} dropped · ${s.clients} client${s.clients === 1 ? "" : "s"}, ` +
      `${s.clientFramesDropped} frames dropped for slow clients · ${s.recording ? "RECORDING" : "not recording"}`);
    setLevel(this.serverLine, v.newDrops > 0 ? "error" : v.newClientDrops > 0 ? "warn" : "ok");
    this.recBadge.hidden = !s.recording;
    showArchive(this.archiveBadge, s);
  }
}

function fmtDuration(s: number): string {
  if (s < 120) return `${s.toFixed(0)} s`;
  if (s < 7200) return `${(s / 60).toFixed(0)} min`;
  return `${(s / 3600).toFixed(1)} h`;
}
