// The view, the plot and the gauge over one model and a stream of frames, whatever their
// source: the live page feeds it from the WebSocket; the review page will feed it from a
// recorded trial (REST) with the same calls (and resetHistory when the reviewer jumps).
import type { Frame, ModelDrawing } from "../gen/myolive/v1/live_pb.js";
import { ChannelSet, GROUP_LABELS, type ChannelGroup } from "../data/channels.js";
import { SampleRing } from "../data/ring.js";
import { bandFromRange, classify, gaugeScale, makeBand, type Band, type BandState } from "../gauge/gauge-logic.js";
import { GaugeView } from "../gauge/gauge-view.js";
import { Tone } from "../gauge/tone.js";
import { TimePlot } from "../plots/time-plot.js";
import { Viewer } from "../viewer/viewer.js";
import { h, setText } from "./dom.js";

export const HISTORY_SECONDS = 10;
export const PLOT_SECONDS = 5;

export interface WorkbenchElements {
  canvas: HTMLCanvasElement;
  plotBox: HTMLElement;
  plotSelect: HTMLSelectElement;
  plotTitle: HTMLElement;
  perKg: HTMLInputElement;
  gaugeCard: HTMLElement;
  gaugeBox: HTMLElement;
  gaugeSelect: HTMLSelectElement;
  bandLo: HTMLInputElement;
  bandHi: HTMLInputElement;
  bandAuto: HTMLButtonElement;
  tone: HTMLInputElement;
}

export class Workbench {
  readonly viewer: Viewer;
  readonly gauge: GaugeView;
  readonly tone = new Tone();
  model: ModelDrawing | null = null;
  channels: ChannelSet | null = null;
  ring: SampleRing | null = null;
  plot: TimePlot | null = null;
  latest: Frame | null = null;
  private applied: Frame | null = null;
  /** While paused the view keeps its pose (the history still fills). */
  paused = false;
  plotChannel = -1;
  gaugeChannel = -1;
  band: Band | null = null;
  /** The operator edited the band (then it is never replaced automatically). */
  private bandTouched = false;
  /** Time of the first frame since the gauge's variable was chosen (NaN: none yet). */
  private gaugeSince = NaN;
  bandState: BandState = "unknown";
  /** Mean time to append a frame to the history, ms. */
  ingestMs = 0;
  private ingestTotal = 0;
  private ingestCount = 0;
  private lastTime = -Infinity;

  constructor(private readonly el: WorkbenchElements) {
    // ?aa=0|1 and ?muscles=lines|ribbons override the defaults (see Viewer).
    const q = new URLSearchParams(window.location.search);
    const aa = q.get("aa");
    const muscles = q.get("muscles");
    this.viewer = new Viewer(el.canvas, {
      ...(aa === null ? {} : { antialias: aa !== "0" }),
      ...(muscles === "lines" || muscles === "ribbons" ? { muscles } : {}),
    });
    this.gauge = new GaugeView(el.gaugeCard);
    el.gaugeBox.append(this.gauge.el);
    el.plotSelect.addEventListener("change", () => this.selectPlot(el.plotSelect.value));
    el.gaugeSelect.addEventListener("change", () => this.selectGauge(el.gaugeSelect.value));
    el.perKg.addEventListener("change", () => this.autoBand());
    const onBand = () => {
      this.band = makeBand(parseFloat(el.bandLo.value), parseFloat(el.bandHi.value));
      this.bandTouched = true;
    };
    el.bandLo.addEventListener("input", onBand);
    el.bandHi.addEventListener("input", onBand);
    el.bandAuto.addEventListener("click", () => this.autoBand());
    el.tone.addEventListener("change", () => this.tone.setEnabled(el.tone.checked));
  }

  setModel(model: ModelDrawing, cameraRate: number): void {
    this.model = model;
    this.channels = new ChannelSet(model);
    const rate = cameraRate > 0 ? cameraRate : 100;
    this.ring = new SampleRing(Math.ceil(HISTORY_SECONDS * rate) + 8, this.channels.size);
    if (!this.plot) this.plot = new TimePlot(this.el.plotBox, this.ring.capacity, PLOT_SECONDS);
    this.viewer.setModel(model);
    this.latest = this.applied = null;
    this.lastTime = -Infinity;
    const hasMass = model.bodyMass > 0;
    this.el.perKg.disabled = !hasMass;
    this.el.perKg.title = hasMass ? `per kg of ${model.bodyMass.toFixed(1)} kg` : "the server sends no body mass yet";
    if (!hasMass) this.el.perKg.checked = false;
    fillSelect(this.el.plotSelect, this.channels);
    fillSelect(this.el.gaugeSelect, this.channels);
    const plotDefault = this.channels.firstOf("coord:thigh_r_beta", "coord:shank_r_beta");
    const gaugeDefault = this.channels.firstOf("effort:knee_r_y", "grf:foot_r:fz");
    this.selectPlot(this.channels.channels[Math.max(plotDefault, 0)]?.id ?? "");
    this.selectGauge(this.channels.channels[Math.max(gaugeDefault, 0)]?.id ?? "");
  }

