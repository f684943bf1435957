// The operator's card on the live page (data-role="operator": only operators and admins have
// it): the subject controls, Reinitialize, start and stop recording. Commands go over the
// WebSocket; the server answers with events (done, failed, forbidden), shown under the buttons.
import { h, setText } from "../shared/dom.js";
import type { CommandInit } from "./connection.js";
import { buildSubjectControls, type SubjectControls } from "./subject-controls.js";

export class OperatorControls {
  readonly el: HTMLElement;
  readonly subjects: SubjectControls;
  private readonly note = h("div.note#controls-note");

  /** send: the command over the WebSocket, false when not connected. */
  constructor(private readonly send: (c: CommandInit) => boolean) {
    const reinit = h("button#reinitialize", { type: "button", title: "label and scale again (a new tracker)" }, "Reinitialize");
    const trialName = h("input#trial-name", { type: "text", value: "trial", "aria-label": "trial name", size: 10 });
    const startRec = h("button#start-recording", { type: "button" }, "● Record");
    const stopRec = h("button#stop-recording", { type: "button" }, "■ Stop");
    this.subjects = buildSubjectControls((what, c) => this.command(what, c));
    this.el = h("section.card.controls#controls", { "data-role": "operator" },
      h("h2", null, "Operator"),
      this.subjects.el,
      h("div.row", null, reinit),
      h("div.row", null, trialName, startRec, stopRec),
      this.note);
    reinit.addEventListener("click", () => this.command("reinitialize", { case: "reinitialize", value: {} }));
    startRec.addEventListener("click", () =>
      this.command("start recording", { case: "startRecording", value: { trialName: trialName.value.trim() || "trial" } }));
    stopRec.addEventListener("click", () => this.command("stop recording", { case: "stopRecording", value: {} }));
  }

  /** A server event under the buttons ("recording started: …"). */
  showEvent(kind: string, message: string): void {
    setText(this.note, `${kind.replace(/_/g, " ")}: ${message}`);
  }

  private command(what: string, c: CommandInit): void {
    const ok = this.send(c);
    setText(this.note, ok ? `${what} sent ${new Date().toLocaleTimeString()}` : "not connected: nothing sent");
  }
}
