import { describe, expect, it } from "vitest";
import { ChannelSet } from "../src/data/channels.js";
import { frame, model } from "./fixtures.js";

describe("plot channels", () => {
  const ch = new ChannelSet(model());
  const row = new Float32Array(ch.size);

  it("names channels from the model with units", () => {
    const ids = ch.channels.map((c) => c.id);
    expect(ids).toContain("coord:thigh_r_beta");
    expect(ids).toContain("effort:knee_r_y");
    expect(ids).toContain("grf:foot_r:fz");
    expect(ids).toContain("act:vas_int_r");
    expect(ids).toContain("jr:knee_r:force");
    expect(ch.channels[ch.indexOf("coord:pelvis_tx")].unit).toBe("m");
    expect(ch.channels[ch.indexOf("coord:thigh_r_beta")].unit).toBe("deg");
    expect(ch.channels[ch.indexOf("effort:pelvis_residual_fx")].unit).toBe("N");
    expect(ch.channels[ch.indexOf("effort:knee_r_y")].unit).toBe("N·m");
    expect(ch.firstOf("nope", "effort:knee_r_y")).toBe(ch.indexOf("effort:knee_r_y"));
  });

  it("samples a frame in SI and converts for display (deg, per kg)", () => {
    ch.sample(frame(), row);
    const at = (id: string) => row[ch.indexOf(id)];
    expect(at("coord:thigh_r_beta")).toBeCloseTo(Math.PI / 4, 6);
    const beta = ch.indexOf("coord:thigh_r_beta");
    expect(at("coord:thigh_r_beta") * ch.displayFactor(beta, false, 70)).toBeCloseTo(45, 4);
    const knee = ch.indexOf("effort:knee_r_y");
    expect(at("effort:knee_r_y")).toBe(-35);
    expect(at("effort:knee_r_y") * ch.displayFactor(knee, true, 70)).toBeCloseTo(-0.5, 6);
    expect(ch.displayUnit(knee, true, 70)).toBe("N·m/kg");
    expect(ch.displayUnit(knee, true, 0)).toBe("N·m"); // no mass: no per-kg
    expect(ch.displayFactor(beta, true, 70)).toBeCloseTo(180 / Math.PI, 9); // angles never per kg
    expect(at("grf:foot_r:fz")).toBe(700);
    expect(at("grf:foot_r:norm")).toBeCloseTo(Math.hypot(30, 40, 700), 3);
    expect(at("act:rect_fem_r")).toBe(1);
    expect(at("jr:knee_r:force")).toBe(3000);
    expect(at("jr:knee_r:moment")).toBe(40);
    expect(at("q:innovation")).toBeCloseTo(1.1, 6);
    expect(at("q:latency") * ch.displayFactor(ch.indexOf("q:latency"), false, 0)).toBeCloseTo(0.25, 6);
  });

  it("knows a ground-reaction channel the EKF-D estimated in a frame", () => {
    const two = new ChannelSet(model({ feet: ["foot_r", "foot_l"] }));
    const f = frame({ feet: [{ body: 2, force: [0, 0, 700], cop: [0, 0, 0], plate: 0 }, { body: 2, force: [0, 0, 300], cop: [0, 0, 0], plate: -1, estimated: true }] });
    for (const a of ["fx", "fy", "fz", "norm"]) {
      expect(two.isEstimated(two.indexOf(`grf:foot_l:${a}`), f)).toBe(true);
      expect(two.isEstimated(two.indexOf(`grf:foot_r:${a}`), f)).toBe(false);
    }
    expect(two.isEstimated(two.indexOf("act:vas_int_r"), f)).toBe(false); // not a foot's channel
    expect(two.isEstimated(two.indexOf("grf:foot_l:fz"), frame())).toBe(false); // a frame with one foot
    expect(two.isEstimated(two.indexOf("grf:foot_l:fz"), null)).toBe(false);
  });

  it("gives NaN for what a frame lacks (e.g. no muscles yet)", () => {
    ch.sample(frame({ muscleActivations: [], jointReactions: [], feet: [], efforts: [] }), row);
    expect(row[ch.indexOf("act:vas_int_r")]).toBeNaN();
    expect(row[ch.indexOf("jr:knee_r:force")]).toBeNaN();
    expect(row[ch.indexOf("grf:foot_r:fz")]).toBeNaN();
    expect(row[ch.indexOf("effort:knee_r_y")]).toBeNaN();
    expect(row[ch.indexOf("coord:thigh_r_beta")]).toBeCloseTo(Math.PI / 4, 6);
  });
});
