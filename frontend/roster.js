// Instructors' student registration on the gradebook page (its own block, #roster-panel):
// who may register in a course (roster / approval / open), the roster CSV import, pending
// registrations to approve or reject, and temporary passwords (/api/auth/courses).
import { t } from "./i18n.js";
import { h } from "./common.js";
import { api, ApiError, csrfToken, errorCode, errorMessage } from "./auth.js";
import { fmtTime, messageBox } from "./exercises-common.js";

const MODES = ["roster", "approval", "open"];
const state = {
  courses: [],
  code: null, // the course shown
  course: null, // GET /api/auth/courses/{code}
  error: null,
  msgs: {}, // section → {kind, key, vars} or {kind, text}
  busy: false,
};

// each part of the block: a titled column of label-above-field rows (phone and desktop
// alike), ruled off like the gradebook's own forms; inline: the block brings no stylesheet
const SECTION = "display: flex; flex-direction: column; align-items: flex-start; gap: .35rem; "
  + "margin-top: .8rem; border-top: 1px solid var(--line); padding-top: .6rem; min-width: 0";
const WIDE = "align-self: stretch; max-width: 100%; margin: 0";

/** A section (a <form> if ``onsubmit``) titled ``title``. */
function section(testid, title, children, onsubmit) {
  const el = h(onsubmit ? "form" : "div", { "data-testid": testid, style: SECTION, novalidate: onsubmit ? true : null },
    h("h3", { style: "margin: 0; font-size: .98rem" }, title), ...children);
  if (onsubmit) el.addEventListener("submit", (ev) => { ev.preventDefault(); onsubmit(); });
  return el;
}

const url = (...parts) => `/api/auth/courses/${parts.map(encodeURIComponent).join("/")}`;

function message(err) {
  if (err instanceof ApiError && errorCode(err) === "unknown_student") return { kind: "error", key: "roster.err.unknownStudent" };
  return { kind: "error", text: errorMessage(err) };
}

function msgText(m) {
  return m.key ? t(m.key, m.vars || {}) : m.text;
}

function msgBox(section) {
  const m = state.msgs[section];
  if (!m) return null;
  const box = messageBox(msgText(m), m.kind, `roster-msg-${section}`);
  box.setAttribute("style", WIDE);
  return box;
}

async function loadCourse() {
  if (!state.code) return;
  try {
    state.course = await api(url(state.code));
    state.error = null;
  } catch (e) {
    state.course = null;
    state.error = errorMessage(e);
  }
}

/** Run an action, then reload the course and repaint; ``section`` gets its outcome. */
async function act(section, fn, done) {
  if (state.busy) return;
  state.busy = true;
  try {
    const res = await fn();
    state.msgs[section] = done ? done(res) : null;
  } catch (e) {
    state.msgs[section] = message(e);
  }
  await loadCourse();
  state.busy = false;
  paint();
}

// ---------------------------------------------------------------- sections

function modeForm(course) {
  const select = h("select", { id: "roster-mode", class: "small-input", "data-testid": "roster-mode", style: "max-width: 100%" },
    MODES.map((m) => h("option", { value: m, selected: m === course.registration }, t(`roster.mode.${m}`))));
  return section("roster-mode-form", t("roster.mode"), [
    select,
    h("button", { type: "submit", class: "primary-btn", "data-testid": "roster-mode-save" }, t("roster.save")),
    msgBox("mode"),
  ], () => act("mode", () => api(url(state.code, "registration"), { method: "PUT", body: { mode: select.value } }),
    () => ({ kind: "info", key: "roster.saved" })));
}

function pendingList(course) {
  const pending = course.students.filter((s) => s.status === "pending");
  const out = section("roster-pending", t("roster.pending"), []);
  if (!pending.length) {
    out.append(h("p", { class: "small", style: "margin: 0" }, t("roster.pending.none")));
  } else {
    const rows = pending.map((s) => h("tr", { "data-testid": `pending-${s.student_id}` },
      h("td", {}, s.student_id), h("td", {}, s.display_name), h("td", { class: "num" }, fmtTime(s.created_at)),
      h("td", {},
        h("button", { type: "button", class: "small-btn", "data-testid": `approve-${s.student_id}`,
          onclick: () => act("pending", () => api(url(state.code, "students", s.student_id, "approve"), { method: "POST" })) },
        t("roster.approve")), " ",
        h("button", { type: "button", class: "small-btn", "data-testid": `reject-${s.student_id}`,
          onclick: () => {
            if (!window.confirm(t("roster.rejectConfirm", { id: s.student_id }))) return;
            act("pending", () => api(url(state.code, "students", s.student_id, "reject"), { method: "POST" }));
          } }, t("roster.reject")))));
    out.append(h("div", { class: "table-scroll", style: WIDE }, h("table", { class: "data-table" },
      h("thead", {}, h("tr", {}, h("th", {}, t("roster.col.id")), h("th", {}, t("roster.col.name")),
        h("th", {}, t("roster.col.registered")), h("th", {}, ""))),
      h("tbody", {}, rows))));
  }
  const box = msgBox("pending");
  if (box) out.append(box);
  return out;
}

