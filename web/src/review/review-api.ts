// The storage's review endpoints (any logged-in role): sessions, trials, a trial's frames
// (binary myolive.v1.FrameList) and its exports. JSON answers follow the Protobuf JSON mapping
// of the messages in proto/myolive/v1/live.proto.
import { create, fromBinary } from "@bufbuild/protobuf";
import {
  ClinicalVariableSchema, FrameListSchema, FrameSchema, ModelDrawingSchema, SessionListSchema, TrialListSchema, TrialRecordSchema,
  type ClinicalVariable, type Frame, type ModelDrawing, type SessionRecord, type TrialRecord,
} from "../gen/myolive/v1/live_pb.js";
import { check, getJson, HttpError, queryString } from "../shared/http.js";

export async function listSessions(subject = ""): Promise<SessionRecord[]> {
  return (await getJson(SessionListSchema, `/api/v1/sessions${queryString({ subject })}`)).sessions;
}

export interface TrialFilter { subject?: string; session?: string; name?: string; limit?: number }

export async function listTrials(f: TrialFilter = {}): Promise<TrialRecord[]> {
  return (await getJson(TrialListSchema, `/api/v1/trials${queryString({ subject: f.subject, session: f.session, name: f.name, limit: f.limit })}`)).trials;
}

export async function getTrial(id: bigint | string): Promise<TrialRecord> {
  return getJson(TrialRecordSchema, `/api/v1/trials/${id}`);
}

export async function getModel(): Promise<ModelDrawing> {
  return getJson(ModelDrawingSchema, "/api/v1/model");
}

/**
 * What the frames' `clinical` values are: GET /api/v1/live/frame names them (the server's
 * Hello.clinical, tracking or not; a few tries while the server starts); [] if it does not.
 */
export async function getClinicalVariables(tries = 4, waitMs = 250): Promise<ClinicalVariable[]> {
  for (let k = 0; k < tries; k++) {
    try {
      const f = await getJson(FrameSchema, "/api/v1/live/frame");
      if (f.clinicalVariables.length > 0) return f.clinicalVariables;
    } catch (e) {
      if (e instanceof HttpError && e.status !== 503) return []; // no live pipeline here
    }
    await new Promise((r) => setTimeout(r, waitMs));
  }
  return [];
}

/** Stand-ins for n clinical values nobody named (a server that does not say what they are). */
export function unnamedClinical(n: number): ClinicalVariable[] {
  return Array.from({ length: n }, (_, i) => create(ClinicalVariableSchema, {
    id: `clinical_${i + 1}`, name: `clinical variable ${i + 1}`, joint: "Clinical (unnamed)", kind: "", unit: "", sign: "",
  }));
}

/** Frames with from ≤ time ≤ to (source clock, s), decoded from the binary FrameList. */
export async function fetchFrames(id: bigint | string, from: number, to: number, limit: number): Promise<{ frames: Frame[]; bytes: number; decodeMs: number }> {
  const url = `/api/v1/trials/${id}/frames${queryString({ from: from.toFixed(4), to: to.toFixed(4), limit, format: "protobuf" })}`;
  const r = await check(await fetch(url, { headers: { Accept: "application/x-protobuf" }, cache: "no-store" }), url);
  const bytes = new Uint8Array(await r.arrayBuffer());
  const t0 = performance.now();
  const frames = fromBinary(FrameListSchema, bytes).frames;
  return { frames, bytes: bytes.byteLength, decodeMs: performance.now() - t0 };
}

export type ExportWhat = "markers" | "kinematics" | "torques" | "grf" | "muscles" | "clinical" | "steps" | "cycles";
export type ExportFormat = "trc" | "mot" | "sto" | "csv" | "c3d";

/** The exports the storage offers: the clinical variables (Plug-in Gait's names) as CSV or STO,
 * markers as TRC or CSV (or the whole take — markers, plates, events, clinical variables as
 * Plug-in Gait points — as C3D), the others as MOT, STO or CSV; the gait tables (one row per
 * complete stride; each plausible stride's clinical variables over 0–100 % of its cycle) as CSV. */
export const EXPORTS: readonly { what: ExportWhat; label: string; formats: readonly ExportFormat[]; perKg?: boolean }[] = [
  { what: "clinical", label: "Clinical (Plug-in Gait)", formats: ["csv", "sto"] },
  { what: "markers", label: "Markers", formats: ["trc", "csv", "c3d"] },
  { what: "kinematics", label: "Kinematics", formats: ["mot", "sto", "csv"] },
  { what: "torques", label: "Joint moments", formats: ["sto", "mot", "csv"], perKg: true },
  { what: "grf", label: "Ground reactions", formats: ["mot", "sto", "csv"] },
  { what: "muscles", label: "Muscle activations", formats: ["sto", "mot", "csv"] },
  { what: "steps", label: "Gait steps (per stride)", formats: ["csv"] },
  { what: "cycles", label: "Gait cycles (0–100 %)", formats: ["csv"] },
];

export function exportUrl(id: bigint | string, what: ExportWhat, format: ExportFormat, perKg = false): string {
  return `/api/v1/trials/${id}/export${queryString({ what, format, per_kg: perKg ? 1 : undefined })}`;
}
