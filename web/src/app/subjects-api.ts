// Subjects for the live page's operator: the list (GET /api/v1/subjects, any role) and a new
// one (POST /api/v1/subjects, operator or admin; 409 for an existing code, 400 for implausible
// values, each with the server's `detail`).
import { create, fromJson, toJsonString } from "@bufbuild/protobuf";
import { SubjectRecordSchema, type SubjectRecord } from "../gen/myolive/v1/live_pb.js";
import { check } from "../review/review-api.js";
import type { NewSubject } from "./subject-logic.js";

export { listSubjects, HttpError } from "../review/review-api.js";

export async function createSubject(s: NewSubject): Promise<SubjectRecord> {
  const url = "/api/v1/subjects";
  const body = toJsonString(SubjectRecordSchema, create(SubjectRecordSchema, { code: s.code, mass: s.mass, height: s.height, notes: s.notes }));
  const r = await check(await fetch(url, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: "application/json" },
    body,
  }), url);
  return fromJson(SubjectRecordSchema, await r.json(), { ignoreUnknownFields: true });
}
