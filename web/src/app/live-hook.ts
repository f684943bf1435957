// window.__myolive on the live page: what the end-to-end test reads and drives, and a console
// hook for debugging (the workbench itself with ?debug=1).
import type { Session } from "../shared/session.js";
import { PALETTE } from "../viewer/palette.js";
import type { CameraPreset } from "../viewer/viewer.js";
import type { GaitPanel } from "../workbench/gait-panel.js";
import { CURRENT_COLOUR, SIDE_COLOURS } from "../plots/cycle-plot.js";
import type { Workbench } from "../workbench/workbench.js";
import type { WorkbenchUi } from "../workbench/workbench-ui.js";
import { decodeServerMessage, type LiveConnection } from "./connection.js";
import type { LiveStatus } from "./live-status.js";
import type { LiveStream } from "./live-stream.js";
import type { SubjectPanel } from "./subject-panel.js";

export interface LiveParts {
  session: Session;
  stream: LiveStream;
  ui: WorkbenchUi;
  status: LiveStatus;
  subject: SubjectPanel;
  gait: GaitPanel;
}

export function exposeLiveHook({ session, stream, ui, status, subject, gait }: LiveParts): void {
  const { bench, muscles, follow } = ui;
  const { conn, latency } = stream;
  const names = () => stream.hello?.model?.muscleNames;
  (window as unknown as { __myolive: unknown }).__myolive = {
    palette: PALETTE,
    session,
    get connection() { return { state: stream.connState, ...conn.stats }; },
    get hello() { const hello = stream.hello; return hello ? { cameraRate: hello.cameraRate, bodies: hello.model?.bodies.length ?? 0, markers: hello.model?.markerNames.length ?? 0, muscles: hello.model?.muscleNames.length ?? 0, bodyMass: hello.model?.bodyMass ?? 0, clinical: hello.clinical.length } : null; },
    /** Arrival at the server → paint (and → the next display frame), the clock offset, the per-frame cost; over the last 5 s. */
    get latency() { return latency.summary(performance.now()); },
    get muscles() { return { names: names()?.slice() ?? [], hovered: muscles.hovered, tip: muscles.tip.hidden ? "" : muscles.tip.textContent ?? "" }; },
    /** Minimum and maximum of a plotted variable over the last `seconds`, in its display unit. */
    range: (id: string, seconds = 10) => bench.range(id, seconds),
    /** A screen point (canvas CSS px) on a drawn muscle (by name, or any), for the hover test. */
    muscleScreenPoint: (name?: string) => bench.viewer.muscleScreenPoint(name ? names()?.indexOf(name) ?? -1 : -1),
    get render() { return { ...bench.viewer.stats }; },
    get frame() {
      const f = bench.latest;
      const m = bench.viewer.model;
      return f ? { number: Number(f.number), time: f.time, state: f.state, bodies: f.bodyPositions.length / 3, points: f.points.length / 3,
        drawnBodies: m?.skeleton.visibleBodies ?? 0, lastNotTracking: stream.lastNotTracking, clinical: f.clinical.length,
        musclePoints: f.musclePoints.length / 3, muscleSegments: m?.muscles.segments ?? 0, muscleError: m?.muscles.error ?? "",
        arrows: m?.arrows.shown ?? 0 } : null;
    },
    get plot() { return { channel: bench.channels?.channels[bench.plotChannel]?.id ?? "", points: bench.plot?.points ?? 0, generation: bench.plot?.generation ?? 0, lastValue: bench.plot?.lastValue ?? NaN, title: document.querySelector("#plot-title")?.textContent ?? "", units: bench.unitMode }; },
    get gauge() { return { channel: bench.channels?.channels[bench.gaugeChannel]?.id ?? "", band: bench.band, state: bench.bandState, mode: bench.gaugeMode, step: stepGauge(bench) }; },
    get problems() { return status.problems.textContent; },
    get events() { return stream.events.slice(); },
    get recording() { return status.server?.status?.recording ?? null; },
    get subject() { return subject.summary(); },
    /** The cycle plot's last drawing (variable, cycles kept and left out, band, mean, current cycle) and the per-step bar's bars. */
    get gait() {
      return { ...gait.last, variable: gait.variable, side: gait.side, draws: gait.plot.draws, steps: { ...gait.steps.shown },
        colours: { sides: [...SIDE_COLOURS], current: CURRENT_COLOUR }, reference: gait.reference ? gait.reference.source : null,
        strides: gait.tracker?.verdicts.map((v) => ({ ...v })) ?? [], cost: { ...gait.cost },
        received: { sharedBelt: { ...(gait.tracker?.sharedBelt ?? { stances: 0, strides: 0 }) } } };
    },
    /** The cycle plot's variable (side-less, e.g. "KneeAngles_X") and side (0 right, 1 left). */
    selectCycle: (variable: string, side = 0) => gait.select(variable, side),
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
    bench: (n = 500) => decodeBenchmark(conn, bench, n),
  };
}

/** The per-step gauge: its settings, baseline, steps so far, blocks and what its view drew. */
function stepGauge(bench: Workbench) {
  const fb = bench.stepFeedback;
  const o = fb.options;
  return { metric: o.metric, sides: o.sides, baselineSteps: o.baselineSteps, baseline: fb.baseline, baselineCount: fb.baselineCount,
    band: fb.band(), trained: fb.trained, skipped: fb.skipped, sharedBelt: fb.sharedBelt, blocks: fb.blocks.map((b) => ({ ...b })),
    last: fb.last ? { ...fb.last } : null, shown: { ...bench.stepGauge.view.shown } };
}

/** The in-page benchmark: the newest frame message decoded, sampled into a history row and applied to the scene, n times. */
function decodeBenchmark(conn: LiveConnection, bench: Workbench, n: number) {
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
}
