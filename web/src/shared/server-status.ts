// GET /api/v1/status: once when the page starts (what kind of server: a review server, an
// archive), and every second on the live page (input drops, clients, recording, the archive's
// pushes); the review page polls it only when the server has an archive.
import { fromJson } from "@bufbuild/protobuf";
import { StatusSchema, type Status } from "../gen/myolive/v1/live_pb.js";

export interface ServerStatusView {
  status: Status | null;
  error: string;
  /** Input frames the pipeline dropped since the previous poll. */
  newDrops: number;
  newClientDrops: number;
}

/** What the page knows of its server when it starts. */
export interface ServerInfo {
  /** A review server (Status.review): no live stream, no live page. */
  review: boolean;
  /** The first GET /api/v1/status (null: it failed, e.g. an older server). */
  status: Status | null;
}

async function getStatus(url = "/api/v1/status"): Promise<Status> {
  const r = await fetch(url, { headers: { Accept: "application/json" }, cache: "no-store" });
  if (!r.ok) throw new Error(`status ${r.status}`);
  return fromJson(StatusSchema, await r.json(), { ignoreUnknownFields: true });
}

/** The server's status once (after the session: a server with login answers it only then). */
export async function loadServerInfo(): Promise<ServerInfo> {
  try {
    const status = await getStatus();
    return { review: status.review, status };
  } catch {
    return { review: false, status: null };
  }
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
      const s = await getStatus(this.url);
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
