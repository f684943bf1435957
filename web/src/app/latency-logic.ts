// The arrival-to-paint latency a clinician can trust: the server's steady clock (Frame.
// arrival_steady_ns, Pong.server_steady_ns) mapped onto the page's clock (performance.now()) by
// the pong with the smallest round trip over a recent window (its error is at most half that
// round trip), and percentiles of recent samples. Pure (unit-tested).
import type { Level } from "../shared/status-logic.js";

/** Arrival-to-paint above this (ms, p99 over the window): amber. */
export const PAINT_WARN_MS = 30;

/** Offset of the server's steady clock from the page's, from ping/pong round trips. */
export class ClockOffset {
  private base: bigint | null = null; // server ns subtracted before converting to a double
  private readonly sent: Float64Array;
  private readonly received: Float64Array;
  private readonly server: Float64Array; // ms since base
  private head = 0;
  private count = 0;
  /** How many pongs were used (a rejected one, e.g. a negative round trip, is not). */
  pongs = 0;

  /** window: only pongs received within this many ms of the newest count; capacity: pongs kept. */
  constructor(readonly windowMs = 30000, capacity = 64) {
    this.sent = new Float64Array(capacity);
    this.received = new Float64Array(capacity);
    this.server = new Float64Array(capacity);
  }

  reset(): void {
    this.base = null;
    this.head = this.count = this.pongs = 0;
  }

  /** A pong: the ping's send time and the pong's receipt on the page's clock (ms), the server's time (ns). */
  add(sentMs: number, receivedMs: number, serverNs: bigint): void {
    if (!(receivedMs >= sentMs) || !Number.isFinite(sentMs) || serverNs <= 0n) return;
    this.base ??= serverNs;
    const cap = this.sent.length;
    this.sent[this.head] = sentMs;
    this.received[this.head] = receivedMs;
    this.server[this.head] = Number(serverNs - this.base) / 1e6;
    this.head = (this.head + 1) % cap;
    if (this.count < cap) this.count++;
    this.pongs++;
  }

  /** The pong used: the smallest round trip among those within the window of the newest. */
  private best(): number {
    if (this.count === 0) return -1;
    const cap = this.sent.length;
    const newest = this.received[(this.head + cap - 1) % cap];
    let best = -1;
    let bestRtt = Infinity;
    for (let k = 0; k < this.count; k++) {
      const i = (this.head + cap - 1 - k) % cap;
      if (this.received[i] < newest - this.windowMs) continue;
      const rtt = this.received[i] - this.sent[i];
      if (rtt < bestRtt) {
        bestRtt = rtt;
        best = i;
      }
    }
    return best;
  }

  /** Server time minus page time (ms, relative to the first pong's server time); NaN without a pong. */
  get offsetMs(): number {
    const i = this.best();
    return i < 0 ? NaN : this.server[i] - (this.sent[i] + this.received[i]) / 2;
  }

  /** Round trip of the pong the offset comes from (ms); its error is at most half of it. */
  get rttMs(): number {
    const i = this.best();
    return i < 0 ? NaN : this.received[i] - this.sent[i];
  }

  /** A server steady time (ns) on the page's clock (ms); NaN before the first pong or for 0. */
  toPageMs(serverNs: bigint): number {
    if (this.base === null || serverNs <= 0n) return NaN;
    return Number(serverNs - this.base) / 1e6 - this.offsetMs;
  }
}

export interface WindowStats {
  n: number;
  median: number;
  p99: number;
  max: number;
}

/** Value at percentile p (0–100) of sorted values, interpolated between the closest ranks. */
export function percentile(sorted: ArrayLike<number>, n: number, p: number): number {
  if (n <= 0) return NaN;
  const r = (Math.min(Math.max(p, 0), 100) / 100) * (n - 1);
  const lo = Math.floor(r);
  const hi = Math.min(lo + 1, n - 1);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * (r - lo);
}

/** Timed samples (the newest `capacity`), summarised over a recent span. */
export class SampleWindow {
  private readonly t: Float64Array;
  private readonly v: Float64Array;
  private readonly scratch: Float64Array;
  private head = 0;
  private count = 0;

  constructor(capacity = 2048) {
    this.t = new Float64Array(capacity);
    this.v = new Float64Array(capacity);
    this.scratch = new Float64Array(capacity);
  }

  get length(): number {
    return this.count;
  }

  clear(): void {
    this.head = this.count = 0;
  }

  add(t: number, v: number): void {
    if (!Number.isFinite(v)) return;
    this.t[this.head] = t;
    this.v[this.head] = v;
    this.head = (this.head + 1) % this.t.length;
    if (this.count < this.t.length) this.count++;
  }

  /** Median, p99 and maximum of the samples with t ≥ now − spanMs. */
  stats(now: number, spanMs: number): WindowStats {
    let n = 0;
    const cap = this.t.length;
    for (let k = 0; k < this.count; k++) {
      const i = (this.head + cap - 1 - k) % cap;
      if (this.t[i] < now - spanMs) continue;
      this.scratch[n++] = this.v[i];
    }
    const s = this.scratch.subarray(0, n).sort();
    return { n, median: percentile(s, n, 50), p99: percentile(s, n, 99), max: n ? s[n - 1] : NaN };
  }
}

/** The status tile's text and level for arrival-to-paint statistics. */
export function paintLatencyItem(s: WindowStats, synced: boolean): { value: string; level: Level } {
  if (!synced) return { value: "syncing clock…", level: "idle" };
  if (s.n === 0) return { value: "—", level: "idle" };
  return {
    value: `${s.median.toFixed(0)} ms · p99 ${s.p99.toFixed(0)}`,
    level: s.p99 > PAINT_WARN_MS ? "warn" : "ok",
  };
}
