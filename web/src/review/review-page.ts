// Review of recorded takes (login, subjects, sessions, trials, playback, export) needs the
// storage issue's REST endpoints. It will feed the same Workbench as the live page from
// frames fetched over REST, with a timeline driving which frame is drawn.
import { h } from "../app/dom.js";

export function mountReviewPage(root: HTMLElement): void {
  root.replaceChildren(
    h("div.app", null,
      h("header.topbar", null, h("span.brand", null, "myolive"),
        h("nav", null, h("a", { href: "/" }, "Live"), h("a.active", { href: "/review" }, "Review"))),
      h("main.placeholder", null,
        h("h1", null, "Review"),
        h("p", null, "Reviewing recorded takes comes with storage (sessions, trials, export). ",
          h("a", { href: "/" }, "Back to the live view"), "."))),
  );
}
