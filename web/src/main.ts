// Entry: picks the page from the path (the server answers index.html for every non-API path).
import "./styles.css";
import { mountLivePage } from "./app/live-page.js";
import { mountLoginPage } from "./shared/login-page.js";
import { loadSession } from "./shared/session.js";
import { mountReviewPage } from "./review/review-page.js";

async function main(): Promise<void> {
  const root = document.getElementById("root");
  if (!root) throw new Error("index.html lacks #root");
  const s = await loadSession();
  if (s.kind === "login") mountLoginPage(root, s.reason); // reloads into the same path
  else if (window.location.pathname.startsWith("/review")) mountReviewPage(root, s.session);
  else mountLivePage(root, s.session);
}

void main();
