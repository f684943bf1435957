// The plottable variables of a model: joint angles, joint moments, ground reactions, muscle
// activations, joint reactions and quality figures, named from the Hello's ModelDrawing.
// `sample` fills one row of values (SI, as on the wire) per frame; units for display come
// from each channel's factor (rad → deg) and, for moments, optionally 1/body mass.
import type { Frame, ModelDrawing } from "../gen/myolive/v1/live_pb.js";

export type ChannelGroup = "angle" | "moment" | "grf" | "activation" | "reaction" | "quality";

export const GROUP_LABELS: Record<ChannelGroup, string> = {
  angle: "Joint angles",
  moment: "Joint moments",
  grf: "Ground reactions",
  activation: "Muscle activations",
  reaction: "Joint reactions",
  quality: "Tracking quality",
};

export interface Channel {
  /** Stable id, e.g. "coord:thigh_r_beta", "effort:knee_r_y", "grf:foot_r:fz". */
  id: string;
  group: ChannelGroup;
  label: string;
  /** Display unit with factor 1 applied, e.g. "deg", "N·m", "N". */
  unit: string;
  /** Display value = SI value × factor. */
  factor: number;
  /** Moments and forces that can be shown per kg of body mass. */
  perKg: boolean;
}

const RAD2DEG = 180 / Math.PI;
const TRANSLATION = /_t[xyz]$/;
const RESIDUAL_FORCE = /_residual_f[xyz]$/;
const AXES = ["x", "y", "z"] as const;

export class ChannelSet {
  readonly channels: Channel[] = [];
  private readonly byId = new Map<string, number>();
  private readonly nCoord: number;
  private readonly nEffort: number;
  private readonly nFeet: number;
  private readonly nMuscle: number;
  private readonly nReaction: number;
  private readonly base: { effort: number; grf: number; activation: number; reaction: number; quality: number };

  constructor(model: ModelDrawing) {
    this.nCoord = model.coordinateNames.length;
    this.nEffort = model.effortNames.length;
    this.nFeet = model.feet.length;
    this.nMuscle = model.muscleNames.length;
    this.nReaction = model.reactionJoints.length;

    for (const name of model.coordinateNames) {
      const lin = TRANSLATION.test(name);
      this.add({ id: `coord:${name}`, group: "angle", label: name, unit: lin ? "m" : "deg", factor: lin ? 1 : RAD2DEG, perKg: false });
    }
    for (const name of model.effortNames) {
      const force = RESIDUAL_FORCE.test(name);
      this.add({ id: `effort:${name}`, group: "moment", label: name, unit: force ? "N" : "N·m", factor: 1, perKg: true });
    }
    for (const foot of model.feet) {
      for (const a of AXES) this.add({ id: `grf:${foot}:f${a}`, group: "grf", label: `${foot} F${a}`, unit: "N", factor: 1, perKg: true });
      this.add({ id: `grf:${foot}:norm`, group: "grf", label: `${foot} |F|`, unit: "N", factor: 1, perKg: true });
    }
    for (const name of model.muscleNames) {
      this.add({ id: `act:${name}`, group: "activation", label: name, unit: "", factor: 1, perKg: false });
    }
    for (const j of model.reactionJoints) {
      this.add({ id: `jr:${j}:force`, group: "reaction", label: `${j} |F|`, unit: "N", factor: 1, perKg: true });
      this.add({ id: `jr:${j}:moment`, group: "reaction", label: `${j} |M|`, unit: "N·m", factor: 1, perKg: true });
    }
    this.add({ id: "q:innovation", group: "quality", label: "innovation (NIS)", unit: "", factor: 1, perKg: false });
    this.add({ id: "q:residual_force", group: "quality", label: "residual force", unit: "N", factor: 1, perKg: true });
    this.add({ id: "q:residual_moment", group: "quality", label: "residual moment", unit: "N·m", factor: 1, perKg: true });
    this.add({ id: "q:markers_lost", group: "quality", label: "markers lost", unit: "", factor: 1, perKg: false });
    this.add({ id: "q:latency", group: "quality", label: "server latency", unit: "ms", factor: 1e-3, perKg: false });

    const effort = this.nCoord;
    const grf = effort + this.nEffort;
    const activation = grf + 4 * this.nFeet;
    const reaction = activation + this.nMuscle;
    const quality = reaction + 2 * this.nReaction;
    this.base = { effort, grf, activation, reaction, quality };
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

  /** Writes one value per channel (SI; NaN when the frame lacks it) into out (length ≥ size). */
  sample(f: Frame, out: Float32Array): void {
    copyOrNaN(f.coordinates, this.nCoord, out, 0);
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

  /** Display factor of channel i: unit factor, and 1/mass for per-kg display when possible. */
  displayFactor(i: number, perKg: boolean, bodyMass: number): number {
    const c = this.channels[i];
    if (!c) return 1;
    return c.factor * (perKg && c.perKg && bodyMass > 0 ? 1 / bodyMass : 1);
  }

  displayUnit(i: number, perKg: boolean, bodyMass: number): string {
    const c = this.channels[i];
    if (!c) return "";
    return perKg && c.perKg && bodyMass > 0 ? `${c.unit}/kg` : c.unit;
  }

  private add(c: Channel): void {
    this.byId.set(c.id, this.channels.length);
    this.channels.push(c);
  }
}

function copyOrNaN(src: ArrayLike<number>, n: number, out: Float32Array, offset: number): void {
  const m = Math.min(src.length, n);
  for (let i = 0; i < m; i++) out[offset + i] = src[i];
  for (let i = m; i < n; i++) out[offset + i] = NaN;
}
