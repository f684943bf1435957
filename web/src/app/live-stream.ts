// The live page's stream: the WebSocket (connection.ts) feeding the workbench, with what the
// status needs to know about it (the Hello, when it opened, the last frame, reboots, the
// server's events) and the latency monitor fed by its pings and frames.
import { PipelineState, type Event, type Frame, type Hello } from "../gen/myolive/v1/live_pb.js";
import type { ConnectionState } from "../shared/status-logic.js";
import type { Workbench } from "../workbench/workbench.js";
import { LiveConnection, liveUrl, type CommandInit } from "./connection.js";
import { LatencyMonitor } from "./latency-monitor.js";

/** The server's events kept (newest last). */
const EVENTS_KEPT = 50;

export interface StreamListener {
  event(e: Event): void;
  state(s: ConnectionState, detail: string): void;
  /** After the workbench took the Hello (its model and clinical variables). */
  hello?(h: Hello): void;
  /** After the workbench took a frame. */
  frame?(f: Frame): void;
}

export class LiveStream {
  readonly conn: LiveConnection;
  readonly latency: LatencyMonitor;
  hello: Hello | null = null;
  connState: ConnectionState = "connecting";
  connectedAt = 0;
  lastFrameAt = 0;
  rebootAt = -Infinity;
  /** Number of the newest frame that was not TRACKING. */
  lastNotTracking = -1;
  readonly events: { kind: string; message: string; at: number }[] = [];
  /** Decode + history append of the newest frame (ms): its share of the per-frame cost. */
  latestReceiveMs = 0;
  private lastReboots = -1;

  constructor(private readonly bench: Workbench, private readonly on: StreamListener) {
    this.latency = new LatencyMonitor((t) => this.conn.ping(t));
    this.conn = new LiveConnection(liveUrl(), {
      hello: (hm) => this.onHello(hm),
      frame: (f, at, decodeMs) => this.onFrame(f, at, decodeMs),
      pong: (p, at) => this.latency.pong(p, at),
      event: (e) => {
        this.events.push({ kind: e.kind, message: e.message, at: performance.now() });
        if (this.events.length > EVENTS_KEPT) this.events.shift();
        on.event(e);
      },
      state: (s, detail) => {
        this.connState = s;
        if (s === "open") {
          this.connectedAt = performance.now();
          this.latency.connected();
        }
        on.state(s, detail);
      },
    });
  }

  start(): void {
    this.conn.start();
  }

  /** Sends a command; false when not connected. */
  send(c: CommandInit): boolean {
    return this.conn.send(c);
  }

  /** After the workbench's tick: the frame it painted (if any) for the latency figures. */
  painted(applied: Frame | null): void {
    if (applied) this.latency.painted(applied, performance.now(), this.latestReceiveMs + this.bench.lastApplyMs + this.bench.lastPlotMs);
  }

  private onHello(hm: Hello): void {
    this.hello = hm;
    if (hm.model) this.bench.setModel(hm.model, hm.cameraRate, hm.clinical);
    this.lastReboots = -1;
    this.on.hello?.(hm);
  }

  private onFrame(f: Frame, at: number, decodeMs: number): void {
    this.lastFrameAt = at;
    const reboots = f.quality?.reboots ?? 0;
    if (this.lastReboots >= 0 && reboots > this.lastReboots) this.rebootAt = at;
    this.lastReboots = reboots;
    if (f.state !== PipelineState.TRACKING) this.lastNotTracking = Number(f.number);
    this.bench.ingest(f);
    this.on.frame?.(f);
    this.latestReceiveMs = decodeMs + this.bench.lastIngestMs;
    this.latency.received(f, at);
  }
}
