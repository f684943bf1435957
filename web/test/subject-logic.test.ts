import { describe, expect, it } from "vitest";
import { fromBinary } from "@bufbuild/protobuf";
import { encodeCommand } from "../src/app/connection.js";
import { ClientMessageSchema } from "../src/gen/myolive/v1/live_pb.js";
import {
  describeSubject, NO_SUBJECT, parseDecimal, STATUS_STALE_MS, subjectOnEvent, subjectOnStatus, validateSubjectForm,
  type StatusSubjectFields, type SubjectState,
} from "../src/app/subject-logic.js";

const form = (code: string, mass: string, height: string, notes = "") => validateSubjectForm({ code, mass, height, notes });
const errors = (r: ReturnType<typeof validateSubjectForm>) => (r.ok ? {} : r.errors);

describe("new-subject form", () => {
  it("accepts a plausible subject, trimmed, with a decimal comma", () => {
    expect(form(" S07 ", "68,5", "1.74", "  left knee  ")).toEqual({ ok: true, subject: { code: "S07", mass: 68.5, height: 1.74, notes: "left knee" } });
    expect(form("p-01_a.2", "10", "0.5").ok).toBe(true);
    expect(form("P1", "300", "2.5").ok).toBe(true);
  });

  it("names each bad field", () => {
    expect(errors(form("", "", ""))).toEqual({ code: expect.any(String), mass: expect.any(String), height: expect.any(String) });
    expect(errors(form("S 07", "68", "1.7")).code).toMatch(/letters, digits/);
    expect(errors(form("S/07", "68", "1.7")).code).toBeTruthy();
    expect(errors(form("x".repeat(65), "68", "1.7")).code).toMatch(/64/);
    expect(errors(form("S07", "abc", "1.7")).mass).toMatch(/number/);
    expect(errors(form("S07", "68 kg", "1.7")).mass).toMatch(/number/);
    expect(errors(form("S07", "-5", "1.7")).mass).toMatch(/10–300/);
    expect(errors(form("S07", "68500", "1.7")).mass).toMatch(/not g/);
    expect(errors(form("S07", "68", "174")).height).toBe("in m (1.74, not 174)");
    expect(errors(form("S07", "68", "3")).height).toMatch(/0.5–2.5/);
    expect(errors(form("S07", "68", "1.7", "n".repeat(1001))).notes).toMatch(/1000/);
  });

  it("parses decimals strictly", () => {
    expect(parseDecimal("1.74")).toBe(1.74);
    expect(parseDecimal(".5")).toBe(0.5);
    expect(parseDecimal("68,")).toBe(68);
    expect(parseDecimal("")).toBeNaN();
    expect(parseDecimal("1e3")).toBeNaN();
    expect(parseDecimal("1.2.3")).toBeNaN();
  });
});

const status = (subject: string, fromStore: boolean, stored: number, tracking = true): StatusSubjectFields =>
  ({ subject, calibrationFromStore: fromStore, calibrationsStored: stored, tracking });

