// A recorded trial's frames, fetched in chunks of a few seconds as playback needs them
// (GET /api/v1/trials/{id}/frames?from&to&format=protobuf), the chunk under the playhead first
// and the next one ahead; chunks far from the playhead are dropped again so that a long trial
// does not fill the browser's memory. Chunk k holds the frames with times in
// [start + k·C, start + (k+1)·C) (the last chunk includes the end); a request reaches half a
// frame beyond both edges and the store keeps only its own interval, so a frame on an edge
// is kept exactly once whichever way the server rounds.
import type { Frame } from "../gen/myolive/v1/live_pb.js";

export type FrameFetcher = (from: number, to: number, limit: number) => Promise<{ frames: Frame[]; bytes: number; decodeMs?: number }>;

export const CHUNK_SECONDS = 2;
/** Chunks kept in memory (beyond that the farthest from the playhead are dropped). */
export const MAX_CHUNKS = 30;

type Chunk = { state: "loading" } | { state: "loaded"; frames: Frame[] } | { state: "failed"; error: string };

export interface FetchStats {
  requests: number;
  frames: number;
  bytes: number;
  /** Total time of the requests (each from sending to decoded), ms. */
  ms: number;
  lastMs: number;
  lastBytes: number;
  lastFrames: number;
  /** Of ms: decoding the FrameList (when the fetcher tells). */
  decodeMs: number;
  errors: number;
}

export class FrameStore {
  readonly chunkCount: number;
  private readonly chunks = new Map<number, Chunk>();
  readonly stats: FetchStats = { requests: 0, frames: 0, bytes: 0, ms: 0, lastMs: 0, lastBytes: 0, lastFrames: 0, decodeMs: 0, errors: 0 };
  /** Called when a chunk arrives (or fails). */
  onChange: (() => void) | null = null;
  lastError = "";

  constructor(
    readonly start: number,
    readonly end: number,
    readonly rate: number,
    private readonly fetcher: FrameFetcher,
    readonly chunkSeconds = CHUNK_SECONDS,
    readonly maxChunks = MAX_CHUNKS,
  ) {
    this.chunkCount = Math.max(1, Math.ceil((end - start) / chunkSeconds - 1e-9));
  }

  chunkOf(t: number): number {
    const k = Math.floor((t - this.start) / this.chunkSeconds);
    return Math.min(this.chunkCount - 1, Math.max(0, Number.isFinite(k) ? k : 0));
  }

  chunkStart(k: number): number { return this.start + k * this.chunkSeconds; }
  chunkEnd(k: number): number { return k >= this.chunkCount - 1 ? this.end : this.start + (k + 1) * this.chunkSeconds; }

  isLoaded(t: number): boolean { return this.chunks.get(this.chunkOf(t))?.state === "loaded"; }
  get loadedChunks(): number { let n = 0; for (const c of this.chunks.values()) if (c.state === "loaded") n++; return n; }

  /** The end of the frames available without a gap from t on (t itself when its chunk is missing). */
  loadedUntil(t: number): number {
    let k = this.chunkOf(t);
    if (this.chunks.get(k)?.state !== "loaded") return Math.max(this.start, Math.min(t, this.end));
    while (k + 1 < this.chunkCount && this.chunks.get(k + 1)?.state === "loaded") k++;
    return this.chunkEnd(k);
  }

  /** Requests the chunk under t and `ahead` chunks after it that are neither loaded nor loading. */
  ensure(t: number, ahead = 1): void {
    const k0 = this.chunkOf(t);
    for (let k = k0; k <= Math.min(this.chunkCount - 1, k0 + ahead); k++) {
      const c = this.chunks.get(k);
      if (!c || c.state === "failed") void this.load(k, k0);
    }
  }

  private async load(k: number, around: number): Promise<void> {
    this.chunks.set(k, { state: "loading" });
    const half = 0.5 / (this.rate > 0 ? this.rate : 100);
    const lo = this.chunkStart(k), hi = this.chunkEnd(k);
    const last = k >= this.chunkCount - 1;
    const limit = Math.ceil((hi - lo + 4 * half) * (this.rate > 0 ? this.rate : 100) * 1.5) + 16;
    const t0 = performance.now();
    this.stats.requests++;
    try {
      const { frames, bytes, decodeMs } = await this.fetcher(lo - half, hi + half, limit);
      const mine = frames.filter((f) => f.time >= lo && (last ? f.time <= hi + half : f.time < hi));
      mine.sort((a, b) => a.time - b.time);
      if (!this.chunks.has(k)) return; // dropped meanwhile
      this.chunks.set(k, { state: "loaded", frames: mine });
      const ms = performance.now() - t0;
      Object.assign(this.stats, { frames: this.stats.frames + mine.length, bytes: this.stats.bytes + bytes, ms: this.stats.ms + ms, lastMs: ms, lastBytes: bytes, lastFrames: mine.length, decodeMs: this.stats.decodeMs + (decodeMs ?? 0) });
      this.evict(around);
    } catch (e) {
      this.stats.errors++;
      this.lastError = e instanceof Error ? e.message : String(e);
      this.chunks.set(k, { state: "failed", error: this.lastError });
    }
    this.onChange?.();
  }

  private evict(around: number): void {
    if (this.chunks.size <= this.maxChunks) return;
    const far = [...this.chunks.keys()].sort((a, b) => Math.abs(b - around) - Math.abs(a - around));
    for (const k of far) {
      if (this.chunks.size <= this.maxChunks) break;
      if (this.chunks.get(k)?.state === "loaded") this.chunks.delete(k);
    }
  }

  private framesOf(k: number): Frame[] | null {
    const c = this.chunks.get(k);
    return c?.state === "loaded" ? c.frames : null;
  }

  /** The frame shown at t: the last one at or before t (the first of the trial before it); null when not loaded. */
  frameAt(t: number): Frame | null {
    const k = this.chunkOf(t);
    const fr = this.framesOf(k);
    if (!fr) return null;
    const i = lastAtOrBefore(fr, t);
    if (i >= 0) return fr[i];
    const prev = k > 0 ? this.framesOf(k - 1) : null;
    if (prev && prev.length) return prev[prev.length - 1];
    return fr[0] ?? null;
  }

  /** Loaded frames with t0 < time ≤ t1, in time order (for the plots' history). */
  framesBetween(t0: number, t1: number): Frame[] {
    const out: Frame[] = [];
    if (!(t1 > t0)) return out;
    for (let k = this.chunkOf(t0); k <= this.chunkOf(t1); k++) {
      const fr = this.framesOf(k);
      if (!fr) continue;
      for (let i = lastAtOrBefore(fr, t0) + 1; i < fr.length && fr[i].time <= t1; i++) out.push(fr[i]);
    }
    return out;
  }
}

/** Index of the last frame with time ≤ t (-1: none). */
export function lastAtOrBefore(frames: readonly Frame[], t: number): number {
  let lo = 0, hi = frames.length; // invariant: frames[<lo].time ≤ t < frames[≥hi].time
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (frames[mid].time <= t) lo = mid + 1;
    else hi = mid;
  }
  return lo - 1;
}
