// Display units of forces, moments and powers from the subject's mass: absolute (N, N·m, W),
// per kg (N/kg, N·m/kg, W/kg) or body weight (forces in %BW, moments and powers per kg, as gait
// labs report them). Pure: the plot, the gauge and the tooltips read their factor and unit here.

export const GRAVITY = 9.81;

/** How forces and moments are shown. */
export type UnitMode = "si" | "perKg" | "bw";

export const UNIT_MODES: readonly { mode: UnitMode; label: string }[] = [
  { mode: "si", label: "N, N·m" },
  { mode: "perKg", label: "per kg" },
  { mode: "bw", label: "%BW, per kg" },
];

/**
 * What a value is, for its units: `force` (N), `moment` (N·m), `power` (W) scale with mass;
 * `other` never does (angles, lengths, activations, counts, times).
 */
export type Quantity = "force" | "moment" | "power" | "other";

export interface Scale {
  /** Display value = base value × factor. */
  factor: number;
  unit: string;
}

const ABSOLUTE: Record<Exclude<Quantity, "other">, string> = { force: "N", moment: "N·m", power: "W" };

/**
 * The factor and unit to show a value of `quantity` in `mode`. `base` is the unit the value
 * has (after its own factor, e.g. rad → deg); `perKgNative` says the value is already divided
 * by the body mass (the clinical moments, N·m/kg, and powers, W/kg). Without a mass (≤ 0 or not
 * finite) nothing is converted.
 */
export function displayScale(quantity: Quantity, base: string, perKgNative: boolean, mode: UnitMode, mass: number): Scale {
  if (quantity === "other" || !(mass > 0) || !Number.isFinite(mass)) return { factor: 1, unit: base };
  const abs = ABSOLUTE[quantity];
  if (mode === "si") return perKgNative ? { factor: mass, unit: abs } : { factor: 1, unit: base };
  if (mode === "bw" && quantity === "force") {
    const toBw = 100 / (mass * GRAVITY);
    return { factor: perKgNative ? toBw * mass : toBw, unit: "%BW" };
  }
  return perKgNative ? { factor: 1, unit: base } : { factor: 1 / mass, unit: `${base}/kg` };
}

/** The other unit shown beside the chosen one (absolute beside normalised and back), or null. */
export function alternateMode(quantity: Quantity, mode: UnitMode): UnitMode | null {
  if (quantity === "other") return null;
  if (mode !== "si") return "si";
  return quantity === "force" ? "bw" : "perKg";
}

/** The wire's unit spelling ("N*m/kg") for display ("N·m/kg"). */
export function prettyUnit(u: string): string {
  return u.replace(/\*/g, "·");
}

/** A value with a precision that suits its magnitude: 1234 → "1234", 12.3 → "12.3", 0.123 → "0.123". */
export function formatValue(v: number): string {
  if (!Number.isFinite(v)) return "—";
  const a = Math.abs(v);
  return v.toFixed(a >= 100 ? 0 : a >= 10 ? 1 : a >= 1 ? 2 : 3);
}

/** "702 N", "102 %BW", "0.42" (no unit). */
export function withUnit(v: number, unit: string): string {
  const s = formatValue(v);
  return unit ? `${s} ${unit}` : s;
}
