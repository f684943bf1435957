// Review of recorded takes: subjects, sessions and trials (with filters); open a trial and play,
// pause, scrub and change speed; the same workbench (3-D view, plot, gauge) and status tiles as
// the live page, fed from frames fetched over REST in chunks (FrameStore) at the position of a
// playback clock (PlaybackClock); export buttons for the storage's formats. One
// requestAnimationFrame loop: advance the clock, append the frames passed to the history, draw.
import type { ClinicalVariable, ModelDrawing, TrialRecord } from "../gen/myolive/v1/live_pb.js";
import { PipelineState } from "../gen/myolive/v1/live_pb.js";
import { h, setLevel, setText } from "../app/dom.js";
import { logoutButton } from "../app/live-page.js";
import { applyRole, type Session } from "../app/session.js";
import { assessLive, STATE_TEXT } from "../app/status-logic.js";
import { StatusTiles } from "../app/status-tiles.js";
import { PLOT_SECONDS } from "../app/workbench.js";
import { buildWorkbench } from "../app/workbench-ui.js";
import { PALETTE } from "../viewer/palette.js";
import type { CameraPreset } from "../viewer/viewer.js";
import { FrameStore } from "./frame-store.js";
import { formatTime, PlaybackClock, SPEEDS } from "./playback.js";
import {
  EXPORTS, exportUrl, fetchFrames, getClinicalVariables, getModel, getTrial, HttpError, listSessions, listSubjects, listTrials, unnamedClinical,
} from "./review-api.js";

/** Status items that describe a live connection, not a recording. */
const LIVE_ONLY = new Set(["connection", "rate", "latency"]);

