// The live page: the stream from the WebSocket, status at a glance, server status, the
// workbench (3-D view, plot, gauge) and the operator's controls. One requestAnimationFrame loop
// draws the latest frame; messages are decoded and appended to the history as they arrive.
import { h, setText } from "../shared/dom.js";
import { applyRole, pageHeader } from "../shared/page-chrome.js";
import { mayOperate, reloadIfLoggedOut, type Session } from "../shared/session.js";
import type { Workbench } from "../workbench/workbench.js";
import { buildWorkbench } from "../workbench/workbench-ui.js";
import { exposeLiveHook } from "./live-hook.js";
import { LiveStatus } from "./live-status.js";
import { LiveStream } from "./live-stream.js";
import { OperatorControls } from "./operator-controls.js";
import { ServerStatusPoller } from "./server-status.js";
import { SubjectPanel } from "./subject-panel.js";

/** Status at a glance this often at most (ms). */
const STATUS_EVERY_MS = 200;

export function mountLivePage(root: HTMLElement, session: Session): void {
  const ui = buildWorkbench();
  const operator = new OperatorControls((c) => stream.send(c));
  const subject = new SubjectPanel(operator.subjects);
  const stream = new LiveStream(ui.bench, {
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

  const header = pageHeader(session, "live", status.stateBadge, status.connBadge, status.recBadge);
  const panel = h("aside.panel", null, status.card, ui.gaugeCard, ui.plotCard, operator.el, status.serverLine);
  root.replaceChildren(h("div.app", null, header, status.problems, h("main.live", null, ui.view, panel)));
  applyRole(root, session.role);

  stream.start();
  new ServerStatusPoller((v) => {
    status.server = v;
    if (v.status && !v.error) subject.serverStatus(v.status);
  }).start(1000);
  if (mayOperate(session.role)) void operator.subjects.refresh();
  runLoop(stream, ui.bench, status);
  exposeLiveHook({ session, stream, ui, status, subject });
}

/** One display frame: the latest pose drawn (and its latency noted), the status now and then. */
function runLoop(stream: LiveStream, bench: Workbench, status: LiveStatus): void {
  let lastStatus = 0;
  const loop = (now: number) => {
    stream.latency.displayFrame(now);
    stream.painted(bench.tick());
    if (now - lastStatus > STATUS_EVERY_MS) {
      status.render(now);
      lastStatus = now;
    }
    requestAnimationFrame(loop);
  };
  requestAnimationFrame(loop);
}
