// Session helpers of the exercise pages: API calls with the CSRF double submit, the
// logged-in user, the header's user box (who, role, logout) and the login redirect.
import { t } from "./i18n.js";
import { h } from "./common.js";

const CSRF_COOKIE = "csrf_token";
let csrfFallback = "";
let me = null;

/** The csrf_token cookie (JS-readable by design), else the token of the last login/me. */
export function csrfToken() {
  for (const part of document.cookie.split(";")) {
    const [k, ...v] = part.trim().split("=");
    if (k === CSRF_COOKIE) return decodeURIComponent(v.join("="));
  }
  return csrfFallback;
}

/** An API error: status, detail text and the Retry-After seconds of a 429. */
export class ApiError extends Error {
  constructor(status, body, retryAfter) {
    super(`${status}`);
    this.status = status;
    this.body = body;
    this.retryAfter = retryAfter;
  }
}

/** fetch JSON; writes carry X-CSRF-Token. Resolves to the body, rejects with ApiError. */
export async function api(url, { method = "GET", body, signal } = {}) {
  const headers = { Accept: "application/json" };
  if (body !== undefined) headers["Content-Type"] = "application/json";
  if (method !== "GET" && method !== "HEAD") headers["X-CSRF-Token"] = csrfToken();
  let res;
  try {
    res = await fetch(url, { method, headers, body: body === undefined ? undefined : JSON.stringify(body),
      credentials: "same-origin", signal });
  } catch (e) {
    if (e.name === "AbortError") throw e;
    throw new ApiError(0, null, null);
  }
  let data = null;
  try { data = await res.json(); } catch (_) { data = null; }
  if (!res.ok) {
    const ra = res.headers.get("Retry-After");
    throw new ApiError(res.status, data, ra === null ? null : Number(ra));
  }
  if (data && typeof data.csrf_token === "string") csrfFallback = data.csrf_token;
  return data;
}

/** The API's error detail as one line of text (422 lists are joined). */
export function detailText(err) {
  const d = err && err.body && err.body.detail;
  if (!d) return "";
  if (typeof d === "string") return d;
  if (Array.isArray(d)) return d.map((x) => x.msg || JSON.stringify(x)).join("; ");
  return JSON.stringify(d);
}

/** The reason code of a refusal of the account API (``{"detail", "code"}``), or "". */
export function errorCode(err) {
  const body = err && err.body;
  return body && typeof body.code === "string" ? body.code : "";
}

/** A user-facing message for an API error (network, 401, 403, 429 with wait time …). */
export function errorMessage(err) {
  if (!(err instanceof ApiError)) return String(err && err.message ? err.message : err);
  if (err.status === 0) return t("auth.err.network");
  if (err.status === 429) {
    return err.retryAfter ? t("auth.err.rate", { s: err.retryAfter }) : t("auth.err.rateNoWait");
  }
  if (err.status === 401) return t("auth.err.session");
  if (err.status === 403) return t("auth.err.forbidden");
  if (err.status === 413) return t("auth.err.tooLarge");
  if (err.status === 503 && errorCode(err) === "busy") return t("auth.err.busy");
  const d = detailText(err);
  return d ? `${t("auth.err.generic", { status: err.status })}: ${d}` : t("auth.err.generic", { status: err.status });
}

/** The logged-in user ({user, csrf_token}) or null. */
export async function fetchMe() {
  // no csrf_token cookie: no session either (both are set together), so skip the 401
  if (!csrfToken()) { me = null; return null; }
  try {
    me = await api("/api/auth/me");
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) { me = null; return null; }
    throw e;
  }
  return me;
}

export function currentUser() {
  return me && me.user;
}

/** A same-site relative path to go back to after login (nothing else is followed). */
export function safeNext(raw, fallback) {
  if (typeof raw !== "string" || !raw) return fallback;
  if (!raw.startsWith("/") || raw.startsWith("//") || raw.includes("\\")) return fallback;
  // the URL parser drops tabs and newlines ("/\t/evil.example/" is "//evil.example/"): so
  // refuse any control character, and keep only what resolves to this origin
  if (/[\u0000-\u001f\u007f]/.test(raw)) return fallback;
  let url;
  try { url = new URL(raw, location.origin); } catch (_) { return fallback; }
  if (url.origin !== location.origin) return fallback;
  return url.pathname + url.search + url.hash;
}

/** Go to the login page, coming back here afterwards. */
export function toLogin() {
  const here = location.pathname + location.search;
  location.href = `login.html?next=${encodeURIComponent(here)}`;
}

/** The user, or null after starting a redirect to the login page. */
export async function requireUser() {
  const m = await fetchMe();
  if (!m) { toLogin(); return null; }
  return m.user;
}

export function roleLabel(role) {
  return t(`role.${role}`);
}

/** Fill the header's user box: nav links, who is logged in, role, logout. */
export function renderUserBox() {
  const box = document.getElementById("user-box");
  if (!box) return;
  box.replaceChildren();
  const user = currentUser();
  // the link of the page shown is marked, not dropped: the row keeps its place on every page
  const here = location.pathname.replace(/^.*\//, "") || "index.html";
  const link = (href, testid, key) => h("a", { href, "data-testid": testid,
    "aria-current": href === here ? "page" : null }, t(key));
  const nav = h("nav", { class: "top-nav", "aria-label": t("nav.aria") },
    link("index.html", "nav-scenarios", "nav.scenarios"),
    link("exercises.html", "nav-exercises", "nav.exercises"),
    link("hardware.html", "nav-hardware-link", "nav.hardware"),
    user && user.role === "instructor" ? link("gradebook.html", "nav-gradebook", "nav.gradebook") : null);
  box.append(nav);
  if (!user) {
    box.append(h("a", { href: "login.html", class: "login-link", "data-testid": "nav-login" }, t("auth.login")));
    return;
  }
  const name = user.display_name && user.display_name.toLowerCase() !== user.username
    ? `${user.display_name} (${user.username})` : user.username;
  box.append(
    h("span", { class: "whoami", "data-testid": "whoami", title: user.course ? `${t("auth.course")}: ${user.course}` : null },
      // the name leads to the password change (login.html#password), looking like the name
      h("a", { class: "whoami-name", href: "login.html#password", "data-testid": "whoami-link",
        title: t("auth.whoami.title"), style: "color: inherit; text-decoration: none" }, name),
      h("span", { class: `role-chip role-${user.role}`, "data-testid": "role" }, roleLabel(user.role))),
    h("button", { type: "button", class: "logout-btn", "data-testid": "logout", onclick: logout }, t("auth.logout")));
}

export async function logout() {
  try {
    await api("/api/auth/logout", { method: "POST" });
  } catch (_) { /* the session may be gone already */ }
  me = null;
  location.href = "login.html";
}