function importForm() {
  const file = h("input", { type: "file", id: "roster-file", accept: ".csv,.txt,text/csv,text/plain", "data-testid": "roster-file",
    style: "max-width: 100%" });
  const text = h("textarea", { id: "roster-text", rows: "4", class: "small-input", "data-testid": "roster-text",
    placeholder: "24t0001,山田 太郎", style: "width: 24rem; max-width: 100%" });
  const replace = h("input", { type: "checkbox", id: "roster-replace", "data-testid": "roster-replace" });
  const submit = async () => {
    const csv = file.files && file.files[0] ? await file.files[0].text() : text.value;
    if (!csv.trim()) { state.msgs.roster = { kind: "error", key: "roster.err.empty" }; paint(); return; }
    act("roster", () => api(url(state.code, "roster"), { method: "POST", body: { csv, replace: replace.checked } }),
      (res) => {
        const lines = res.refused.map((r) => t("roster.line", { line: r.line, value: r.value, reason: t(`roster.reason.${r.reason}`) }));
        const parts = [t("roster.imported", res)];
        if (lines.length) parts.push(t("roster.refused", { rows: lines.join(", ") }));
        return { kind: lines.length ? "error" : "info", text: parts.join(" ") };
      });
  };
  return section("roster-import", t("roster.upload"), [
    h("p", { class: "field-hint", style: "margin: 0" }, t("roster.upload.hint")),
    h("label", { for: "roster-file" }, t("roster.file")), file,
    h("label", { for: "roster-text" }, t("roster.paste")), text,
    h("label", { class: "check-inline" }, replace, h("span", {}, t("roster.replace"))),
    h("button", { type: "submit", class: "primary-btn", "data-testid": "roster-import-submit" }, t("roster.import")),
    msgBox("roster"),
  ], submit);
}

function rosterTable(course) {
  const details = h("details", { "data-testid": "roster-list", style: SECTION.replace("display: flex; ", "") },
    h("summary", {}, t("roster.list", { n: course.roster.length })));
  if (!course.roster.length) {
    details.append(h("p", { class: "small" }, t("roster.none")));
    return details;
  }
  const rows = course.roster.map((r) => h("tr", {},
    h("td", {}, r.student_id), h("td", {}, r.name),
    h("td", {}, r.registered ? t("roster.registered") : t("roster.notRegistered")),
    h("td", {}, h("button", { type: "button", class: "small-btn", "data-testid": `unlist-${r.student_id}`,
      onclick: () => act("roster", () => api(url(state.code, "roster", r.student_id), { method: "DELETE" })) },
    t("roster.remove")))));
  details.append(h("div", { class: "table-scroll" }, h("table", { class: "data-table" },
    h("thead", {}, h("tr", {}, h("th", {}, t("roster.col.id")), h("th", {}, t("roster.col.name")),
      h("th", {}, t("roster.col.registered")), h("th", {}, ""))),
    h("tbody", {}, rows))));
  return details;
}

function resetForm() {
  const input = h("input", { id: "roster-reset-id", class: "small-input", autocomplete: "off", "data-testid": "roster-reset-id",
    style: "max-width: 100%" });
  return section("roster-reset", t("roster.reset"), [
    h("p", { class: "field-hint", style: "margin: 0" }, t("roster.reset.hint")),
    h("label", { for: "roster-reset-id" }, t("roster.reset.id")), input,
    h("button", { type: "submit", class: "primary-btn", "data-testid": "roster-reset-submit" }, t("roster.reset.submit")),
    msgBox("reset"),
  ], () => {
    const id = input.value.trim();
    if (!id || !window.confirm(t("roster.reset.confirm", { id }))) return;
    act("reset", () => api(url(state.code, "students", id, "reset-password"), { method: "POST" }),
      (res) => ({ kind: "info", key: "roster.reset.done",
        vars: { id: res.student_id, pw: res.temporary_password, until: fmtTime(res.expires_at) } }));
  });
}

// ---------------------------------------------------------------- page

function paint() {
  const panel = document.getElementById("roster-panel");
  const body = document.getElementById("roster-body");
  const select = document.getElementById("roster-course");
  panel.hidden = false;
  // the join code only: a title is the instructor's text, in whatever language it was given
  select.replaceChildren(...state.courses.map((c) => h("option", { value: c.code, selected: c.code === state.code,
    title: c.title && c.title !== c.code ? c.title : null }, c.code)));
  body.replaceChildren();
  if (!state.courses.length) { body.append(h("p", { class: "small" }, t("roster.noCourses"))); return; }
  if (state.error) { body.append(messageBox(state.error)); return; }
  const course = state.course;
  if (!course) return;
  body.append(modeForm(course), pendingList(course), importForm(), rosterTable(course), resetForm());
}

async function main() {
  if (!csrfToken()) return; // no session: the gradebook page sends the visitor to log in
  try {
    state.courses = await api("/api/auth/courses");
  } catch (_) {
    return; // a student (403) or no session (401): the block stays hidden
  }
  state.code = state.courses.length ? state.courses[0].code : null;
  await loadCourse();
  paint();
  document.getElementById("roster-course").addEventListener("change", async (ev) => {
    state.code = ev.target.value;
    state.msgs = {};
    await loadCourse();
    paint();
  });
  // repaint in the new language after the page's own toggle handler switched it
  const toggle = document.getElementById("lang-toggle");
  if (toggle) toggle.addEventListener("click", () => setTimeout(paint, 0));
}

main();
