// The REST helpers both pages use: a failed answer as an HttpError with the server's
// problem+json `detail`, JSON answers decoded by the Protobuf JSON mapping, query strings.
import { fromJson, type DescMessage, type MessageShape } from "@bufbuild/protobuf";

export class HttpError extends Error {
  constructor(readonly status: number, readonly url: string, readonly detail: string) {
    super(`${url}: ${status}${detail ? ` ${detail}` : ""}`);
  }
}

/** The response if it is OK, else an HttpError with the problem+json `detail`. */
export async function check(r: Response, url: string): Promise<Response> {
  if (r.ok) return r;
  let detail = "";
  try { detail = ((await r.json()) as { detail?: string }).detail ?? ""; } catch { /* not JSON */ }
  throw new HttpError(r.status, url, detail);
}

/** GET url as JSON, decoded into the message (unknown fields ignored). */
export async function getJson<S extends DescMessage>(schema: S, url: string): Promise<MessageShape<S>> {
  const r = await check(await fetch(url, { headers: { Accept: "application/json" }, cache: "no-store" }), url);
  return fromJson(schema, await r.json(), { ignoreUnknownFields: true });
}

/** "?a=1&b=x" of the parameters that are set ("" without any). */
export function queryString(params: Record<string, string | number | undefined>): string {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v !== undefined && v !== "") q.set(k, String(v));
  const s = q.toString();
  return s ? `?${s}` : "";
}
