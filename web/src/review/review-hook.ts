// window.__myolive on the review page: what the end-to-end test reads and drives, and a console
// hook for debugging.
import type { Session } from "../shared/session.js";
import { PALETTE } from "../viewer/palette.js";
import type { CameraPreset } from "../viewer/viewer.js";
import type { WorkbenchUi } from "../workbench/workbench-ui.js";
import { parseStepsCsv } from "../data/gait-steps.js";
import { SIDE_COLOURS } from "../plots/cycle-plot.js";
import type { TrialGait } from "./trial-gait.js";
import type { TrialPlayer } from "./trial-player.js";

export interface ReviewParts {
  session: Session;
  ui: WorkbenchUi;
  player: TrialPlayer;
  gait: TrialGait;
  openTrial(id: string): Promise<void>;
}

export function exposeReviewHook({ session, ui: { bench, follow }, player, gait, openTrial }: ReviewParts): void {
  (window as unknown as { __myolive: unknown }).__myolive = {
    palette: PALETTE,
    session,
    get review() {
      const { clock, store, trial } = player;
      return clock && store && trial ? {
        trialId: String(trial.id), start: clock.start, end: clock.end, time: clock.time, playing: clock.playing, speed: clock.speed,
        buffering: clock.buffering, loading: player.needRefill, chunks: store.chunkCount, loadedChunks: store.loadedChunks, fetch: { ...store.stats },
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
    /** The trial's gait: the sweep's state, the steps table's rows, what the cycle plot and the per-step bar drew. */
    get gait() {
      const p = gait.panel;
      return { state: gait.state, frames: gait.frames, readUntil: gait.readUntil, readMs: gait.readMs, error: gait.error, strides: gait.strideCount,
        rows: gait.table.rows.map((r) => ({ ...r, values: [...r.values] })), status: gait.table.status.textContent ?? "",
        ...p.last, variable: p.variable, side: p.side, draws: p.plot.draws, steps: { ...p.steps.shown }, colours: { sides: [...SIDE_COLOURS] },
        reference: p.reference ? p.reference.source : null, kept: [0, 1].map((side) => p.tracker?.counts(side).kept ?? 0) };
    },
    selectCycle: (variable: string, side = 0) => gait.panel.select(variable, side),
    /** The steps export's strides, parsed as the page would (the e2e checks the download against the table). */
    parseStepsCsv: (text: string) => parseStepsCsv(text),
    get clinical() { return bench.channels?.clinical.map((c) => c.id) ?? []; },
    /** Minimum and maximum of a plotted variable over the last `seconds` of history, in its display unit. */
    range: (id: string, seconds = 10) => bench.range(id, seconds),
    setPreset: (p: CameraPreset) => bench.viewer.setPreset(p),
    setFollow: (on: boolean) => { bench.viewer.follow = on; follow.checked = on; },
    bodyScreenBox: () => bench.viewer.bodyScreenBox(),
    resetStats: () => bench.viewer.resetStats(),
    openTrial: (id: string) => openTrial(id),
    seek: (t: number) => player.seek(t),
  };
}