describe("the chosen subject's calibration", () => {
  it("follows the events: to be scaled, stored, chosen again from the store, recalibrating", () => {
    let s: SubjectState = subjectOnStatus(NO_SUBJECT, status("", false, 0), 0);
    expect(s.calibration).toBe("none");
    s = subjectOnEvent(s, "subject_chosen", "S07: to be scaled", 100);
    expect(s).toMatchObject({ code: "S07", calibration: "scaling" });
    // The status in the meantime (the new tracker not started yet) changes nothing.
    s = subjectOnStatus(s, status("S07", false, 0), 200);
    expect(s.calibration).toBe("scaling");
    s = subjectOnEvent(s, "calibration_stored", "S07", 5000);
    expect(s).toMatchObject({ code: "S07", calibration: "storedNow", since: 5000 });
    s = subjectOnStatus(s, status("S07", false, 1), 5100);
    expect(s.calibration).toBe("storedNow");
    s = subjectOnEvent(s, "subject_chosen", "S07: stored calibration", 6000);
    expect(s.calibration).toBe("stored");
    s = subjectOnEvent(s, "recalibrating", "by op", 7000);
    expect(s.calibration).toBe("scaling");
    s = subjectOnEvent(s, "calibration_not_stored", "disk full", 9000);
    expect(s).toMatchObject({ calibration: "notStored", detail: "disk full" });
    expect(subjectOnEvent(s, "reinitialized", "", 9500)).toBe(s);
  });

  it("takes a code with ': ' from subject_chosen whole", () => {
    expect(subjectOnEvent(NO_SUBJECT, "subject_chosen", "a: b: stored calibration", 1).code).toBe("a: b");
    expect(subjectOnEvent(NO_SUBJECT, "subject_chosen", "garbled", 1)).toBe(NO_SUBJECT);
    expect(subjectOnEvent(NO_SUBJECT, "recalibrating", "by op", 1)).toBe(NO_SUBJECT);
  });

  it("a stored calibration seen only in the status (missed event) counts while scaling", () => {
    let s = subjectOnStatus(NO_SUBJECT, status("S07", false, 2, false), 0);
    expect(s).toMatchObject({ code: "S07", calibration: "scaling", storedCount: 2 });
    s = subjectOnStatus(s, status("S07", false, 3), 1000);
    expect(s).toMatchObject({ calibration: "storedNow", since: 1000, storedCount: 3 });
  });

  it("reads the first status of a page opened later", () => {
    expect(subjectOnStatus(NO_SUBJECT, status("S07", true, 0), 0).calibration).toBe("stored");
    expect(subjectOnStatus(NO_SUBJECT, status("S07", false, 1, true), 0).calibration).toBe("scaled");
    expect(subjectOnStatus(NO_SUBJECT, status("S07", false, 0, false), 0).calibration).toBe("scaling");
  });

  it("ignores a status polled before the choice (it arrives after the event)", () => {
    let s = subjectOnStatus(NO_SUBJECT, status("", false, 4), 0);
    s = subjectOnEvent(s, "subject_chosen", "S07: stored calibration", 1000);
    s = subjectOnStatus(s, status("", false, 3), 1500);
    expect(s).toMatchObject({ code: "S07", calibration: "stored", storedCount: 4 });
    s = subjectOnStatus(s, status("S07", true, 4), 2000);
    expect(s.calibration).toBe("stored");
    // Long after the event, the status rules: the server was restarted without a subject.
    expect(subjectOnStatus(s, status("", false, 0), 1000 + STATUS_STALE_MS).calibration).toBe("none");
  });

  it("follows another operator's choice and a server without a subject", () => {
    let s = subjectOnStatus(NO_SUBJECT, status("S07", true, 0), 0);
    s = subjectOnStatus(s, status("S08", false, 0), 1000);
    expect(s).toMatchObject({ code: "S08", calibration: "scaling" });
    s = subjectOnStatus(s, status("", false, 0), 2000);
    expect(s).toMatchObject({ code: "", calibration: "none" });
  });

  it("describes the state in words", () => {
    const clock = () => "12:00:00";
    const at = (calibration: SubjectState["calibration"], since = 0): SubjectState => ({ ...NO_SUBJECT, code: "S07", calibration, since, detail: "disk full" });
    expect(describeSubject(NO_SUBJECT, 0)).toMatchObject({ level: "idle", text: expect.stringMatching(/No subject/) });
    expect(describeSubject(at("stored"), 0)).toEqual({ level: "ok", text: "Subject S07 · stored calibration" });
    expect(describeSubject(at("scaling"), 0)).toMatchObject({ level: "warn", text: expect.stringMatching(/S07 · being scaled/) });
    expect(describeSubject(at("storedNow", 1000), 30_000, clock).text).toBe("Subject S07 · calibration stored just now");
    expect(describeSubject(at("storedNow", 1000), 120_000, clock).text).toBe("Subject S07 · calibration stored at 12:00:00");
    expect(describeSubject(at("notStored"), 0)).toMatchObject({ level: "error", text: expect.stringMatching(/NOT stored: disk full/) });
  });
});

describe("subject commands", () => {
  it("encodes chooseSubject and recalibrate", () => {
    const m = fromBinary(ClientMessageSchema, encodeCommand({ case: "chooseSubject", value: { code: "S07" } }));
    expect(m.kind.case === "command" && m.kind.value.kind.case === "chooseSubject" && m.kind.value.kind.value.code).toBe("S07");
    const bytes = encodeCommand({ case: "recalibrate", value: {} });
    expect(Array.from(bytes)).toEqual([0x12, 0x02, 0x2a, 0x00]); // field 2 (command) { field 5 (recalibrate) {} }
  });
});
