// A variable chooser (<select>) filled from a ChannelSet in the clinician's groups
// (data/channel-groups.ts), each option named with its display unit and sign words; the texts
// follow the unit mode.
import type { ChannelSet } from "../data/channels.js";
import { groupChannels, optionText } from "../data/channel-groups.js";
import type { UnitMode } from "../data/units.js";
import { h } from "../shared/dom.js";

export class ChannelChooser {
  private options: { el: HTMLOptionElement; index: number }[] = [];
  private channels: ChannelSet | null = null;

  constructor(readonly select: HTMLSelectElement) {}

  /** Fills the chooser from a channel set (keeps no selection: the caller chooses). */
  fill(channels: ChannelSet, mode: UnitMode, bodyMass: number): void {
    this.channels = channels;
    this.options = [];
    this.select.replaceChildren();
    for (const g of groupChannels(channels.channels)) {
      const group = h("optgroup", { label: g.label });
      for (const i of g.channels) {
        const el = h("option", { value: channels.channels[i].id });
        this.options.push({ el, index: i });
        group.append(el);
      }
      this.select.append(group);
    }
    this.relabel(mode, bodyMass);
  }

  /** Option texts in the unit mode (e.g. "Right knee extensor moment (N·m/kg, extensor +)"). */
  relabel(mode: UnitMode, bodyMass: number): void {
    const ch = this.channels;
    if (!ch) return;
    for (const { el, index } of this.options) {
      const text = optionText(ch.channels[index], ch.scale(index, mode, bodyMass));
      if (el.textContent !== text) el.textContent = text;
    }
  }
}
