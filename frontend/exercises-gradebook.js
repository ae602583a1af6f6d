// Instructor pages (gradebook.html): students × exercises, CSV exports, per-exercise
// statistics and model-answer policy, manual grading of free-text answers. Everything is
// about the instructor's own courses (the course menu narrows it to one); a cell marked *
// holds submissions made after the model answers were shown to that student.
import { t, tr } from "./i18n.js";
import { h, setupLang } from "./common.js";
import { api, ApiError, errorMessage, renderUserBox, requireUser } from "./auth.js";
import {
  exerciseGroup, exerciseLabel, fmtScore, fmtTime, groupName, kindLabel, mathText, messageBox, scoreOf, texToText,
  verdictBadge,
} from "./exercises-common.js";

const state = {
  user: null,
  exercises: [], // the exercise list (titles, parts)
  book: null,
  bookError: null,
  selected: null,
  stats: null,
  statsError: null,
  policy: null,
  policyMsg: null,
  courses: [], // the instructor's courses, with their rules ({course, title, mode, …})
  coursePolicy: null,
  coursePolicyMsg: null,
  pending: null,
  pendingError: null,
  gradeMsgs: new Map(), // attempt id → {kind, text|key}
};

const exById = () => new Map(state.exercises.map((e) => [e.id, e]));

const MODES = ["closed", "practice", "open"];

function courseQuery() {
  const c = document.getElementById("gb-course").value.trim();
  return c ? `?course=${encodeURIComponent(c)}` : "";
}

/** The course the policy forms are about: the one chosen, else the only one; or null. */
function policyCourse() {
  const c = document.getElementById("gb-course").value.trim();
  if (c) return c;
  return state.courses.length === 1 ? state.courses[0].course : null;
}

function policyQuery() {
  const c = policyCourse();
  return c ? `?course=${encodeURIComponent(c)}` : "";
}

/** The course menu: all of the instructor's courses, or one of them. */
function paintCourses() {
  const sel = document.getElementById("gb-course");
  const cur = sel.value;
  sel.replaceChildren(h("option", { value: "" }, t("gb.course.all")),
    ...state.courses.map((c) => h("option", { value: c.course }, c.title && c.title !== c.course ? `${c.course} — ${c.title}` : c.course)));
  sel.value = state.courses.some((c) => c.course === cur) ? cur : "";
}

function modeOptions(sel, value, withCourse) {
  const course = state.courses.find((c) => c.course === policyCourse());
  const opts = MODES.map((m) => h("option", { value: m }, t(`gb.mode.${m}`)));
  if (withCourse) {
    opts.unshift(h("option", { value: "" }, t("gb.policy.mode.course", { mode: course ? t(`gb.mode.${course.mode}`) : "—" })));
  }
  sel.replaceChildren(...opts);
  sel.value = value;
}

// ---------------------------------------------------------------- gradebook

async function loadBook() {
  try {
    state.book = await api(`/api/gradebook${courseQuery()}`);
    state.bookError = null;
    state.courses = state.book.courses || [];
  } catch (e) {
    state.bookError = errorMessage(e);
  }
  paintCourses();
  paintBook();
}

function scoreClass(score, max) {
  if (score === null || score === undefined) return "gb-none";
  if (score >= max - 1e-9) return "gb-full";
  if (score > 0) return "gb-some";
  return "gb-zero";
}

