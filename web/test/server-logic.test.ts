// The server's kind in the page: a review server's routing (no live page) and a lab server's
// archive in words.
import { create } from "@bufbuild/protobuf";
import { describe, expect, it } from "vitest";
import { ArchiveStatusSchema } from "../src/gen/myolive/v1/live_pb.js";
import { archiveSummary, routeFor } from "../src/shared/server-logic.js";

const archive = (over: Parameters<typeof create<typeof ArchiveStatusSchema>>[1] = {}) =>
  create(ArchiveStatusSchema, { archive: "host=archive dbname=myolive password=***", connected: true, ...over });

describe("routing by the server's kind", () => {
  it("a lab server: / is the live page, /review the review", () => {
    expect(routeFor("/", "", false)).toEqual({ page: "live" });
    expect(routeFor("/", "?role=reviewer", false)).toEqual({ page: "live" });
    expect(routeFor("/review", "?trial=3", false)).toEqual({ page: "review" });
    expect(routeFor("/review/", "", false)).toEqual({ page: "review" });
  });

  it("a review server: / goes to /review (the query kept), /review stays", () => {
    expect(routeFor("/", "", true)).toEqual({ page: "review", replaceWith: "/review" });
    expect(routeFor("/", "?trial=12", true)).toEqual({ page: "review", replaceWith: "/review?trial=12" });
    expect(routeFor("/live", "", true)).toEqual({ page: "review", replaceWith: "/review" });
    expect(routeFor("/review", "?trial=12", true)).toEqual({ page: "review" });
  });

  it("a path that only begins like /review is not the review", () => {
    expect(routeFor("/reviewer", "", false)).toEqual({ page: "live" });
    expect(routeFor("/reviewer", "", true)).toEqual({ page: "review", replaceWith: "/review" });
  });
});

describe("the archive in words", () => {
  it("shows nothing without an archive", () => {
    expect(archiveSummary(undefined)).toBeNull();
    expect(archiveSummary(null)).toBeNull();
  });

  it("all pushed (green)", () => {
    const a = archiveSummary(archive({ pushed: 4n }));
    expect(a).toMatchObject({ text: "Archive: all pushed", level: "ok" });
    expect(a?.detail).toBe("host=archive dbname=myolive password=*** · 4 trials pushed since the server started · 0 trials pending");
  });

  it("trials pending, one and many", () => {
    expect(archiveSummary(archive({ pending: 3n }))).toMatchObject({ text: "Archive: 3 trials pending", level: "idle" });
    expect(archiveSummary(archive({ pending: 1n }))).toMatchObject({ text: "Archive: 1 trial pending", level: "idle" });
  });

  it("pushing a trial, and how many more wait (the pending count includes it)", () => {
    expect(archiveSummary(archive({ pending: 1n, pushingTrial: 12n }))).toMatchObject({ text: "Archive: pushing trial 12", level: "ok" });
    expect(archiveSummary(archive({ pending: 3n, pushingTrial: 12n }))).toMatchObject({ text: "Archive: pushing trial 12 (2 more pending)", level: "ok" });
  });

  it("unreachable (amber) with the server's error", () => {
    const a = archiveSummary(archive({ connected: false, pending: 2n, lastError: "connection refused" }));
    expect(a).toMatchObject({ text: "Archive unreachable: connection refused", level: "warn" });
    expect(a?.detail).toMatch(/2 trials pending · last error: connection refused$/);
  });

  it("a multi-line error on one line", () => {
    const a = archiveSummary(archive({ connected: false, lastError: "connection refused\n\tIs the server running?" }));
    expect(a?.text).toBe("Archive unreachable: connection refused Is the server running?");
  });

  it("connecting before the first connection (no error yet)", () => {
    expect(archiveSummary(archive({ connected: false }))).toMatchObject({ text: "Archive: connecting…", level: "idle" });
  });

  it("reconnected: the last error still counts while trials are pending, not once all are pushed", () => {
    expect(archiveSummary(archive({ pending: 2n, lastError: "server closed the connection" })))
      .toMatchObject({ text: "Archive: 2 trials pending, last push failed: server closed the connection", level: "warn" });
    expect(archiveSummary(archive({ pending: 0n, lastError: "server closed the connection" })))
      .toMatchObject({ text: "Archive: all pushed", level: "ok" });
  });
});
