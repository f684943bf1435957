// Synthetic Hello/Frame messages built with protobuf-es create(), as the server would send them.
import { create, toBinary } from "@bufbuild/protobuf";
import {
  ClinicalVariableSchema,
  FrameSchema,
  ModelDrawingSchema,
  PipelineState,
  ServerMessageSchema,
  type ClinicalVariable,
  type Frame,
  type ModelDrawing,
} from "../src/gen/myolive/v1/live_pb.js";
import { Shape_Kind } from "../src/gen/myolive/v1/model_pb.js";
import type { MessageInitShape } from "@bufbuild/protobuf";

type Init<S extends Parameters<typeof create>[0]> = Exclude<MessageInitShape<S>, { $typeName: string }>;

/** Three bodies: pelvis (ellipsoid, root), thigh (capsule 0.4 m down), shank (capsule, radius 0.05). */
export function model(extra: Init<typeof ModelDrawingSchema> = {}): ModelDrawing {
  return create(ModelDrawingSchema, {
    name: "test",
    bodies: [
      { name: "pelvis", parent: -1, shape: { kind: Shape_Kind.ELLIPSOID, from: [0, 0, -0.1], radii: [0.1, 0.15, 0.1] }, joint: [0, 0, 0] },
      { name: "thigh_r", parent: 0, shape: { kind: Shape_Kind.CAPSULE, from: [0, 0, 0], to: [0, 0, -0.4] }, joint: [0, -0.08, -0.2] },
      { name: "shank_r", parent: 1, shape: { kind: Shape_Kind.CAPSULE, from: [0, 0, 0], to: [0, 0, -0.38], radius: 0.05 }, joint: [0, 0, -0.4] },
    ],
    markerNames: ["A", "B", "C"],
    markerBodies: [0, 1, 2],
    coordinateNames: ["pelvis_tx", "pelvis_ty", "pelvis_tz", "thigh_r_beta"],
    effortNames: ["pelvis_residual_fx", "knee_r_y"],
    forcePlates: [{ name: "plate1", corners: [0.45, 0, 0, -0.45, 0, 0, -0.45, -0.45, 0, 0.45, -0.45, 0], origin: [0, -0.225, -0.04] }],
    feet: ["foot_r"],
    muscleNames: ["vas_int_r", "rect_fem_r"],
    reactionJoints: ["knee_r"],
    bodyMass: 70,
    ...extra,
  });
}

/** A tracking frame: pelvis at (1, 2, 0.9), the thigh rotated 90° about z, the shank identity. */
export function frame(extra: Init<typeof FrameSchema> = {}): Frame {
  const s = Math.SQRT1_2;
  return create(FrameSchema, {
    number: 42n,
    time: 0.42,
    state: PipelineState.TRACKING,
    bodyPositions: [1, 2, 0.9, 1, 1.92, 0.7, 1, 1.92, 0.3],
    bodyRotations: [1, 0, 0, 0, s, 0, 0, s, 1, 0, 0, 0], // w x y z
    points: [0.1, 0.2, 0.3, 1, 1, 1, NaN, 0, 0, 2, 2, 2],
    pointLabels: [0, -1, 1, 2],
    markers: [0.1, 0.2, 0.3, 1, 1, 1, 2, 2, 2],
    coordinates: [1, 2, 0.9, Math.PI / 4],
    efforts: [5, -35],
    feet: [{ body: 2, force: [30, 40, 700], cop: [1, 1.9, 0], plate: 0 }],
    muscleActivations: [0, 1],
    musclePoints: [0, 0, 1, 0, 0, 0.5, 0, 0, 0, /* second */ 1, 0, 1, 1, 0, 0],
    musclePointCounts: [3, 2],
    jointReactions: [{ force: [0, 0, -3000], moment: [0, 40, 0] }],
    quality: { markersSeen: 3, markersLost: 0, unassignedPoints: 1, innovation: 1.1, residualForce: 20, residualMoment: 3, reboots: 0 },
    latencyUs: 250,
    ...extra,
  });
}

/** The bytes of ServerMessage{frame}, as they arrive on the WebSocket. */
export function frameBytes(f: Frame): Uint8Array {
  return toBinary(ServerMessageSchema, create(ServerMessageSchema, { kind: { case: "frame", value: f } }));
}

/** Clinical variables as the server's Hello.clinical names them (a subset, in its order: right side, then left). */
export function clinicalVariables(): ClinicalVariable[] {
  const v = (id: string, name: string, unit: string, joint: string, kind: string, sign: string) =>
    create(ClinicalVariableSchema, { id, name, unit, joint, kind, sign });
  return [
    v("RPelvisAngles_X", "Right pelvic tilt", "deg", "Right pelvis", "angle", "anterior +"),
    v("RHipAngles_X", "Right hip flexion", "deg", "Right hip", "angle", "flexion +"),
    v("RKneeAngles_X", "Right knee flexion", "deg", "Right knee", "angle", "flexion +"),
    v("RKneeAngles_Y", "Right knee adduction (varus)", "deg", "Right knee", "angle", "varus +"),
    v("RHipMoment_X", "Right hip extensor moment", "N*m/kg", "Right hip", "moment", "extensor +"),
    v("RKneeMoment_X", "Right knee extensor moment", "N*m/kg", "Right knee", "moment", "extensor +"),
    v("RKneeMoment_Y", "Right knee adduction moment (external)", "N*m/kg", "Right knee", "moment", "adduction +"),
    v("RKneePower_Z", "Right knee power", "W/kg", "Right knee", "power", "generation +"),
    v("LKneeAngles_X", "Left knee flexion", "deg", "Left knee", "angle", "flexion +"),
    v("LKneeMoment_Y", "Left knee adduction moment (external)", "N*m/kg", "Left knee", "moment", "adduction +"),
  ];
}