export function mountReviewPage(root: HTMLElement, session: Session): void {
  // ---- layout
  const { view, overlay, plotCard, gaugeCard, follow, muscles, bench } = buildWorkbench();
  const stateBadge = h("span.badge#pipeline-state", null, "—");
  const header = h("header.topbar", null,
    h("span.brand", null, "myolive"), stateBadge,
    h("nav", null, h("a", { href: "/" }, "Live"), h("a.active", { href: "/review" }, "Review")),
    h("span.user#user", null, session.demo ? `demo · ${session.role} (no login)` : `${session.name} · ${session.role}`),
    session.demo ? null : logoutButton());

  const play = h("button#play", { type: "button", disabled: true, "aria-label": "play" }, "▶ Play");
  const scrub = h("input#scrub", { type: "range", min: "0", max: "0", step: "0.01", value: "0", disabled: true, "aria-label": "position" });
  const timeText = h("span.time#time", null, "–:–");
  const speed = h("select#speed", { "aria-label": "speed", disabled: true },
    ...SPEEDS.map((s) => h("option", { value: String(s), selected: s === 1 }, `${s}×`)));
  const trialTitle = h("span.trial-title#trial-title", null, "no trial open");
  const transport = h("div.transport#transport", null, play, scrub, timeText, h("label", null, "speed ", speed), trialTitle);

  const fSubject = h("select#f-subject", { "aria-label": "subject" }, h("option", { value: "" }, "all subjects"));
  const fSession = h("select#f-session", { "aria-label": "session" }, h("option", { value: "" }, "all sessions"));
  const fName = h("input#f-name", { type: "search", placeholder: "trial name", "aria-label": "trial name", size: 10 });
  const refresh = h("button#f-refresh", { type: "button", title: "list again" }, "↻");
  const trialList = h("div.trial-list#trial-list", { role: "list" });
  const listNote = h("div.note#trials-note");
  const trialsCard = h("section.card.trials#trials", null,
    h("div.row", null, h("h2", null, "Trials"), refresh),
    h("div.row", null, fSubject, fSession), h("div.row", null, fName), trialList, listNote);

  const tiles = new StatusTiles();
  const problems = h("div.note#problems");
  const statusCard = h("section.card", null, h("h2", null, "Status (recorded)"), tiles.el, problems);

  const exportPerKg = h("input#export-per-kg", { type: "checkbox" });
  const exportLinks: { a: HTMLAnchorElement; what: (typeof EXPORTS)[number]; format: string }[] = [];
  const exportRows = EXPORTS.map((x) => h("div.row.export-row", null,
    h("span.export-what", null, x.label),
    ...x.formats.map((format) => {
      const a = h("a.button.export", { "data-what": x.what, "data-format": format, download: "", "aria-disabled": "true" }, format.toUpperCase());
      exportLinks.push({ a, what: x, format });
      return a;
    }),
    x.perKg ? h("label", { title: "joint moments divided by the subject's mass" }, exportPerKg, "per kg") : null));
  const exportCard = h("section.card.exports#exports", null, h("h2", null, "Export"), ...exportRows);
  const info = h("div.server#trial-info", null, "");

  const panel = h("aside.panel", null, trialsCard, statusCard, plotCard, gaugeCard, exportCard, info);
  root.replaceChildren(h("div.app", null, header, transport, h("main.live.review", null, view, panel)));
  applyRole(root, session.role);

  // ---- state
  let model: ModelDrawing | null = null;
  let clinical: ClinicalVariable[] | null = null;
  let trial: TrialRecord | null = null;
  let clock: PlaybackClock | null = null;
  let store: FrameStore | null = null;
  let lastIngested = -Infinity;
  let needRefill = false;
  let dragging = false;
  let opening = 0;
  const q = () => new URLSearchParams(window.location.search);

  const authFailed = (e: unknown) => {
    if (e instanceof HttpError && e.status === 401) window.location.reload(); // the login expired
  };

  // ---- trial list
  async function loadSubjects(): Promise<void> {
    try {
      const subjects = await listSubjects();
      fSubject.replaceChildren(h("option", { value: "" }, "all subjects"),
        ...subjects.map((s) => h("option", { value: s.code }, s.code + (s.mass > 0 ? ` (${s.mass.toFixed(0)} kg)` : ""))));
    } catch (e) {
      authFailed(e);
      setText(listNote, `subjects: ${e instanceof Error ? e.message : e}`);
    }
  }

  async function loadSessions(): Promise<void> {
    try {
      const sessions = await listSessions(fSubject.value);
      const keep = fSession.value;
      fSession.replaceChildren(h("option", { value: "" }, "all sessions"),
        ...sessions.map((s) => h("option", { value: String(s.id) },
          `#${s.id} ${s.subjectCode || "no subject"} · ${s.operator} · ${s.created.slice(0, 16).replace("T", " ")}`)));
      if (sessions.some((s) => String(s.id) === keep)) fSession.value = keep;
    } catch (e) {
      authFailed(e);
      setText(listNote, `sessions: ${e instanceof Error ? e.message : e}`);
    }
  }

  let listing = 0;
  async function loadTrials(): Promise<void> {
    const my = ++listing;
    setText(listNote, "listing…");
    try {
      const trials = await listTrials({ subject: fSubject.value, session: fSession.value, name: fName.value.trim(), limit: 200 });
      if (my !== listing) return;
      trialList.replaceChildren(...trials.map((t) => {
        const b = h("button.trial", { type: "button", role: "listitem", "data-trial-id": String(t.id) },
          h("span.trial-name", null, t.name || `trial ${t.id}`),
          h("span.trial-meta", null, `#${t.id} · ${t.subjectCode || "no subject"} · ${(t.ended - t.started).toFixed(1)} s · ` +
            `${t.frames} frames · ${t.created.slice(0, 16).replace("T", " ")}`));
        if (trial && t.id === trial.id) b.classList.add("active");
        b.addEventListener("click", () => void openTrial(String(t.id)));
        return b;
      }));
      setText(listNote, trials.length ? `${trials.length} trial${trials.length === 1 ? "" : "s"}` : "no trials match");
    } catch (e) {
      authFailed(e);
      if (my === listing) setText(listNote, `trials: ${e instanceof Error ? e.message : e}`);
    }
  }

  fSubject.addEventListener("change", async () => { await loadSessions(); void loadTrials(); });
  fSession.addEventListener("change", () => void loadTrials());
  let nameTimer = 0;
  fName.addEventListener("input", () => { clearTimeout(nameTimer); nameTimer = window.setTimeout(() => void loadTrials(), 300); });
  refresh.addEventListener("click", async () => { await loadSubjects(); await loadSessions(); void loadTrials(); });

  // ---- a trial
  async function openTrial(id: string): Promise<void> {
    const my = ++opening;
    setText(trialTitle, `opening trial ${id}…`);
    try {
      if (!model) model = await getModel();
      if (!clinical?.length) clinical = await getClinicalVariables();
      const t = await getTrial(id);
      if (my !== opening) return;
      trial = t;
      let mass = model.bodyMass;
      try { mass = (JSON.parse(t.settings || "{}") as { subjectMass?: number }).subjectMass ?? mass; } catch { /* no settings */ }
      bench.setModel({ ...model, bodyMass: mass > 0 ? mass : model.bodyMass }, t.cameraRate, clinical);
      clock = new PlaybackClock(t.started, Math.max(t.started, t.ended));
      clock.setSpeed(parseFloat(speed.value));
      store = new FrameStore(t.started, clock.end, t.cameraRate, (a, b, limit) => fetchFrames(t.id, a, b, limit));
      lastIngested = -Infinity;
      needRefill = true;
      store.ensure(clock.time);
      scrub.max = clock.duration.toFixed(2);
      scrub.value = "0";
      scrub.disabled = play.disabled = speed.disabled = false;
      setText(trialTitle, `${t.name || "trial"} · #${t.id} · ${t.subjectCode || "no subject"} · ${t.created.slice(0, 16).replace("T", " ")}`);
      trialList.querySelectorAll<HTMLElement>(".trial").forEach((b) => b.classList.toggle("active", b.dataset.trialId === String(t.id)));
      updateExports();
      const ev = t.events.map((e) => `${formatTime(e.time - t.started)} ${e.kind.replace(/_/g, " ")}${e.message ? `: ${e.message}` : ""}`);
      setText(info, `${t.frames} frames at ${t.cameraRate.toFixed(0)} Hz, filter ${t.filter || "—"}` + (ev.length ? ` · events: ${ev.join("; ")}` : ""));
      const url = new URL(window.location.href);
      url.searchParams.set("trial", String(t.id));
      window.history.replaceState(null, "", url);
    } catch (e) {
      authFailed(e);
      if (my === opening) setText(trialTitle, `trial ${id}: ${e instanceof Error ? e.message : e}`);
    }
  }

  function updateExports(): void {
    for (const { a, what, format } of exportLinks) {
      if (!trial) continue;
      a.href = exportUrl(trial.id, what.what, format as never, !!what.perKg && exportPerKg.checked);
      a.removeAttribute("aria-disabled");
    }
  }
  exportPerKg.addEventListener("change", updateExports);

  // ---- transport
  const seek = (t: number) => {
    if (!clock || !store) return;
    clock.seek(t);
    needRefill = true;
    store.ensure(clock.time);
  };
  play.addEventListener("click", () => clock?.toggle(performance.now()));
  scrub.addEventListener("input", () => { if (clock) seek(clock.start + parseFloat(scrub.value)); });
  scrub.addEventListener("pointerdown", () => (dragging = true));
  window.addEventListener("pointerup", () => (dragging = false));
  speed.addEventListener("change", () => clock?.setSpeed(parseFloat(speed.value)));
  window.addEventListener("keydown", (e) => {
    if (e.key === " " && clock && !(e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement || e.target instanceof HTMLButtonElement)) {
      e.preventDefault();
      clock.toggle(performance.now());
    }
  });

  // ---- one loop
  let lastStatus = 0;
  let shownPlaying: boolean | null = null;
  function step(now: number): void {
    if (clock && store) {
      const t = clock.advance(now, store.loadedUntil(clock.time));
      store.ensure(t);
      // Clinical values nobody named (a server without the live frame's names): plotted as such.
      const shown = store.frameAt(t);
      if (model && shown && shown.clinical.length > 0 && bench.channels && bench.channels.clinical.length === 0) {
        bench.setModel(bench.model ?? model, trial?.cameraRate ?? 100, unnamedClinical(shown.clinical.length));
        needRefill = true;
      }
      if (needRefill) {
        if (store.isLoaded(t)) {
          bench.resetHistory();
          for (const f of store.framesBetween(t - PLOT_SECONDS, t)) bench.ingest(f);
          const f = store.frameAt(t);
          if (f) bench.latest = f;
          lastIngested = t;
          needRefill = false;
        }
      } else if (t > lastIngested) {
        for (const f of store.framesBetween(lastIngested, t)) bench.ingest(f);
        lastIngested = t;
      }
      if (!dragging) {
        const v = (t - clock.start).toFixed(2);
        if (scrub.value !== v) scrub.value = v;
      }
      setText(timeText, `${formatTime(t - clock.start)} / ${formatTime(clock.duration)}${clock.buffering || needRefill ? " · loading" : ""}`);
      if (shownPlaying !== clock.playing) {
        shownPlaying = clock.playing;
        setText(play, clock.playing ? "❚❚ Pause" : "▶ Play");
        play.setAttribute("aria-label", clock.playing ? "pause" : "play");
      }
    }
    bench.tick();
    if (now - lastStatus > 200) {
      lastStatus = now;
      renderStatus();
    }
    requestAnimationFrame(step);
  }

  function renderStatus(): void {
    const f = bench.latest;
    const m = bench.model;
    const a = assessLive({
      connection: "open", frame: f, frameRate: trial?.cameraRate ?? 0, cameraRate: trial?.cameraRate ?? 0, sinceLastFrameMs: 0,
      markerCount: m?.markerNames.length ?? 0, bodyMass: m?.bodyMass ?? 0, sinceRebootMs: Infinity, connectedForMs: Infinity,
    });
    tiles.update(a.items.filter((i) => !LIVE_ONLY.has(i.key)));
    muscles.update();
    setText(stateBadge, f ? STATE_TEXT[f.state] ?? "—" : "—");
    setLevel(stateBadge, !f ? "idle" : f.state === PipelineState.TRACKING ? "ok" : f.state === PipelineState.REBOOTING ? "error" : "warn");
    const list = a.problems.filter((p) => !/server|frames\/s|latency/i.test(p.text)).map((p) => p.text);
    if (store?.lastError) list.push(`frames: ${store.lastError}`);
    setText(problems, f ? (list.length ? list.join(" · ") : "no problems in this frame") : "");
    if (f && clock) setText(overlay, `frame ${f.number} · t ${f.time.toFixed(2)} s · ${bench.viewer.stats.renderFps.toFixed(0)} fps render`);
    else if (!trial) setText(overlay, "open a trial from the list");
  }

  requestAnimationFrame(step);
  void (async () => {
    await loadSubjects();
    await loadSessions();
    await loadTrials();
    const id = q().get("trial");
    if (id) await openTrial(id);
  })();

  // ---- a hook for the end-to-end test and for debugging in the console
  (window as unknown as { __myolive: unknown }).__myolive = {
    palette: PALETTE,
    session,
    get review() {
      return clock && store && trial ? {
        trialId: String(trial.id), start: clock.start, end: clock.end, time: clock.time, playing: clock.playing, speed: clock.speed,
        buffering: clock.buffering, loading: needRefill, chunks: store.chunkCount, loadedChunks: store.loadedChunks, fetch: { ...store.stats },
      } : null;
    },
    get render() { return { ...bench.viewer.stats }; },
    get frame() {
      const f = bench.latest;
      const md = bench.viewer.model;
      return f ? { number: Number(f.number), time: f.time, state: f.state, bodies: f.bodyPositions.length / 3, points: f.points.length / 3,
        drawnBodies: md?.skeleton.visibleBodies ?? 0, musclePoints: f.musclePoints.length / 3, muscleSegments: md?.muscles.segments ?? 0 } : null;
    },
    get plot() { return { channel: bench.channels?.channels[bench.plotChannel]?.id ?? "", points: bench.plot?.points ?? 0, generation: bench.plot?.generation ?? 0, lastValue: bench.plot?.lastValue ?? NaN }; },
    get clinical() { return bench.channels?.clinical.map((c) => c.id) ?? []; },
    /** Minimum and maximum of a plotted variable over the last `seconds` of history, in its display unit. */
    range: (id: string, seconds = 10) => bench.range(id, seconds),
    setPreset: (p: CameraPreset) => bench.viewer.setPreset(p),
    setFollow: (on: boolean) => { bench.viewer.follow = on; follow.checked = on; },
    bodyScreenBox: () => bench.viewer.bodyScreenBox(),
    resetStats: () => bench.viewer.resetStats(),
    openTrial: (id: string) => openTrial(id),
    seek: (t: number) => seek(t),
  };
}
