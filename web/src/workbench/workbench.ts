// The view, the plot and the gauge over one model and a stream of frames, whatever their
// source: the live page feeds it from the WebSocket; the review page feeds it from a recorded
// trial (REST) with the same calls (and resetHistory when the reviewer jumps). Plot and gauge
// choose among the clinical variables first (defaults: right knee flexion, the right knee's
// adduction moment); forces and moments follow the unit mode (N, per kg, body weight). The
// gauge shows a variable continuously or, in per-step mode, a metric of the server's GaitStride
// once per step against the subject's baseline (gauge/step-feedback.ts).
import type { ClinicalVariable, Frame, ModelDrawing } from "../gen/myolive/v1/live_pb.js";
import { ChannelSet } from "../data/channels.js";
import { SampleRing } from "../data/ring.js";
import { alternateMode, formatValue, type UnitMode } from "../data/units.js";
import { bandFromRange, classify, gaugeScale, makeBand, type Band, type BandState } from "../gauge/gauge-logic.js";
import { GaugeView } from "../gauge/gauge-view.js";
import { StepFeedback } from "../gauge/step-feedback.js";
import { Tone } from "../gauge/tone.js";
import { TimePlot } from "../plots/time-plot.js";
import { ENVELOPE_SCENE, Viewer } from "../viewer/viewer.js";
import { setText } from "../shared/dom.js";
import { ChannelChooser } from "./channel-chooser.js";
import { StepGaugePanel } from "./step-gauge-panel.js";

export const HISTORY_SECONDS = 10;
export const PLOT_SECONDS = 5;

/** First choices that exist: the clinical variable, else the multibody one of older servers. */
export const PLOT_DEFAULTS = ["clin:RKneeAngles_X", "coord:shank_r_beta", "coord:thigh_r_beta"];
export const GAUGE_DEFAULTS = ["clin:RKneeMoment_Y", "clin:RKneeMoment_X", "effort:knee_r_y", "grf:foot_r:fz"];

export interface WorkbenchElements {
  canvas: HTMLCanvasElement;
  plotBox: HTMLElement;
  plotSelect: HTMLSelectElement;
  plotTitle: HTMLElement;
  units: HTMLSelectElement;
  gaugeCard: HTMLElement;
  gaugeBox: HTMLElement;
  /** "variable" (continuous) or "step" (per step). */
  gaugeMode: HTMLSelectElement;
  gaugeSelect: HTMLSelectElement;
  /** Where the per-step controls go. */
  stepBox: HTMLElement;
  bandLo: HTMLInputElement;
  bandHi: HTMLInputElement;
  bandAuto: HTMLButtonElement;
  tone: HTMLInputElement;
}

export class Workbench {
  readonly viewer: Viewer;
  readonly gauge: GaugeView;
  readonly tone = new Tone();
  /** The per-step gauge's logic (fed every frame's strides, in either mode) and its controls and view. */
  readonly stepFeedback = new StepFeedback();
  readonly stepGauge: StepGaugePanel;
  gaugeMode: "variable" | "step" = "variable";
  model: ModelDrawing | null = null;
  channels: ChannelSet | null = null;
  ring: SampleRing | null = null;
  plot: TimePlot | null = null;
  latest: Frame | null = null;
  private applied: Frame | null = null;
  /** While paused the view keeps its pose (the history still fills); a new model takes the next pose. */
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
  /** The last frame's: history append; scene apply and plot + gauge update of the last tick that applied one (ms). */
  lastIngestMs = 0;
  lastApplyMs = 0;
  lastPlotMs = 0;
  /** How forces and moments are shown. */
  unitMode: UnitMode = "si";
  private unitsTouched = false;
  private ingestTotal = 0;
  private ingestCount = 0;
  private lastTime = -Infinity;
  /** The newest frame whose strides went into the per-step feedback: each step counts once (a review's jump back refills the history, not the steps). */
  private stepsUpTo = -Infinity;
  private readonly plotChooser: ChannelChooser;
  private readonly gaugeChooser: ChannelChooser;

