// The review's steps table: one row per complete stride of the trial (data/gait-steps.ts), with
// per side the mean ± SD of its plausible strides at the bottom. Times from the trial's start;
// a click on a row (or Enter on it) seeks the player to that stride's strike. A stride on a
// shared belt (treadmill: both feet on one belt, loads not attributable) says "shared belt" in
// its own column and in its kinetic cells, never a value.
import { sideSummary, STEP_COLUMNS, type StepRow } from "../data/gait-steps.js";
import { SIDE_COLOURS } from "../plots/cycle-plot.js";
import { h, setText } from "../shared/dom.js";

const SIDE_LETTERS = ["R", "L"];

const fmt = (v: number, digits: number) => (Number.isFinite(v) ? v.toFixed(digits) : "—");

export class StepsTable {
  readonly el: HTMLElement;
  /** What the sweep is doing ("reading…", "12 strides", "no gait cycles in this trial"). */
  readonly status = h("div.step-sub#gait-status", null, "");
  private readonly body = h("tbody");
  private readonly foot = h("tfoot");
  private readonly wrap: HTMLElement;
  rows: readonly StepRow[] = [];

  /** seek: the player to a time on the trial's clock (s). */
  constructor(seek: (t: number) => void) {
    const head = h("tr", null, h("th", null, "side"), h("th", { title: "s from the trial's start" }, "strike", h("small", null, "s")),
      ...STEP_COLUMNS.map((c) => h("th", null, c.label, h("small", null, c.unit))),
      h("th", { title: "the whole stance on force plates" }, "kinetics"),
      h("th", { title: "a belt under the foot carried the other foot too (treadmill): loads not attributable" }, "belt"),
      h("th", { title: "the server's verdict (empty: plausible)" }, "implausible"));
    const table = h("table.steps-table#steps-table", null, h("thead", null, head), this.body, this.foot);
    this.wrap = h("div.steps-wrap", null, table);
    this.el = h("section.card.steps-card#gait-table", null, h("h2", null, "Steps"),
      h("div.step-sub", null, "one row per complete stride; a click goes to its strike; mean ± SD of the plausible strides below (kinetics: measured ones only)"),
      this.status, this.wrap);
    const go = (e: Event) => {
      const tr = (e.target as Element).closest?.("tr[data-row]");
      const row = tr ? this.rows[Number(tr.getAttribute("data-row"))] : undefined;
      if (row) seek(row.strike);
    };
    this.body.addEventListener("click", go);
    this.body.addEventListener("keydown", (e) => { if (e.key === "Enter") go(e); });
  }

  /** The rows (strike order) of a trial starting at `start` (s). */
  update(rows: readonly StepRow[], start: number): void {
    this.rows = rows;
    this.wrap.style.display = rows.length ? "" : "none";
    this.body.replaceChildren(...rows.map((r, i) => h(`tr.stride-row${r.implausible ? ".implausible" : ""}`, { "data-row": i, "data-side": r.side, tabindex: 0,
      title: `go to ${(r.strike - start).toFixed(2)} s (foot off ${(r.footOff - start).toFixed(2)} s, next strike ${(r.nextStrike - start).toFixed(2)} s)` },
    sideCell(r.side), h("td", null, (r.strike - start).toFixed(2)),
    ...STEP_COLUMNS.map((c, k) => kineticCell(c.kinetic ? r : null, fmt(r.values[k], c.digits))),
    h("td", null, r.kineticsMeasured ? "yes" : "no"),
    r.notAttributable ? h("td.shared-belt", { title: SHARED_TITLE }, "shared belt") : h("td"),
    h("td.reason", null, r.implausible))));
    this.foot.replaceChildren(...[0, 1].map((side) => {
      const s = sideSummary(rows, side);
      return h("tr.side-summary", { "data-side": side }, sideCell(side), h("td", { title: "plausible strides" }, `n ${s.strides}`),
        ...STEP_COLUMNS.map((c, k) => h("td", { title: `${s.n[k]} values, mean ± SD` },
          s.n[k] === 0 ? "—" : s.n[k] === 1 ? fmt(s.mean[k], c.digits) : `${fmt(s.mean[k], c.digits)} ± ${fmt(s.sd[k], c.digits)}`)),
        h("td", { colspan: 3 }, "mean ± SD"));
    }));
  }

  setStatus(text: string): void {
    setText(this.status, text);
  }
}

const SHARED_TITLE = "shared belt: both feet on one belt, loads not attributable (no kinetics)";

/** A table cell: a kinetic column's "s.b." (shared belt) or "n.m." (not measured), else the value. */
function kineticCell(r: StepRow | null, text: string): HTMLElement {
  if (r?.notAttributable) return h("td.shared-belt", { title: SHARED_TITLE }, "s.b.");
  if (r && !r.kineticsMeasured) return h("td", { title: "not measured: the stance was not wholly on force plates" }, "n.m.");
  return h("td", null, text);
}

function sideCell(side: number): HTMLElement {
  return h("td.side", { style: `color:${SIDE_COLOURS[side] ?? "#888"}` }, SIDE_LETTERS[side] ?? "?");
}
