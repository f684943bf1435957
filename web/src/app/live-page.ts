// The live page: connection, status at a glance, server status, the workbench (3-D view, plot,
// gauge) and the operator's controls. One requestAnimationFrame loop draws the latest frame;
// messages are decoded and appended to the history as they arrive.
import { PipelineState, type Frame, type Hello } from "../gen/myolive/v1/live_pb.js";
import { PALETTE } from "../viewer/palette.js";
import type { CameraPreset } from "../viewer/viewer.js";
import { decodeServerMessage, LiveConnection, liveUrl, type ConnectionState } from "./connection.js";
import { h, setLevel, setText } from "./dom.js";
import { LatencyMonitor } from "./latency-monitor.js";
import { ServerStatusPoller, type ServerStatusView } from "./server-status.js";
import { applyRole, logOut, mayOperate, type Session } from "./session.js";
import { assessLive, STATE_TEXT, type Level } from "./status-logic.js";
import { StatusTiles } from "./status-tiles.js";
import { buildSubjectControls } from "./subject-controls.js";
import { describeSubject, NO_SUBJECT, subjectOnEvent, subjectOnStatus, type SubjectState } from "./subject-logic.js";
import { buildWorkbench } from "./workbench-ui.js";

export function logoutButton(): HTMLButtonElement {
  const b = h("button#logout", { type: "button" }, "Log out");
  b.addEventListener("click", async () => {
    await logOut();
    window.location.reload();
  });
  return b;
}

