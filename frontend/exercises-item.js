// One exercise (exercise.html?id=ex7.4): statement, the student's variant, an answer box per
// part with a live preview of the parsed math, submission with per-part verdicts, the
// student's previous attempts and, when the policy allows, the model answers. Once the
// exercise has closed for the student (attempts used up, past due) the form takes no more
// answers; an attempt made after the model answers were shown is marked "not scored".
import { t, tr, getLang } from "./i18n.js";
import { h, setupLang } from "./common.js";
import { api, ApiError, errorMessage, renderUserBox, requireUser, toLogin } from "./auth.js";
import {
  exerciseLabel, fmtScore, fmtTime, groupName, mathEl, mathText, messageBox, nameTex, numberTex, scenarioLink, scoreOf,
  texNode, texToText, verdictBadge,
} from "./exercises-common.js";

const PREVIEW_DELAY = 300; // ms
const TEXT_KINDS = new Set(["FreeTextAnswer", "SelfCheckAnswer"]);

const exerciseId = new URLSearchParams(location.search).get("id") || "";
const state = {
  ex: null,
  loadError: null,
  parts: new Map(), // part id → {part, input, els…, preview, previewSeq, timer, result}
  submitting: false,
  message: null, // {key, vars} | {text}; kind
  last: null, // the last submit response
};

// ---------------------------------------------------------------- preview

function schedulePreview(pid) {
  const p = state.parts.get(pid);
  clearTimeout(p.timer);
  p.previewSeq += 1; // any older answer in flight is stale now
  if (!p.input.value.trim()) {
    p.preview = null;
    paintPreview(pid);
    return;
  }
  p.previewEl.dataset.state = "waiting";
  p.timer = setTimeout(() => runPreview(pid), PREVIEW_DELAY);
}

async function runPreview(pid) {
  const p = state.parts.get(pid);
  const text = p.input.value;
  const seq = ++p.previewSeq;
  p.previewEl.dataset.state = "loading";
  let preview;
  try {
    const res = await api(`/api/exercises/${encodeURIComponent(exerciseId)}/preview`,
      { method: "POST", body: { answers: { [pid]: text } } });
    preview = { text, ...res.results[pid] };
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) { toLogin(); return; }
    preview = { text, failed: e };
  }
  if (seq !== p.previewSeq) return; // the box changed meanwhile
  p.preview = preview;
  paintPreview(pid);
}

/** The answer with the offending character marked and a caret under it. */
function caretView(text, position) {
  const chars = Array.from(text);
  if (typeof position !== "number" || position < 0) return null;
  const pos = Math.min(position, chars.length);
  const before = chars.slice(0, pos).join("");
  const at = pos < chars.length ? chars[pos] : " ";
  const after = chars.slice(pos + 1).join("");
  return h("div", { class: "caret-box", "data-testid": "caret", "data-position": String(position) },
    h("code", { class: "caret-line" }, before, h("mark", { class: "caret-char" }, at), after),
    h("code", { class: "caret-line caret-under", "aria-hidden": "true" },
      h("span", { class: "caret-pad" }, before), "^"));
}

function parseErrorView(res, text) {
  const msg = getLang() === "ja" ? (res.message_ja || res.message) : (res.message || res.message_ja);
  const where = typeof res.position === "number" && res.position >= 0
    ? t("ex.preview.at", { n: res.position + 1 }) : t("ex.preview.whole");
  return [
    h("div", { class: "preview-error" }, h("strong", {}, t("ex.preview.error")), " ", msg || "", h("span", { class: "muted small" }, ` (${where})`)),
    caretView(text, res.position),
  ];
}

