// Subjects on the live page, without the DOM: the "new subject" form's validation and the
// chosen subject's calibration state, from the server's events (as they happen) and from
// GET /api/v1/status (which catches a page opened later, or a missed event).

// ---- the new-subject form

export interface SubjectFormInput {
  code: string;
  mass: string;
  height: string;
  notes: string;
}

export interface NewSubject {
  code: string;
  mass: number; // kg
  height: number; // m
  notes: string;
}

export type SubjectFormErrors = Partial<Record<keyof SubjectFormInput, string>>;

export type SubjectFormResult = { ok: true; subject: NewSubject } | { ok: false; errors: SubjectFormErrors };

/** Limits of the form (the server's own: code 1–64 characters, 0 ≤ mass < 500 kg, 0 ≤ height < 3 m). */
export const SUBJECT_LIMITS = { codeMax: 64, massMin: 10, massMax: 300, heightMin: 0.5, heightMax: 2.5, notesMax: 1000 } as const;

/** A number as typed: "68.5" or "68,5"; NaN for anything else (empty included). */
export function parseDecimal(text: string): number {
  const t = text.trim().replace(",", ".");
  return /^[+-]?(\d+\.?\d*|\.\d+)$/.test(t) ? Number(t) : NaN;
}

/**
 * Checks the form: a code of letters, digits, "-", "_" or "." (it appears in URLs, file names
 * and the trial list), a plausible body mass in kg and height in m (the usual slips — grams,
 * centimetres — are named), notes of reasonable length.
 */
export function validateSubjectForm(f: SubjectFormInput): SubjectFormResult {
  const L = SUBJECT_LIMITS;
  const errors: SubjectFormErrors = {};
  const code = f.code.trim();
  if (!code) errors.code = "a code is needed (e.g. S07)";
  else if (code.length > L.codeMax) errors.code = `at most ${L.codeMax} characters`;
  else if (!/^[A-Za-z0-9._-]+$/.test(code)) errors.code = "letters, digits, '-', '_' and '.' only";

  const mass = parseDecimal(f.mass);
  if (f.mass.trim() === "") errors.mass = "body mass in kg is needed";
  else if (!Number.isFinite(mass)) errors.mass = "a number in kg";
  else if (mass >= 1000) errors.mass = "in kg, not g";
  else if (mass < L.massMin || mass > L.massMax) errors.mass = `${L.massMin}–${L.massMax} kg`;

  const height = parseDecimal(f.height);
  if (f.height.trim() === "") errors.height = "height in m is needed";
  else if (!Number.isFinite(height)) errors.height = "a number in m";
  else if (height >= 50 && height <= 250) errors.height = `in m (${(height / 100).toFixed(2)}, not ${height})`;
  else if (height < L.heightMin || height > L.heightMax) errors.height = `${L.heightMin}–${L.heightMax} m`;

  const notes = f.notes.trim();
  if (notes.length > L.notesMax) errors.notes = `at most ${L.notesMax} characters`;

  if (Object.keys(errors).length) return { ok: false, errors };
  return { ok: true, subject: { code, mass, height, notes } };
}

// ---- the chosen subject and its calibration

/**
 * none: no subject chosen; stored: the tracker uses the subject's stored calibration;
 * scaling: the next initialization scales (chosen without a calibration, or recalibrating);
 * storedNow: scaled, and the new calibration stored (at `since`); scaled: scaled, not from
 * the store, seen only in the status (a page opened after the scaling); notStored: scaled but
 * the server could not store it (`detail` says why).
 */
export type CalibrationState = "none" | "stored" | "scaling" | "storedNow" | "scaled" | "notStored";

export interface SubjectState {
  code: string;
  calibration: CalibrationState;
  /** ms (the caller's clock) when the state last changed. */
  since: number;
  detail: string;
  /** Status.calibrations_stored when last seen; -1 before the first status. */
  storedCount: number;
  /** When an event last changed the state (a status polled before it may still arrive). */
  eventAt: number;
}

/** A status that disagrees with an event younger than this is taken as polled before it. */
export const STATUS_STALE_MS = 2500;

