// The live page's latency figures: pings over the WebSocket (a burst on connecting, then one a
// second), the server-clock offset from the pongs, per received frame the delay from its
// arrival at the server to its decoding in the page, and per painted frame the delay to its paint (the page's clock after the tick that applied and
// rendered it), to the next display frame (requestAnimationFrame's time: the compositor shows
// it about then), and its cost in the page (decode + history + scene + plot).
import type { Frame, Pong } from "../gen/myolive/v1/live_pb.js";
import { ClockOffset, paintLatencyItem, SampleWindow, type WindowStats } from "./latency-logic.js";
import type { StatusItem } from "../shared/status-logic.js";

/** The span the figures summarise (ms). */
export const LATENCY_SPAN_MS = 5000;
const PING_EVERY_MS = 1000;
const BURST = 5;

export interface LatencySummary {
  /** Arrival at the server → decoded in the page (ms), every frame. */
  receive: WindowStats;
  /** Arrival at the server → rendered in the page (ms). */
  paint: WindowStats;
  /** Arrival at the server → the next requestAnimationFrame (ms): an upper bound of its display. */
  nextFrame: WindowStats;
  /** Decode + history + scene + plot per painted frame (ms). */
  cost: WindowStats;
  offsetMs: number;
  rttMs: number;
  pongs: number;
}

export class LatencyMonitor {
  readonly clock = new ClockOffset();
  readonly receive = new SampleWindow();
  readonly paint = new SampleWindow();
  readonly nextFrame = new SampleWindow();
  readonly cost = new SampleWindow();
  private pendingArrival = NaN;
  private timer: ReturnType<typeof setInterval> | null = null;

  constructor(private readonly sendPing: (clientTimeMs: number) => boolean) {}

  /** After (re)connecting: a new clock estimate, a few quick pings, then one a second. */
  connected(): void {
    this.clock.reset();
    this.receive.clear();
    this.paint.clear();
    this.nextFrame.clear();
    for (let k = 0; k < BURST; k++) setTimeout(() => this.sendPing(performance.now()), 50 + 100 * k);
    if (!this.timer) this.timer = setInterval(() => this.sendPing(performance.now()), PING_EVERY_MS);
  }

  pong(p: Pong, receivedAt: number): void {
    this.clock.add(p.clientTimeMs, receivedAt, p.serverSteadyNs);
  }

  /** A frame was received (the page's clock when its message arrived). */
  received(f: Frame, at: number): void {
    const arrival = this.clock.toPageMs(f.arrivalSteadyNs);
    if (Number.isFinite(arrival)) this.receive.add(at, at - arrival);
  }

  /**
   * A frame was applied and rendered; `paintedAt` is the page's clock after render(), `costMs`
   * what the frame cost in the page. Call `displayFrame` at the next requestAnimationFrame.
   */
  painted(f: Frame, paintedAt: number, costMs: number): void {
    this.cost.add(paintedAt, costMs);
    const arrival = this.clock.toPageMs(f.arrivalSteadyNs);
    if (!Number.isFinite(arrival)) return;
    this.paint.add(paintedAt, paintedAt - arrival);
    this.pendingArrival = arrival;
  }

  /** The requestAnimationFrame time after a painted frame. */
  displayFrame(rafTime: number): void {
    if (Number.isFinite(this.pendingArrival)) this.nextFrame.add(rafTime, rafTime - this.pendingArrival);
    this.pendingArrival = NaN;
  }

  summary(now: number): LatencySummary {
    return {
      receive: this.receive.stats(now, LATENCY_SPAN_MS),
      paint: this.paint.stats(now, LATENCY_SPAN_MS),
      nextFrame: this.nextFrame.stats(now, LATENCY_SPAN_MS),
      cost: this.cost.stats(now, LATENCY_SPAN_MS),
      offsetMs: this.clock.offsetMs,
      rttMs: this.clock.rttMs,
      pongs: this.clock.pongs,
    };
  }

  /** The status tile: median and p99 of arrival → paint, amber above 30 ms. */
  statusItem(now: number): StatusItem {
    const s = this.paint.stats(now, LATENCY_SPAN_MS);
    const { value, level } = paintLatencyItem(s, this.clock.pongs > 0);
    return { key: "paint", label: "Arrival → paint", value, level };
  }
}
