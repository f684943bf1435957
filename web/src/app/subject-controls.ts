// The operator's subject controls on the live page: a picker (GET /api/v1/subjects) with
// "Choose" (the chooseSubject command over the WebSocket), "Recalibrate" (recalibrate), and a
// "new subject" form (POST /api/v1/subjects; validated here, the server's error shown). The
// chosen subject's calibration state is not shown here but in the status card, for everyone.
import type { SubjectRecord } from "../gen/myolive/v1/live_pb.js";
import { h, setText } from "../shared/dom.js";
import { HttpError } from "../shared/http.js";
import { createSubject, listSubjects } from "../shared/subjects-api.js";
import type { CommandInit } from "./connection.js";
import { validateSubjectForm, type SubjectFormInput } from "./subject-logic.js";

export interface SubjectControls {
  /** The rows to put in the operator card. */
  el: HTMLElement;
  /** Reload the list (after another operator may have added one). */
  refresh(): Promise<void>;
  /** The chosen subject's code from the status ("" none): enables Recalibrate, selects it. */
  setChosen(code: string): void;
  readonly subjects: readonly SubjectRecord[];
  readonly listError: string;
}

export function buildSubjectControls(send: (what: string, c: CommandInit) => void): SubjectControls {
  const select = h("select#subject-select", { "aria-label": "subject" }, h("option", { value: "" }, "subjects: loading…"));
  const choose = h("button#choose-subject", { type: "button", title: "use this subject's stored calibration, or scale and store one" }, "Choose");
  const recal = h("button#recalibrate", { type: "button", title: "scale the chosen subject again and store the new calibration", disabled: true }, "Recalibrate");

  const field = (id: string, label: string, attrs: Record<string, string | number>) => {
    const input = h("input", { id, name: id, ...attrs });
    const err = h("span.field-error", { id: `${id}-error`, "aria-live": "polite" });
    return { input, err, el: h("label.field", null, h("span", null, label), input, err) };
  };
  const code = field("subject-code", "Code", { type: "text", size: 8, maxlength: 64, placeholder: "S07", autocomplete: "off" });
  const mass = field("subject-mass", "Mass (kg)", { type: "text", inputmode: "decimal", size: 5, placeholder: "68.5" });
  const height = field("subject-height", "Height (m)", { type: "text", inputmode: "decimal", size: 5, placeholder: "1.74" });
  const notes = field("subject-notes", "Notes", { type: "text", size: 18, maxlength: 1000 });
  const create = h("button#create-subject", { type: "submit" }, "Create");
  const formMessage = h("div.note#subject-form-message", { role: "status" });
  const form = h("form.subject-form#new-subject-form", { novalidate: true },
    h("div.row", null, code.el, mass.el, height.el), h("div.row", null, notes.el, create), formMessage);
  const details = h("details.new-subject#new-subject", null, h("summary", null, "New subject…"), form);

  const el = h("div.subject-controls", null, h("div.row", null, select, choose, recal), details);

  let subjects: SubjectRecord[] = [];
  let listError = "";
  let chosen = "";

  function fill(selectCode: string): void {
    const want = selectCode || select.value || chosen;
    const opts: HTMLOptionElement[] = [];
    if (listError) opts.push(h("option", { value: "" }, `subjects: ${listError}`));
    else opts.push(h("option", { value: "" }, subjects.length ? "— subject —" : "no subjects yet: create one"));
    for (const s of subjects) {
      const o = h("option", { value: s.code }, `${s.code}${s.mass > 0 ? ` · ${s.mass} kg` : ""}${s.height > 0 ? ` · ${s.height} m` : ""}${s.code === chosen ? " (chosen)" : ""}`);
      opts.push(o);
    }
    select.replaceChildren(...opts);
    select.value = subjects.some((s) => s.code === want) ? want : "";
    select.disabled = !!listError;
    choose.disabled = !!listError || !select.value;
    details.hidden = !!listError; // no storage: nothing to create
  }

  async function refresh(selectCode = ""): Promise<void> {
    try {
      subjects = (await listSubjects()).slice().sort((a, b) => a.code.localeCompare(b.code, undefined, { numeric: true }));
      listError = "";
    } catch (e) {
      listError = e instanceof HttpError ? (e.detail || `${e.status}`) : e instanceof Error ? e.message : String(e);
      subjects = [];
    }
    fill(selectCode);
  }

  select.addEventListener("change", () => { choose.disabled = !select.value; });
  choose.addEventListener("click", () => {
    if (select.value) send(`choose subject ${select.value}`, { case: "chooseSubject", value: { code: select.value } });
  });
  recal.addEventListener("click", () => send(`recalibrate ${chosen}`, { case: "recalibrate", value: {} }));

  const fields = { code, mass, height, notes };
  const read = (): SubjectFormInput => ({ code: code.input.value, mass: mass.input.value, height: height.input.value, notes: notes.input.value });
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    const v = validateSubjectForm(read());
    for (const [k, f] of Object.entries(fields)) {
      const msg = v.ok ? "" : v.errors[k as keyof SubjectFormInput] ?? "";
      setText(f.err, msg);
      f.input.toggleAttribute("aria-invalid", !!msg);
    }
    if (!v.ok) {
      setText(formMessage, "Please correct the marked fields.");
      formMessage.setAttribute("data-level", "error");
      return;
    }
    create.disabled = true;
    setText(formMessage, "creating…");
    formMessage.removeAttribute("data-level");
    try {
      const made = await createSubject(v.subject);
      for (const f of Object.values(fields)) f.input.value = "";
      await refresh(made.code);
      setText(formMessage, `Created ${made.code}; choose it to use it.`);
      formMessage.setAttribute("data-level", "ok");
    } catch (e) {
      const why = e instanceof HttpError ? `${e.detail || "refused"} (${e.status})` : e instanceof Error ? e.message : String(e);
      setText(formMessage, `Not created: ${why}`);
      formMessage.setAttribute("data-level", "error");
      if (e instanceof HttpError && e.status === 409) setText(code.err, "exists already");
    } finally {
      create.disabled = false;
    }
  });

  return {
    el,
    refresh: () => refresh(),
    setChosen(c: string) {
      recal.disabled = !c;
      if (c === chosen) return;
      chosen = c;
      // A subject another operator created and chose: reload the list.
      if (c && !listError && !subjects.some((s) => s.code === c)) void refresh(c);
      else fill(c);
    },
    get subjects() { return subjects; },
    get listError() { return listError; },
  };
}
