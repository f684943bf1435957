// The review's playback clock: a position in the trial's time (source clock, s) that advances
// with the wall clock times the speed while playing, stops at the end, and never runs past the
// frames that have arrived (it waits for them: "buffering"). Pure logic, no DOM: the page
// calls advance() once per display frame with performance.now().
export const SPEEDS = [0.25, 0.5, 1, 2, 4] as const;
export const MIN_SPEED = 0.25;
export const MAX_SPEED = 4;
/** A longer pause between two display frames (a hidden tab) does not jump ahead. */
export const MAX_STEP_S = 0.25;

export class PlaybackClock {
  private t: number;
  private lastWall = NaN;
  private _playing = false;
  private _speed = 1;
  /** The last advance was held back by missing frames. */
  buffering = false;

  constructor(readonly start: number, readonly end: number) {
    if (!(end >= start)) throw new Error(`bad trial range ${start}…${end}`);
    this.t = start;
  }

  get time(): number { return this.t; }
  get playing(): boolean { return this._playing; }
  get speed(): number { return this._speed; }
  get duration(): number { return this.end - this.start; }
  /** 0…1 through the trial. */
  get fraction(): number { return this.duration > 0 ? (this.t - this.start) / this.duration : 0; }

  /** Starts playing (from the start again when at the end). */
  play(nowMs: number): void {
    if (this.t >= this.end) this.t = this.start;
    this._playing = true;
    this.lastWall = nowMs;
  }

  pause(): void {
    this._playing = false;
    this.buffering = false;
  }

  toggle(nowMs: number): void {
    if (this._playing) this.pause();
    else this.play(nowMs);
  }

  /** Jumps to t (clamped to the trial); playing goes on from there. */
  seek(t: number): void {
    this.t = Math.min(this.end, Math.max(this.start, Number.isFinite(t) ? t : this.start));
  }

  /** The nearest allowed speed, clamped to 0.25×…4×. */
  setSpeed(s: number): void {
    this._speed = Number.isFinite(s) ? Math.min(MAX_SPEED, Math.max(MIN_SPEED, s)) : 1;
  }

  /**
   * One display frame at wall time nowMs: moves the position by the elapsed time × speed, but
   * not beyond `availableUntil` (the end of the frames that have arrived) nor the trial's end
   * (there it stops). Returns the position.
   */
  advance(nowMs: number, availableUntil = Infinity): number {
    if (!this._playing) return this.t;
    const dt = Number.isFinite(this.lastWall) ? Math.min(MAX_STEP_S, Math.max(0, (nowMs - this.lastWall) / 1000)) : 0;
    this.lastWall = nowMs;
    const want = this.t + dt * this._speed;
    const limit = Math.min(this.end, availableUntil);
    this.buffering = want > limit && limit < this.end;
    this.t = Math.max(this.t, Math.min(want, limit));
    if (this.t >= this.end) {
      this.t = this.end;
      this._playing = false;
    }
    return this.t;
  }
}

/** m:ss.cc of a position relative to the trial's start. */
export function formatTime(s: number): string {
  const v = Math.round(Math.max(0, s) * 100) / 100;
  const m = Math.floor(v / 60);
  const rest = v - 60 * m;
  return `${m}:${rest < 10 ? "0" : ""}${rest.toFixed(2)}`;
}