  constructor(private readonly el: WorkbenchElements) {
    // ?aa=0|1, ?muscles=lines|ribbons and ?bones=envelopes override the defaults (see Viewer).
    const q = new URLSearchParams(window.location.search);
    const aa = q.get("aa");
    const muscles = q.get("muscles");
    this.viewer = new Viewer(el.canvas, {
      ...(aa === null ? {} : { antialias: aa !== "0" }),
      ...(muscles === "lines" || muscles === "ribbons" ? { muscles } : {}),
      ...(q.get("bones") === "envelopes" ? { look: ENVELOPE_SCENE } : {}),
    });
    this.gauge = new GaugeView(el.gaugeCard);
    this.stepGauge = new StepGaugePanel(this.stepFeedback, el.gaugeCard);
    el.stepBox.append(this.stepGauge.controls);
    el.gaugeBox.append(this.gauge.el, this.stepGauge.view.el);
    el.gaugeMode.addEventListener("change", () => this.setGaugeMode(el.gaugeMode.value === "step" ? "step" : "variable"));
    this.setGaugeMode("variable");
    this.plotChooser = new ChannelChooser(el.plotSelect);
    this.gaugeChooser = new ChannelChooser(el.gaugeSelect);
    el.plotSelect.addEventListener("change", () => this.selectPlot(el.plotSelect.value));
    el.gaugeSelect.addEventListener("change", () => this.selectGauge(el.gaugeSelect.value));
    el.units.addEventListener("change", () => {
      this.unitsTouched = true;
      this.setUnitMode(el.units.value as UnitMode);
    });
    const onBand = () => {
      this.band = makeBand(parseFloat(el.bandLo.value), parseFloat(el.bandHi.value));
      this.bandTouched = true;
    };
    el.bandLo.addEventListener("input", onBand);
    el.bandHi.addEventListener("input", onBand);
    el.bandAuto.addEventListener("click", () => this.autoBand());
    el.tone.addEventListener("change", () => this.tone.setEnabled(el.tone.checked));
  }

  /**
   * A model (a Hello, again after the subject is scaled) and the clinical variables its frames
   * carry. The variables chosen before stay chosen when the new model has them.
   */
  setModel(model: ModelDrawing, cameraRate: number, clinical: readonly ClinicalVariable[] = []): void {
    const keepPlot = this.channels?.channels[this.plotChannel]?.id;
    const keepGauge = this.channels?.channels[this.gaugeChannel]?.id;
    this.model = model;
    this.channels = new ChannelSet(model, clinical);
    const rate = cameraRate > 0 ? cameraRate : 100;
    this.ring = new SampleRing(Math.ceil(HISTORY_SECONDS * rate) + 8, this.channels.size);
    if (!this.plot) this.plot = new TimePlot(this.el.plotBox, this.ring.capacity, PLOT_SECONDS);
    this.viewer.setModel(model);
    this.latest = this.applied = null;
    this.lastTime = -Infinity;
    const hasMass = model.bodyMass > 0;
    this.el.units.disabled = !hasMass;
    this.el.units.title = hasMass ? `body mass ${model.bodyMass.toFixed(1)} kg` : "the server sends no body mass yet";
    // Gait labs' units by default: forces in body weights, moments and powers per kg.
    const mode: UnitMode = !hasMass ? "si" : this.unitsTouched ? this.unitMode : "bw";
    this.unitMode = mode;
    this.el.units.value = mode;
    this.plotChooser.fill(this.channels, mode, model.bodyMass);
    this.gaugeChooser.fill(this.channels, mode, model.bodyMass);
    this.plotChannel = this.gaugeChannel = -1;
    const pick = (keep: string | undefined, defaults: string[]) =>
      this.channels!.channels[Math.max(this.channels!.firstOf(...(keep ? [keep] : []), ...defaults), 0)]?.id ?? "";
    this.selectPlot(pick(keepPlot, PLOT_DEFAULTS));
    this.selectGauge(pick(keepGauge, GAUGE_DEFAULTS));
  }

  /** Shows forces and moments in N and N·m, per kg, or in body weights (forces) and per kg. */
  setUnitMode(mode: UnitMode): void {
    const mass = this.model?.bodyMass ?? 0;
    this.unitMode = mass > 0 ? mode : "si";
    this.el.units.value = this.unitMode;
    if (this.channels) {
      this.plotChooser.relabel(this.unitMode, mass);
      this.gaugeChooser.relabel(this.unitMode, mass);
    }
    this.autoBand();
  }

  /** Minimum and maximum of a variable over the last `seconds` of history, in its display unit; null if none. */
  range(id: string, seconds: number): { min: number; max: number } | null {
    const i = this.channels?.indexOf(id) ?? -1;
    if (i < 0 || !this.ring || !this.channels || !this.model) return null;
    const factor = this.channels.scale(i, this.unitMode, this.model.bodyMass).factor;
    return this.ring.range(i, factor, this.ring.lastTime - seconds);
  }

  /** The frame drawn in the view (the last applied), or null. */
  get drawn(): Frame | null {
    return this.applied;
  }

  /** Appends a frame to the history and keeps it as the one to draw next. */
  ingest(f: Frame): void {
    const ring = this.ring;
    const ch = this.channels;
    if (!ring || !ch) return;
    const t0 = performance.now();
    if (f.time < this.lastTime) {
      // The source restarted its clock.
      ring.clear();
      this.stepsUpTo = -Infinity;
    }
    this.lastTime = f.time;
    ch.sample(f, ring.row());
    ring.commit(f.time);
    if (f.time > this.stepsUpTo) {
      this.stepFeedback.push(f);
      this.stepsUpTo = f.time;
    }
    this.latest = f;
    this.lastIngestMs = performance.now() - t0;
    this.ingestTotal += this.lastIngestMs;
    this.ingestCount++;
    this.ingestMs = this.ingestTotal / this.ingestCount;
  }

