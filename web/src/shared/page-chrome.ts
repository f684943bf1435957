// What frames both pages: the header (brand, a review server's badge, the page's badges,
// Live/Review navigation, who is logged in, Log out), the pipeline-state and archive badges, and
// the role applied to the page's controls.
import { PipelineState, type Frame, type Status } from "../gen/myolive/v1/live_pb.js";
import { h, setLevel, setText } from "./dom.js";
import { archiveSummary, REVIEW_SERVER_TEXT, type PageName } from "./server-logic.js";
import type { ServerInfo } from "./server-status.js";
import { logOut, mayOperate, type Role, type Session } from "./session.js";
import { STATE_TEXT } from "./status-logic.js";

export type { PageName } from "./server-logic.js";

export function logoutButton(): HTMLButtonElement {
  const b = h("button#logout", { type: "button" }, "Log out");
  b.addEventListener("click", async () => {
    await logOut();
    window.location.reload();
  });
  return b;
}

/**
 * The top bar: brand, on a review server its badge, the page's badges, navigation (this page
 * marked; no Live on a review server: it has no live stream), the user, Log out.
 */
export function pageHeader(session: Session, page: PageName, server: ServerInfo, ...badges: HTMLElement[]): HTMLElement {
  const reviewBadge = server.review
    ? h("span.badge.review-server#review-server", { title: server.status?.source || "a review server: the archive's trials, no capture source" }, REVIEW_SERVER_TEXT)
    : null;
  return h("header.topbar", null,
    h("span.brand", null, "myolive"), reviewBadge, ...badges,
    h("nav", null,
      server.review ? null : h(page === "live" ? "a.active" : "a", { href: "/" }, "Live"),
      h(page === "review" ? "a.active" : "a", { href: "/review" }, "Review")),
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

/** The archive's badge: hidden until a status with an archive is shown on it. */
export function archiveBadge(): HTMLElement {
  return h("span.badge.archive#archive", { hidden: true, role: "status" }, "");
}

/** The archive's state in words on its badge (hidden when the server has no archive). */
export function showArchive(badge: HTMLElement, status: Status | null): void {
  const a = archiveSummary(status?.archive);
  badge.hidden = !a;
  if (!a) return;
  setText(badge, a.text);
  setLevel(badge, a.level);
  if (badge.title !== a.detail) badge.title = a.detail;
}

/** Hides every element marked data-role="operator" unless the role may operate. */
export function applyRole(root: ParentNode, role: Role): void {
  root.querySelectorAll<HTMLElement>('[data-role="operator"]').forEach((el) => {
    el.hidden = !mayOperate(role);
  });
}
