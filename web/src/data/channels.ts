// The plottable variables of a model: the clinical variables the server computes (Hello.clinical:
// Plug-in Gait's angles, moments and powers), ground reactions, muscle activations, tracking
// quality, and — for the specialist — the multibody coordinates, efforts and joint reactions,
// named from the Hello's ModelDrawing. `sample` fills one row of values per frame (SI as on the
// wire, clinical values in their own units); display units come from each channel's factor
// (rad → deg) and its quantity (force, moment, power) with the body mass (units.ts).
import type { ClinicalVariable, Frame, ModelDrawing } from "../gen/myolive/v1/live_pb.js";
import { displayScale, prettyUnit, type Quantity, type Scale, type UnitMode } from "./units.js";

export interface Channel {
  /** Stable id, e.g. "clin:RKneeAngles_X", "coord:thigh_r_beta", "effort:knee_r_y", "grf:foot_r:fz". */
  id: string;
  /** Key of its group in the chooser (channel-groups.ts), e.g. "joint:Right knee", "grf", "adv:coord". */
  group: string;
  label: string;
  /** What is positive, in words ("flexion +"), or "". */
  sign: string;
  /** Unit of the sampled value × factor, e.g. "deg", "N·m", "N", "N·m/kg". */
  unit: string;
  /** Base value = sampled value × factor. */
  factor: number;
  quantity: Quantity;
  /** Already divided by the body mass (the clinical moments and powers). */
  perKgNative: boolean;
  /** A force or moment: shown per kg or in body weights when asked. */
  perKg: boolean;
}

const RAD2DEG = 180 / Math.PI;
const TRANSLATION = /_t[xyz]$/;
const RESIDUAL_FORCE = /_residual_f[xyz]$/;
const AXES = ["x", "y", "z"] as const;
const AXIS_WORDS = { x: "anteroposterior", y: "mediolateral", z: "vertical" } as const;

/** "Right", "Left" or "" from a name's "_r" / "_l" suffix (OpenSim's convention). */
export function sideOfName(name: string): "Right" | "Left" | "" {
  return /_r$/i.test(name) ? "Right" : /_l$/i.test(name) ? "Left" : "";
}

/** The quantity and base unit of a multibody coordinate or effort from its wire unit ("m", "rad", "N", "N*m"). */
function fromWireUnit(unit: string): { quantity: Quantity; unit: string; factor: number } {
  switch (unit) {
    case "rad": return { quantity: "other", unit: "deg", factor: RAD2DEG };
    case "N": return { quantity: "force", unit: "N", factor: 1 };
    case "N*m": return { quantity: "moment", unit: "N·m", factor: 1 };
    default: return { quantity: "other", unit: prettyUnit(unit), factor: 1 };
  }
}

/** The quantity of a clinical variable from its kind and unit. */
export function clinicalQuantity(v: Pick<ClinicalVariable, "kind" | "unit">): { quantity: Quantity; perKgNative: boolean } {
  const perKg = /\/kg$/.test(v.unit);
  if (v.kind === "moment") return { quantity: "moment", perKgNative: perKg };
  if (v.kind === "power") return { quantity: "power", perKgNative: perKg };
  return { quantity: "other", perKgNative: false };
}

export class ChannelSet {
  readonly channels: Channel[] = [];
  /** The clinical variables (Hello.clinical), in Frame.clinical's order. */
  readonly clinical: readonly ClinicalVariable[];
  private readonly byId = new Map<string, number>();
  private readonly nClin: number;
  private readonly nCoord: number;
  private readonly nEffort: number;
  private readonly nFeet: number;
  private readonly nMuscle: number;
  private readonly nReaction: number;
  private readonly base: { coord: number; effort: number; grf: number; activation: number; reaction: number; quality: number };

  constructor(model: ModelDrawing, clinical: readonly ClinicalVariable[] = []) {
    this.clinical = clinical;
    this.nClin = clinical.length;
    this.nCoord = model.coordinateNames.length;
    this.nEffort = model.effortNames.length;
    this.nFeet = model.feet.length;
    this.nMuscle = model.muscleNames.length;
    this.nReaction = model.reactionJoints.length;

    for (const v of clinical) {
      const q = clinicalQuantity(v);
      this.add({ id: `clin:${v.id}`, group: `joint:${v.joint || "Clinical"}`, label: v.name || v.id, sign: v.sign,
        unit: prettyUnit(v.unit), factor: 1, ...q });
    }
    model.coordinateNames.forEach((name, i) => {
      const wire = model.coordinateUnits[i] || (TRANSLATION.test(name) ? "m" : "rad");
      this.add({ id: `coord:${name}`, group: "adv:coord", label: name, sign: "", perKgNative: false, ...fromWireUnit(wire) });
    });
    model.effortNames.forEach((name, i) => {
      const wire = model.effortUnits[i] || (RESIDUAL_FORCE.test(name) ? "N" : "N*m");
      this.add({ id: `effort:${name}`, group: "adv:effort", label: name, sign: "", perKgNative: false, ...fromWireUnit(wire) });
    });
    for (const foot of model.feet) {
      const who = sideOfName(foot) || foot;
      for (const a of AXES) {
        this.add({ id: `grf:${foot}:f${a}`, group: "grf", label: `${who} ground reaction, ${AXIS_WORDS[a]} (F${a})`, sign: "",
          unit: "N", factor: 1, quantity: "force", perKgNative: false });
      }
      this.add({ id: `grf:${foot}:norm`, group: "grf", label: `${who} ground reaction, magnitude |F|`, sign: "",
        unit: "N", factor: 1, quantity: "force", perKgNative: false });
    }
    for (const name of model.muscleNames) {
      const side = sideOfName(name);
      this.add({ id: `act:${name}`, group: side ? `muscles:${side}` : "muscles", label: name, sign: "", unit: "", factor: 1,
        quantity: "other", perKgNative: false });
    }
    for (const j of model.reactionJoints) {
      this.add({ id: `jr:${j}:force`, group: "adv:reaction", label: `${j} |F|`, sign: "", unit: "N", factor: 1, quantity: "force", perKgNative: false });
      this.add({ id: `jr:${j}:moment`, group: "adv:reaction", label: `${j} |M|`, sign: "", unit: "N·m", factor: 1, quantity: "moment", perKgNative: false });
    }
    const quality = (id: string, label: string, unit: string, quantity: Quantity, factor = 1) =>
      this.add({ id, group: "quality", label, sign: "", unit, factor, quantity, perKgNative: false });
    quality("q:innovation", "innovation (NIS)", "", "other");
    quality("q:residual_force", "residual force", "N", "force");
    quality("q:residual_moment", "residual moment", "N·m", "moment");
    quality("q:markers_lost", "markers lost", "", "other");
    quality("q:latency", "server latency", "ms", "other", 1e-3);

    const coord = this.nClin;
    const effort = coord + this.nCoord;
    const grf = effort + this.nEffort;
    const activation = grf + 4 * this.nFeet;
    const reaction = activation + this.nMuscle;
    const qualityBase = reaction + 2 * this.nReaction;
    this.base = { coord, effort, grf, activation, reaction, quality: qualityBase };
  }

