// A recorded trial played into the workbench: its model (GET /api/v1/model, the trial's body
// mass), the clinical variables' names, a FrameStore fetching its frames in chunks and a
// PlaybackClock. Once per display frame: advance the clock, append the frames passed to the
// plot history (after a jump: refill the last PLOT_SECONDS) and leave the one at the position
// to be drawn.
import type { ClinicalVariable, ModelDrawing, TrialRecord } from "../gen/myolive/v1/live_pb.js";
import { PLOT_SECONDS, type Workbench } from "../workbench/workbench.js";
import { FrameStore } from "./frame-store.js";
import { PlaybackClock } from "./playback.js";
import { fetchFrames, getClinicalVariables, getModel, getTrial, unnamedClinical } from "./review-api.js";

export class TrialPlayer {
  trial: TrialRecord | null = null;
  clock: PlaybackClock | null = null;
  store: FrameStore | null = null;
  /** The plot history must be refilled at the position (after opening or a jump). */
  needRefill = false;
  private model: ModelDrawing | null = null;
  private clinical: ClinicalVariable[] | null = null;
  private lastIngested = -Infinity;

  constructor(private readonly bench: Workbench) {}

  /** The trial's record, with the model and the clinical variables' names fetched once before. */
  async fetch(id: string): Promise<TrialRecord> {
    if (!this.model) this.model = await getModel();
    if (!this.clinical?.length) this.clinical = await getClinicalVariables();
    return getTrial(id);
  }

  /** Plays a fetched trial from its start (paused) at the given speed. */
  start(t: TrialRecord, speed: number): PlaybackClock {
    const model = this.model!;
    this.trial = t;
    let mass = model.bodyMass;
    try { mass = (JSON.parse(t.settings || "{}") as { subjectMass?: number }).subjectMass ?? mass; } catch { /* no settings */ }
    this.bench.setModel({ ...model, bodyMass: mass > 0 ? mass : model.bodyMass }, t.cameraRate, this.clinical ?? []);
    const clock = new PlaybackClock(t.started, Math.max(t.started, t.ended));
    clock.setSpeed(speed);
    this.clock = clock;
    this.store = new FrameStore(t.started, clock.end, t.cameraRate, (a, b, limit) => fetchFrames(t.id, a, b, limit));
    this.lastIngested = -Infinity;
    this.needRefill = true;
    this.store.ensure(clock.time);
    return clock;
  }

  seek(t: number): void {
    if (!this.clock || !this.store) return;
    this.clock.seek(t);
    this.needRefill = true;
    this.store.ensure(this.clock.time);
  }

  /** One display frame: the position moves on (not past the frames that arrived); the history follows. Null without a trial. */
  advance(now: number): PlaybackClock | null {
    const { clock, store } = this;
    if (!clock || !store) return null;
    const t = clock.advance(now, store.loadedUntil(clock.time));
    store.ensure(t);
    this.nameUnnamedClinical(store, t);
    if (this.needRefill) this.refill(store, t);
    else if (t > this.lastIngested) {
      for (const f of store.framesBetween(this.lastIngested, t)) this.bench.ingest(f);
      this.lastIngested = t;
    }
    return clock;
  }

  /** Once the position's chunk is there: the history of the last PLOT_SECONDS, and the frame at the position to draw. */
  private refill(store: FrameStore, t: number): void {
    if (!store.isLoaded(t)) return;
    this.bench.resetHistory();
    for (const f of store.framesBetween(t - PLOT_SECONDS, t)) this.bench.ingest(f);
    const f = store.frameAt(t);
    if (f) this.bench.latest = f;
    this.lastIngested = t;
    this.needRefill = false;
  }

  /** Clinical values nobody named (a server without the live frame's names): plotted as such. */
  private nameUnnamedClinical(store: FrameStore, t: number): void {
    const bench = this.bench;
    const shown = store.frameAt(t);
    if (this.model && shown && shown.clinical.length > 0 && bench.channels && bench.channels.clinical.length === 0) {
      bench.setModel(bench.model ?? this.model, this.trial?.cameraRate ?? 100, unnamedClinical(shown.clinical.length));
      this.needRefill = true;
    }
  }
}
