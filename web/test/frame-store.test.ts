import { describe, expect, it } from "vitest";
import type { Frame } from "../src/gen/myolive/v1/live_pb.js";
import { FrameStore, lastAtOrBefore } from "../src/review/frame-store.js";
import { frame } from "./fixtures.js";

/** A recorded trial at 100 Hz from 7.74 s to 10.74 s (301 frames), served inclusively. */
function server(start = 7.74, n = 301, rate = 100) {
  const all: Frame[] = [];
  for (let i = 0; i < n; i++) all.push(frame({ number: BigInt(774 + i), time: Math.round((start + i / rate) * 1e6) / 1e6 }));
  const calls: { from: number; to: number; limit: number }[] = [];
  const pending: (() => void)[] = [];
  let hold = false;
  const fetcher = (from: number, to: number, limit: number) => {
    calls.push({ from, to, limit });
    const frames = all.filter((f) => f.time >= from && f.time <= to).slice(0, limit);
    const answer = { frames, bytes: 6000 * frames.length };
    if (!hold) return Promise.resolve(answer);
    return new Promise<typeof answer>((r) => pending.push(() => r(answer)));
  };
  return { all, calls, fetcher, pending, setHold: (v: boolean) => (hold = v) };
}

const settle = () => new Promise((r) => setTimeout(r, 0));

describe("FrameStore", () => {
  it("splits the trial into chunks of a few seconds", () => {
    const s = server();
    const st = new FrameStore(7.74, 10.74, 100, s.fetcher, 2);
    expect(st.chunkCount).toBe(2);
    expect(st.chunkOf(7.74)).toBe(0);
    expect(st.chunkOf(9.73)).toBe(0);
    expect(st.chunkOf(9.75)).toBe(1);
    expect(st.chunkOf(10.74)).toBe(1);
    expect(st.chunkOf(99)).toBe(1);
    expect(st.chunkOf(-5)).toBe(0);
    expect(new FrameStore(0, 4, 100, s.fetcher, 2).chunkCount).toBe(2); // an exact multiple: no empty third chunk
    expect(new FrameStore(5, 5, 100, s.fetcher, 2).chunkCount).toBe(1);
  });

  it("fetches the chunk under the playhead and the next, once each, and keeps every frame exactly once", async () => {
    const s = server();
    const st = new FrameStore(7.74, 10.74, 100, s.fetcher, 2);
    let changes = 0;
    st.onChange = () => changes++;
    expect(st.frameAt(8)).toBeNull();
    st.ensure(7.74);
    st.ensure(7.8); // already requested: no second request
    expect(s.calls.length).toBe(2);
    await settle();
    expect(changes).toBe(2);
    expect(st.loadedChunks).toBe(2);
    // requests reach half a frame past both edges, with a limit above the chunk's frames
    expect(s.calls[0].from).toBeCloseTo(7.735, 9);
    expect(s.calls[0].to).toBeCloseTo(9.745, 9);
    expect(s.calls[0].limit).toBeGreaterThan(201);
    const all = st.framesBetween(-Infinity, 11);
    expect(all.length).toBe(301);
    expect(new Set(all.map((f) => f.number)).size).toBe(301);
    expect(all.map((f) => f.time)).toEqual([...all.map((f) => f.time)].sort((a, b) => a - b));
    expect(st.stats.frames).toBe(301);
    expect(st.stats.requests).toBe(2);
  });

  it("answers the frame at or before a time, across chunk edges", async () => {
    const s = server();
    const st = new FrameStore(7.74, 10.74, 100, s.fetcher, 2);
    st.ensure(7.74);
    await settle();
    expect(st.frameAt(7.74)?.number).toBe(774n);
    expect(st.frameAt(8.005)?.number).toBe(800n);
    expect(st.frameAt(9.74)?.number).toBe(974n); // the first frame of chunk 1
    expect(st.frameAt(9.7399)?.number).toBe(973n);
    expect(st.frameAt(10.74)?.number).toBe(1074n); // the last frame of the trial
    expect(st.frameAt(7.0)?.number).toBe(774n); // before the first: the first
    const between = st.framesBetween(9.7, 9.8);
    expect(between.map((f) => Number(f.number))).toEqual([971, 972, 973, 974, 975, 976, 977, 978, 979, 980]);
    expect(st.framesBetween(9, 9)).toEqual([]);
  });

  it("tells how far playback can go without a gap", async () => {
    const s = server(0, 1001); // 10 s: 5 chunks
    const st = new FrameStore(0, 10, 100, s.fetcher, 2);
    expect(st.loadedUntil(3)).toBe(3); // nothing there: stay
    st.ensure(0); // chunks 0 and 1
    await settle();
    expect(st.loadedUntil(0.5)).toBe(4);
    expect(st.isLoaded(4.5)).toBe(false);
    st.ensure(8, 0); // only chunk 4 (ahead 0)
    await settle();
    expect(st.loadedUntil(1)).toBe(4); // the gap at chunks 2 and 3 stops it
    expect(st.loadedUntil(8.5)).toBe(10); // the last chunk reaches the end
  });

  it("keeps playback waiting while a chunk is in flight and does not ask twice", async () => {
    const s = server();
    s.setHold(true);
    const st = new FrameStore(7.74, 10.74, 100, s.fetcher, 2);
    st.ensure(7.74, 0);
    st.ensure(7.74, 0);
    expect(s.calls.length).toBe(1);
    expect(st.isLoaded(7.74)).toBe(false);
    expect(st.loadedUntil(7.74)).toBe(7.74);
    s.pending.shift()!();
    await settle();
    expect(st.isLoaded(7.74)).toBe(true);
    expect(st.loadedUntil(7.74)).toBeCloseTo(9.74, 9);
  });

  it("retries a failed chunk and reports the error", async () => {
    let fail = true;
    const s = server();
    const st = new FrameStore(7.74, 10.74, 100, (a, b, l) => (fail ? Promise.reject(new Error("HTTP 500")) : s.fetcher(a, b, l)), 2);
    st.ensure(7.74, 0);
    await settle();
    expect(st.isLoaded(7.74)).toBe(false);
    expect(st.lastError).toBe("HTTP 500");
    expect(st.stats.errors).toBe(1);
    fail = false;
    st.ensure(7.74, 0);
    await settle();
    expect(st.isLoaded(7.74)).toBe(true);
  });

  it("drops the chunks farthest from the playhead beyond its limit", async () => {
    const s = server(0, 2001); // 20 s at 2 s chunks: 10 chunks
    const st = new FrameStore(0, 20, 100, s.fetcher, 2, 3);
    for (let t = 0; t < 20; t += 2) {
      st.ensure(t, 0);
      await settle();
    }
    expect(st.loadedChunks).toBeLessThanOrEqual(3);
    expect(st.isLoaded(19)).toBe(true); // the newest (at the playhead) stays
    expect(st.isLoaded(1)).toBe(false);
    st.ensure(1, 0); // needed again: fetched again
    await settle();
    expect(st.isLoaded(1)).toBe(true);
  });

  it("binary-searches the last frame at or before a time", () => {
    const fr = [0, 0.01, 0.02, 0.03].map((time) => frame({ time }));
    expect(lastAtOrBefore(fr, -1)).toBe(-1);
    expect(lastAtOrBefore(fr, 0)).toBe(0);
    expect(lastAtOrBefore(fr, 0.015)).toBe(1);
    expect(lastAtOrBefore(fr, 5)).toBe(3);
    expect(lastAtOrBefore([], 1)).toBe(-1);
  });
});
