// What the operator must see at a glance: each figure with a level, and the problems in words.
// Pure (no DOM), unit-tested; thresholds are named here, once. The live page assesses its
// stream, the review page a recorded frame (without the connection's items).
import { sideOfName } from "../data/channels.js";
import { PipelineState, type Frame } from "../gen/myolive/v1/live_pb.js";

/** The live WebSocket's state (app/connection.ts); a recording is judged as "open". */
export type ConnectionState = "connecting" | "open" | "closed";

export type Level = "ok" | "warn" | "error" | "idle";

export interface StatusItem {
  key: string;
  label: string;
  value: string;
  level: Level;
}

export interface Problem {
  level: "warn" | "error";
  text: string;
}

export const THRESHOLDS = {
  /** Received frame rate below this fraction of the camera rate: warn; below half: error. */
  rateWarn: 0.9,
  /** No frame for this long (ms): error. */
  staleMs: 500,
  /** Lost markers as a fraction of the protocol: warn, error (the tracker reboots above 0.5). */
  lostWarn: 0.1,
  lostError: 0.3,
  unassignedWarn: 10,
  /** Normalized innovation squared per coordinate (≈1 when consistent; reboot above 50). */
  innovationWarn: 5,
  innovationError: 20,
  /** Residual force and moment as fractions of body weight (N) and body weight × 1 m (N·m). */
  residualForceWarn: 0.25,
  residualMomentWarn: 0.1,
  latencyWarnUs: 5000,
  latencyErrorUs: 20000,
  /** A reboot within this many ms is shown as a problem. */
  recentRebootMs: 10000,
  /** Body mass assumed for the residual thresholds when the model gives none. */
  defaultMassKg: 70,
  /** Labeled points against the estimated markers, RMS in m: warn, error. */
  markerResidualWarn: 0.02,
  markerResidualError: 0.04,
  /** A thigh's or shank's axial rotation to the pelvis beyond this (deg) is implausible. */
  axialRotationWarn: 30,
} as const;

export const STATE_TEXT: Record<PipelineState, string> = {
  [PipelineState.PIPELINE_STATE_UNSPECIFIED]: "—",
  [PipelineState.WAITING_FOR_MARKERS]: "WAITING FOR MARKERS",
  [PipelineState.LABELING]: "LABELING",
  [PipelineState.TRACKING]: "TRACKING",
  [PipelineState.REBOOTING]: "REBOOTING",
};

export interface LiveInput {
  connection: ConnectionState;
  frame: Frame | null;
  frameRate: number;
  cameraRate: number;
  sinceLastFrameMs: number;
  markerCount: number;
  bodyMass: number;
  sinceRebootMs: number;
  /** Time since the WebSocket opened (the received rate is only judged after 2 s). */
  connectedForMs?: number;
  /** Body labels in the model's order (Quality.worst_segment indexes them). */
  bodyLabels?: string[];
  /** The feet's body names (ModelDrawing.feet; Frame.feet follows them). */
  feet?: readonly string[];
}

/** "left foot", "right and left feet" (or the feet's names) for the feet `idx` of `names`. */
function feetInWords(idx: number[], names: readonly string[]): string {
  const sides = idx.map((i) => sideOfName(names[i] ?? "").toLowerCase());
  if (sides.every((s) => s)) return sides.length === 1 ? `${sides[0]} foot` : `${sides.join(" and ")} feet`;
  return idx.map((i) => names[i] || `foot ${i + 1}`).join(", ");
}

const worst = (a: Level, b: Level): Level => {
  const rank: Record<Level, number> = { idle: 0, ok: 1, warn: 2, error: 3 };
  return rank[b] > rank[a] ? b : a;
};

