// The gait-cycle plot with uPlot: x = % of the gait cycle (0–100); the reference band (shaded
// mean ± SD, its mean dashed), the last cycles' mean ± SD (shaded, in the side's colour) and
// the current cycle as it happens. Values come already scaled to the display unit; NaN is a gap.
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import { CYCLE_POINTS, PERCENT } from "../data/gait-cycles.js";

/** Per side (0 right, 1 left): gait labs' green right, red left. */
export const SIDE_COLOURS = ["#5fd38d", "#ff6b6b"] as const;
const SIDE_FILLS = ["rgba(95, 211, 141, 0.22)", "rgba(255, 107, 107, 0.22)"] as const;
export const BAND_FILL = "rgba(170, 180, 191, 0.3)";
export const CURRENT_COLOUR = "#ffd54f";

export interface CycleCurves {
  band: { mean: ArrayLike<number>; sd: ArrayLike<number> } | null;
  recent: { mean: ArrayLike<number>; sd: ArrayLike<number> } | null;
  current: ArrayLike<number> | null;
  /** Display factor applied to every value (mean and SD alike; SD by its magnitude). */
  factor: number;
}

type Column = (number | null)[];

export class CyclePlot {
  readonly plot: uPlot;
  side = 0;
  /** Finite points drawn in the last update, per curve (for the e2e check). */
  points = { band: 0, mean: 0, current: 0 };
  draws = 0;
  private readonly cols: Column[];

  constructor(container: HTMLElement) {
    const rect = container.getBoundingClientRect();
    this.cols = Array.from({ length: 7 }, () => new Array<number | null>(CYCLE_POINTS).fill(null));
    const side = () => this.side;
    const line = (label: string, stroke: uPlot.Series.Stroke, width: number, dash?: number[]): uPlot.Series =>
      ({ label, stroke, width, points: { show: false }, ...(dash ? { dash } : {}) });
    const opts: uPlot.Options = {
      width: Math.max(200, Math.floor(rect.width)),
      height: Math.max(140, Math.floor(rect.height)),
      legend: { show: false },
      cursor: { show: false },
      scales: { x: { time: false, range: [0, 100] }, y: { auto: true } },
      axes: [
        { stroke: "#aab4bf", grid: { stroke: "#2a3138" }, ticks: { stroke: "#2a3138" }, splits: () => [0, 20, 40, 60, 80, 100], values: (_u, v) => v.map((p) => `${p} %`) },
        { stroke: "#aab4bf", grid: { stroke: "#2a3138" }, ticks: { stroke: "#2a3138" }, size: 56 },
      ],
      series: [
        {},
        line("band −SD", "rgba(170, 180, 191, 0.45)", 1),
        line("band +SD", "rgba(170, 180, 191, 0.45)", 1),
        line("band mean", "rgba(205, 212, 220, 0.85)", 1.5, [5, 4]),
        line("−SD", () => SIDE_FILLS[side()], 1),
        line("+SD", () => SIDE_FILLS[side()], 1),
        line("mean", () => SIDE_COLOURS[side()], 2.5),
        line("current", CURRENT_COLOUR, 1.5),
      ],
      bands: [
        { series: [2, 1], fill: BAND_FILL },
        { series: [5, 4], fill: () => SIDE_FILLS[side()] },
      ],
    };
    this.plot = new uPlot(opts, [PERCENT as number[], ...this.cols] as uPlot.AlignedData, container);
    new ResizeObserver(() => {
      const r = container.getBoundingClientRect();
      if (r.width > 0 && r.height > 0) this.plot.setSize({ width: Math.floor(r.width), height: Math.floor(r.height) });
    }).observe(container);
  }

  update(c: CycleCurves): void {
    const f = c.factor;
    const af = Math.abs(f);
    const put = (col: Column, src: ArrayLike<number> | null | undefined, g: (k: number) => number): number => {
      let n = 0;
      for (let k = 0; k < CYCLE_POINTS; k++) {
        const v = src ? g(k) : NaN;
        col[k] = Number.isFinite(v) ? v : null;
        if (col[k] !== null) n++;
      }
      return n;
    };
    const [bandLo, bandHi, bandMean, lo, hi, mean, cur] = this.cols;
    const b = c.band;
    put(bandLo, b?.mean, (k) => b!.mean[k] * f - b!.sd[k] * af);
    put(bandHi, b?.mean, (k) => b!.mean[k] * f + b!.sd[k] * af);
    const nBand = put(bandMean, b?.mean, (k) => b!.mean[k] * f);
    const r = c.recent;
    put(lo, r?.mean, (k) => r!.mean[k] * f - r!.sd[k] * af);
    put(hi, r?.mean, (k) => r!.mean[k] * f + r!.sd[k] * af);
    const nMean = put(mean, r?.mean, (k) => r!.mean[k] * f);
    const nCur = put(cur, c.current, (k) => c.current![k] * f);
    this.points = { band: nBand, mean: nMean, current: nCur };
    // In a batch: drawn now (not in a microtask), so that the caller's timing includes the paint.
    this.plot.batch(() => this.plot.setData([PERCENT as number[], bandLo, bandHi, bandMean, lo, hi, mean, cur] as uPlot.AlignedData));
    this.draws++;
  }
}
