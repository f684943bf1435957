// Frame.muscle_points / muscle_point_counts / muscle_activations → line segments with colours.
// Pure and three.js-free so that it is unit-tested on synthetic frames.
import { activationColor } from "./colormap.js";

export interface MusclePathResult {
  /** Number of segments written. */
  segments: number;
  /** Why nothing was drawn although data arrived, or "" when fine or simply empty. */
  error: string;
}

/** Segments the muscles of one frame need (Σ max(count − 1, 0)); −1 if the counts do not match the points. */
export function countMuscleSegments(points: ArrayLike<number>, counts: ArrayLike<number>): number {
  let total = 0;
  let segments = 0;
  for (let i = 0; i < counts.length; i++) {
    const c = counts[i];
    total += c;
    if (c > 1) segments += c - 1;
  }
  return total * 3 === points.length ? segments : -1;
}

/**
 * Writes one segment per consecutive pair of path points of each muscle: positions as
 * (start xyz, end xyz) in outPos, colours likewise in outCol (both 6 floats per segment),
 * muscle i coloured by activations[i] (grey when missing). At most `capacity` segments.
 * outMuscle (optional, ≥ capacity long) receives each segment's muscle index (for picking).
 */
export function buildMuscleSegments(
  points: ArrayLike<number>,
  counts: ArrayLike<number>,
  activations: ArrayLike<number>,
  outPos: Float32Array,
  outCol: Float32Array,
  capacity: number,
  outMuscle?: Uint16Array,
): MusclePathResult {
  if (counts.length === 0) {
    return { segments: 0, error: points.length > 0 ? "muscle_points without muscle_point_counts" : "" };
  }
  const needed = countMuscleSegments(points, counts);
  if (needed < 0) {
    let total = 0;
    for (let i = 0; i < counts.length; i++) total += counts[i];
    return { segments: 0, error: `muscle_point_counts sum to ${total} points, muscle_points has ${points.length / 3}` };
  }
  let seg = 0;
  let p = 0; // first point of the current muscle
  for (let m = 0; m < counts.length; m++) {
    const c = counts[m];
    const a = m < activations.length ? activations[m] : NaN;
    for (let k = 0; k + 1 < c && seg < capacity; k++) {
      const i0 = (p + k) * 3;
      const o = seg * 6;
      outPos[o] = points[i0];
      outPos[o + 1] = points[i0 + 1];
      outPos[o + 2] = points[i0 + 2];
      outPos[o + 3] = points[i0 + 3];
      outPos[o + 4] = points[i0 + 4];
      outPos[o + 5] = points[i0 + 5];
      activationColor(a, outCol, o);
      outCol[o + 3] = outCol[o];
      outCol[o + 4] = outCol[o + 1];
      outCol[o + 5] = outCol[o + 2];
      if (outMuscle) outMuscle[seg] = m;
      seg++;
    }
    p += c;
  }
  return { segments: seg, error: seg < needed ? `${needed - seg} muscle segments beyond capacity ${capacity}` : "" };
}
