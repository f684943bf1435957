// The login form, shown when the server answers 401 (it has users). The server sets an
// HttpOnly session cookie; the page then reloads into the page asked for (live or review).
import { h, setText } from "./dom.js";
import { logIn } from "./session.js";

export function mountLoginPage(root: HTMLElement, reason = ""): void {
  const name = h("input#login-name", { type: "text", autocomplete: "username", required: true, "aria-label": "name" });
  const password = h("input#login-password", { type: "password", autocomplete: "current-password", required: true, "aria-label": "password" });
  const submit = h("button#login-submit", { type: "submit" }, "Log in");
  const message = h("div.login-message#login-message", { role: "alert" }, reason);
  const form = h("form.login-form", null,
    h("h1", null, "myolive"),
    h("label", null, "Name", name),
    h("label", null, "Password", password),
    submit, message);
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    submit.disabled = true;
    setText(message, "Logging in…");
    const why = await logIn(name.value.trim(), password.value);
    if (!why) {
      window.location.reload();
      return;
    }
    setText(message, why);
    submit.disabled = false;
    password.select();
  });
  root.replaceChildren(h("div.app.login", null, form));
  name.focus();
}