  /** Empties the history (review: after a jump in time); the drawn pose and the per-step feedback stay. */
  resetHistory(): void {
    this.ring?.clear();
    this.lastTime = -Infinity;
  }

  /** The gauge on a variable, continuously, or on a per-step metric. */
  setGaugeMode(mode: "variable" | "step"): void {
    this.gaugeMode = mode;
    this.el.gaugeMode.value = mode;
    this.el.gaugeCard.dataset.mode = mode;
    this.gauge.el.style.display = mode === "step" ? "none" : "";
    this.stepGauge.view.el.style.display = mode === "step" ? "" : "none";
    this.bandState = "unknown";
    this.gauge.invalidate();
    this.stepGauge.view.invalidate();
  }

  /**
   * One display frame: the latest pose into the scene, render, plot and gauge. Returns the
   * frame applied to the scene in this tick (null if none was new).
   */
  tick(): Frame | null {
    let applied: Frame | null = null;
    // Paused, the view keeps its pose; without one (a new model after a re-initialization) it takes the next.
    const posed = (this.viewer.model?.skeleton.visibleBodies ?? 0) > 0;
    if ((!this.paused || !posed) && this.latest && this.latest !== this.applied) {
      const t0 = performance.now();
      this.viewer.applyFrame(this.latest);
      this.lastApplyMs = performance.now() - t0;
      this.applied = applied = this.latest;
    }
    this.viewer.render();
    const ring = this.ring;
    const ch = this.channels;
    if (!ring || !ch || !this.model) return applied;
    const t0 = performance.now();
    const mode = this.unitMode;
    const mass = this.model.bodyMass;
    if (this.plot && this.plotChannel >= 0) {
      const s = ch.scale(this.plotChannel, mode, mass);
      this.plot.update(ring, this.plotChannel, s.factor);
      setText(this.el.plotTitle, this.plotTitle(ch, s.unit, this.plot.lastValue, mode, mass));
    }
    if (this.gaugeMode === "step") {
      this.bandState = this.stepGauge.view.update(this.stepFeedback, this.latest?.time ?? NaN);
      this.tone.update(this.bandState);
    } else if (this.gaugeChannel >= 0) {
      // No band yet (the variable was chosen before any history): start from the first second.
      if (Number.isNaN(this.gaugeSince) && ring.length > 0) this.gaugeSince = ring.lastTime;
      if (!this.band && !this.bandTouched && ring.lastTime - this.gaugeSince >= 1) this.autoBand();
      const { factor, unit } = ch.scale(this.gaugeChannel, mode, mass);
      const value = ring.latest(this.gaugeChannel) * factor;
      const width = this.band ? this.band.hi - this.band.lo : 0;
      this.bandState = classify(value, this.band, this.bandState, 0.02 * width);
      const recent = ring.range(this.gaugeChannel, factor, ring.lastTime - PLOT_SECONDS);
      const scale = this.band ? gaugeScale(this.band, recent) : recent ?? { min: 0, max: 1 };
      this.gauge.update(value, this.band, scale, this.bandState, unit);
      this.tone.update(this.bandState);
    }
    if (applied) this.lastPlotMs = performance.now() - t0;
    return applied;
  }

  /** "Right knee flexion [deg, flexion +]: 23.40", with the value in the other unit for forces and moments; a foot's
   * ground reaction the EKF-D estimated says so. */
  private plotTitle(ch: ChannelSet, unit: string, v: number, mode: UnitMode, mass: number): string {
    const c = ch.channels[this.plotChannel];
    const tags = [unit, c.sign].filter((x) => x).join(", ");
    let text = `${c.label}${tags ? ` [${tags}]` : ""}: ${Number.isFinite(v) ? v.toFixed(2) : "no data"}`;
    const alt = alternateMode(c.quantity, mode);
    if (alt && Number.isFinite(v)) {
      const here = ch.scale(this.plotChannel, mode, mass);
      const there = ch.scale(this.plotChannel, alt, mass);
      if (there.unit !== here.unit && here.factor !== 0) text += ` (${formatValue((v / here.factor) * there.factor)} ${there.unit})`;
    }
    if (ch.isEstimated(this.plotChannel, this.latest)) text += " · estimated (no plate)";
    return text;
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
    const factor = ch.scale(this.gaugeChannel, this.unitMode, this.model.bodyMass).factor;
    const b = bandFromRange(ring.range(this.gaugeChannel, factor, ring.lastTime - 3));
    this.band = b;
    this.bandTouched = false;
    this.bandState = "unknown";
    const digits = b && Math.abs(b.hi - b.lo) < 1 ? 3 : 1;
    this.el.bandLo.value = b ? b.lo.toFixed(digits) : "";
    this.el.bandHi.value = b ? b.hi.toFixed(digits) : "";
  }
}
