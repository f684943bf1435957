// The subjects (GET /api/v1/subjects, any role: the live page's picker, the review's filter) and
// a new one (POST /api/v1/subjects, operator or admin; 409 for an existing code, 400 for
// implausible values, each with the server's `detail`).
import { create, fromJson, toJsonString } from "@bufbuild/protobuf";
import { SubjectListSchema, SubjectRecordSchema, type SubjectRecord } from "../gen/myolive/v1/live_pb.js";
import { check, getJson } from "./http.js";

export async function listSubjects(): Promise<SubjectRecord[]> {
  return (await getJson(SubjectListSchema, "/api/v1/subjects")).subjects;
}

export async function createSubject(s: Pick<SubjectRecord, "code" | "mass" | "height" | "notes">): Promise<SubjectRecord> {
  const url = "/api/v1/subjects";
  const body = toJsonString(SubjectRecordSchema, create(SubjectRecordSchema, { code: s.code, mass: s.mass, height: s.height, notes: s.notes }));
  const r = await check(await fetch(url, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: "application/json" },
    body,
  }), url);
  return fromJson(SubjectRecordSchema, await r.json(), { ignoreUnknownFields: true });
}
