// Who is looking: GET /api/v1/session (myolive.v1.SessionInfo). The role decides which
// controls exist; the server enforces roles itself (a reviewer's commands are refused), hiding
// controls only spares a reviewer buttons that cannot work.
import { fromJson, toJsonString, create } from "@bufbuild/protobuf";
import { LoginRequestSchema, SessionInfoSchema } from "../gen/myolive/v1/server_pb.js";
import { HttpError } from "./http.js";

export type Role = "operator" | "reviewer" | "admin";

export interface Session {
  role: Role;
  name: string;
  /** Demo mode: the server has no users; everyone is its operator. */
  demo: boolean;
}

export type SessionResult = { kind: "session"; session: Session } | { kind: "login"; reason: string };

export function parseRole(value: unknown): Role {
  return value === "operator" || value === "admin" ? value : "reviewer"; // anything unknown gets the least
}

/** Roles that may send commands (start/stop recording, reinitialize): not reviewers. */
export function mayOperate(role: Role): boolean {
  return role === "operator" || role === "admin";
}

/**
 * The session from the server: 401 asks for a login; 404 (a server without login) means the
 * demo's operator. `?role=reviewer` in the page URL previews the reviewer's page (it can only
 * lower the role, never raise it).
 */
export async function loadSession(search = window.location.search): Promise<SessionResult> {
  let s: Session;
  try {
    const r = await fetch("/api/v1/session", { headers: { Accept: "application/json" }, cache: "no-store" });
    if (r.status === 401) return { kind: "login", reason: "" };
    if (r.status === 404) {
      s = { role: "operator", name: "demo", demo: true };
    } else if (r.ok) {
      const info = fromJson(SessionInfoSchema, await r.json(), { ignoreUnknownFields: true });
      s = { role: parseRole(info.role), name: info.name, demo: info.demo };
    } else {
      return { kind: "login", reason: `GET /api/v1/session: ${r.status}` };
    }
  } catch (e) {
    return { kind: "login", reason: `server unreachable (${e instanceof Error ? e.message : e})` };
  }
  if (new URLSearchParams(search).get("role") === "reviewer") s.role = "reviewer";
  return { kind: "session", session: s };
}

/** POST /api/v1/login; the server sets the session cookie. Returns "" or why it failed. */
export async function logIn(name: string, password: string): Promise<string> {
  try {
    const r = await fetch("/api/v1/login", {
      method: "POST",
      headers: { "Content-Type": "application/json", Accept: "application/json" },
      body: toJsonString(LoginRequestSchema, create(LoginRequestSchema, { name, password })),
    });
    if (r.ok) return "";
    if (r.status === 401) return "Wrong name or password.";
    return `Login failed (${r.status}).`;
  } catch (e) {
    return `Server unreachable (${e instanceof Error ? e.message : e}).`;
  }
}

export async function logOut(): Promise<void> {
  await fetch("/api/v1/logout", { method: "POST" }).catch(() => undefined);
}

/** A lost WebSocket looks the same whether or not the login expired: asks, and reloads into the login form if it did. */
export function reloadIfLoggedOut(): void {
  void fetch("/api/v1/session", { cache: "no-store" }).then((r) => { if (r.status === 401) window.location.reload(); }, () => undefined);
}

/** A REST call refused with 401 (the login expired): reloads into the login form. */
export function reloadIfUnauthorized(e: unknown): void {
  if (e instanceof HttpError && e.status === 401) window.location.reload();
}