function paintBook() {
  const wrap = document.getElementById("gb-table-wrap");
  const q = courseQuery();
  document.getElementById("export-gradebook").href = `/api/gradebook.csv${q}`;
  document.getElementById("export-attempts").href = `/api/attempts.csv${q}`;
  wrap.replaceChildren();
  if (state.bookError) { wrap.append(messageBox(state.bookError)); return; }
  const book = state.book;
  if (!book) return;
  const onlyTried = document.getElementById("gb-only-tried").checked;
  const titles = exById();
  let cols = book.exercises;
  if (onlyTried) cols = cols.filter((e) => book.students.some((s) => (s.attempts[e.id] || 0) > 0));
  if (!book.students.length) {
    wrap.append(h("p", { class: "muted", "data-testid": "gb-empty" }, t("gb.noStudents")));
  }
  const head = h("tr", {},
    h("th", { class: "sticky-col" }, t("gb.col.student")),
    h("th", {}, t("gb.col.name")),
    h("th", {}, t("gb.col.course")),
    ...cols.map((e) => {
      const ex = titles.get(e.id);
      return h("th", { class: "num gb-ex", title: ex ? `${exerciseLabel(ex)} ${texToText(tr(ex.title))}` : e.id },
        h("button", { type: "button", class: "link-btn", "data-testid": `gb-col-${e.id}`, onclick: () => selectExercise(e.id, true) },
          columnLabel(e.id, ex)),
        h("div", { class: "muted gb-max" }, `/${fmtScore(e.max_score)}`));
    }),
    h("th", { class: "num" }, t("gb.col.total")));
  const maxTotal = book.exercises.reduce((a, e) => a + e.max_score, 0);
  const rows = book.students.map((s) => h("tr", { "data-testid": `gb-row-${s.student_id}` },
    h("th", { class: "sticky-col", scope: "row" }, s.student_id),
    h("td", {}, s.display_name || ""),
    h("td", {}, s.course || ""),
    ...cols.map((e) => {
      const sc = s.scores[e.id];
      const n = s.attempts[e.id] || 0;
      const late = (s.after_answers || {})[e.id] || 0;
      const seen = (s.answers_seen || {})[e.id];
      const title = [t("gb.cellTitle", { n }), seen ? t("gb.seen.title", { time: fmtTime(seen) }) : null,
        late ? t("gb.after.title", { n: late }) : null].filter(Boolean).join(" · ");
      return h("td", { class: `num ${scoreClass(sc, e.max_score)}`, "data-testid": `gb-cell-${s.student_id}-${e.id}`,
        "data-after-answers": late ? String(late) : null, title },
      sc === null || sc === undefined ? (n ? "—" : "") : fmtScore(sc),
      late ? h("sup", { class: "gb-after", "data-testid": `gb-after-${s.student_id}-${e.id}`, "aria-label": t("gb.after.title", { n: late }) }, "*") : null);
    }),
    h("td", { class: "num gb-total", "data-testid": `gb-total-${s.student_id}` }, `${fmtScore(s.total)} / ${fmtScore(maxTotal)}`)));
  wrap.append(h("table", { class: "data-table gb-table", "data-testid": "gradebook-table" },
    h("thead", {}, head), h("tbody", {}, ...rows)));
  if (book.students.some((s) => Object.keys(s.after_answers || {}).length)) {
    wrap.append(h("p", { class: "muted small", "data-testid": "gb-after-legend" }, t("gb.after.legend")));
  }
  if (onlyTried && !cols.length && book.students.length) {
    wrap.append(h("p", { class: "muted small" }, t("gb.noAttempts")));
  }
}

// ---------------------------------------------------------------- one exercise: stats, policy

async function selectExercise(id, scroll = false) {
  state.selected = id;
  paintSelect();
  state.stats = null; state.statsError = null; state.policy = null; state.policyMsg = null;
  paintStats(); paintPolicy();
  const [stats, policy] = await Promise.allSettled([
    api(`/api/exercises/${encodeURIComponent(id)}/stats${courseQuery()}`),
    policyCourse() ? api(`/api/exercises/${encodeURIComponent(id)}/policy${policyQuery()}`)
      : Promise.reject(new Error(t("gb.policy.needCourse")))]);
  if (state.selected !== id) return;
  if (stats.status === "fulfilled") state.stats = stats.value; else state.statsError = errorMessage(stats.reason);
  if (policy.status === "fulfilled") state.policy = policy.value;
  else state.policyMsg = { kind: "error", text: errorMessage(policy.reason) };
  paintStats(); paintPolicy();
  if (scroll) document.getElementById("ex-tools").scrollIntoView({ block: "start" });
}

/** A column's short name: "7.4"; a paper's exercise "並列振子 1" (never the raw id). */
function columnLabel(id, ex) {
  if (ex && ex.paper) return `${groupName(ex)} ${ex.number}`;
  return id.replace(/^ex/, "");
}

/** The exercise menu: a disclosure whose entries show the titles typeset (a native
 * <select> can only hold plain text), grouped by chapter (a paper's exercises by paper). */