function paintPreview(pid) {
  const p = state.parts.get(pid);
  const el = p.previewEl;
  el.replaceChildren();
  const pv = p.preview;
  if (!pv) { el.dataset.state = "empty"; return; }
  if (pv.failed) {
    el.dataset.state = "failed";
    el.append(h("span", { class: "muted small" }, `${t("ex.preview.failed")}: ${errorMessage(pv.failed)}`));
    return;
  }
  if (pv.ok) {
    el.dataset.state = "ok";
    el.append(h("span", { class: "preview-label muted small" }, t("ex.preview.label")));
    if (pv.tex) el.append(texNode(pv.tex, true, "preview-tex"));
    else el.append(h("code", { class: "preview-canonical" }, pv.canonical || pv.text));
    // how the answer was read ("log is the natural logarithm", "1/2x is read as 1/(2x)")
    const notes = (pv.notes || []).map((n) => (getLang() === "ja" ? n.ja || n.en : n.en || n.ja));
    if (notes.length) {
      el.append(h("ul", { class: "preview-notes muted small", "data-testid": "preview-notes" },
        ...notes.map((n) => h("li", {}, n))));
    }
    return;
  }
  el.dataset.state = "error";
  el.append(...parseErrorView(pv, pv.text));
}

// ---------------------------------------------------------------- submit

async function submit(ev) {
  ev.preventDefault();
  if (state.submitting) return;
  const answers = {};
  for (const [pid, p] of state.parts) {
    if (p.input.value.trim()) answers[pid] = p.input.value;
  }
  if (!Object.keys(answers).length) {
    state.message = { key: "ex.submit.empty", kind: "error" };
    paintStatus();
    return;
  }
  if (state.ex && state.ex.submission_open === false) {
    state.message = { ...closedMessage(state.ex), kind: "error" };
    paintStatus();
    return;
  }
  state.submitting = true;
  state.message = { key: "ex.submit.grading", kind: "info" };
  paintStatus();
  try {
    const res = await api(`/api/exercises/${encodeURIComponent(exerciseId)}/submit`, { method: "POST", body: { answers } });
    state.last = res;
    for (const [pid, r] of Object.entries(res.results)) {
      const p = state.parts.get(pid);
      if (p) p.result = { ...r, answer: answers[pid] };
    }
    const unscored = Object.values(res.results).some((r) => r.counted === false);
    const key = unscored ? "ex.submit.notCounted"
      : res.score === null || res.score === undefined ? "ex.submit.stored" : "ex.submit.done";
    state.message = { key, vars: { score: fmtScore(res.score), max: fmtScore(res.max_score), n: res.attempts_used }, kind: "info" };
    try {
      const detail = await api(`/api/exercises/${encodeURIComponent(exerciseId)}`);
      state.ex = detail;
    } catch (_) { /* the verdicts are shown anyway */ }
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) { toLogin(); return; }
    const closed = e instanceof ApiError && e.status === 409 && e.body && e.body.detail;
    if (closed && closed.reason) {
      // closed meanwhile (another tab, the due date): say why, show what is open now
      state.message = { ...closedMessage({ closed_reason: closed.reason, policy: closed }), kind: "error" };
      try { state.ex = await api(`/api/exercises/${encodeURIComponent(exerciseId)}`); } catch (_) { /* the message says it */ }
    } else {
      state.message = { text: `${t("ex.submit.failed")}: ${errorMessage(e)}`, kind: "error" };
    }
  } finally {
    state.submitting = false;
  }
  paintAll();
}

// ---------------------------------------------------------------- painting

function feedbackText(fb) {
  if (!fb) return "";
  return tr(fb);
}

function paintVerdict(pid) {
  const p = state.parts.get(pid);
  const el = p.verdictEl;
  el.replaceChildren();
  const r = p.result;
  el.hidden = !r;
  if (!r) return;
  const row = h("div", { class: "verdict-row" },
    verdictBadge(r.verdict, { "data-testid": `verdict-${pid}` }),
    h("span", { class: "verdict-score", "data-testid": `score-${pid}` }, scoreOf(r.score, r.max_score)),
    r.tex ? h("span", { class: "verdict-tex" }, texNode(r.tex)) : null);
  el.append(row, h("p", { class: "feedback", "data-testid": `feedback-${pid}` }, ...mathText(feedbackText(r.feedback))));
  if (r.counted === false) {
    el.append(h("p", { class: "muted small not-counted", "data-testid": `not-counted-${pid}` }, t("ex.notCounted")));
  }
  if (r.verdict === "invalid" && typeof r.position === "number") {
    const cv = caretView(r.answer || "", r.position);
    if (cv) el.append(cv);
  }
}

