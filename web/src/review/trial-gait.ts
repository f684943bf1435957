// A recorded trial's gait cycles and steps for the review: on opening, the whole trial's frames
// are read once from start to end in pieces of SWEEP_SECONDS (GET …/frames, independent of the
// playback's chunks, which only cover the playhead) and run through the live page's cycle logic
// (a GaitPanel in the "trial" scope: every cycle and step kept, no current cycle); the frames'
// complete strides make the steps table. Each piece is dropped once read (a long trial does not
// stay in memory); the plot and the table grow as pieces arrive and are the whole trial's once
// the sweep is done.
import type { ClinicalVariable, GaitStride, TrialRecord } from "../gen/myolive/v1/live_pb.js";
import { stepRows } from "../data/gait-steps.js";
import { GaitPanel } from "../workbench/gait-panel.js";
import type { Workbench } from "../workbench/workbench.js";
import { fetchFrames } from "./review-api.js";
import { StepsTable } from "./steps-table.js";

/** Seconds of frames per request of the sweep. */
export const SWEEP_SECONDS = 10;
export const NO_CYCLES = "no gait cycles in this trial";

export class TrialGait {
  readonly panel: GaitPanel;
  readonly table: StepsTable;
  state: "none" | "reading" | "done" | "failed" = "none";
  /** Frames read, and up to which time (s, the trial's clock). */
  frames = 0;
  readUntil = NaN;
  /** From opening to the whole trial read (ms). */
  readMs = NaN;
  error = "";
  private strides: GaitStride[] = [];
  private token = 0;

  constructor(bench: Workbench, seek: (t: number) => void) {
    this.panel = new GaitPanel(bench, "trial");
    this.table = new StepsTable(seek);
  }

  get strideCount(): number {
    return this.table.rows.length;
  }

  /** Reads a trial (whose model and clinical variables the workbench already has); a newer call cancels an older one. */
  async load(t: TrialRecord, clinical: readonly ClinicalVariable[]): Promise<void> {
    const my = ++this.token;
    const start = t.started, end = Math.max(t.started, t.ended);
    const rate = t.cameraRate > 0 ? t.cameraRate : 100;
    this.panel.setClinical(clinical, true);
    this.panel.showEmpty("");
    this.strides = [];
    this.frames = 0;
    this.readUntil = start;
    this.error = "";
    this.readMs = NaN;
    this.state = "reading";
    const t0 = performance.now();
    this.show(start, end);
    let last = -Infinity;
    try {
      for (let a = start; ; a += SWEEP_SECONDS) {
        const final = a + SWEEP_SECONDS >= end;
        // The last piece reaches beyond the end, whichever way the server rounds it.
        const b = final ? end + 1 : a + SWEEP_SECONDS;
        const { frames } = await fetchFrames(t.id, a, b, Math.ceil((b - a) * rate * 1.5) + 16);
        if (my !== this.token) return;
        frames.sort((x, y) => x.time - y.time);
        for (const f of frames) {
          if (f.time <= last) continue; // on the edge of two pieces: read once
          last = f.time;
          this.panel.ingest(f);
          for (const g of f.gaitStrides) if (g.complete) this.strides.push(g);
          this.frames++;
        }
        this.readUntil = Math.min(end, b);
        this.show(start, end);
        if (final) break;
      }
      this.state = "done";
      this.readMs = performance.now() - t0;
    } catch (e) {
      if (my !== this.token) return;
      this.state = "failed";
      this.error = e instanceof Error ? e.message : String(e);
    }
    this.show(start, end);
  }

  /** The table, the status line and (once the trial is read without any stride) the note instead of the plots. */
  private show(start: number, end: number): void {
    const rows = stepRows(this.strides);
    this.table.update(rows, start);
    const plausible = rows.filter((r) => !r.implausible).length;
    const counts = [0, 1].map((s) => this.panel.tracker?.counts(s).kept ?? 0);
    const shared = rows.filter((r) => r.notAttributable).length;
    const found = rows.length ? `${rows.length} strides (${plausible} plausible${shared ? `, ${shared} on a shared belt` : ""}) · cycles kept: right ${counts[0]}, left ${counts[1]}` : "";
    if (this.state === "reading") {
      this.table.setStatus(`reading the trial's gait cycles… ${(this.readUntil - start).toFixed(0)} of ${(end - start).toFixed(0)} s${found ? ` · ${found}` : ""}`);
    } else if (this.state === "failed") {
      this.table.setStatus(`gait cycles: ${this.error}${found ? ` · so far ${found}` : ""}`);
    } else {
      this.table.setStatus(found || NO_CYCLES);
      if (!rows.length && !counts[0] && !counts[1]) this.panel.showEmpty(NO_CYCLES);
    }
    this.panel.render();
  }
}
