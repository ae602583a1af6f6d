// Login, student registration and password change (login.html).
import { t } from "./i18n.js";
import { setupLang } from "./common.js";
import {
  api, ApiError, detailText, errorCode, errorMessage, fetchMe, currentUser, renderUserBox, safeNext, roleLabel,
} from "./auth.js";

const MIN_PASSWORD = 12;
const params = new URLSearchParams(location.search);
const errors = { login: null, register: null, pw: null }; // {key, vars} or {text}
// the password form: null (hidden), {mode: "session"} (logged in) or {mode: "forced", name,
// current} (a login with an instructor's temporary password, which gives no session)
let pwState = null;
let pwDone = false;
let pending = false; // registered in an approval course: waiting

// the API's reason codes (body.code) and password rules (body.rule) → messages
const RULE_KEYS = {
  length: "auth.err.password", whitespace: "auth.err.rule.whitespace", user_id: "auth.err.rule.user_id",
  common: "auth.err.rule.common", pattern: "auth.err.rule.pattern", reuse: "auth.err.rule.reuse",
};
const CODE_KEYS = {
  registration_refused: "auth.err.refused", unknown_course: "auth.err.course",
  approval_pending: "auth.err.pending", wrong_password: "auth.err.wrongCurrent", busy: "auth.err.busy",
  student_id: "auth.err.studentId",
};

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

/** The message of a refusal the API named by its code, else null. */
function codedError(err) {
  const code = errorCode(err);
  const body = err.body || {};
  if (code === "password_rule") return { key: RULE_KEYS[body.rule] || "auth.err.password" };
  if (code === "display_name") {
    return { key: body.reason === "role" ? "auth.err.displayRole" : "auth.err.displayControl" };
  }
  return CODE_KEYS[code] ? { key: CODE_KEYS[code] } : null;
}

/** A stored error that follows the language toggle. */
function errorFor(err, which) {
  if (!(err instanceof ApiError)) return { text: String(err) };
  if (err.status === 429) {
    return err.retryAfter ? { key: "auth.err.rate", vars: { s: err.retryAfter } } : { key: "auth.err.rateNoWait" };
  }
  const coded = codedError(err);
  if (coded) return coded;
  if (err.status === 401 && which === "login") return { key: "auth.err.wrong" };
  if (err.status === 401 && which === "pw" && pwState && pwState.mode === "forced") return { key: "auth.err.tempWrong" };
  if (err.status === 403 && which !== "pw") return { key: "auth.err.origin" };
  if (err.status === 422) {
    const fields = Array.isArray(err.body && err.body.detail) ? err.body.detail.map((d) => d.field || (d.loc || []).slice(-1)[0]) : [];
    if (fields.some((f) => String(f).includes("password"))) return { key: "auth.err.password" };
    if (fields.includes("student_id")) return { key: "auth.err.studentId" };
    return { text: `${t("auth.err.invalid")}: ${detailText(err)}` };
  }
  return { text: errorMessage(err) };
}

function fail(which, entry) {
  errors[which] = entry;
  showError(which);
}

async function login(name, password, button) {
  fail("login", null);
  button.disabled = true;
  try {
    const res = await api("/api/auth/login", { method: "POST", body: { student_id: name, password } });
    location.href = target(res.user);
  } catch (err) {
    button.disabled = false;
    if (err instanceof ApiError && errorCode(err) === "password_change_required") {
      openPasswordForm({ mode: "forced", name, current: password });
      return;
    }
    fail("login", errorFor(err, "login"));
  }
}

async function register(body, button) {
  fail("register", null);
  pending = false;
  button.disabled = true;
  try {
    const res = await api("/api/auth/register", { method: "POST", body });
    if (res && res.pending) { // 202: no session until an instructor approves
      pending = true;
      paint();
      button.disabled = false;
      return;
    }
    location.href = target(res.user);
  } catch (err) {
    fail("register", errorFor(err, "register"));
    button.disabled = false;
  }
}

// ---------------------------------------------------------------- password change

