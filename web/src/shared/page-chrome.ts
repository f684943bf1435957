// What frames both pages: the header (brand, badges, Live/Review navigation, who is logged in,
// Log out), the pipeline-state badge, and the role applied to the page's controls.
import { PipelineState, type Frame } from "../gen/myolive/v1/live_pb.js";
import { h, setLevel, setText } from "./dom.js";
import { logOut, mayOperate, type Role, type Session } from "./session.js";
import { STATE_TEXT } from "./status-logic.js";

export type PageName = "live" | "review";

export function logoutButton(): HTMLButtonElement {
  const b = h("button#logout", { type: "button" }, "Log out");
  b.addEventListener("click", async () => {
    await logOut();
    window.location.reload();
  });
  return b;
}

/** The top bar: brand, the page's badges, navigation (this page marked), the user, Log out. */
export function pageHeader(session: Session, page: PageName, ...badges: HTMLElement[]): HTMLElement {
  return h("header.topbar", null,
    h("span.brand", null, "myolive"), ...badges,
    h("nav", null, h(page === "live" ? "a.active" : "a", { href: "/" }, "Live"), h(page === "review" ? "a.active" : "a", { href: "/review" }, "Review")),
    h("span.user#user", null, session.demo ? `demo · ${session.role} (no login)` : `${session.name} · ${session.role}`),
    session.demo ? null : logoutButton());
}

export function pipelineStateBadge(): HTMLElement {
  return h("span.badge#pipeline-state", null, "—");
}

/** The badge names the frame's pipeline state: green tracking, red rebooting, amber otherwise. */
export function showPipelineState(badge: HTMLElement, f: Frame | null): void {
  setText(badge, f ? STATE_TEXT[f.state] ?? "—" : "—");
  setLevel(badge, !f ? "idle" : f.state === PipelineState.TRACKING ? "ok" : f.state === PipelineState.REBOOTING ? "error" : "warn");
}

/** Hides every element marked data-role="operator" unless the role may operate. */
export function applyRole(root: ParentNode, role: Role): void {
  root.querySelectorAll<HTMLElement>('[data-role="operator"]').forEach((el) => {
    el.hidden = !mayOperate(role);
  });
}
