// Entry: picks the page from the path (the server answers index.html for every non-API path)
// and the server's kind: a review server (Status.review) has no live page, `/` goes to /review.
import "./styles.css";
import { mountLivePage } from "./app/live-page.js";
import { mountLoginPage } from "./shared/login-page.js";
import { routeFor } from "./shared/server-logic.js";
import { loadServerInfo } from "./shared/server-status.js";
import { loadSession } from "./shared/session.js";
import { mountReviewPage } from "./review/review-page.js";

async function main(): Promise<void> {
  const root = document.getElementById("root");
  if (!root) throw new Error("index.html lacks #root");
  const s = await loadSession();
  if (s.kind === "login") {
    mountLoginPage(root, s.reason); // reloads into the same path
    return;
  }
  const server = await loadServerInfo();
  const route = routeFor(window.location.pathname, window.location.search, server.review);
  if (route.replaceWith) window.history.replaceState(null, "", route.replaceWith + window.location.hash);
  if (route.page === "review") mountReviewPage(root, s.session, server);
  else mountLivePage(root, s.session, server);
}

void main();
