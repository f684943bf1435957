// What kind of server the page talks to, in words and as a decision; pure (no DOM), unit-tested.
// A review server (Status.review: `serve --review`, no capture source, the archive's trials)
// has no live page: `/` goes to the review. A lab server with an archive (Status.archive) says
// how its pushes stand, in the clinician's words.
import type { ArchiveStatus } from "../gen/myolive/v1/live_pb.js";
import type { Level } from "./status-logic.js";

export type PageName = "live" | "review";

export interface Route {
  page: PageName;
  /** The address to show instead of the one asked for (history.replaceState), if any. */
  replaceWith?: string;
}

/**
 * The page for a path: `/review…` is the review; anything else is the live page, except on a
 * review server, where it is the review at `/review` (the query kept: `?trial=`, `?role=`).
 */
export function routeFor(pathname: string, search: string, review: boolean): Route {
  if (pathname === "/review" || pathname.startsWith("/review/")) return { page: "review" };
  if (!review) return { page: "live" };
  return { page: "review", replaceWith: `/review${search}` };
}

export interface ArchiveSummary {
  /** The badge's text ("Archive: all pushed"). */
  text: string;
  level: Level;
  /** On hover: the archive's address, the pushes since the server started, the last error. */
  detail: string;
}

const trials = (n: number) => `${n} trial${n === 1 ? "" : "s"}`;

/**
 * The archive's state in words, null without an archive (nothing is shown then):
 * unreachable (amber, with the server's error), connecting, pushing trial N, N trials pending,
 * all pushed (green). A reconnected archive keeps the last error until a push succeeds: with
 * trials still pending it is shown (amber); with none it is over.
 */
export function archiveSummary(a: ArchiveStatus | null | undefined): ArchiveSummary | null {
  if (!a) return null;
  const error = a.lastError.replace(/\s+/g, " ").trim(); // libpq's are multi-line
  const pending = Number(a.pending);
  const pushing = Number(a.pushingTrial);
  const detail = [a.archive || "archive", `${trials(Number(a.pushed))} pushed since the server started`,
    `${trials(pending)} pending`, error ? `last error: ${error}` : ""].filter(Boolean).join(" · ");
  if (!a.connected && error) return { text: `Archive unreachable: ${error}`, level: "warn", detail };
  if (!a.connected) return { text: "Archive: connecting…", level: "idle", detail };
  if (pushing > 0) {
    const more = pending - 1; // the pending count includes the trial being pushed
    return { text: `Archive: pushing trial ${pushing}${more > 0 ? ` (${more} more pending)` : ""}`, level: "ok", detail };
  }
  if (pending > 0) {
    return error
      ? { text: `Archive: ${trials(pending)} pending, last push failed: ${error}`, level: "warn", detail }
      : { text: `Archive: ${trials(pending)} pending`, level: "idle", detail };
  }
  return { text: "Archive: all pushed", level: "ok", detail };
}

/** The header's words for a review server. */
export const REVIEW_SERVER_TEXT = "Review server — archive";
