// Muscle colours: blue (inactive) to red (fully active), as in the 2023 paper's Fig. 3.
// Linear in RGB, like THREE.Color.lerp(blue, red, a); written out so the per-frame path
// allocates nothing.

export const INACTIVE_RGB = [0.1, 0.25, 1.0] as const;
export const ACTIVE_RGB = [1.0, 0.08, 0.05] as const;
/** Colour of a muscle whose activation is missing or not finite. */
export const UNKNOWN_RGB = [0.55, 0.55, 0.55] as const;

/** Writes the colour of activation `a` (clamped to 0..1) as r, g, b at out[offset…offset+2]. */
export function activationColor(a: number, out: Float32Array | number[], offset = 0): void {
  if (!Number.isFinite(a)) {
    out[offset] = UNKNOWN_RGB[0];
    out[offset + 1] = UNKNOWN_RGB[1];
    out[offset + 2] = UNKNOWN_RGB[2];
    return;
  }
  const t = a < 0 ? 0 : a > 1 ? 1 : a;
  out[offset] = INACTIVE_RGB[0] + (ACTIVE_RGB[0] - INACTIVE_RGB[0]) * t;
  out[offset + 1] = INACTIVE_RGB[1] + (ACTIVE_RGB[1] - INACTIVE_RGB[1]) * t;
  out[offset + 2] = INACTIVE_RGB[2] + (ACTIVE_RGB[2] - INACTIVE_RGB[2]) * t;
}
