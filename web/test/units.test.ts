import { describe, expect, it } from "vitest";
import { ChannelSet } from "../src/data/channels.js";
import { alternateMode, displayScale, formatValue, GRAVITY, prettyUnit } from "../src/data/units.js";
import { clinicalVariables, frame, model } from "./fixtures.js";

describe("units per kg and body weight", () => {
  it("shows forces in N, N/kg or %BW from the body mass", () => {
    expect(displayScale("force", "N", false, "si", 70)).toEqual({ factor: 1, unit: "N" });
    expect(displayScale("force", "N", false, "perKg", 70)).toEqual({ factor: 1 / 70, unit: "N/kg" });
    const bw = displayScale("force", "N", false, "bw", 70);
    expect(bw.unit).toBe("%BW");
    expect(700 * bw.factor).toBeCloseTo((100 * 700) / (70 * GRAVITY), 9); // 700 N for 70 kg: 101.9 %BW
  });

  it("shows moments in N·m or N·m/kg (body-weight mode: per kg)", () => {
    expect(displayScale("moment", "N·m", false, "si", 80)).toEqual({ factor: 1, unit: "N·m" });
    expect(displayScale("moment", "N·m", false, "perKg", 80)).toEqual({ factor: 1 / 80, unit: "N·m/kg" });
    expect(displayScale("moment", "N·m", false, "bw", 80)).toEqual({ factor: 1 / 80, unit: "N·m/kg" });
  });

  it("turns values already per kg (clinical moments, powers) back into N·m and W", () => {
    expect(displayScale("moment", "N·m/kg", true, "si", 80)).toEqual({ factor: 80, unit: "N·m" });
    expect(displayScale("moment", "N·m/kg", true, "perKg", 80)).toEqual({ factor: 1, unit: "N·m/kg" });
    expect(displayScale("power", "W/kg", true, "si", 80)).toEqual({ factor: 80, unit: "W" });
    expect(displayScale("power", "W/kg", true, "bw", 80)).toEqual({ factor: 1, unit: "W/kg" });
  });

  it("converts nothing without a mass, and never angles", () => {
    expect(displayScale("force", "N", false, "bw", 0)).toEqual({ factor: 1, unit: "N" });
    expect(displayScale("moment", "N·m/kg", true, "si", NaN)).toEqual({ factor: 1, unit: "N·m/kg" });
    expect(displayScale("other", "deg", false, "perKg", 70)).toEqual({ factor: 1, unit: "deg" });
  });

  it("names the other unit to show beside the chosen one", () => {
    expect(alternateMode("force", "si")).toBe("bw");
    expect(alternateMode("force", "bw")).toBe("si");
    expect(alternateMode("moment", "si")).toBe("perKg");
    expect(alternateMode("other", "si")).toBeNull();
    expect(prettyUnit("N*m/kg")).toBe("N·m/kg");
    expect(formatValue(1234.4)).toBe("1234");
    expect(formatValue(12.34)).toBe("12.3");
    expect(formatValue(0.1234)).toBe("0.123");
    expect(formatValue(NaN)).toBe("—");
  });

  it("samples the clinical variables and scales every channel by its quantity", () => {
    const clinical = clinicalVariables();
    const ch = new ChannelSet(model({ coordinateUnits: ["m", "m", "m", "rad"], effortUnits: ["N", "N*m"] }), clinical);
    const row = new Float32Array(ch.size);
    const values = clinical.map((_, i) => i + 0.5);
    ch.sample(frame({ clinical: values }), row);
    const knee = ch.indexOf("clin:RKneeAngles_X");
    const moment = ch.indexOf("clin:RKneeMoment_Y");
    expect(row[knee]).toBeCloseTo(2.5, 6);
    expect(row[moment]).toBeCloseTo(6.5, 6);
    expect(ch.channels[knee]).toMatchObject({ label: "Right knee flexion", sign: "flexion +", unit: "deg", group: "joint:Right knee" });
    expect(ch.scale(knee, "si", 70)).toEqual({ factor: 1, unit: "deg" });
    expect(ch.scale(moment, "si", 70)).toEqual({ factor: 70, unit: "N·m" });
    expect(ch.scale(moment, "bw", 70)).toEqual({ factor: 1, unit: "N·m/kg" });
    const fz = ch.indexOf("grf:foot_r:fz");
    expect(row[fz] * ch.scale(fz, "bw", 70).factor).toBeCloseTo((100 * 700) / (70 * GRAVITY), 3);
    expect(ch.scale(fz, "perKg", 70).unit).toBe("N/kg");
    const effort = ch.indexOf("effort:knee_r_y");
    expect(ch.scale(effort, "perKg", 70)).toEqual({ factor: 1 / 70, unit: "N·m/kg" });
    expect(ch.channels[ch.indexOf("coord:thigh_r_beta")].unit).toBe("deg");
    // The other channels are where they were (clinical ones first in the row).
    expect(row[ch.indexOf("coord:thigh_r_beta")]).toBeCloseTo(Math.PI / 4, 6);
    expect(row[ch.indexOf("act:rect_fem_r")]).toBe(1);
    // Frames that are not tracked carry no clinical values.
    ch.sample(frame({ clinical: [] }), row);
    expect(row[knee]).toBeNaN();
  });
});
