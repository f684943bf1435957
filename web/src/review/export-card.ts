// The review's export card: a link per variable set and format
// (/api/v1/trials/{id}/export), joint moments optionally per kg; disabled until a trial is open.
import type { TrialRecord } from "../gen/myolive/v1/live_pb.js";
import { h } from "../shared/dom.js";
import { EXPORTS, exportUrl, type ExportFormat } from "./review-api.js";

export class ExportCard {
  readonly el: HTMLElement;
  private readonly perKg = h("input#export-per-kg", { type: "checkbox" });
  private readonly links: { a: HTMLAnchorElement; what: (typeof EXPORTS)[number]; format: ExportFormat }[] = [];
  private trial: TrialRecord | null = null;

  constructor() {
    const rows = EXPORTS.map((x) => h("div.row.export-row", null,
      h("span.export-what", null, x.label),
      ...x.formats.map((format) => {
        const a = h("a.button.export", { "data-what": x.what, "data-format": format, download: "", "aria-disabled": "true" }, format.toUpperCase());
        this.links.push({ a, what: x, format });
        return a;
      }),
      x.perKg ? h("label", { title: "joint moments divided by the subject's mass" }, this.perKg, "per kg") : null));
    this.el = h("section.card.exports#exports", null, h("h2", null, "Export"), ...rows);
    this.perKg.addEventListener("change", () => this.update());
  }

  /** The links now export this trial. */
  setTrial(t: TrialRecord): void {
    this.trial = t;
    this.update();
  }

  private update(): void {
    for (const { a, what, format } of this.links) {
      if (!this.trial) continue;
      a.href = exportUrl(this.trial.id, what.what, format, !!what.perKg && this.perKg.checked);
      a.removeAttribute("aria-disabled");
    }
  }
}
