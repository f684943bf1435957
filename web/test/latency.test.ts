import { describe, expect, it } from "vitest";
import { fromBinary } from "@bufbuild/protobuf";
import { encodePing } from "../src/app/connection.js";
import { ClockOffset, paintLatencyItem, percentile, SampleWindow } from "../src/app/latency-logic.js";
import { ClientMessageSchema } from "../src/gen/myolive/v1/live_pb.js";

/** A server whose steady clock reads page time + 5e6 ms (plus a large base), in ns. */
const serverNs = (pageMs: number) => BigInt(Math.round((pageMs + 5e6) * 1e6)) + 10n ** 15n;

describe("server clock offset from pongs", () => {
  it("uses the pong with the smallest round trip", () => {
    const c = new ClockOffset();
    expect(c.offsetMs).toBeNaN();
    expect(c.toPageMs(serverNs(0))).toBeNaN();
    // Answered 1 ms after sending, 9 ms before receipt: a 10-ms round trip, off by 4 ms.
    c.add(1000, 1010, serverNs(1001));
    // Answered in the middle of a 1-ms round trip: exact.
    c.add(2000, 2001, serverNs(2000.5));
    c.add(3000, 3020, serverNs(3019));
    expect(c.rttMs).toBe(1);
    // A frame that arrived at the server at page time 2500 ms.
    expect(c.toPageMs(serverNs(2500))).toBeCloseTo(2500, 3);
    expect(c.pongs).toBe(3);
  });

  it("forgets pongs older than its window and rejects impossible ones", () => {
    const c = new ClockOffset(10000);
    c.add(0, 1, serverNs(0.5)); // the best, but 20 s before the newest
    c.add(20000, 20008, serverNs(20006)); // rtt 8, answered 2 ms late of the middle
    expect(c.rttMs).toBe(8);
    expect(c.toPageMs(serverNs(20000))).toBeCloseTo(19998, 3); // off by the 2 ms of asymmetry
    c.add(30000, 29990, serverNs(30000)); // received before sent
    c.add(30000, 30001, 0n); // no server time
    expect(c.pongs).toBe(2);
    c.reset();
    expect(c.offsetMs).toBeNaN();
  });

  it("encodes a ping with the page's time", () => {
    const m = fromBinary(ClientMessageSchema, encodePing(1234.5));
    expect(m.kind.case).toBe("ping");
    if (m.kind.case === "ping") expect(m.kind.value.clientTimeMs).toBe(1234.5);
  });
});

describe("latency percentiles", () => {
  it("interpolates percentiles between ranks", () => {
    const s = Float64Array.from([1, 2, 3, 4]);
    expect(percentile(s, 4, 50)).toBe(2.5);
    expect(percentile(s, 4, 0)).toBe(1);
    expect(percentile(s, 4, 100)).toBe(4);
    expect(percentile(s, 0, 50)).toBeNaN();
  });

  it("summarises the recent span: median, p99, max", () => {
    const w = new SampleWindow(256);
    for (let i = 0; i < 100; i++) w.add(i * 10, i < 99 ? 5 + (i % 10) : 80); // 0.99 s of samples, one outlier
    w.add(-5000, 1000); // long ago
    const s = w.stats(1000, 2000);
    expect(s.n).toBe(100);
    expect(s.median).toBe(9.5);
    expect(s.max).toBe(80);
    expect(s.p99).toBeGreaterThan(14);
    expect(s.p99).toBeLessThanOrEqual(80);
    expect(w.stats(1000, 105).n).toBe(10); // t ≥ 895: 900 … 990
    w.add(2000, NaN); // ignored
    expect(w.length).toBe(101);
  });

  it("keeps only the newest samples when full", () => {
    const w = new SampleWindow(4);
    for (let i = 1; i <= 6; i++) w.add(i, i);
    const s = w.stats(6, 100);
    expect(s.n).toBe(4);
    expect(s.median).toBe(4.5);
  });

  it("turns amber above 30 ms at p99", () => {
    expect(paintLatencyItem({ n: 10, median: 8, p99: 14, max: 15 }, true)).toEqual({ value: "8 ms · p99 14", level: "ok" });
    expect(paintLatencyItem({ n: 10, median: 12, p99: 31, max: 40 }, true).level).toBe("warn");
    expect(paintLatencyItem({ n: 0, median: NaN, p99: NaN, max: NaN }, true).level).toBe("idle");
    expect(paintLatencyItem({ n: 10, median: 8, p99: 14, max: 15 }, false).value).toMatch(/syncing/);
  });
});
