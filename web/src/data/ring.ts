// Fixed-size history of all plotted channels: one row per frame (time + one value per channel),
// the oldest row overwritten once full. Sized once per model; pushing allocates nothing.

export class SampleRing {
  readonly capacity: number;
  readonly channels: number;
  private readonly times: Float64Array;
  private readonly values: Float32Array;
  private head = 0; // next slot to write
  private size = 0;

  constructor(capacity: number, channels: number) {
    if (capacity < 2 || !Number.isInteger(capacity)) throw new Error(`ring capacity must be an integer ≥ 2, got ${capacity}`);
    this.capacity = capacity;
    this.channels = channels;
    this.times = new Float64Array(capacity);
    this.values = new Float32Array(capacity * Math.max(channels, 1));
  }

  get length(): number {
    return this.size;
  }

  /** Time of the newest row, NaN when empty. */
  get lastTime(): number {
    return this.size === 0 ? NaN : this.times[(this.head + this.capacity - 1) % this.capacity];
  }

  clear(): void {
    this.head = 0;
    this.size = 0;
  }

  /** The row the next push will fill: write channel values into it, then call commit(t). */
  row(): Float32Array {
    const start = this.head * this.channels;
    return this.values.subarray(start, start + this.channels);
  }

  /** Appends a row: `values[c]` for channel c (missing ones become NaN). */
  push(t: number, values: ArrayLike<number>): void {
    const base = this.head * this.channels;
    const n = Math.min(values.length, this.channels);
    for (let c = 0; c < n; c++) this.values[base + c] = values[c];
    for (let c = n; c < this.channels; c++) this.values[base + c] = NaN;
    this.commit(t);
  }

  /** Completes the row returned by row() at time t. */
  commit(t: number): void {
    this.times[this.head] = t;
    this.head = (this.head + 1) % this.capacity;
    if (this.size < this.capacity) this.size++;
  }

  /**
   * Copies channel c, oldest first, into outT/outV (each at least `capacity` long): times
   * minus `t0`, values × `factor`, only rows with t ≥ sinceT and a finite value (a plot has no
   * NaN; a gap is simply bridged). Returns the number of rows copied.
   */
  copySeries(c: number, outT: Float64Array, outV: Float64Array, factor = 1, sinceT = -Infinity, t0 = 0): number {
    if (c < 0 || c >= this.channels) return 0;
    const first = (this.head - this.size + this.capacity) % this.capacity;
    let n = 0;
    for (let i = 0; i < this.size; i++) {
      const slot = (first + i) % this.capacity;
      const t = this.times[slot];
      if (t < sinceT) continue;
      const v = this.values[slot * this.channels + c] * factor;
      if (!Number.isFinite(v)) continue;
      outT[n] = t - t0;
      outV[n] = v;
      n++;
    }
    return n;
  }

  /** The newest value of channel c, NaN when empty. */
  latest(c: number): number {
    if (this.size === 0 || c < 0 || c >= this.channels) return NaN;
    const slot = (this.head + this.capacity - 1) % this.capacity;
    return this.values[slot * this.channels + c];
  }

  /** Minimum and maximum of channel c's finite values (× factor) since sinceT; null if none. */
  range(c: number, factor = 1, sinceT = -Infinity): { min: number; max: number } | null {
    if (c < 0 || c >= this.channels) return null;
    const first = (this.head - this.size + this.capacity) % this.capacity;
    let min = Infinity;
    let max = -Infinity;
    for (let i = 0; i < this.size; i++) {
      const slot = (first + i) % this.capacity;
      if (this.times[slot] < sinceT) continue;
      const v = this.values[slot * this.channels + c] * factor;
      if (!Number.isFinite(v)) continue;
      if (v < min) min = v;
      if (v > max) max = v;
    }
    return min <= max ? { min, max } : null;
  }
}
