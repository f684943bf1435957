// The live WebSocket: binary myolive.v1.ServerMessage in, ClientMessage out. Reconnects with
// backoff. Decodes every message on arrival (counted and timed); what to do with it is the
// page's business.
import { create, fromBinary, toBinary, type MessageInitShape } from "@bufbuild/protobuf";
import {
  ClientMessageSchema,
  ServerMessageSchema,
  type CommandSchema,
  type Event,
  type Frame,
  type Hello,
  type Pong,
  type Status,
} from "../gen/myolive/v1/live_pb.js";
import type { ConnectionState } from "../shared/status-logic.js";

export type CommandInit = MessageInitShape<typeof CommandSchema>["kind"];

export interface LiveHandlers {
  hello(h: Hello): void;
  /** decodeMs: the time fromBinary took for this frame's message. */
  frame(f: Frame, receivedAt: number, decodeMs: number): void;
  pong?(p: Pong, receivedAt: number): void;
  status?(s: Status): void;
  event?(e: Event): void;
  state?(s: ConnectionState, detail: string): void;
}

export interface ConnectionStats {
  messages: number;
  frames: number;
  bytes: number;
  /** Frames per second over the last full second. */
  frameRate: number;
  /** Mean fromBinary time per message, ms (since the last reset). */
  decodeMs: number;
  decodeErrors: number;
  reconnects: number;
}

export function liveUrl(loc: Location = window.location): string {
  const proto = loc.protocol === "https:" ? "wss:" : "ws:";
  return `${proto}//${loc.host}/ws/live`;
}

/** Decodes one binary ServerMessage (throws on malformed bytes). */
export function decodeServerMessage(bytes: Uint8Array) {
  return fromBinary(ServerMessageSchema, bytes);
}

/** The bytes of ClientMessage{command}. */
export function encodeCommand(command: CommandInit): Uint8Array {
  return toBinary(ClientMessageSchema, create(ClientMessageSchema, { kind: { case: "command", value: { kind: command } } }));
}

/** The bytes of ClientMessage{ping}: the server answers at once with a Pong echoing the time. */
export function encodePing(clientTimeMs: number): Uint8Array {
  return toBinary(ClientMessageSchema, create(ClientMessageSchema, { kind: { case: "ping", value: { clientTimeMs } } }));
}

export class LiveConnection {
  readonly stats: ConnectionStats = { messages: 0, frames: 0, bytes: 0, frameRate: 0, decodeMs: 0, decodeErrors: 0, reconnects: 0 };
  state: ConnectionState = "closed";
  /** The newest frame message as received (kept for the in-page decode benchmark). */
  lastFrameBytes: Uint8Array | null = null;
  private ws: WebSocket | null = null;
  private stopped = false;
  private backoffMs = 500;
  private decodeTotal = 0;
  private decodeCount = 0;
  private rateWindowStart = 0;
  private rateWindowFrames = 0;
  private rateSettled = false;
  private retry: ReturnType<typeof setTimeout> | null = null;

  constructor(private readonly url: string, private readonly on: LiveHandlers) {}

  start(): void {
    this.stopped = false;
    this.open();
  }

  stop(): void {
    this.stopped = true;
    if (this.retry) clearTimeout(this.retry);
    this.ws?.close();
  }

  /** Sends a command; false when not connected. */
  send(command: CommandInit): boolean {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(encodeCommand(command));
    return true;
  }

  /** Sends a ping stamped with the page's clock; false when not connected. */
  ping(clientTimeMs = performance.now()): boolean {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(encodePing(clientTimeMs));
    return true;
  }

  resetStats(): void {
    this.decodeTotal = this.decodeCount = 0;
  }

  private setState(s: ConnectionState, detail = ""): void {
    this.state = s;
    this.on.state?.(s, detail);
  }

  private open(): void {
    this.setState("connecting", this.url);
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    ws.onopen = () => {
      this.backoffMs = 500;
      this.rateWindowStart = performance.now();
      this.rateWindowFrames = 0;
      this.rateSettled = false;
      this.setState("open");
    };
    ws.onmessage = (ev: MessageEvent) => this.receive(ev.data);
    ws.onclose = (ev: CloseEvent) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.stats.frameRate = 0;
      this.setState("closed", ev.reason || `code ${ev.code}`);
      if (this.stopped) return;
      this.stats.reconnects++;
      this.retry = setTimeout(() => this.open(), this.backoffMs);
      this.backoffMs = Math.min(this.backoffMs * 2, 5000);
    };
  }

  private receive(data: unknown): void {
    if (!(data instanceof ArrayBuffer)) return; // the server sends binary only
    const now = performance.now();
    const bytes = new Uint8Array(data);
    let msg;
    try {
      msg = decodeServerMessage(bytes);
    } catch {
      this.stats.decodeErrors++;
      return;
    }
    const decodeMs = performance.now() - now;
    this.decodeTotal += decodeMs;
    this.decodeCount++;
    this.stats.decodeMs = this.decodeTotal / this.decodeCount;
    this.stats.messages++;
    this.stats.bytes += data.byteLength;
    switch (msg.kind.case) {
      case "hello":
        this.on.hello(msg.kind.value);
        break;
      case "frame":
        this.stats.frames++;
        this.lastFrameBytes = bytes;
        this.rateWindowFrames++;
        if (now - this.rateWindowStart >= 1000) {
          this.stats.frameRate = (this.rateWindowFrames * 1000) / (now - this.rateWindowStart);
          this.rateWindowStart = now;
          this.rateWindowFrames = 0;
          this.rateSettled = true;
        } else if (!this.rateSettled && now - this.rateWindowStart >= 250) {
          // The first second after connecting: a provisional rate rather than 0.
          this.stats.frameRate = (this.rateWindowFrames * 1000) / (now - this.rateWindowStart);
        }
        this.on.frame(msg.kind.value, now, decodeMs);
        break;
      case "pong":
        this.on.pong?.(msg.kind.value, now);
        break;
      case "status":
        this.on.status?.(msg.kind.value);
        break;
      case "event":
        this.on.event?.(msg.kind.value);
        break;
    }
  }
}
