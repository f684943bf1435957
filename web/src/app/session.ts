// Who is looking: the role decides which controls exist. Login comes with storage; until the
// server has /api/v1/session (404 today) the demo's user is the operator. The server must
// enforce roles itself; hiding controls is only so that a reviewer is not offered them.
export type Role = "operator" | "reviewer";

export interface Session {
  role: Role;
  user: string;
  /** True when the server has no login (demo mode). */
  demo: boolean;
}

export function parseRole(value: unknown): Role {
  return value === "operator" ? "operator" : "reviewer"; // anything unknown gets the least
}

/**
 * The session from the server. `?role=reviewer` in the page URL shows the reviewer's view
 * (it can only lower the role, never raise it).
 */
export async function loadSession(search = window.location.search): Promise<Session> {
  let s: Session;
  try {
    const r = await fetch("/api/v1/session", { headers: { Accept: "application/json" } });
    if (r.ok) {
      const j = (await r.json()) as { role?: string; user?: string };
      s = { role: parseRole(j.role), user: j.user ?? "", demo: false };
    } else if (r.status === 404) {
      s = { role: "operator", user: "", demo: true };
    } else {
      s = { role: "reviewer", user: "", demo: false };
    }
  } catch {
    s = { role: "reviewer", user: "", demo: false };
  }
  if (new URLSearchParams(search).get("role") === "reviewer") s.role = "reviewer";
  return s;
}

/** Hides every element marked data-role="operator" unless the role is operator. */
export function applyRole(root: ParentNode, role: Role): void {
  root.querySelectorAll<HTMLElement>('[data-role="operator"]').forEach((el) => {
    el.hidden = role !== "operator";
  });
}
