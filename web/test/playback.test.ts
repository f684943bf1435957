import { describe, expect, it } from "vitest";
import { formatTime, MAX_STEP_S, PlaybackClock } from "../src/review/playback.js";

describe("PlaybackClock", () => {
  it("starts paused at the trial's start and advances with wall time × speed while playing", () => {
    const c = new PlaybackClock(7.74, 10.74);
    expect(c.time).toBe(7.74);
    expect(c.advance(1000)).toBe(7.74); // paused: no motion
    c.play(1000);
    expect(c.advance(1100)).toBeCloseTo(7.84, 9);
    c.setSpeed(2);
    expect(c.advance(1200)).toBeCloseTo(8.04, 9);
    c.setSpeed(0.25);
    expect(c.advance(1400)).toBeCloseTo(8.09, 9);
    c.pause();
    expect(c.advance(5000)).toBeCloseTo(8.09, 9);
    c.play(6000); // resuming does not count the paused time
    expect(c.advance(6040)).toBeCloseTo(8.1, 9);
  });

  it("clamps speed to 0.25×…4× and ignores nonsense", () => {
    const c = new PlaybackClock(0, 1);
    c.setSpeed(10);
    expect(c.speed).toBe(4);
    c.setSpeed(0.01);
    expect(c.speed).toBe(0.25);
    c.setSpeed(NaN);
    expect(c.speed).toBe(1);
  });

  it("stops at the end and plays from the start again", () => {
    const c = new PlaybackClock(0, 1);
    c.play(0);
    for (let t = 16; t <= 2000; t += 16) c.advance(t);
    expect(c.time).toBe(1);
    expect(c.playing).toBe(false);
    expect(c.fraction).toBe(1);
    c.play(3000);
    expect(c.time).toBe(0);
    expect(c.playing).toBe(true);
  });

  it("never jumps more than a capped step (a hidden tab) and never runs backwards", () => {
    const c = new PlaybackClock(0, 100);
    c.play(0);
    expect(c.advance(60_000)).toBeCloseTo(MAX_STEP_S, 9);
    expect(c.advance(59_000)).toBeCloseTo(MAX_STEP_S, 9); // a wall clock going back moves nothing
  });

  it("scrubbing clamps to the trial and keeps playing from there", () => {
    const c = new PlaybackClock(2, 5);
    c.seek(10);
    expect(c.time).toBe(5);
    c.seek(-1);
    expect(c.time).toBe(2);
    c.seek(NaN);
    expect(c.time).toBe(2);
    c.seek(3.5);
    c.play(0);
    expect(c.advance(200)).toBeCloseTo(3.7, 9);
    c.seek(2.5); // back while playing
    expect(c.advance(300)).toBeCloseTo(2.6, 9);
  });

  it("waits at the end of the frames that have arrived (buffering), not at the trial's end", () => {
    const c = new PlaybackClock(0, 10);
    c.play(0);
    expect(c.advance(200, 2)).toBeCloseTo(0.2, 9);
    expect(c.buffering).toBe(false);
    c.seek(1.95);
    expect(c.advance(400, 2)).toBe(2);
    expect(c.buffering).toBe(true);
    expect(c.playing).toBe(true); // still playing: goes on once the chunk is there
    expect(c.advance(500, 4)).toBeCloseTo(2.1, 9);
    expect(c.buffering).toBe(false);
    expect(c.advance(600, 1)).toBeCloseTo(2.1, 9); // a limit behind the position never moves it back
  });

  it("rejects an inverted range and formats positions as m:ss.cc", () => {
    expect(() => new PlaybackClock(3, 2)).toThrow();
    expect(formatTime(0)).toBe("0:00.00");
    expect(formatTime(3.004)).toBe("0:03.00");
    expect(formatTime(59.999)).toBe("1:00.00");
    expect(formatTime(75.5)).toBe("1:15.50");
    expect(formatTime(-1)).toBe("0:00.00");
  });
});