  /** Appends a frame to the history and keeps it as the one to draw next. */
  ingest(f: Frame): void {
    const ring = this.ring;
    const ch = this.channels;
    if (!ring || !ch) return;
    const t0 = performance.now();
    if (f.time < this.lastTime) ring.clear(); // the source restarted its clock
    this.lastTime = f.time;
    ch.sample(f, ring.row());
    ring.commit(f.time);
    this.latest = f;
    this.ingestTotal += performance.now() - t0;
    this.ingestCount++;
    this.ingestMs = this.ingestTotal / this.ingestCount;
  }

  /** Empties the history (review: after a jump in time); the drawn pose stays. */
  resetHistory(): void {
    this.ring?.clear();
    this.lastTime = -Infinity;
  }

  /** One display frame: the latest pose into the scene, render, plot and gauge. */
  tick(): void {
    if (!this.paused && this.latest && this.latest !== this.applied) {
      this.viewer.applyFrame(this.latest);
      this.applied = this.latest;
    }
    this.viewer.render();
    const ring = this.ring;
    const ch = this.channels;
    if (!ring || !ch || !this.model) return;
    const perKg = this.el.perKg.checked;
    const mass = this.model.bodyMass;
    if (this.plot && this.plotChannel >= 0) {
      this.plot.update(ring, this.plotChannel, ch.displayFactor(this.plotChannel, perKg, mass));
      const unit = ch.displayUnit(this.plotChannel, perKg, mass);
      const v = this.plot.lastValue;
      setText(this.el.plotTitle, `${ch.channels[this.plotChannel].label}${unit ? ` [${unit}]` : ""}: ${Number.isFinite(v) ? v.toFixed(2) : "no data"}`);
    }
    if (this.gaugeChannel >= 0) {
      // No band yet (the variable was chosen before any history): start from the first second.
      if (Number.isNaN(this.gaugeSince) && ring.length > 0) this.gaugeSince = ring.lastTime;
      if (!this.band && !this.bandTouched && ring.lastTime - this.gaugeSince >= 1) this.autoBand();
      const factor = ch.displayFactor(this.gaugeChannel, perKg, mass);
      const value = ring.latest(this.gaugeChannel) * factor;
      const width = this.band ? this.band.hi - this.band.lo : 0;
      this.bandState = classify(value, this.band, this.bandState, 0.02 * width);
      const recent = ring.range(this.gaugeChannel, factor, ring.lastTime - PLOT_SECONDS);
      const scale = this.band ? gaugeScale(this.band, recent) : recent ?? { min: 0, max: 1 };
      this.gauge.update(value, this.band, scale, this.bandState, ch.displayUnit(this.gaugeChannel, perKg, mass));
      this.tone.update(this.bandState);
    }
  }

  selectPlot(id: string): boolean {
    const i = this.channels?.indexOf(id) ?? -1;
    if (i < 0) return false;
    this.plotChannel = i;
    this.el.plotSelect.value = id;
    return true;
  }

  selectGauge(id: string): boolean {
    const i = this.channels?.indexOf(id) ?? -1;
    if (i < 0) return false;
    this.gaugeChannel = i;
    this.el.gaugeSelect.value = id;
    this.gaugeSince = this.ring?.lastTime ?? NaN;
    this.autoBand();
    return true;
  }

  /** A starting band from the last seconds of the gauge's variable. */
  autoBand(): void {
    const ring = this.ring;
    const ch = this.channels;
    if (!ring || !ch || this.gaugeChannel < 0 || !this.model) return;
    const factor = ch.displayFactor(this.gaugeChannel, this.el.perKg.checked, this.model.bodyMass);
    const b = bandFromRange(ring.range(this.gaugeChannel, factor, ring.lastTime - 3));
    this.band = b;
    this.bandTouched = false;
    this.bandState = "unknown";
    const digits = b && Math.abs(b.hi - b.lo) < 1 ? 3 : 1;
    this.el.bandLo.value = b ? b.lo.toFixed(digits) : "";
    this.el.bandHi.value = b ? b.hi.toFixed(digits) : "";
  }
}

function fillSelect(sel: HTMLSelectElement, ch: ChannelSet): void {
  sel.replaceChildren();
  const groups = new Map<ChannelGroup, HTMLOptGroupElement>();
  for (const c of ch.channels) {
    let g = groups.get(c.group);
    if (!g) {
      g = h("optgroup", { label: GROUP_LABELS[c.group] });
      groups.set(c.group, g);
      sel.append(g);
    }
    g.append(h("option", { value: c.id }, c.unit ? `${c.label} (${c.unit})` : c.label));
  }
}