export function assessLive(x: LiveInput): { items: StatusItem[]; problems: Problem[]; overall: Level } {
  const items: StatusItem[] = [];
  const problems: Problem[] = [];
  const T = THRESHOLDS;
  const f = x.frame;
  const add = (key: string, label: string, value: string, level: Level, problem?: string) => {
    items.push({ key, label, value, level });
    if (problem && (level === "warn" || level === "error")) problems.push({ level, text: problem });
  };

  // Connection and data flow.
  if (x.connection !== "open") {
    add("connection", "Server", x.connection === "connecting" ? "connecting…" : "disconnected", "error",
      x.connection === "connecting" ? "Connecting to the server…" : "Not connected to the server");
  } else if (!f) {
    add("connection", "Server", "connected, no frames yet", "warn", "Connected, waiting for frames");
  } else if (x.sinceLastFrameMs > T.staleMs) {
    add("connection", "Server", "no frames", "error", `No frames for ${(x.sinceLastFrameMs / 1000).toFixed(1)} s`);
  } else {
    add("connection", "Server", "connected", "ok");
  }
  // No rate yet (just connected) is not judged here; no frames at all is the stale check above.
  const settling = (x.connectedForMs ?? Infinity) < 2000;
  const rateLevel: Level = !f || x.connection !== "open" || x.cameraRate <= 0 || x.frameRate === 0 || settling ? "idle"
    : x.frameRate < 0.5 * x.cameraRate ? "error" : x.frameRate < T.rateWarn * x.cameraRate ? "warn" : "ok";
  add("rate", "Frames/s", f ? x.frameRate.toFixed(0) : "—", rateLevel,
    `Receiving ${x.frameRate.toFixed(0)} of ${x.cameraRate.toFixed(0)} frames/s`);
  if (!f) return { items, problems, overall: items.reduce<Level>((l, i) => worst(l, i.level), "idle") };

  // Pipeline state.
  const st = f.state;
  const stateLevel: Level = st === PipelineState.TRACKING ? "ok" : st === PipelineState.REBOOTING ? "error" : "warn";
  const stateProblem = st === PipelineState.WAITING_FOR_MARKERS ? "Waiting for markers"
    : st === PipelineState.LABELING ? "Labeling: the subject should stand in the reference pose"
    : st === PipelineState.REBOOTING ? "Tracking lost: rebooting" : "Pipeline state unknown";
  add("state", "Pipeline", STATE_TEXT[st] ?? String(st), stateLevel, stateProblem);

  const q = f.quality;
  const tracking = st === PipelineState.TRACKING;
  if (q) {
    const m = Math.max(1, x.markerCount);
    const lostFrac = q.markersLost / m;
    add("seen", "Markers seen", `${q.markersSeen}/${x.markerCount}`, tracking ? "ok" : "idle");
    add("lost", "Lost", String(q.markersLost),
      !tracking ? "idle" : lostFrac > T.lostError ? "error" : lostFrac > T.lostWarn ? "warn" : "ok",
      `${q.markersLost} markers lost`);
    add("unassigned", "Unassigned points", String(q.unassignedPoints),
      q.unassignedPoints > T.unassignedWarn ? "warn" : "ok", `${q.unassignedPoints} unassigned points (ghosts)`);
    add("innovation", "Innovation", q.innovation.toFixed(2),
      !tracking ? "idle" : q.innovation > T.innovationError ? "error" : q.innovation > T.innovationWarn ? "warn" : "ok",
      `Large innovation (${q.innovation.toFixed(1)}): markers disagree with the model`);
    const bw = (x.bodyMass > 0 ? x.bodyMass : T.defaultMassKg) * 9.81;
    add("residualForce", "Residual force", `${q.residualForce.toFixed(0)} N`,
      !tracking ? "idle" : q.residualForce > T.residualForceWarn * bw ? "warn" : "ok",
      `Residual force ${q.residualForce.toFixed(0)} N (${((100 * q.residualForce) / bw).toFixed(0)} % BW): a foot off the plates?`);
    add("residualMoment", "Residual moment", `${q.residualMoment.toFixed(0)} N·m`,
      !tracking ? "idle" : q.residualMoment > T.residualMomentWarn * bw ? "warn" : "ok",
      `Residual moment ${q.residualMoment.toFixed(0)} N·m`);
    add("reboots", "Reboots", String(q.reboots), x.sinceRebootMs < T.recentRebootMs ? "warn" : "ok",
      `Tracking rebooted ${(x.sinceRebootMs / 1000).toFixed(0)} s ago`);
    // How well the markers fit, and whether the pose is anatomically plausible: a take that is
    // "tracked" but implausible must say so.
    if (tracking) {
      const seg = q.worstSegment >= 0 ? x.bodyLabels?.[q.worstSegment] ?? `body ${q.worstSegment}` : "";
      const res = q.markerResidual;
      add("markerFit", "Marker fit", `${(1000 * res).toFixed(0)} mm`,
        res > T.markerResidualError ? "error" : res > T.markerResidualWarn ? "warn" : "ok",
        `Markers fit poorly: ${(1000 * res).toFixed(0)} mm RMS` +
          (seg ? `, worst ${seg} ${(1000 * q.worstSegmentResidual).toFixed(0)} mm` : ""));
      const axial = q.axialRotationDeg;
      const names = ["right thigh", "right shank", "left thigh", "left shank"];
      const turned = axial.findIndex((a) => Math.abs(a) > T.axialRotationWarn);
      const text = q.implausible
        ? `${q.implausible} ${q.implausibleValue.toFixed(0)}° is beyond its physiological range`
        : turned >= 0 ? `${names[turned]} turned ${axial[turned].toFixed(0)}° about its axis from the pelvis` : "";
      add("plausibility", "Anatomy", text ? "implausible" : axial.length ? "plausible" : "—",
        text ? "warn" : axial.length ? "ok" : "idle", `Implausible pose: ${text} — check the markers and the calibration`);
    }
    // Which filter's estimate the frame shows (serve --filter ekf-d), and the feet whose reaction
    // the EKF-D estimated (on the ground beside the plates: no plate measured it).
    const estimated = q.ekfD ? f.feet.flatMap((r, i) => (r.estimated ? [i] : [])) : [];
    add("estimate", "Estimate", !tracking ? "—" : !q.ekfD ? "EKF-K"
      : estimated.length ? `EKF-D, ${feetInWords(estimated, x.feet ?? [])} estimated` : "EKF-D", tracking ? "ok" : "idle");
  }
  const tm = f.timings;
  if (tm && tm.pipelineUs > 0) {
    const budgetUs = x.cameraRate > 0 ? 1e6 / x.cameraRate : 10000; // one camera frame
    add("pipelineTime", "Pipeline time", `${(tm.pipelineUs / 1000).toFixed(2)} ms`,
      tm.pipelineUs > budgetUs ? "error" : tm.pipelineUs > 0.5 * budgetUs ? "warn" : "ok",
      `Pipeline takes ${(tm.pipelineUs / 1000).toFixed(1)} ms of a ${(budgetUs / 1000).toFixed(0)} ms frame`);
  }
  add("latency", "Latency", `${(f.latencyUs / 1000).toFixed(2)} ms`,
    f.latencyUs > T.latencyErrorUs ? "error" : f.latencyUs > T.latencyWarnUs ? "warn" : "ok",
    `Server latency ${(f.latencyUs / 1000).toFixed(1)} ms`);

  problems.sort((a, b) => (a.level === b.level ? 0 : a.level === "error" ? -1 : 1));
  return { items, problems, overall: items.reduce<Level>((l, i) => worst(l, i.level), "idle") };
}