function openPasswordForm(state) {
  pwState = state;
  pwDone = false;
  errors.pw = null;
  paintPasswordForm();
  const form = document.getElementById("password-form");
  form.scrollIntoView({ block: "start" });
  (state.mode === "forced" ? form.elements.new_password : form.elements.current).focus();
}

function paintPasswordForm() {
  const form = document.getElementById("password-form");
  form.hidden = !pwState;
  const forced = Boolean(pwState && pwState.mode === "forced");
  document.getElementById("pw-forced").hidden = !forced;
  document.getElementById("pw-current-label").hidden = forced;
  form.elements.current.hidden = forced;
  form.querySelector("[data-testid=pw-done]").hidden = !pwDone;
  showError("pw");
}

async function changePassword(form) {
  const f = form.elements;
  const forced = pwState.mode === "forced";
  const body = { current_password: forced ? pwState.current : f.current.value, new_password: f.new_password.value };
  if (forced) body.student_id = pwState.name;
  pwDone = false;
  paintPasswordForm();
  if (!body.current_password || !body.new_password) { fail("pw", { key: "auth.err.empty" }); return; }
  if (body.new_password.length < MIN_PASSWORD) { fail("pw", { key: "auth.err.password" }); return; }
  if (body.new_password !== f.new_password2.value) { fail("pw", { key: "auth.err.mismatch" }); return; }
  fail("pw", null);
  const button = form.querySelector("button[type=submit]");
  button.disabled = true;
  try {
    const res = await api("/api/auth/password", { method: "POST", body });
    if (forced) { location.href = target(res.user); return; }
    for (const name of ["current", "new_password", "new_password2"]) f[name].value = "";
    pwDone = true;
    await fetchMe();
    paint();
  } catch (err) {
    fail("pw", errorFor(err, "pw"));
  }
  button.disabled = false;
}

// ---------------------------------------------------------------- page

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
  const change = document.createElement("button");
  change.type = "button";
  change.className = "link-btn";
  change.dataset.testid = "pw-open";
  change.textContent = t("auth.pw.open");
  change.addEventListener("click", () => openPasswordForm({ mode: "session" }));
  box.append(a, " · ", change);
}

function paint() {
  renderUserBox();
  paintAlready();
  document.getElementById("pending-box").hidden = !pending;
  showError("login");
  showError("register");
  paintPasswordForm();
}

async function main() {
  setupLang(paint);
  const loginForm = document.getElementById("login-form");
  const regForm = document.getElementById("register-form");
  const pwForm = document.getElementById("password-form");
  loginForm.addEventListener("submit", (ev) => {
    ev.preventDefault();
    const name = loginForm.elements.name.value.trim();
    const password = loginForm.elements.password.value;
    if (!name || !password) { fail("login", { key: "auth.err.empty" }); return; }
    // students log in with their id, instructors with a user name: the API takes either
    login(name, password, loginForm.querySelector("button[type=submit]"));
  });
  regForm.addEventListener("submit", (ev) => {
    ev.preventDefault();
    const f = regForm.elements;
    const body = { course_code: f.course_code.value.trim(), student_id: f.student_id.value.trim(),
      password: f.password.value };
    if (f.display_name.value.trim()) body.display_name = f.display_name.value.trim();
    if (!body.course_code || !body.student_id || !body.password) { fail("register", { key: "auth.err.empty" }); return; }
    if (body.password.length < MIN_PASSWORD) { fail("register", { key: "auth.err.password" }); return; }
    if (body.password !== f.password2.value) { fail("register", { key: "auth.err.mismatch" }); return; }
    register(body, regForm.querySelector("button[type=submit]"));
  });
  pwForm.addEventListener("submit", (ev) => {
    ev.preventDefault();
    changePassword(pwForm);
  });
  try { await fetchMe(); } catch (_) { /* offline: the forms say so on submit */ }
  paint();
  const fromHash = () => {
    if (currentUser() && location.hash === "#password") openPasswordForm({ mode: "session" });
  };
  fromHash();
  // the user box's name links to #password: on this page that only changes the hash
  window.addEventListener("hashchange", fromHash);
}

main();