function paintSelect() {
  const picker = document.getElementById("ex-picker");
  const open = picker.open;
  const cur = state.exercises.find((e) => e.id === state.selected);
  const summary = h("summary", { class: "ex-picker-summary", "data-testid": "ex-picker-summary",
    "aria-label": `${t("gb.picker")}: ${cur ? `${exerciseLabel(cur)} ${texToText(tr(cur.title))}` : ""}` },
  h("span", { class: "ex-picker-caption muted small" }, t("gb.picker")),
  cur ? h("span", { class: "ex-picker-current" }, h("strong", {}, exerciseLabel(cur)), " ", ...mathText(tr(cur.title)))
    : h("span", { class: "muted" }, "—"));
  const byGroup = new Map(); // the chapters, then a group per paper
  for (const e of state.exercises) {
    const g = exerciseGroup(e);
    if (!byGroup.has(g)) byGroup.set(g, []);
    byGroup.get(g).push(e);
  }
  const list = h("div", { class: "ex-picker-list", role: "list" },
    ...[...byGroup.values()].map((exs) => h("div", { class: "ex-picker-group", role: "listitem" },
      h("div", { class: "ex-picker-chapter muted small" }, groupName(exs[0])),
      ...exs.map((e) => h("button", { type: "button", class: `ex-picker-item${e.id === state.selected ? " current" : ""}`,
        "data-testid": `ex-pick-${e.id}`, "aria-current": e.id === state.selected ? "true" : null,
        onclick: () => { picker.open = false; selectExercise(e.id); picker.querySelector("summary").focus(); } },
      h("span", { class: "fig-id" }, exerciseLabel(e)), " ", ...mathText(tr(e.title)))))));
  picker.replaceChildren(summary, list);
  picker.open = open;
}

function paintStats() {
  const el = document.getElementById("stats");
  el.replaceChildren();
  if (state.statsError) { el.append(messageBox(state.statsError)); return; }
  const s = state.stats;
  if (!s) { el.append(h("p", { class: "muted" }, t("index.loading"))); return; }
  const ex = exById().get(s.exercise);
  el.append(h("p", { class: "gb-stats-head" },
    ex ? h("strong", {}, exerciseLabel(ex), " ", ...mathText(tr(ex.title))) : s.exercise, " — ",
    t("gb.stats.summary", { attempts: s.attempts, submissions: s.submissions, students: s.students })));
  el.append(h("div", { class: "table-scroll", "data-testid": "stats-scroll" }, h("table", { class: "data-table stats-table", "data-testid": "stats-table" },
    h("thead", {}, h("tr", {}, ...["gb.stats.part", "gb.stats.verdicts", "gb.stats.mean", "gb.stats.attempts",
      "gb.stats.students", "gb.stats.wrong"].map((k) => h("th", {}, t(k))))),
    h("tbody", {}, ...s.parts.map((p) => h("tr", { "data-testid": `stats-${p.part}` },
      h("th", { scope: "row" }, p.part, h("div", { class: "muted small part-kind", "data-kind": p.kind }, kindLabel(p.kind))),
      h("td", {}, h("div", { class: "verdict-counts" }, ...Object.entries(p.verdicts || {}).map(([v, n]) =>
        h("span", {}, verdictBadge(v), ` ${n}`)))),
      h("td", { class: "num" }, p.mean_score === null || p.mean_score === undefined ? "—" : `${fmtScore(p.mean_score)} / ${fmtScore(p.max_score)}`),
      h("td", { class: "num" }, String(p.attempts),
        p.after_answers ? h("div", { class: "muted small" }, `${t("gb.stats.after")} ${p.after_answers}`) : null),
      h("td", { class: "num" }, String(p.students)),
      h("td", { class: "stats-wrong" }, p.most_common_wrong && p.most_common_wrong.length
        ? h("ol", { class: "wrong-list" }, ...p.most_common_wrong.map((w) => h("li", {}, h("code", {}, w.canonical), ` ×${w.count}`)))
        : h("span", { class: "muted" }, "—"))))))));
}

