// Optional biofeedback tone (off by default): silent inside the band, a low tone below it and a
// high one above. The AudioContext is made on first enable (browsers need a user gesture).
import type { BandState } from "./gauge-logic.js";

export class Tone {
  private ctx: AudioContext | null = null;
  private osc: OscillatorNode | null = null;
  private gain: GainNode | null = null;
  private enabled = false;
  private last: BandState = "unknown";

  get on(): boolean {
    return this.enabled;
  }

  setEnabled(on: boolean): void {
    this.enabled = on;
    if (on && !this.ctx) {
      const Ctx = window.AudioContext;
      if (!Ctx) return;
      this.ctx = new Ctx();
      this.osc = this.ctx.createOscillator();
      this.gain = this.ctx.createGain();
      this.gain.gain.value = 0;
      this.osc.type = "sine";
      this.osc.connect(this.gain).connect(this.ctx.destination);
      this.osc.start();
    }
    if (on) void this.ctx?.resume();
    this.last = "unknown";
    this.update(on ? this.last : "inside");
  }

  update(state: BandState): void {
    if (!this.ctx || !this.osc || !this.gain || state === this.last) return;
    this.last = state;
    const t = this.ctx.currentTime;
    const audible = this.enabled && (state === "below" || state === "above");
    this.gain.gain.setTargetAtTime(audible ? 0.12 : 0, t, 0.02);
    if (audible) this.osc.frequency.setTargetAtTime(state === "above" ? 880 : 330, t, 0.01);
  }
}