function modelAnswerFor(pid) {
  const ex = state.ex;
  if (ex && ex.model_answers && ex.model_answers[pid]) return ex.model_answers[pid];
  const p = state.parts.get(pid);
  if (p.result && p.result.model_answer) return p.result.model_answer;
  if (state.last && state.last.model_answers && state.last.model_answers[pid]) return state.last.model_answers[pid];
  return null;
}

function paintModel(pid) {
  const p = state.parts.get(pid);
  const el = p.modelEl;
  el.replaceChildren();
  const m = modelAnswerFor(pid);
  el.hidden = !m;
  if (!m) return;
  el.append(h("div", { class: "model-head" }, t("ex.model")));
  // inline mode: KaTeX may break a long model answer after = and + (display math cannot)
  if (m.tex) el.append(h("div", { class: "model-tex" }, texNode(m.tex)));
  if (m.text) el.append(mathEl("p", { class: "model-text" }, tr(m.text)));
}

function paintPart(pid) {
  const p = state.parts.get(pid);
  const prompt = tr(p.part.prompt);
  const numbered = prompt.trimStart().startsWith(`(${pid})`); // "(1) P 制御" carries its id
  p.labelEl.replaceChildren(
    numbered ? null : h("span", { class: "part-id" }, t("ex.part", { id: pid })),
    ...mathText(prompt),
    h("span", { class: "part-max muted small" }, ` (${t("ex.points", { n: fmtScore(p.part.max_score) })})`));
  p.hintEl.textContent = t(hintKey(p.part.kind));
  p.input.setAttribute("placeholder", t(placeholderKey(p.part.kind)));
  paintPreview(pid);
  paintVerdict(pid);
  paintModel(pid);
}

function hintKey(kind) {
  if (kind === "FreeTextAnswer") return "ex.hint.free";
  if (kind === "SelfCheckAnswer") return "ex.hint.self";
  if (kind === "TrueFalseAnswer") return "ex.hint.tf";
  if (kind === "ChoiceAnswer") return "ex.hint.choice";
  if (kind === "MatrixAnswer") return "ex.hint.matrix";
  if (kind === "NumberSetAnswer") return "ex.hint.set";
  if (kind === "EquationAnswer") return "ex.hint.equation";
  if (kind === "NumberAnswer") return "ex.hint.number";
  if (kind === "FunctionOfTAnswer") return "ex.hint.time";
  return "ex.hint.expr";
}

function placeholderKey(kind) {
  if (TEXT_KINDS.has(kind)) return "ex.placeholder.text";
  if (kind === "TrueFalseAnswer") return "ex.placeholder.tf";
  if (kind === "ChoiceAnswer") return "ex.placeholder.choice";
  if (kind === "MatrixAnswer") return "ex.placeholder.matrix";
  return "ex.placeholder.expr";
}

function paintStatus() {
  const el = document.getElementById("submit-status");
  const btn = document.querySelector("[data-testid=submit]");
  const closed = state.ex && state.ex.submission_open === false;
  if (btn) {
    btn.disabled = state.submitting || closed;
    btn.textContent = t(state.submitting ? "ex.submit.grading" : closed ? "ex.submit.closed" : "ex.submit");
  }
  if (!el) return;
  el.replaceChildren();
  const m = state.message;
  if (!m) return;
  el.append(h("span", { class: m.kind === "error" ? "status-error-text" : "status-info-text", "data-testid": "submit-message" },
    m.key ? t(m.key, m.vars || {}) : m.text));
}

/** Why the exercise takes no more answers ({key, vars}), from a detail or a 409's body. */
function closedMessage(ex) {
  const pol = ex.policy || {};
  if (ex.closed_reason === "past_due") return { key: "ex.closed.due", vars: { due: fmtTime(pol.due_at) } };
  return { key: "ex.closed.attempts", vars: { n: pol.max_attempts } };
}

