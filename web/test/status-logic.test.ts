import { describe, expect, it } from "vitest";
import { PipelineState } from "../src/gen/myolive/v1/live_pb.js";
import { assessLive, type LiveInput } from "../src/shared/status-logic.js";
import { frame } from "./fixtures.js";

const base = (over: Partial<LiveInput> = {}): LiveInput => ({
  connection: "open", frame: frame(), frameRate: 100, cameraRate: 100, sinceLastFrameMs: 10,
  markerCount: 36, bodyMass: 70, sinceRebootMs: Infinity, ...over,
});
const level = (r: ReturnType<typeof assessLive>, key: string) => r.items.find((i) => i.key === key)?.level;

describe("status at a glance", () => {
  it("is all green while tracking well", () => {
    const r = assessLive(base());
    expect(r.problems).toEqual([]);
    expect(r.overall).toBe("ok");
  });

  it("shows a lost connection and stale frames as errors", () => {
    expect(assessLive(base({ connection: "closed" })).problems[0]).toEqual({ level: "error", text: "Not connected to the server" });
    const stale = assessLive(base({ sinceLastFrameMs: 2000 }));
    expect(level(stale, "connection")).toBe("error");
    expect(stale.problems[0].text).toMatch(/No frames for 2\.0 s/);
  });

  it("flags the pipeline states", () => {
    expect(level(assessLive(base({ frame: frame({ state: PipelineState.LABELING }) })), "state")).toBe("warn");
    expect(level(assessLive(base({ frame: frame({ state: PipelineState.WAITING_FOR_MARKERS }) })), "state")).toBe("warn");
    const reb = assessLive(base({ frame: frame({ state: PipelineState.REBOOTING }) }));
    expect(level(reb, "state")).toBe("error");
    expect(reb.overall).toBe("error");
  });

  it("flags low frame rates, lost markers, large innovation, residuals and latency", () => {
    expect(level(assessLive(base({ frameRate: 80 })), "rate")).toBe("warn");
    expect(level(assessLive(base({ frameRate: 30 })), "rate")).toBe("error");
    expect(level(assessLive(base({ frameRate: 30, connectedForMs: 500 })), "rate")).toBe("idle"); // just connected
    const q = (quality: object) => assessLive(base({ frame: frame({ quality: { markersSeen: 30, ...quality } }) }));
    expect(level(q({ markersLost: 2 }), "lost")).toBe("ok");
    expect(level(q({ markersLost: 5 }), "lost")).toBe("warn");
    expect(level(q({ markersLost: 12 }), "lost")).toBe("error");
    expect(level(q({ innovation: 8 }), "innovation")).toBe("warn");
    expect(level(q({ innovation: 30 }), "innovation")).toBe("error");
    expect(level(q({ residualForce: 300 }), "residualForce")).toBe("warn"); // > 25 % of 687 N
    expect(level(q({ residualForce: 100 }), "residualForce")).toBe("ok");
    expect(level(assessLive(base({ frame: frame({ latencyUs: 8000 }) })), "latency")).toBe("warn");
    expect(level(assessLive(base({ sinceRebootMs: 2000 })), "reboots")).toBe("warn");
    const t = (pipelineUs: number) => level(assessLive(base({ frame: frame({ timings: { pipelineUs } }) })), "pipelineTime");
    expect(t(800)).toBe("ok");
    expect(t(6000)).toBe("warn"); // over half of the 10 ms frame at 100 Hz
    expect(t(12000)).toBe("error");
    expect(q({ innovation: 30 }).problems[0].level).toBe("error"); // errors first
  });

  it("says when a tracked pose is implausible or the markers fit poorly", () => {
    const q = (quality: object) =>
      assessLive(base({ bodyLabels: ["pelvis", "thigh_r"], frame: frame({ quality: { markersSeen: 30, ...quality } }) }));
    const text = (r: ReturnType<typeof assessLive>) => r.problems.map((p) => p.text).join(" | ");
    expect(level(q({ markerResidual: 0.008, axialRotationDeg: [2, -3, 1, 0] }), "plausibility")).toBe("ok");
    expect(level(q({ markerResidual: 0.008 }), "markerFit")).toBe("ok");
    const turned = q({ axialRotationDeg: [2, -76, 1, 0] });
    expect(level(turned, "plausibility")).toBe("warn");
    expect(text(turned)).toMatch(/right shank turned -76° about its axis/);
    const knee = q({ implausible: "right knee rotation", implausibleValue: 72, axialRotationDeg: [0, 0, 0, 0] });
    expect(text(knee)).toMatch(/right knee rotation 72° is beyond its physiological range/);
    const fit = q({ markerResidual: 0.05, worstSegment: 1, worstSegmentResidual: 0.07 });
    expect(level(fit, "markerFit")).toBe("error");
    expect(text(fit)).toMatch(/worst thigh_r 70 mm/);
    expect(level(q({ markerResidual: 0.03 }), "markerFit")).toBe("warn");
  });

  it("names the filter whose estimate the frame shows", () => {
    const est = (quality: object) => assessLive(base({ frame: frame({ quality: { markersSeen: 30, ...quality } }) }))
      .items.find((i) => i.key === "estimate")?.value;
    expect(est({ ekfD: true })).toBe("EKF-D");
    expect(est({})).toBe("EKF-K");
  });

  it("names the feet whose reaction the EKF-D estimated", () => {
    const foot = (estimated?: boolean) => ({ body: 2, force: [0, 0, 500], cop: [0, 0, 0], plate: estimated ? -1 : 0, estimated });
    const est = (ekfD: boolean, e: (boolean | undefined)[], feet: string[] = ["foot_r", "foot_l"]) =>
      assessLive(base({ feet, frame: frame({ feet: e.map(foot), quality: { markersSeen: 30, ekfD } }) }))
        .items.find((i) => i.key === "estimate")?.value;
    expect(est(true, [false, true])).toBe("EKF-D, left foot estimated");
    expect(est(true, [true, true])).toBe("EKF-D, right and left feet estimated");
    expect(est(true, [undefined, false])).toBe("EKF-D");
    expect(est(true, [true, false], ["calcn", "toes"])).toBe("EKF-D, calcn estimated");
    expect(est(true, [true], [])).toBe("EKF-D, foot 1 estimated"); // no names from the model
    expect(est(false, [true, false])).toBe("EKF-K"); // only the EKF-D's flag counts
  });

  it("does not judge tracking figures while not tracking", () => {
    const r = assessLive(base({ frame: frame({ state: PipelineState.LABELING, quality: { markersLost: 30, innovation: 99 } }) }));
    expect(level(r, "lost")).toBe("idle");
    expect(level(r, "innovation")).toBe("idle");
  });
});