export const NO_SUBJECT: SubjectState = { code: "", calibration: "none", since: 0, detail: "", storedCount: -1, eventAt: -Infinity };

/** The state after one of the server's events (others leave it as it is). */
export function subjectOnEvent(s: SubjectState, kind: string, message: string, now: number): SubjectState {
  const next = eventChange(s, kind, message, now);
  return next === s ? s : { ...next, eventAt: now };
}

function eventChange(s: SubjectState, kind: string, message: string, now: number): SubjectState {
  switch (kind) {
    case "subject_chosen": {
      // "S07: stored calibration" or "S07: to be scaled"
      const m = /^(.*): (stored calibration|to be scaled)$/.exec(message);
      if (!m) return s;
      return { ...s, code: m[1], calibration: m[2] === "stored calibration" ? "stored" : "scaling", since: now, detail: "" };
    }
    case "recalibrating":
      return s.code ? { ...s, calibration: "scaling", since: now, detail: "" } : s;
    case "calibration_stored":
      return { ...s, code: message || s.code, calibration: "storedNow", since: now, detail: "" };
    case "calibration_not_stored":
      return { ...s, calibration: "notStored", since: now, detail: message };
    default:
      return s;
  }
}

export interface StatusSubjectFields {
  subject: string;
  calibrationFromStore: boolean;
  calibrationsStored: number;
  /** The pipeline tracks (Status.state == TRACKING). */
  tracking: boolean;
}

/**
 * The state after a status poll. The events are the finer source: for the subject the page
 * already knows, the status only catches a calibration stored while an event was missed
 * (calibrations_stored went up during scaling). A different subject (another operator's
 * choice, or the page's first status) is taken from the status: from the store, or not (then
 * being scaled, or — when the pipeline already tracks on the page's first status — scaled).
 */
export function subjectOnStatus(s: SubjectState, st: StatusSubjectFields, now: number): SubjectState {
  const first = s.storedCount < 0;
  const count = Math.max(st.calibrationsStored, s.storedCount);
  // Polled before the event that changed the subject: only the count.
  if (st.subject !== s.code && now - s.eventAt < STATUS_STALE_MS) return count === s.storedCount ? s : { ...s, storedCount: count };
  if (!st.subject) return s.code || first ? { ...NO_SUBJECT, since: s.code ? now : s.since, storedCount: count } : { ...s, storedCount: count };
  if (st.subject !== s.code) {
    const calibration: CalibrationState = st.calibrationFromStore ? "stored" : first && st.tracking ? "scaled" : "scaling";
    return { ...NO_SUBJECT, code: st.subject, calibration, since: now, storedCount: count };
  }
  if (s.calibration === "scaling" && !first && count > s.storedCount) return { ...s, calibration: "storedNow", since: now, storedCount: count };
  return s.storedCount === count ? s : { ...s, storedCount: count };
}

export type SubjectLevel = "idle" | "ok" | "warn" | "error";

/** The status line: "S07 · stored calibration", "S07 · being scaled …", … */
export function describeSubject(s: SubjectState, now: number, clock: (t: number) => string = defaultClock): { text: string; level: SubjectLevel } {
  switch (s.calibration) {
    case "none":
      return { text: "No subject chosen (default model, scaled at each initialization)", level: "idle" };
    case "stored":
      return { text: `Subject ${s.code} · stored calibration`, level: "ok" };
    case "scaling":
      return { text: `Subject ${s.code} · being scaled (calibration stored when done)`, level: "warn" };
    case "storedNow": {
      const ago = now - s.since;
      return { text: `Subject ${s.code} · calibration stored ${ago < 60_000 ? "just now" : `at ${clock(s.since)}`}`, level: "ok" };
    }
    case "scaled":
      return { text: `Subject ${s.code} · scaled on the server (not from the store)`, level: "ok" };
    case "notStored":
      return { text: `Subject ${s.code} · scaled, calibration NOT stored: ${s.detail}`, level: "error" };
  }
}

function defaultClock(t: number): string {
  return new Date(Date.now() - (performance.now() - t)).toLocaleTimeString();
}
