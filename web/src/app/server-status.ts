// GET /api/v1/status every second: server-level figures (input drops, clients, recording).
import { fromJson } from "@bufbuild/protobuf";
import { StatusSchema, type Status } from "../gen/myolive/v1/live_pb.js";

export interface ServerStatusView {
  status: Status | null;
  error: string;
  /** Input frames the pipeline dropped since the previous poll. */
  newDrops: number;
  newClientDrops: number;
}

export class ServerStatusPoller {
  readonly view: ServerStatusView = { status: null, error: "", newDrops: 0, newClientDrops: 0 };
  private timer: ReturnType<typeof setInterval> | null = null;
  private inFlight = false;

  constructor(private readonly onUpdate: (v: ServerStatusView) => void, private readonly url = "/api/v1/status") {}

  start(periodMs = 1000): void {
    void this.poll();
    this.timer = setInterval(() => void this.poll(), periodMs);
  }

  stop(): void {
    if (this.timer) clearInterval(this.timer);
  }

  private async poll(): Promise<void> {
    if (this.inFlight) return;
    this.inFlight = true;
    try {
      const r = await fetch(this.url, { headers: { Accept: "application/json" }, cache: "no-store" });
      if (!r.ok) throw new Error(`status ${r.status}`);
      const s = fromJson(StatusSchema, await r.json(), { ignoreUnknownFields: true });
      const prev = this.view.status;
      this.view.newDrops = prev ? Number(s.framesDropped - prev.framesDropped) : 0;
      this.view.newClientDrops = prev ? Number(s.clientFramesDropped - prev.clientFramesDropped) : 0;
      this.view.status = s;
      this.view.error = "";
    } catch (e) {
      this.view.error = e instanceof Error ? e.message : String(e);
    } finally {
      this.inFlight = false;
      this.onUpdate(this.view);
    }
  }
}