function policyText(ex) {
  const pol = ex.policy || {};
  const mode = pol.mode || "closed";
  if (ex.submission_open === false) {
    const m = closedMessage(ex);
    let then = "";
    if (ex.model_answer_available) then = t("ex.answers.shown");
    else if (ex.answers_after_due) {
      then = pol.due_at ? t("ex.answers.afterDue", { due: fmtTime(pol.due_at) }) : t("ex.answers.afterDueNone");
    }
    return `${t(m.key, m.vars)} ${then}`.trim();
  }
  if (ex.model_answer_available) {
    if (mode === "practice") return `${t("ex.policy.open")} ${t("ex.policy.noLater")}`;
    if (mode === "open") return `${t("ex.policy.open")} ${t("ex.policy.laterScored")}`;
    return t("ex.policy.open");
  }
  // answers seen earlier (the exercise was opened again since): later ones are not scored
  const seen = ex.answers_seen_at && mode !== "open" ? ` ${t("ex.policy.seen", { time: fmtTime(ex.answers_seen_at) })}` : "";
  const hasCount = pol.show_after_attempts !== null && pol.show_after_attempts !== undefined;
  if (mode === "closed") {
    if (!hasCount && !pol.due_at) return t("ex.policy.never") + seen;
    const parts = [];
    if (hasCount) parts.push(t("ex.policy.left", { left: ex.attempts_left ?? pol.max_attempts, n: pol.max_attempts }));
    if (pol.due_at) parts.push(t("ex.policy.dueOn", { due: fmtTime(pol.due_at) }));
    parts.push(t(ex.answers_after_due ? "ex.policy.closesRuleShared" : "ex.policy.closesRule"));
    return parts.join(" ") + seen;
  }
  const parts = [];
  if (hasCount) {
    parts.push(t("ex.policy.after", { n: pol.show_after_attempts, used: ex.attempts_used }));
  }
  if (pol.due_at) parts.push(t("ex.policy.due", { due: fmtTime(pol.due_at) }));
  if (!parts.length) return t("ex.policy.never") + seen;
  const later = mode === "practice" ? t("ex.policy.noLater") : t("ex.policy.laterScored");
  return `${parts.join(t("ex.policy.or"))}${t("ex.policy.end")} ${later}${seen}`;
}

function paintHeader() {
  const ex = state.ex;
  const head = document.getElementById("ex-head");
  head.replaceChildren(
    h("h1", { "data-testid": "title" }, h("span", { class: "fig-id" }, exerciseLabel(ex)), " ", ...mathText(tr(ex.title))),
    h("p", { class: "muted small source" }, `${t("ex.source")}: ${ex.source}`),
    h("p", { class: "ex-best", "data-testid": "best" },
      t("ex.best"), ": ", h("strong", {}, scoreOf(ex.best_score, ex.max_score)),
      h("span", { class: "muted" }, ` · ${t("ex.attemptsN", { n: ex.attempts_used })}`)));
  document.title = `Control Lab — ${exerciseLabel(ex)} ${texToText(tr(ex.title))}`;
  const back = document.querySelector("[data-testid=back]");
  if (back) {
    if (ex.paper) {
      back.href = `exercises.html?paper=${encodeURIComponent(ex.paper)}#paper-${ex.paper}`;
      back.textContent = t("ex.backPaper", { paper: groupName(ex) });
    } else {
      back.href = `exercises.html?chapter=${ex.chapter}#chapter-${ex.chapter}`;
      back.textContent = t("ex.backChapter", { n: ex.chapter });
    }
  }
  const st = document.getElementById("statement");
  st.replaceChildren(h("h2", {}, t("ex.statement")), mathEl("p", { class: "statement-text", "data-testid": "statement" }, tr(ex.statement)),
    citedEquations(ex.equations || []) || ""); // replaceChildren would print a null
  paintScenarios(ex.scenarios || []);
  const vars = Object.entries(ex.variant || {});
  const vb = document.getElementById("variant");
  vb.hidden = !vars.length;
  vb.replaceChildren();
  if (vars.length) {
    vb.append(h("h2", {}, t("ex.variant")), h("p", { class: "muted small" }, t("ex.variant.intro")),
      h("ul", { class: "variant-list", "data-testid": "variant" },
        ...vars.map(([k, v]) => h("li", { "data-name": k }, texNode(`${nameTex(k)} = ${typeof v === "number" ? numberTex(v) : String(v)}`)))));
  }
  document.getElementById("hints").replaceChildren(
    h("summary", {}, t("ex.hints")),
    h("p", { class: "small" }, t("ex.hints.intro")),
    h("table", { class: "data-table hint-table", "data-testid": "hints" },
      h("thead", {}, h("tr", {}, h("th", {}, t("ex.hints.input")), h("th", {}, t("ex.hints.meaning")))),
      h("tbody", {}, ...HINTS.map(([input, tex, key]) => h("tr", {},
        h("td", {}, h("code", {}, input)),
        h("td", {}, texNode(tex), key ? h("span", { class: "muted small" }, ` ${t(key)}`) : null))))));
  document.getElementById("policy").textContent = policyText(ex);
}