/** ISO with offset → the value of a datetime-local input (local time). */
function toLocalInput(iso) {
  if (!iso) return "";
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return "";
  const p = (n) => String(n).padStart(2, "0");
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())}T${p(d.getHours())}:${p(d.getMinutes())}`;
}

/** A datetime-local value → ISO 8601 with this browser's offset (the API needs one). */
function fromLocalInput(v) {
  if (!v) return null;
  const d = new Date(v);
  if (Number.isNaN(d.getTime())) return null;
  const off = -d.getTimezoneOffset();
  const sign = off >= 0 ? "+" : "-";
  const p = (n) => String(Math.floor(Math.abs(n))).padStart(2, "0");
  const base = v.length === 16 ? `${v}:00` : v;
  return `${base}${sign}${p(off / 60)}:${p(off % 60)}`;
}

function paintPolicy() {
  const pol = state.policy;
  const form = document.getElementById("policy-form");
  const after = document.getElementById("pol-after");
  const due = document.getElementById("pol-due");
  const mode = document.getElementById("pol-mode");
  const dirty = form.dataset.dirty;
  const modeValue = dirty ? mode.value : pol && pol.source === "exercise" ? pol.mode : "";
  modeOptions(mode, modeValue, true);
  if (pol && !dirty) {
    after.value = pol.show_after_attempts === null || pol.show_after_attempts === undefined ? "" : String(pol.show_after_attempts);
    due.value = toLocalInput(pol.due_at);
  }
  const usable = Boolean(policyCourse());
  for (const el of form.querySelectorAll("input, select, button")) el.disabled = !usable;
  document.getElementById("policy-reset").hidden = !(pol && pol.source === "exercise");
  document.getElementById("policy-source").textContent = pol ? t(`gb.policy.source.${pol.source === "exercise" ? "exercise" : "course"}`) : "";
  const msg = document.getElementById("policy-msg");
  const m = usable ? state.policyMsg : { kind: "info", key: "gb.policy.needCourse" };
  msg.className = `small ${m && m.kind === "error" ? "status-error-text" : "status-info-text"}`;
  msg.textContent = m ? (m.key ? t(m.key, m.vars || {}) : m.text) : "";
  paintCoursePolicy();
}

async function savePolicy(ev) {
  ev.preventDefault();
  const id = state.selected;
  if (!id || !policyCourse()) return;
  const afterRaw = document.getElementById("pol-after").value.trim();
  const modeRaw = document.getElementById("pol-mode").value;
  const body = { show_after_attempts: afterRaw === "" ? null : Number(afterRaw),
    due_at: fromLocalInput(document.getElementById("pol-due").value), mode: modeRaw || null };
  if (body.show_after_attempts !== null && (!Number.isInteger(body.show_after_attempts) || body.show_after_attempts < 0)) {
    state.policyMsg = { kind: "error", key: "gb.policy.bad" };
    paintPolicy();
    return;
  }
  try {
    state.policy = await api(`/api/exercises/${encodeURIComponent(id)}/policy${policyQuery()}`, { method: "PUT", body });
    delete document.getElementById("policy-form").dataset.dirty;
    state.policyMsg = { kind: "info", key: "gb.policy.saved" };
  } catch (e) {
    state.policyMsg = { kind: "error", text: errorMessage(e) };
  }
  paintPolicy();
}

async function resetPolicy() {
  const id = state.selected;
  if (!id || !policyCourse()) return;
  try {
    state.policy = await api(`/api/exercises/${encodeURIComponent(id)}/policy${policyQuery()}`, { method: "DELETE" });
    delete document.getElementById("policy-form").dataset.dirty;
    state.policyMsg = { kind: "info", key: "gb.policy.saved" };
  } catch (e) {
    state.policyMsg = { kind: "error", text: errorMessage(e) };
  }
  paintPolicy();
}

// ---------------------------------------------------------------- the course's rule

async function loadCoursePolicy() {
  state.coursePolicy = null;
  state.coursePolicyMsg = null;
  if (policyCourse()) {
    try {
      state.coursePolicy = await api(`/api/course-policy${policyQuery()}`);
    } catch (e) {
      state.coursePolicyMsg = { kind: "error", text: errorMessage(e) };
    }
  }
  paintCoursePolicy();
}

function paintCoursePolicy() {
  const form = document.getElementById("course-policy-form");
  const cp = state.coursePolicy;
  form.hidden = !policyCourse();
  document.getElementById("cpol-heading").textContent = t("gb.policy.courseHeading", { course: policyCourse() || "" });
  const mode = document.getElementById("cpol-mode");
  const after = document.getElementById("cpol-after");
  if (!form.dataset.dirty) {
    modeOptions(mode, cp ? cp.mode : "closed", false);
    after.value = cp && cp.show_after_attempts !== null && cp.show_after_attempts !== undefined ? String(cp.show_after_attempts) : "";
  } else {
    modeOptions(mode, mode.value, false);
  }
  const msg = document.getElementById("course-policy-msg");
  const m = state.coursePolicyMsg;
  msg.className = `small ${m && m.kind === "error" ? "status-error-text" : "status-info-text"}`;
  msg.textContent = m ? (m.key ? t(m.key, m.vars || {}) : m.text) : "";
}

async function saveCoursePolicy(ev) {
  ev.preventDefault();
  if (!policyCourse()) return;
  const afterRaw = document.getElementById("cpol-after").value.trim();
  const body = { mode: document.getElementById("cpol-mode").value,
    show_after_attempts: afterRaw === "" ? null : Number(afterRaw) };
  if (body.show_after_attempts !== null && (!Number.isInteger(body.show_after_attempts) || body.show_after_attempts < 0)) {
    state.coursePolicyMsg = { kind: "error", key: "gb.policy.bad" };
    paintCoursePolicy();
    return;
  }
  try {
    state.coursePolicy = await api(`/api/course-policy${policyQuery()}`, { method: "PUT", body });
    delete document.getElementById("course-policy-form").dataset.dirty;
    state.coursePolicyMsg = { kind: "info", key: "gb.policy.saved" };
    const c = state.courses.find((x) => x.course === state.coursePolicy.course);
    if (c) Object.assign(c, state.coursePolicy);
    if (state.selected) selectExercise(state.selected); // its rule may follow the course's
  } catch (e) {
    state.coursePolicyMsg = { kind: "error", text: errorMessage(e) };
  }
  paintCoursePolicy();
}

/** Another course chosen: every panel is about it now. */
async function courseChanged() {
  await loadBook();
  await Promise.all([loadPending(), loadCoursePolicy(), state.selected ? selectExercise(state.selected) : null]);
}

// ---------------------------------------------------------------- manual grading

async function loadPending() {
  try {
    const c = document.getElementById("gb-course").value.trim();
    state.pending = await api(`/api/attempts?verdict=pending&limit=200${c ? `&course=${encodeURIComponent(c)}` : ""}`);
    state.pendingError = null;
  } catch (e) {
    state.pendingError = errorMessage(e);
  }
  paintPending();
}

async function grade(a, form) {
  const score = Number(form.elements.score.value);
  if (form.elements.score.value.trim() === "" || !Number.isFinite(score) || score < 0 || score > a.max_score) {
    state.gradeMsgs.set(a.attempt_id, { kind: "error", key: "gb.grade.bad", vars: { max: fmtScore(a.max_score) } });
    paintPending();
    return;
  }
  try {
    await api(`/api/attempts/${a.attempt_id}/grade`, { method: "POST", body: {
      score, feedback_ja: form.elements.feedback_ja.value, feedback_en: form.elements.feedback_en.value } });
    state.pending = state.pending.filter((x) => x.attempt_id !== a.attempt_id);
    state.gradeMsgs.set("last", { kind: "info", key: "gb.grade.saved", vars: { student: a.student_id, ex: a.exercise, part: a.part } });
    loadBook();
  } catch (e) {
    state.gradeMsgs.set(a.attempt_id, { kind: "error", text: errorMessage(e) });
  }
  paintPending();
}

function msgText(m) {
  return m.key ? t(m.key, m.vars || {}) : m.text;
}

function paintPending() {
  const el = document.getElementById("pending");
  // keep what is being typed in the grading forms across repaints (language toggle)
  const typed = new Map();
  el.querySelectorAll("form[data-attempt]").forEach((f) => typed.set(f.dataset.attempt, {
    score: f.elements.score.value, feedback_ja: f.elements.feedback_ja.value, feedback_en: f.elements.feedback_en.value }));
  el.replaceChildren();
  const last = state.gradeMsgs.get("last");
  if (last) el.append(h("p", { class: "status-info-text small", "data-testid": "grade-saved" }, msgText(last)));
  if (state.pendingError) { el.append(messageBox(state.pendingError)); return; }
  if (!state.pending) { el.append(h("p", { class: "muted" }, t("index.loading"))); return; }
  if (!state.pending.length) { el.append(h("p", { class: "muted", "data-testid": "pending-empty" }, t("gb.pending.none"))); return; }
  const titles = exById();
  for (const a of state.pending) {
    const ex = titles.get(a.exercise);
    const form = h("form", { class: "grade-form", "data-attempt": String(a.attempt_id), "data-testid": `grade-${a.attempt_id}`, novalidate: true },
      h("div", { class: "grade-head" },
        h("strong", {}, a.student_id), " · ", ex ? exerciseLabel(ex) : a.exercise, " ", t("ex.part", { id: a.part }),
        h("span", { class: "muted small" }, ` · ${fmtTime(a.created_at)}`)),
      h("pre", { class: "grade-answer" }, a.answer),
      h("div", { class: "grade-fields" },
        h("label", {}, t("gb.grade.score", { max: fmtScore(a.max_score) }),
          h("input", { name: "score", type: "number", min: "0", max: String(a.max_score), step: "any", class: "small-input" })),
        h("label", {}, t("gb.grade.fbJa"), h("textarea", { name: "feedback_ja", rows: "2", maxlength: "5000" })),
        h("label", {}, t("gb.grade.fbEn"), h("textarea", { name: "feedback_en", rows: "2", maxlength: "5000" })),
        h("button", { type: "submit", class: "primary-btn" }, t("gb.grade.save"))));
    const saved = typed.get(String(a.attempt_id));
    if (saved) for (const [k, v] of Object.entries(saved)) form.elements[k].value = v;
    const m = state.gradeMsgs.get(a.attempt_id);
    if (m) form.append(h("p", { class: m.kind === "error" ? "status-error-text small" : "status-info-text small" }, msgText(m)));
    form.addEventListener("submit", (ev) => { ev.preventDefault(); grade(a, form); });
    el.append(form);
  }
}

// ---------------------------------------------------------------- page

function paintAll() {
  renderUserBox();
  if (!state.user || state.user.role !== "instructor") return;
  paintCourses();
  paintBook();
  paintSelect();
  paintStats();
  paintPolicy();
  paintPending();
}

async function main() {
  setupLang(paintAll);
  const root = document.getElementById("gradebook");
  const err = document.getElementById("gb-error");
  try {
    state.user = await requireUser();
    if (!state.user) return;
  } catch (e) {
    err.replaceChildren(messageBox(errorMessage(e)));
    root.setAttribute("aria-busy", "false");
    return;
  }
  renderUserBox();
  if (state.user.role !== "instructor") {
    err.replaceChildren(messageBox(t("gb.instructorsOnly"), "error", "instructors-only"));
    root.setAttribute("aria-busy", "false");
    return;
  }
  document.getElementById("gb-body").hidden = false;
  document.getElementById("gb-reload").addEventListener("click", loadBook);
  document.getElementById("gb-course").addEventListener("change", courseChanged);
  document.getElementById("gb-only-tried").addEventListener("change", paintBook);
  const picker = document.getElementById("ex-picker");
  picker.addEventListener("keydown", (ev) => {
    if (ev.key === "Escape" && picker.open) { picker.open = false; picker.querySelector("summary").focus(); }
  });
  document.addEventListener("click", (ev) => { // a click elsewhere closes the menu
    if (picker.open && !picker.contains(ev.target)) picker.open = false;
  });
  const pf = document.getElementById("policy-form");
  pf.addEventListener("submit", savePolicy);
  pf.addEventListener("input", () => { pf.dataset.dirty = "1"; });
  document.getElementById("policy-reset").addEventListener("click", resetPolicy);
  const cf = document.getElementById("course-policy-form");
  cf.addEventListener("submit", saveCoursePolicy);
  cf.addEventListener("input", () => { cf.dataset.dirty = "1"; });
  document.getElementById("pending-reload").addEventListener("click", loadPending);
  try {
    state.exercises = await api("/api/exercises");
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) return;
    err.replaceChildren(messageBox(errorMessage(e)));
  }
  paintSelect();
  await Promise.all([loadBook(), loadPending()]);
  await loadCoursePolicy();
  const first = state.book && state.book.exercises.find((e) => state.book.students.some((s) => (s.attempts[e.id] || 0) > 0));
  await selectExercise(first ? first.id : (state.exercises[0] && state.exercises[0].id));
  root.setAttribute("aria-busy", "false");
}

main();
