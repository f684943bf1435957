import { describe, expect, it } from "vitest";
import { ChannelSet } from "../src/data/channels.js";
import { groupChannels, optionText } from "../src/data/channel-groups.js";
import { clinicalVariables, model } from "./fixtures.js";

describe("variable groups", () => {
  const ch = new ChannelSet(model({ muscleNames: ["vas_int_r", "rect_fem_l", "psoas"] }), clinicalVariables());
  const groups = groupChannels(ch.channels);
  const ids = (key: string) => groups.find((g) => g.key === key)!.channels.map((i) => ch.channels[i].id);

  it("puts the clinical joints first, by side, then ground reaction, muscles, quality, advanced", () => {
    expect(groups.map((g) => g.label)).toEqual([
      "Right pelvis", "Right hip", "Right knee", "Left knee",
      "Ground reaction", "Right muscles (activation)", "Left muscles (activation)", "Muscles (activation)",
      "Tracking quality",
      "Advanced · multibody coordinates", "Advanced · multibody efforts", "Advanced · joint reactions",
    ]);
    expect(groups.reduce((n, g) => n + g.channels.length, 0)).toBe(ch.size); // every channel once
  });

  it("orders a joint's variables: angles, moments, power", () => {
    expect(ids("joint:Right knee")).toEqual(["clin:RKneeAngles_X", "clin:RKneeAngles_Y", "clin:RKneeMoment_X", "clin:RKneeMoment_Y", "clin:RKneePower_Z"]);
    expect(ids("joint:Right hip")).toEqual(["clin:RHipAngles_X", "clin:RHipMoment_X"]);
    expect(ids("muscles:Left")).toEqual(["act:rect_fem_l"]);
    expect(ids("adv:effort")).toEqual(["effort:pelvis_residual_fx", "effort:knee_r_y"]);
  });

  it("names options with their unit and what is positive", () => {
    const knee = ch.indexOf("clin:RKneeAngles_X");
    expect(optionText(ch.channels[knee], ch.scale(knee, "bw", 70))).toBe("Right knee flexion (deg, flexion +)");
    const m = ch.indexOf("clin:RKneeMoment_Y");
    expect(optionText(ch.channels[m], ch.scale(m, "si", 70))).toBe("Right knee adduction moment (external) (N·m, adduction +)");
    const fz = ch.indexOf("grf:foot_r:fz");
    expect(optionText(ch.channels[fz], ch.scale(fz, "bw", 70))).toBe("Right ground reaction, vertical (Fz) (%BW)");
    const act = ch.indexOf("act:vas_int_r");
    expect(optionText(ch.channels[act], ch.scale(act, "si", 70))).toBe("vas_int_r");
  });

  it("without clinical variables, the multibody ones are still there", () => {
    const plain = new ChannelSet(model());
    const g = groupChannels(plain.channels);
    expect(g[0].label).toBe("Ground reaction");
    expect(g.at(-1)!.label).toBe("Advanced · joint reactions");
  });
});