/** The lecture equations the statement cites: number, display math, its "where" lines. */
function citedEquations(eqs) {
  if (!eqs.length) return null;
  return h("div", { class: "cited", "data-testid": "cited-equations" },
    h("h3", { class: "cited-head" }, t("ex.equations")),
    ...eqs.map((e) => h("div", { class: "cited-eq", "data-testid": `eq-${e.number}`, role: "group",
      "aria-label": t("ex.equations.aria", { n: e.number }) },
    h("span", { class: "eq-num" }, `(${e.number})`),
    h("div", { class: "eq-body" },
      h("div", { class: "eq-scroll" }, texNode(e.tex, true)),
      ...(e.where || []).map((w, i) => h("div", { class: "eq-where" },
        i === 0 ? h("span", { class: "eq-where-label muted small" }, t("ex.equations.where")) : null,
        h("div", { class: "eq-scroll" }, texNode(w, true))))))));
}

/** Links to the scenarios of this exercise (or a note that the chapter has none). */
function paintScenarios(list) {
  const el = document.getElementById("scenarios");
  el.replaceChildren(h("h2", {}, t("ex.scenarios")));
  if (!list.length) {
    el.append(h("p", { class: "muted small", "data-testid": "scenarios-none" }, t("ex.scenarios.none"), " ",
      h("a", { href: "index.html" }, t("ex.scenarios.all"))));
    return;
  }
  el.append(h("p", { class: "muted small" }, t("ex.scenarios.intro")),
    h("div", { class: "scenario-links", "data-testid": "scenario-links" },
      ...list.map((sc) => scenarioLink(sc, { "data-testid": `scenario-${sc.id}` }))));
}

const HINTS = [
  ["omega_n^2", "\\omega_n^2", null],
  ["ω_n²", "\\omega_n^2", "ex.hints.unicode"],
  ["2wn", "2\\omega_n", "ex.hints.short"],
  ["K/(T*s + 1)", "\\frac{K}{Ts+1}", null],
  ["exp(-t/T)", "e^{-t/T}", null],
  ["log(x)", "\\ln x", "ex.hints.ln"],
  ["20 log10(|G|)", "20\\log_{10}|G|", "ex.hints.db"],
  ["[a; b]", "\\begin{bmatrix} a \\\\ b \\end{bmatrix}", "ex.hints.column"],
  ["[a, b]", "\\begin{bmatrix} a & b \\end{bmatrix}", "ex.hints.row"],
  ["[[1,0],[0,1]]", "\\begin{bmatrix} 1 & 0 \\\\ 0 & 1 \\end{bmatrix}", "ex.hints.matrix"],
];

function paintAttempts() {
  const el = document.getElementById("attempts");
  el.replaceChildren(h("h2", {}, t("ex.attempts")));
  const list = [...(state.ex.attempts || [])].sort((a, b) => b.attempt_id - a.attempt_id);
  if (!list.length) {
    el.append(h("p", { class: "muted", "data-testid": "attempts-empty" }, t("ex.attempts.none")));
    return;
  }
  const rows = list.map((a) => h("tr", { "data-testid": `attempt-${a.attempt_id}`, "data-verdict": a.verdict },
    h("td", { class: "attempt-part" }, a.part),
    h("td", { class: "attempt-verdict" }, verdictBadge(a.verdict)),
    h("td", { class: "attempt-score" }, scoreOf(a.score, a.max_score),
      a.counted === false ? h("div", { class: "muted small", "data-testid": "not-counted" }, t("ex.notCounted.short")) : null),
    h("td", { class: "attempt-answer" }, h("code", {}, a.answer), a.tex ? h("div", { class: "attempt-tex" }, texNode(a.tex)) : null),
    h("td", { class: "small attempt-feedback" }, ...mathText(feedbackText(a.feedback))),
    h("td", { class: "attempt-time small" }, fmtTime(a.created_at))));
  el.append(h("div", { class: "table-scroll", "data-testid": "attempts-scroll" }, h("table", { class: "data-table attempts-table" },
    h("thead", {}, h("tr", {}, ...["ex.col.part", "ex.col.verdict", "ex.col.score", "ex.col.answer", "ex.col.feedback", "ex.col.time"]
      .map((k) => h("th", {}, t(k))))),
    h("tbody", {}, ...rows))));
}

