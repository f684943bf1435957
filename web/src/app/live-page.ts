// The live page (not on a review server: main.ts sends `/` to the review there): the stream
// from the WebSocket, status at a glance, server status (the archive's pushes too), the
// workbench (3-D view, plot, gauge) and the operator's controls. One requestAnimationFrame loop
// draws the latest frame; messages are decoded and appended to the history as they arrive.
import { h, setText } from "../shared/dom.js";
import { applyRole, pageHeader } from "../shared/page-chrome.js";
import { mayOperate, reloadIfLoggedOut, type Session } from "../shared/session.js";
import { GaitPanel } from "../workbench/gait-panel.js";
import type { Workbench } from "../workbench/workbench.js";
import { buildWorkbench } from "../workbench/workbench-ui.js";
import { exposeLiveHook } from "./live-hook.js";
import { LiveStatus } from "./live-status.js";
import { LiveStream } from "./live-stream.js";
import { OperatorControls } from "./operator-controls.js";
import { ServerStatusPoller, type ServerInfo } from "../shared/server-status.js";
import { SubjectPanel } from "./subject-panel.js";

/** Status at a glance this often at most (ms). */
const STATUS_EVERY_MS = 200;
/** The gait cards this often at most (ms): the current cycle moves on smoothly enough. */
const GAIT_EVERY_MS = 100;

export function mountLivePage(root: HTMLElement, session: Session, server: ServerInfo): void {
  const ui = buildWorkbench();
  const operator = new OperatorControls((c) => stream.send(c));
  const subject = new SubjectPanel(operator.subjects);
  const gait = new GaitPanel(ui.bench);
  const stream = new LiveStream(ui.bench, {
    hello(hm) {
      if (hm.model) gait.setClinical(hm.clinical);
    },
    frame(f) {
      gait.ingest(f);
    },
    event(e) {
      subject.event(e.kind, e.message);
      operator.showEvent(e.kind, e.message);
    },
    state(s, detail) {
      if (s !== "open") setText(ui.overlay, detail ? `${s} (${detail})` : s);
      // A refused upgrade looks like any lost connection: if the login expired, go to the form.
      if (s === "closed" && !session.demo) reloadIfLoggedOut();
    },
  });
  const status = new LiveStatus(stream, ui, subject);

  const header = pageHeader(session, "live", server, status.stateBadge, status.connBadge, status.recBadge, status.archiveBadge);
  const panel = h("aside.panel", null, status.card, ui.gaugeCard, ui.plotCard, gait.cycleCard, gait.stepCard, operator.el, status.serverLine);
  root.replaceChildren(h("div.app", null, header, status.problems, h("main.live", null, ui.view, panel)));
  applyRole(root, session.role);

  stream.start();
  new ServerStatusPoller((v) => {
    status.server = v;
    if (v.status && !v.error) subject.serverStatus(v.status);
  }).start(1000);
  if (mayOperate(session.role)) void operator.subjects.refresh();
  runLoop(stream, ui.bench, status, gait);
  exposeLiveHook({ session, stream, ui, status, subject, gait });
}

/** One display frame: the latest pose drawn (and its latency noted), the status and the gait cards now and then. */
function runLoop(stream: LiveStream, bench: Workbench, status: LiveStatus, gait: GaitPanel): void {
  let lastStatus = 0;
  let lastGait = 0;
  const loop = (now: number) => {
    stream.latency.displayFrame(now);
    stream.painted(bench.tick());
    if (now - lastStatus > STATUS_EVERY_MS) {
      status.render(now);
      lastStatus = now;
    } else if (now - lastGait > GAIT_EVERY_MS) {
      gait.render();
      lastGait = now;
    }
    requestAnimationFrame(loop);
  };
  requestAnimationFrame(loop);
}