  get size(): number {
    return this.channels.length;
  }

  indexOf(id: string): number {
    return this.byId.get(id) ?? -1;
  }

  /** The first channel whose id is in `ids` (in that order), else −1. */
  firstOf(...ids: string[]): number {
    for (const id of ids) {
      const i = this.indexOf(id);
      if (i >= 0) return i;
    }
    return -1;
  }

  /** Whether channel i is a foot's ground reaction that the EKF-D estimated in f (beside the plates, not measured). */
  isEstimated(i: number, f: Frame | null): boolean {
    const k = i - this.base.grf;
    return k >= 0 && k < 4 * this.nFeet && !!f?.feet[k >> 2]?.estimated;
  }

  /** Writes one value per channel (NaN when the frame lacks it) into out (length ≥ size). */
  sample(f: Frame, out: Float32Array): void {
    copyOrNaN(f.clinical, this.nClin, out, 0);
    copyOrNaN(f.coordinates, this.nCoord, out, this.base.coord);
    copyOrNaN(f.efforts, this.nEffort, out, this.base.effort);
    for (let i = 0; i < this.nFeet; i++) {
      const o = this.base.grf + 4 * i;
      const force = i < f.feet.length ? f.feet[i].force : undefined;
      if (force && force.length >= 3) {
        out[o] = force[0];
        out[o + 1] = force[1];
        out[o + 2] = force[2];
        out[o + 3] = Math.hypot(force[0], force[1], force[2]);
      } else {
        out[o] = out[o + 1] = out[o + 2] = out[o + 3] = NaN;
      }
    }
    copyOrNaN(f.muscleActivations, this.nMuscle, out, this.base.activation);
    for (let i = 0; i < this.nReaction; i++) {
      const o = this.base.reaction + 2 * i;
      const r = i < f.jointReactions.length ? f.jointReactions[i] : undefined;
      out[o] = r && r.force.length >= 3 ? Math.hypot(r.force[0], r.force[1], r.force[2]) : NaN;
      out[o + 1] = r && r.moment.length >= 3 ? Math.hypot(r.moment[0], r.moment[1], r.moment[2]) : NaN;
    }
    const q = f.quality;
    const o = this.base.quality;
    out[o] = q ? q.innovation : NaN;
    out[o + 1] = q ? q.residualForce : NaN;
    out[o + 2] = q ? q.residualMoment : NaN;
    out[o + 3] = q ? q.markersLost : NaN;
    out[o + 4] = f.latencyUs;
  }

  /** Display factor (from the sampled value) and unit of channel i in a unit mode. */
  scale(i: number, mode: UnitMode, bodyMass: number): Scale {
    const c = this.channels[i];
    if (!c) return { factor: 1, unit: "" };
    const s = displayScale(c.quantity, c.unit, c.perKgNative, mode, bodyMass);
    return { factor: c.factor * s.factor, unit: s.unit };
  }

  /** Display factor of channel i; `perKg` true/false stands for the modes "perKg"/"si". */
  displayFactor(i: number, perKg: boolean | UnitMode, bodyMass: number): number {
    return this.scale(i, modeOf(perKg), bodyMass).factor;
  }

  displayUnit(i: number, perKg: boolean | UnitMode, bodyMass: number): string {
    return this.scale(i, modeOf(perKg), bodyMass).unit;
  }

  private add(c: Omit<Channel, "perKg">): void {
    this.byId.set(c.id, this.channels.length);
    this.channels.push({ ...c, perKg: c.quantity !== "other" });
  }
}

function modeOf(m: boolean | UnitMode): UnitMode {
  return m === true ? "perKg" : m === false ? "si" : m;
}

function copyOrNaN(src: ArrayLike<number>, n: number, out: Float32Array, offset: number): void {
  const m = Math.min(src.length, n);
  for (let i = 0; i < m; i++) out[offset + i] = src[i];
  for (let i = m; i < n; i++) out[offset + i] = NaN;
}
