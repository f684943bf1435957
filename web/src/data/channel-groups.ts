// How the variable choosers group the channels, in the clinician's order: the clinical
// variables by joint and side (Right pelvis, hip, knee, ankle, foot progression, then Left;
// within a joint its angles, moments, then power), ground reaction, muscles by side, tracking
// quality, and last the multibody variables under "Advanced". Pure (unit-tested).
import type { Channel } from "./channels.js";
import type { Scale } from "./units.js";

export interface ChannelGroupView {
  key: string;
  label: string;
  /** Channel indices, in display order. */
  channels: number[];
}

const FIXED: Record<string, { rank: number; label: string }> = {
  grf: { rank: 1000, label: "Ground reaction" },
  "muscles:Right": { rank: 2000, label: "Right muscles (activation)" },
  "muscles:Left": { rank: 2001, label: "Left muscles (activation)" },
  muscles: { rank: 2002, label: "Muscles (activation)" },
  quality: { rank: 3000, label: "Tracking quality" },
  "adv:coord": { rank: 4000, label: "Advanced · multibody coordinates" },
  "adv:effort": { rank: 4001, label: "Advanced · multibody efforts" },
  "adv:reaction": { rank: 4002, label: "Advanced · joint reactions" },
};

const KIND_ORDER: Record<string, number> = { other: 0, moment: 1, force: 1, power: 2 };

/** The groups of `channels` in display order (a channel's index is its place in `channels`). */
export function groupChannels(channels: readonly Channel[]): ChannelGroupView[] {
  const groups = new Map<string, ChannelGroupView & { rank: number }>();
  let jointRank = 0;
  channels.forEach((c, i) => {
    let g = groups.get(c.group);
    if (!g) {
      const fixed = FIXED[c.group];
      const joint = c.group.startsWith("joint:") ? c.group.slice(6) : "";
      g = { key: c.group, label: fixed?.label ?? (joint || c.group), rank: fixed?.rank ?? (joint ? jointRank++ : 5000), channels: [] };
      groups.set(c.group, g);
    }
    g.channels.push(i);
  });
  const out = [...groups.values()].sort((a, b) => a.rank - b.rank);
  for (const g of out) {
    if (!g.key.startsWith("joint:")) continue;
    // Angles, then moments, then power; stable within a kind (Array.prototype.sort is stable).
    g.channels.sort((a, b) => (KIND_ORDER[channels[a].quantity] ?? 0) - (KIND_ORDER[channels[b].quantity] ?? 0));
  }
  return out.map(({ key, label, channels: ch }) => ({ key, label, channels: ch }));
}

/** A chooser's text for a channel: "Right knee flexion (deg, flexion +)", "vas_lat_r". */
export function optionText(c: Channel, scale: Scale): string {
  const parts = [scale.unit, c.sign].filter((s) => s);
  return parts.length ? `${c.label} (${parts.join(", ")})` : c.label;
}