export function mountLivePage(root: HTMLElement, session: Session): void {
  // ---- layout
  const { view, overlay, plotCard, gaugeCard, follow, muscles, bench } = buildWorkbench();

  const stateBadge = h("span.badge#pipeline-state", null, "—");
  const recBadge = h("span.badge.rec#recording", { hidden: true }, "● REC");
  const connBadge = h("span.badge#connection", null, "—");
  const problems = h("div.problems#problems", { role: "status", "aria-live": "polite" });
  const header = h("header.topbar", null,
    h("span.brand", null, "myolive"), stateBadge, connBadge, recBadge,
    h("nav", null, h("a.active", { href: "/" }, "Live"), h("a", { href: "/review" }, "Review")),
    h("span.user#user", null, session.demo ? `demo · ${session.role} (no login)` : `${session.name} · ${session.role}`),
    session.demo ? null : logoutButton());

  const tiles = new StatusTiles();
  // The chosen subject and its calibration: for everyone (reviewers too).
  const subjectLine = h("div.subject-status#subject-status", { "data-level": "idle" }, "Subject: …");
  const statusCard = h("section.card", null, h("h2", null, "Status"), subjectLine, tiles.el);
  const serverLine = h("div.server#server-status", null, "server: …");

  const reinit = h("button#reinitialize", { type: "button", title: "label and scale again (a new tracker)" }, "Reinitialize");
  const trialName = h("input#trial-name", { type: "text", value: "trial", "aria-label": "trial name", size: 10 });
  const startRec = h("button#start-recording", { type: "button" }, "● Record");
  const stopRec = h("button#stop-recording", { type: "button" }, "■ Stop");
  const controlsNote = h("div.note#controls-note");
  // Commands go over the WebSocket; the server answers with events (done, failed, forbidden).
  const command = (what: string, c: Parameters<LiveConnection["send"]>[0]) => {
    const ok = conn.send(c);
    setText(controlsNote, ok ? `${what} sent ${new Date().toLocaleTimeString()}` : "not connected: nothing sent");
  };
  const subjectControls = buildSubjectControls(command);
  const controls = h("section.card.controls#controls", { "data-role": "operator" },
    h("h2", null, "Operator"),
    subjectControls.el,
    h("div.row", null, reinit),
    h("div.row", null, trialName, startRec, stopRec),
    controlsNote);


  const panel = h("aside.panel", null, statusCard, gaugeCard, plotCard, controls, serverLine);
  root.replaceChildren(h("div.app", null, header, problems, h("main.live", null, view, panel)));
  applyRole(root, session.role);

  // ---- behaviour
  let hello: Hello | null = null;
  let connState: ConnectionState = "connecting";
  let connectedAt = 0;
  let lastFrameAt = 0;
  let lastReboots = -1;
  let lastNotTracking = -1; // number of the newest frame that was not TRACKING
  let rebootAt = -Infinity;
  let serverView: ServerStatusView | null = null;
  const events: { kind: string; message: string; at: number }[] = [];
  let subject: SubjectState = NO_SUBJECT;
  /** Decode + history append of the newest frame (ms): its share of the per-frame cost. */
  let latestReceiveMs = 0;
  const latency = new LatencyMonitor((t) => conn.ping(t));

  const conn = new LiveConnection(liveUrl(), {
    hello(hm) {
      hello = hm;
      if (hm.model) bench.setModel(hm.model, hm.cameraRate, hm.clinical);
      lastReboots = -1;
    },
    frame(f: Frame, at: number, decodeMs: number) {
      lastFrameAt = at;
      const reboots = f.quality?.reboots ?? 0;
      if (lastReboots >= 0 && reboots > lastReboots) rebootAt = at;
      lastReboots = reboots;
      if (f.state !== PipelineState.TRACKING) lastNotTracking = Number(f.number);
      bench.ingest(f);
      latestReceiveMs = decodeMs + bench.lastIngestMs;
      latency.received(f, at);
    },
    pong(p, at) {
      latency.pong(p, at);
    },
    event(e) {
      events.push({ kind: e.kind, message: e.message, at: performance.now() });
      if (events.length > 50) events.shift();
      subject = subjectOnEvent(subject, e.kind, e.message, performance.now());
      subjectControls.setChosen(subject.code);
      setText(controlsNote, `${e.kind.replace(/_/g, " ")}: ${e.message}`);
    },
    state(s, detail) {
      connState = s;
      if (s === "open") {
        connectedAt = performance.now();
        latency.connected();
      }
      if (s !== "open") setText(overlay, detail ? `${s} (${detail})` : s);
      // A refused upgrade looks like any lost connection: if the login expired, go to the form.
      if (s === "closed" && !session.demo)
        void fetch("/api/v1/session", { cache: "no-store" }).then((r) => { if (r.status === 401) window.location.reload(); }, () => undefined);
    },
  });
  conn.start();
  new ServerStatusPoller((v) => {
    serverView = v;
    const s = v.status;
    if (!s || v.error) return;
    subject = subjectOnStatus(subject, { subject: s.subject, calibrationFromStore: s.calibrationFromStore,
      calibrationsStored: s.calibrationsStored, tracking: s.state === PipelineState.TRACKING }, performance.now());
    subjectControls.setChosen(subject.code);
  }).start(1000);
  if (mayOperate(session.role)) void subjectControls.refresh();
  reinit.addEventListener("click", () => command("reinitialize", { case: "reinitialize", value: {} }));
  startRec.addEventListener("click", () =>
    command("start recording", { case: "startRecording", value: { trialName: trialName.value.trim() || "trial" } }));
  stopRec.addEventListener("click", () => command("stop recording", { case: "stopRecording", value: {} }));

  // ---- status at a glance (5 Hz: DOM text is not free)
  function renderStatus(now: number): void {
    const f = bench.latest;
    const model = hello?.model;
    const a = assessLive({
      connection: connState,
      frame: f,
      frameRate: conn.stats.frameRate,
      cameraRate: hello?.cameraRate ?? 0,
      sinceLastFrameMs: f ? now - lastFrameAt : Infinity,
      markerCount: model?.markerNames.length ?? 0,
      bodyMass: model?.bodyMass ?? 0,
      sinceRebootMs: now - rebootAt,
      connectedForMs: now - connectedAt,
      bodyLabels: model?.bodies.map((b) => b.name),
    });
    tiles.update([...a.items, latency.statusItem(now)]);
    muscles.update();
    const sub = describeSubject(subject, now);
    setText(subjectLine, sub.text);
    setLevel(subjectLine, sub.level);
    const stateText = f ? STATE_TEXT[f.state] ?? "—" : "—";
    setText(stateBadge, stateText);
    setLevel(stateBadge, !f ? "idle" : f.state === PipelineState.TRACKING ? "ok" : f.state === PipelineState.REBOOTING ? "error" : "warn");
    setText(connBadge, connState === "open" ? `${conn.stats.frameRate.toFixed(0)} fps` : connState);
    setLevel(connBadge, a.items[0]?.level ?? "idle");
    const list = [...a.problems];
    const musclesError = bench.viewer.model?.muscles.error;
    if (musclesError) list.push({ level: "warn", text: `Muscles not drawn: ${musclesError}` });
    if (sub.level === "error") list.push({ level: "error", text: sub.text });
    if (conn.stats.decodeErrors > 0) list.push({ level: "warn", text: `${conn.stats.decodeErrors} messages could not be decoded` });
    // Server-level problems from REST.
    if (serverView) {
      const s = serverView.status;
      if (serverView.error) list.push({ level: "warn", text: `GET /api/v1/status: ${serverView.error}` });
      if (serverView.newDrops > 0) list.push({ level: "error", text: `Pipeline dropped ${serverView.newDrops} input frames in the last second` });
      if (s) {
        setText(serverLine, `server ${s.serverVersion} · ${s.source}${s.demo ? " (demo)" : ""} · up ${fmtDuration(s.uptime)} · ` +
          `${s.frames} frames, ${s.framesDropped} dropped · ${s.clients} client${s.clients === 1 ? "" : "s"}, ` +
          `${s.clientFramesDropped} frames dropped for slow clients · ${s.recording ? "RECORDING" : "not recording"}`);
        setLevel(serverLine, serverView.newDrops > 0 ? "error" : serverView.newClientDrops > 0 ? "warn" : "ok");
        recBadge.hidden = !s.recording;
      }
    }
    const level: Level = list.some((p) => p.level === "error") ? "error" : list.length ? "warn" : "ok";
    setLevel(problems, level);
    const text = list.length ? list.map((p) => p.text).join(" · ") : "No problems";
    setText(problems, text);
    if (f) setText(overlay, `frame ${f.number} · t ${f.time.toFixed(2)} s · ${bench.viewer.stats.renderFps.toFixed(0)} fps render`);
  }

  // ---- one loop
  let lastStatus = 0;
  function loop(now: number): void {
    latency.displayFrame(now);
    const applied = bench.tick();
    if (applied) latency.painted(applied, performance.now(), latestReceiveMs + bench.lastApplyMs + bench.lastPlotMs);
    if (now - lastStatus > 200) {
      renderStatus(now);
      lastStatus = now;
    }
    requestAnimationFrame(loop);
  }
  requestAnimationFrame(loop);

  // ---- a hook for the end-to-end test and for debugging in the console
  (window as unknown as { __myolive: unknown }).__myolive = {
    palette: PALETTE,
    session,
    get connection() { return { state: connState, ...conn.stats }; },
    get hello() { return hello ? { cameraRate: hello.cameraRate, bodies: hello.model?.bodies.length ?? 0, markers: hello.model?.markerNames.length ?? 0, muscles: hello.model?.muscleNames.length ?? 0, bodyMass: hello.model?.bodyMass ?? 0, clinical: hello.clinical.length } : null; },
    /** Arrival at the server → paint (and → the next display frame), the clock offset, the per-frame cost; over the last 5 s. */
    get latency() { return latency.summary(performance.now()); },
    get muscles() { return { names: hello?.model?.muscleNames.slice() ?? [], hovered: muscles.hovered, tip: muscles.tip.hidden ? "" : muscles.tip.textContent ?? "" }; },
    /** Minimum and maximum of a plotted variable over the last `seconds`, in its display unit. */
    range: (id: string, seconds = 10) => bench.range(id, seconds),
    /** A screen point (canvas CSS px) on a drawn muscle (by name, or any), for the hover test. */
    muscleScreenPoint: (name?: string) => bench.viewer.muscleScreenPoint(name ? hello?.model?.muscleNames.indexOf(name) ?? -1 : -1),
    get render() { return { ...bench.viewer.stats }; },
    get frame() {
      const f = bench.latest;
      const m = bench.viewer.model;
      return f ? { number: Number(f.number), time: f.time, state: f.state, bodies: f.bodyPositions.length / 3, points: f.points.length / 3,
        drawnBodies: m?.skeleton.visibleBodies ?? 0, lastNotTracking, clinical: f.clinical.length,
        musclePoints: f.musclePoints.length / 3, muscleSegments: m?.muscles.segments ?? 0, muscleError: m?.muscles.error ?? "",
        arrows: m?.arrows.shown ?? 0 } : null;
    },
    get plot() { return { channel: bench.channels?.channels[bench.plotChannel]?.id ?? "", points: bench.plot?.points ?? 0, generation: bench.plot?.generation ?? 0, lastValue: bench.plot?.lastValue ?? NaN, title: document.querySelector("#plot-title")?.textContent ?? "", units: bench.unitMode }; },
    get gauge() { return { channel: bench.channels?.channels[bench.gaugeChannel]?.id ?? "", band: bench.band, state: bench.bandState }; },
    get problems() { return problems.textContent; },
    get events() { return events.slice(); },
    get recording() { return serverView?.status?.recording ?? null; },
    get subject() { return { ...subject, text: subjectLine.textContent ?? "", subjects: subjectControls.subjects.map((x) => x.code), listError: subjectControls.listError }; },
    channels: () => bench.channels?.channels.map((c) => c.id) ?? [],
    selectPlot: (id: string) => bench.selectPlot(id),
    selectGauge: (id: string) => bench.selectGauge(id),
    setPreset: (p: CameraPreset) => bench.viewer.setPreset(p),
    setFollow: (on: boolean) => { bench.viewer.follow = on; follow.checked = on; },
    bodyScreenBox: () => bench.viewer.bodyScreenBox(),
    pause: (on: boolean) => { bench.paused = on; },
    /** The workbench itself, with ?debug=1 (profiling from the console). */
    workbench: new URLSearchParams(window.location.search).has("debug") ? bench : undefined,
    resetStats: () => { bench.viewer.resetStats(); conn.resetStats(); },
    /** Decode + history + scene apply of the newest frame's bytes, n times: mean ms each. */
    bench(n = 500) {
      const bytes = conn.lastFrameBytes;
      const model = bench.viewer.model;
      const ch = bench.channels;
      if (!bytes || !model || !ch) return null;
      const row = new Float32Array(ch.size);
      const t0 = performance.now();
      let decode = 0;
      for (let i = 0; i < n; i++) {
        const d0 = performance.now();
        const m = decodeServerMessage(bytes);
        decode += performance.now() - d0;
        if (m.kind.case !== "frame") return null;
        ch.sample(m.kind.value, row);
        model.apply(m.kind.value);
      }
      const total = (performance.now() - t0) / n;
      return { totalMs: total, decodeMs: decode / n, applyMs: total - decode / n, bytes: bytes.byteLength };
    },
  };
}

function fmtDuration(s: number): string {
  if (s < 120) return `${s.toFixed(0)} s`;
  if (s < 7200) return `${(s / 60).toFixed(0)} min`;
  return `${(s / 3600).toFixed(1)} h`;
}
