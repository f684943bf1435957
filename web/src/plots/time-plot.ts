// A live time series with uPlot: the last few seconds of one channel from the sample ring,
// redrawn at display rate (not per message) from preallocated arrays.
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import type { SampleRing } from "../data/ring.js";

export class TimePlot {
  readonly plot: uPlot;
  private readonly xs: Float64Array;
  private readonly ys: Float64Array;
  private channel = -1;
  /** Points drawn in the last update (for tests and the e2e check). */
  points = 0;
  /** Increments whenever the plotted variable changes. */
  generation = 0;
  lastValue = NaN;

  constructor(
    container: HTMLElement,
    capacity: number,
    private readonly windowSeconds = 5,
  ) {
    this.xs = new Float64Array(capacity);
    this.ys = new Float64Array(capacity);
    const rect = container.getBoundingClientRect();
    const opts: uPlot.Options = {
      width: Math.max(200, Math.floor(rect.width)),
      height: Math.max(120, Math.floor(rect.height)),
      legend: { show: false },
      cursor: { show: false },
      scales: {
        x: { time: false, range: [-windowSeconds, 0] },
        y: { auto: true },
      },
      axes: [
        { stroke: "#aab4bf", grid: { stroke: "#2a3138" }, ticks: { stroke: "#2a3138" }, values: (_u, v) => v.map((s) => `${s.toFixed(0)} s`) },
        { stroke: "#aab4bf", grid: { stroke: "#2a3138" }, ticks: { stroke: "#2a3138" }, size: 56 },
      ],
      series: [{}, { label: "", stroke: "#4fc3f7", width: 2, points: { show: false } }],
    };
    this.plot = new uPlot(opts, [this.xs.subarray(0, 0), this.ys.subarray(0, 0)], container);
    new ResizeObserver(() => {
      const r = container.getBoundingClientRect();
      if (r.width > 0 && r.height > 0) this.plot.setSize({ width: Math.floor(r.width), height: Math.floor(r.height) });
    }).observe(container);
  }

  /** Redraws channel c of the ring, values × factor, the newest `windowSeconds`. */
  update(ring: SampleRing, c: number, factor: number): void {
    if (c !== this.channel) {
      this.channel = c;
      this.generation++;
    }
    const tEnd = ring.lastTime;
    const n = Number.isFinite(tEnd) ? ring.copySeries(c, this.xs, this.ys, factor, tEnd - this.windowSeconds, tEnd) : 0;
    this.points = n;
    this.lastValue = n > 0 ? this.ys[n - 1] : NaN;
    this.plot.setData([this.xs.subarray(0, n), this.ys.subarray(0, n)]);
  }
}