function paintAll() {
  renderUserBox();
  const main = document.getElementById("exercise");
  if (state.loadError) {
    main.replaceChildren(h("p", {}, h("a", { href: "exercises.html" }, t("ex.back"))), messageBox(state.loadError));
    return;
  }
  if (!state.ex) return;
  paintHeader();
  for (const pid of state.parts.keys()) paintPart(pid);
  paintStatus();
  paintAttempts();
}

/** The page skeleton and one persistent answer box per part (kept across repaints). */
function build() {
  const ex = state.ex;
  const main = document.getElementById("exercise");
  const form = h("form", { id: "answer-form", class: "answer-form", novalidate: true, "data-testid": "answer-form" });
  form.addEventListener("submit", submit);
  for (const part of ex.parts) {
    const pid = part.id;
    const textKind = TEXT_KINDS.has(part.kind);
    const inputId = `answer-input-${pid}`;
    const input = textKind
      ? h("textarea", { id: inputId, class: "answer-input answer-text", rows: "4", maxlength: "5000", "data-testid": `answer-${pid}`,
        "data-kind": part.kind })
      : h("input", { id: inputId, class: "answer-input", type: "text", maxlength: "2000", autocomplete: "off", autocapitalize: "off",
        spellcheck: "false", "data-testid": `answer-${pid}`, "data-kind": part.kind });
    const p = {
      part, input, timer: null, previewSeq: 0, preview: null, result: null,
      labelEl: h("label", { for: inputId, class: "part-label", "data-testid": `prompt-${pid}` }),
      hintEl: h("span", { class: "field-hint" }),
      previewEl: h("div", { class: "preview", "data-testid": `preview-${pid}`, "data-state": "empty", "aria-live": "polite" }),
      verdictEl: h("div", { class: "verdict", "data-testid": `result-${pid}`, hidden: true, "aria-live": "polite" }),
      modelEl: h("div", { class: "model-answer", "data-testid": `model-${pid}`, hidden: true }),
    };
    if (!textKind) input.addEventListener("input", () => schedulePreview(pid));
    state.parts.set(pid, p);
    form.append(h("section", { class: "panel part", "data-testid": `part-${pid}` },
      p.labelEl, input, p.hintEl, textKind ? null : p.previewEl, p.verdictEl, p.modelEl));
  }
  form.append(h("div", { class: "submit-row" },
    h("button", { type: "submit", class: "primary-btn", "data-testid": "submit" }, t("ex.submit")),
    h("span", { id: "submit-status", class: "submit-status", "aria-live": "polite" })));
  main.replaceChildren(
    h("div", { id: "ex-head", class: "title-block" }),
    h("section", { id: "statement", class: "panel statement" }),
    h("section", { id: "variant", class: "panel variant", hidden: true }),
    h("section", { id: "scenarios", class: "panel ex-scenarios", "data-testid": "scenarios" }),
    h("details", { id: "hints", class: "panel hints" }),
    form,
    h("p", { id: "policy", class: "muted small policy", "data-testid": "policy" }),
    h("section", { id: "attempts", class: "panel", "data-testid": "attempts" }));
}

async function main() {
  setupLang(paintAll);
  const main_ = document.getElementById("exercise");
  try {
    const user = await requireUser();
    if (!user) return;
    if (!exerciseId) throw new Error(t("ex.missingId"));
    state.ex = await api(`/api/exercises/${encodeURIComponent(exerciseId)}`);
    build();
  } catch (e) {
    state.loadError = e instanceof ApiError && e.status === 404
      ? t("ex.notFound", { id: exerciseId }) : `${t("ex.loadError")}: ${errorMessage(e)}`;
  }
  main_.setAttribute("aria-busy", "false");
  paintAll();
}

main();
