// The chosen subject on the live page: its calibration state from the server's events (as they
// happen) and from GET /api/v1/status (a page opened later, a missed event), shown to everyone
// in the status card's line; the operator's subject controls follow the chosen code.
import { PipelineState, type Status } from "../gen/myolive/v1/live_pb.js";
import { h, setLevel, setText } from "../shared/dom.js";
import type { SubjectControls } from "./subject-controls.js";
import { describeSubject, NO_SUBJECT, subjectOnEvent, subjectOnStatus, type SubjectLevel, type SubjectState } from "./subject-logic.js";

export class SubjectPanel {
  readonly line = h("div.subject-status#subject-status", { "data-level": "idle" }, "Subject: …");
  state: SubjectState = NO_SUBJECT;

  constructor(private readonly controls: SubjectControls) {}

  event(kind: string, message: string): void {
    this.state = subjectOnEvent(this.state, kind, message, performance.now());
    this.controls.setChosen(this.state.code);
  }

  serverStatus(s: Status): void {
    this.state = subjectOnStatus(this.state, { subject: s.subject, calibrationFromStore: s.calibrationFromStore,
      calibrationsStored: s.calibrationsStored, tracking: s.state === PipelineState.TRACKING }, performance.now());
    this.controls.setChosen(this.state.code);
  }

  /** Refreshes the line; returns what it says (an "error" is a problem of the page too). */
  render(now: number): { text: string; level: SubjectLevel } {
    const sub = describeSubject(this.state, now);
    setText(this.line, sub.text);
    setLevel(this.line, sub.level);
    return sub;
  }

  /** For the test hook. */
  summary(): SubjectState & { text: string; subjects: string[]; listError: string } {
    return { ...this.state, text: this.line.textContent ?? "", subjects: this.controls.subjects.map((x) => x.code), listError: this.controls.listError };
  }
}
