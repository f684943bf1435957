// Review of recorded takes (on a lab server, or all of a review server's: `serve --review`):
// subjects, sessions and trials (with filters); open a trial and play,
// pause, scrub and change speed; the same workbench (3-D view, plot, gauge) and status tiles as
// the live page, fed from frames fetched over REST in chunks (FrameStore) at the position of a
// playback clock (PlaybackClock); the trial's gait cycles, per-step bar and steps table (TrialGait,
// from the whole trial read once); export links for the storage's formats. One
// requestAnimationFrame loop: advance the clock, append the frames passed to the history, draw.
import type { TrialRecord } from "../gen/myolive/v1/live_pb.js";
import { h, setText } from "../shared/dom.js";
import { applyRole, archiveBadge, pageHeader, showArchive } from "../shared/page-chrome.js";
import { ServerStatusPoller, type ServerInfo } from "../shared/server-status.js";
import { reloadIfUnauthorized, type Session } from "../shared/session.js";
import type { Workbench } from "../workbench/workbench.js";
import { buildWorkbench } from "../workbench/workbench-ui.js";
import { ExportCard } from "./export-card.js";
import { formatTime } from "./playback.js";
import { exposeReviewHook } from "./review-hook.js";
import { ReviewStatus } from "./review-status.js";
import { TrialGait } from "./trial-gait.js";
import { TrialList } from "./trial-list.js";
import { TrialPlayer } from "./trial-player.js";
import { Transport } from "./transport.js";

/** The status card this often at most (ms). */
const STATUS_EVERY_MS = 200;
/** The gait cards this often at most (ms). */
const GAIT_EVERY_MS = 100;

export function mountReviewPage(root: HTMLElement, session: Session, server: ServerInfo): void {
  const ui = buildWorkbench();
  const player = new TrialPlayer(ui.bench);
  const transport = new Transport(() => player.clock, (t) => player.seek(t));
  const trials = new TrialList((id) => void openTrial(id));
  const status = new ReviewStatus(player, ui);
  const exports = new ExportCard();
  const gait = new TrialGait(ui.bench, (t) => player.seek(t));
  const info = h("div.server#trial-info", null, "");

  const archive = archiveBadge();
  const header = pageHeader(session, "review", server, status.stateBadge, archive);
  const panel = h("aside.panel", null, trials.el, status.card, ui.plotCard, ui.gaugeCard,
    gait.panel.cycleCard, gait.panel.stepCard, gait.table.el, exports.el, info);
  root.replaceChildren(h("div.app", null, header, transport.el, h("main.live.review", null, ui.view, panel)));
  applyRole(root, session.role);

  let opening = 0;
  async function openTrial(id: string): Promise<void> {
    const my = ++opening;
    setText(transport.title, `opening trial ${id}…`);
    try {
      const t = await player.fetch(id);
      if (my !== opening) return;
      transport.opened(player.start(t, transport.chosenSpeed));
      void gait.load(t, ui.bench.channels?.clinical ?? []);
      setText(transport.title, `${t.name || "trial"} · #${t.id} · ${t.subjectCode || "no subject"} · ${t.created.slice(0, 16).replace("T", " ")}`);
      trials.markActive(String(t.id));
      exports.setTrial(t);
      setText(info, trialInfo(t));
      const url = new URL(window.location.href);
      url.searchParams.set("trial", String(t.id));
      window.history.replaceState(null, "", url);
    } catch (e) {
      reloadIfUnauthorized(e);
      if (my === opening) setText(transport.title, `trial ${id}: ${e instanceof Error ? e.message : e}`);
    }
  }

  // A lab server's archive: its pushes in the header (a review server has none to show).
  showArchive(archive, server.status);
  if (server.status?.archive) new ServerStatusPoller((v) => { if (v.status) showArchive(archive, v.status); }).start(2000);

  runLoop(player, transport, ui.bench, status, gait);
  void (async () => {
    await trials.load();
    const id = new URLSearchParams(window.location.search).get("trial");
    if (id) await openTrial(id);
  })();
  exposeReviewHook({ session, ui, player, gait, openTrial });
}

/** "600 frames at 100 Hz, filter ekf-k · events: 0:01.20 recording started; …" */
function trialInfo(t: TrialRecord): string {
  const ev = t.events.map((e) => `${formatTime(e.time - t.started)} ${e.kind.replace(/_/g, " ")}${e.message ? `: ${e.message}` : ""}`);
  return `${t.frames} frames at ${t.cameraRate.toFixed(0)} Hz, filter ${t.filter || "—"}` + (ev.length ? ` · events: ${ev.join("; ")}` : "");
}

/** One display frame: the position on and the transport showing it, the pose drawn, the status and the gait cards now and then. */
function runLoop(player: TrialPlayer, transport: Transport, bench: Workbench, status: ReviewStatus, gait: TrialGait): void {
  let lastStatus = 0;
  let lastGait = 0;
  const step = (now: number) => {
    const clock = player.advance(now);
    if (clock) transport.show(clock, player.needRefill);
    bench.tick();
    if (now - lastStatus > STATUS_EVERY_MS) {
      lastStatus = now;
      status.render();
    } else if (now - lastGait > GAIT_EVERY_MS) {
      lastGait = now;
      gait.panel.render();
    }
    requestAnimationFrame(step);
  };
  requestAnimationFrame(step);
}
