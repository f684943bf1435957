import { describe, expect, it } from "vitest";
import { bandFromRange, classify, gaugeScale, makeBand, scaleFraction } from "../src/gauge/gauge-logic.js";

describe("gauge logic", () => {
  const band = makeBand(10, 20)!;

  it("makes a band from two numbers in any order, not from NaN", () => {
    expect(makeBand(20, 10)).toEqual({ lo: 10, hi: 20 });
    expect(makeBand(NaN, 1)).toBeNull();
    expect(makeBand(1, Infinity)).toBeNull();
  });

  it("classifies inside (edges included), below and above", () => {
    expect(classify(15, band)).toBe("inside");
    expect(classify(10, band)).toBe("inside");
    expect(classify(20, band)).toBe("inside");
    expect(classify(9.99, band)).toBe("below");
    expect(classify(20.01, band)).toBe("above");
    expect(classify(NaN, band)).toBe("unknown");
    expect(classify(15, null)).toBe("unknown");
  });

  it("holds its state within the hysteresis of an edge", () => {
    expect(classify(9.6, band, "inside", 0.5)).toBe("inside");
    expect(classify(9.4, band, "inside", 0.5)).toBe("below");
    expect(classify(10.3, band, "below", 0.5)).toBe("below");
    expect(classify(10.6, band, "below", 0.5)).toBe("inside");
    expect(classify(19.7, band, "above", 0.5)).toBe("above");
    expect(classify(19.4, band, "above", 0.5)).toBe("inside");
    // A jump across the band is not held.
    expect(classify(25, band, "below", 0.5)).toBe("above");
    expect(classify(5, band, "above", 0.5)).toBe("below");
  });

  it("puts the band in the middle third of the scale, widened by recent values", () => {
    expect(gaugeScale(band, null)).toEqual({ min: 0, max: 30 });
    expect(gaugeScale(band, { min: -5, max: 12 })).toEqual({ min: -5, max: 30 });
    const point = gaugeScale({ lo: 50, hi: 50 }, null);
    expect(point.min).toBeLessThan(50);
    expect(point.max).toBeGreaterThan(50);
  });

  it("maps values onto the scale, clamped", () => {
    const s = { min: 0, max: 30 };
    expect(scaleFraction(15, s)).toBe(0.5);
    expect(scaleFraction(-10, s)).toBe(0);
    expect(scaleFraction(99, s)).toBe(1);
    expect(scaleFraction(NaN, s)).toBeNaN();
    expect(scaleFraction(3, { min: 1, max: 1 })).toBe(0.5);
  });

  it("starts with the middle half of recent history", () => {
    expect(bandFromRange({ min: 0, max: 100 })).toEqual({ lo: 25, hi: 75 });
    expect(bandFromRange(null)).toBeNull();
    const flat = bandFromRange({ min: 40, max: 40 })!;
    expect(flat.lo).toBeLessThan(40);
    expect(flat.hi).toBeGreaterThan(40);
  });
});
