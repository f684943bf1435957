// The review's trial list: filters by subject, session and name (typing waits 300 ms), newest
// first, each trial a button that opens it; the open one is marked.
import type { TrialRecord } from "../gen/myolive/v1/live_pb.js";
import { h, setText } from "../shared/dom.js";
import { reloadIfUnauthorized } from "../shared/session.js";
import { listSubjects } from "../shared/subjects-api.js";
import { listSessions, listTrials } from "./review-api.js";

const NAME_WAIT_MS = 300;

export class TrialList {
  readonly el: HTMLElement;
  private readonly fSubject = h("select#f-subject", { "aria-label": "subject" }, h("option", { value: "" }, "all subjects"));
  private readonly fSession = h("select#f-session", { "aria-label": "session" }, h("option", { value: "" }, "all sessions"));
  private readonly fName = h("input#f-name", { type: "search", placeholder: "trial name", "aria-label": "trial name", size: 10 });
  private readonly list = h("div.trial-list#trial-list", { role: "list" });
  private readonly note = h("div.note#trials-note");
  private listing = 0;
  private activeId = "";

  constructor(private readonly open: (id: string) => void) {
    const refresh = h("button#f-refresh", { type: "button", title: "list again" }, "↻");
    this.el = h("section.card.trials#trials", null,
      h("div.row", null, h("h2", null, "Trials"), refresh),
      h("div.row", null, this.fSubject, this.fSession), h("div.row", null, this.fName), this.list, this.note);
    this.fSubject.addEventListener("change", async () => { await this.loadSessions(); void this.loadTrials(); });
    this.fSession.addEventListener("change", () => void this.loadTrials());
    let nameTimer = 0;
    this.fName.addEventListener("input", () => { clearTimeout(nameTimer); nameTimer = window.setTimeout(() => void this.loadTrials(), NAME_WAIT_MS); });
    refresh.addEventListener("click", async () => { await this.loadSubjects(); await this.loadSessions(); void this.loadTrials(); });
  }

  /** The filters' choices, then the trials. */
  async load(): Promise<void> {
    await this.loadSubjects();
    await this.loadSessions();
    await this.loadTrials();
  }

  /** Marks the open trial (also in later listings). */
  markActive(id: string): void {
    this.activeId = id;
    this.list.querySelectorAll<HTMLElement>(".trial").forEach((b) => b.classList.toggle("active", b.dataset.trialId === id));
  }

  private async loadSubjects(): Promise<void> {
    try {
      const subjects = await listSubjects();
      this.fSubject.replaceChildren(h("option", { value: "" }, "all subjects"),
        ...subjects.map((s) => h("option", { value: s.code }, s.code + (s.mass > 0 ? ` (${s.mass.toFixed(0)} kg)` : ""))));
    } catch (e) {
      reloadIfUnauthorized(e);
      setText(this.note, `subjects: ${e instanceof Error ? e.message : e}`);
    }
  }

  private async loadSessions(): Promise<void> {
    try {
      const sessions = await listSessions(this.fSubject.value);
      const keep = this.fSession.value;
      this.fSession.replaceChildren(h("option", { value: "" }, "all sessions"),
        ...sessions.map((s) => h("option", { value: String(s.id) },
          `#${s.id} ${s.subjectCode || "no subject"} · ${s.operator} · ${s.created.slice(0, 16).replace("T", " ")}`)));
      if (sessions.some((s) => String(s.id) === keep)) this.fSession.value = keep;
    } catch (e) {
      reloadIfUnauthorized(e);
      setText(this.note, `sessions: ${e instanceof Error ? e.message : e}`);
    }
  }

  private async loadTrials(): Promise<void> {
    const my = ++this.listing;
    setText(this.note, "listing…");
    try {
      const trials = await listTrials({ subject: this.fSubject.value, session: this.fSession.value, name: this.fName.value.trim(), limit: 200 });
      if (my !== this.listing) return;
      this.list.replaceChildren(...trials.map((t) => this.item(t)));
      setText(this.note, trials.length ? `${trials.length} trial${trials.length === 1 ? "" : "s"}` : "no trials match");
    } catch (e) {
      reloadIfUnauthorized(e);
      if (my === this.listing) setText(this.note, `trials: ${e instanceof Error ? e.message : e}`);
    }
  }

  private item(t: TrialRecord): HTMLElement {
    const b = h("button.trial", { type: "button", role: "listitem", "data-trial-id": String(t.id) },
      h("span.trial-name", null, t.name || `trial ${t.id}`),
      h("span.trial-meta", null, `#${t.id} · ${t.subjectCode || "no subject"} · ${(t.ended - t.started).toFixed(1)} s · ` +
        `${t.frames} frames · ${t.created.slice(0, 16).replace("T", " ")}`));
    if (this.activeId && String(t.id) === this.activeId) b.classList.add("active");
    b.addEventListener("click", () => this.open(String(t.id)));
    return b;
  }
}
