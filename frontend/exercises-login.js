// Login and student registration (login.html).
import { t } from "./i18n.js";
import { setupLang } from "./common.js";
import { api, ApiError, detailText, errorMessage, fetchMe, currentUser, renderUserBox, safeNext, roleLabel } from "./auth.js";

const params = new URLSearchParams(location.search);
const errors = { login: null, register: null }; // {key, vars} or {text}

function target(user) {
  const fallback = user && user.role === "instructor" ? "gradebook.html" : "exercises.html";
  return safeNext(params.get("next"), fallback);
}

function showError(which) {
  const el = document.querySelector(`[data-testid=${which}-error]`);
  const e = errors[which];
  el.hidden = !e;
  el.textContent = e ? (e.key ? t(e.key, e.vars || {}) : e.text) : "";
}

/** A stored error that follows the language toggle. */
function errorFor(err, which) {
  if (!(err instanceof ApiError)) return { text: String(err) };
  if (err.status === 429) {
    return err.retryAfter ? { key: "auth.err.rate", vars: { s: err.retryAfter } } : { key: "auth.err.rateNoWait" };
  }
  if (which === "login" && err.status === 401) return { key: "auth.err.wrong" };
  if (err.status === 403) return { key: "auth.err.origin" };
  if (which === "register") {
    if (err.status === 409) return { key: "auth.err.duplicate" };
    if (err.status === 400) return { key: "auth.err.course" };
    if (err.status === 422) {
      const fields = Array.isArray(err.body && err.body.detail) ? err.body.detail.map((d) => d.field || (d.loc || []).slice(-1)[0]) : [];
      if (fields.includes("password")) return { key: "auth.err.password" };
      if (fields.includes("student_id")) return { key: "auth.err.studentId" };
      return { text: `${t("auth.err.invalid")}: ${detailText(err)}` };
    }
  }
  return { text: errorMessage(err) };
}

async function submitForm(which, url, body, button) {
  errors[which] = null;
  showError(which);
  button.disabled = true;
  try {
    const res = await api(url, { method: "POST", body });
    location.href = target(res.user);
  } catch (err) {
    errors[which] = errorFor(err, which);
    showError(which);
    button.disabled = false;
  }
}

function paintAlready() {
  const box = document.getElementById("already");
  const user = currentUser();
  box.hidden = !user;
  if (!user) return;
  box.replaceChildren(t("auth.already", { name: user.username, role: roleLabel(user.role) }), " ");
  const a = document.createElement("a");
  a.href = target(user);
  a.textContent = t("auth.continue");
  a.dataset.testid = "continue";
  box.append(a);
}

function paint() {
  renderUserBox();
  paintAlready();
  showError("login");
  showError("register");
}

async function main() {
  setupLang(paint);
  const loginForm = document.getElementById("login-form");
  const regForm = document.getElementById("register-form");
  loginForm.addEventListener("submit", (ev) => {
    ev.preventDefault();
    const name = loginForm.elements.name.value.trim();
    const password = loginForm.elements.password.value;
    if (!name || !password) { errors.login = { key: "auth.err.empty" }; showError("login"); return; }
    // students log in with their id, instructors with a user name: the API takes either
    submitForm("login", "/api/auth/login", { student_id: name, password },
      loginForm.querySelector("button[type=submit]"));
  });
  regForm.addEventListener("submit", (ev) => {
    ev.preventDefault();
    const f = regForm.elements;
    const body = { course_code: f.course_code.value.trim(), student_id: f.student_id.value.trim(),
      password: f.password.value };
    if (f.display_name.value.trim()) body.display_name = f.display_name.value.trim();
    if (!body.course_code || !body.student_id || !body.password) {
      errors.register = { key: "auth.err.empty" }; showError("register"); return;
    }
    if (body.password.length < 8) { errors.register = { key: "auth.err.password" }; showError("register"); return; }
    if (body.password !== f.password2.value) { errors.register = { key: "auth.err.mismatch" }; showError("register"); return; }
    submitForm("register", "/api/auth/register", body, regForm.querySelector("button[type=submit]"));
  });
  try { await fetchMe(); } catch (_) { /* offline: the forms say so on submit */ }
  paint();
}

main();
