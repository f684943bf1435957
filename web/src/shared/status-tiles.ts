// The status tiles (one per StatusItem, coloured by level), updated in place; a tile missing
// from an assessment shows "—" rather than a stale figure.
import { h, setLevel, setText } from "./dom.js";
import type { StatusItem } from "./status-logic.js";

export class StatusTiles {
  readonly el = h("div.tiles#status");
  private readonly tiles = new Map<string, { box: HTMLElement; value: HTMLElement }>();

  update(items: readonly StatusItem[]): void {
    const seen = new Set<string>();
    for (const it of items) {
      seen.add(it.key);
      let t = this.tiles.get(it.key);
      if (!t) {
        t = { box: h("div.tile", { "data-key": it.key }), value: h("span.value") };
        t.box.append(h("span.label", null, it.label), t.value);
        this.el.append(t.box);
        this.tiles.set(it.key, t);
      }
      setText(t.value, it.value);
      setLevel(t.box, it.level);
    }
    for (const [key, t] of this.tiles) {
      if (seen.has(key)) continue;
      setText(t.value, "—");
      setLevel(t.box, "idle");
    }
  }
}
