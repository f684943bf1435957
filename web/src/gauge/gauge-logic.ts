// Biofeedback: is the value inside the target band? Pure logic, unit-tested; the view and the
// tone only read its result.

export type BandState = "inside" | "below" | "above" | "unknown";

export interface Band {
  lo: number;
  hi: number;
}

/** A band with lo ≤ hi from two numbers in any order; null if either is not finite. */
export function makeBand(a: number, b: number): Band | null {
  if (!Number.isFinite(a) || !Number.isFinite(b)) return null;
  return a <= b ? { lo: a, hi: b } : { lo: b, hi: a };
}

/**
 * Classifies a value against the band. `hysteresis` (≥ 0, in the value's units) keeps the
 * previous state while the value is within that distance of an edge, so that noise on the
 * edge does not flicker the gauge or chatter the tone.
 */
export function classify(value: number, band: Band | null, previous: BandState = "unknown", hysteresis = 0): BandState {
  if (!band || !Number.isFinite(value)) return "unknown";
  const h = Math.max(0, hysteresis);
  if (previous === "inside") {
    if (value < band.lo - h) return "below";
    if (value > band.hi + h) return "above";
    return "inside";
  }
  if (previous === "below" && value < band.lo + h) return value > band.hi ? "above" : "below";
  if (previous === "above" && value > band.hi - h) return value < band.lo ? "below" : "above";
  if (value < band.lo) return "below";
  if (value > band.hi) return "above";
  return "inside";
}

/** The gauge's scale: the band in the middle third, widened to include recent values. */
export function gaugeScale(band: Band, recent: { min: number; max: number } | null): { min: number; max: number } {
  const width = band.hi - band.lo || Math.max(Math.abs(band.lo) * 0.2, 1);
  let min = band.lo - width;
  let max = band.hi + width;
  if (recent) {
    min = Math.min(min, recent.min);
    max = Math.max(max, recent.max);
  }
  return { min, max };
}

/** Position of `value` on the scale as 0..1 (clamped); NaN stays NaN. */
export function scaleFraction(value: number, scale: { min: number; max: number }): number {
  if (!Number.isFinite(value)) return NaN;
  const span = scale.max - scale.min;
  if (!(span > 0)) return 0.5;
  const f = (value - scale.min) / span;
  return f < 0 ? 0 : f > 1 ? 1 : f;
}

/** A starting band from recent history: its middle half, or null without history. */
export function bandFromRange(recent: { min: number; max: number } | null): Band | null {
  if (!recent) return null;
  const mid = (recent.min + recent.max) / 2;
  const half = Math.max((recent.max - recent.min) / 4, Math.abs(mid) * 0.05, 1e-3);
  return { lo: mid - half, hi: mid + half };
}
