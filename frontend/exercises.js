// Exercise list grouped by chapter, with the student's best score (exercises.html).
// exercises.html?chapter=N (the link of a scenario page) opens at chapter N and marks it;
// &from=fig3.4 adds a link back to that scenario.
import { t, tr, has } from "./i18n.js";
import { h, setupLang } from "./common.js";
import { api, errorMessage, renderUserBox, requireUser } from "./auth.js";
import { exerciseLabel, fmtScore, mathEl, messageBox, scenarioLink } from "./exercises-common.js";

const params = new URLSearchParams(location.search);
const focusChapter = (() => {
  const raw = params.get("chapter") || (/^#chapter-(\d+)$/.exec(location.hash) || [])[1];
  const n = Number(raw);
  return Number.isInteger(n) && n > 0 ? n : null;
})();
const fromScenario = /^fig\d+\.\d+$/.test(params.get("from") || "") ? params.get("from") : null;

let items = null;
let scenarios = new Map(); // id → summary (figures, title); empty if /api/scenarios failed
let loadError = null;
let scrolled = false;

function chapterTitle(n) {
  return has(`chapter.${n}`) ? t(`chapter.${n}`) : t("chapter.n", { n });
}

function scoreCell(ex) {
  const done = ex.best_score !== null && ex.best_score !== undefined;
  const full = done && ex.best_score >= ex.max_score - 1e-9;
  return h("span", { class: `ex-score${full ? " full" : done ? " some" : ""}`, "data-testid": `best-${ex.id}`,
    title: t("ex.best") }, done ? `${fmtScore(ex.best_score)} / ${fmtScore(ex.max_score)}` : `— / ${fmtScore(ex.max_score)}`);
}

/** The scenarios the chapter's exercises link to, in the order of /api/scenarios. */
function chapterScenarios(exs) {
  const ids = new Set(exs.flatMap((e) => e.scenarios || []));
  const known = [...scenarios.values()].filter((sc) => ids.has(sc.id));
  const unknown = [...ids].filter((id) => !scenarios.has(id)).map((id) => ({ id, figures: [] }));
  return [...known, ...unknown];
}

function render() {
  renderUserBox();
  const list = document.getElementById("exercise-list");
  const summary = document.getElementById("summary");
  list.replaceChildren();
  summary.replaceChildren();
  if (loadError) { list.append(messageBox(loadError)); return; }
  if (!items) return;
  const byChapter = new Map();
  for (const ex of items) {
    if (!byChapter.has(ex.chapter)) byChapter.set(ex.chapter, []);
    byChapter.get(ex.chapter).push(ex);
  }
  const tried = items.filter((e) => e.attempts > 0).length;
  const total = items.reduce((a, e) => a + (e.best_score || 0), 0);
  const max = items.reduce((a, e) => a + e.max_score, 0);
  summary.append(t("ex.list.summary", { n: items.length, tried, score: fmtScore(total), max: fmtScore(max) }));
  if (fromScenario) {
    const sc = scenarios.get(fromScenario);
    const fig = sc && sc.figures && sc.figures.length ? sc.figures.join(", ") : fromScenario.replace(/^fig/, "");
    list.append(h("p", { class: "from-scenario" }, h("a", { href: `scenario.html?id=${encodeURIComponent(fromScenario)}`,
      "data-testid": "back-to-scenario" }, t("ex.list.fromScenario", { fig }))));
  }
  const chapters = [...byChapter.keys()].sort((a, b) => a - b);
  list.append(h("nav", { class: "chapter-nav", "aria-label": t("index.chapters") },
    ...chapters.map((ch) => h("a", { href: `#chapter-${ch}`, class: `chapter-chip${ch === focusChapter ? " current" : ""}`,
      title: chapterTitle(ch), "aria-current": ch === focusChapter ? "true" : null },
    t("chapter.n", { n: ch }), h("span", { class: "chip-count" }, String(byChapter.get(ch).length))))));
  for (const ch of chapters) {
    const exs = byChapter.get(ch);
    const current = ch === focusChapter;
    const sec = h("section", { class: `chapter${current ? " chapter-current" : ""}`, id: `chapter-${ch}`, "data-testid": `chapter-${ch}`,
      "aria-current": current ? "true" : null },
      h("h2", {}, chapterTitle(ch), h("span", { class: "chapter-count muted" }, t("ex.list.count", { n: exs.length }))));
    const scs = chapterScenarios(exs);
    if (scs.length) {
      sec.append(h("div", { class: "chapter-scenarios", "data-testid": `chapter-scenarios-${ch}` },
        h("span", { class: "muted small" }, t("ex.scenarios.chapter")),
        ...scs.map((sc) => scenarioLink(sc, { "data-testid": `chapter-scenario-${sc.id}` }, true))));
    }
    const ul = h("ul", { class: "scenario-items exercise-items" });
    for (const ex of exs) {
      ul.append(h("li", {},
        h("a", { href: `exercise.html?id=${encodeURIComponent(ex.id)}`, class: "exercise-link", "data-testid": `exercise-link-${ex.id}` },
          h("span", { class: "fig-id" }, exerciseLabel(ex)),
          mathEl("span", { class: "fig-title" }, tr(ex.title)),
          h("span", { class: "tag", title: t("ex.parts.title") }, t(ex.parts === 1 ? "ex.parts1" : "ex.parts", { n: ex.parts })),
          h("span", { class: "ex-attempts muted" }, ex.attempts ? t("ex.attemptsN", { n: ex.attempts }) : ""),
          scoreCell(ex))));
    }
    sec.append(ul);
    list.append(sec);
  }
  if (focusChapter && !scrolled) {
    scrolled = true;
    const target = document.getElementById(`chapter-${focusChapter}`);
    if (target) requestAnimationFrame(() => target.scrollIntoView({ block: "start" }));
  }
}

async function loadScenarios() {
  try {
    const list = await api("/api/scenarios");
    scenarios = new Map(list.map((sc) => [sc.id, { id: sc.id, chapter: sc.chapter, figures: sc.figures, title: sc.title }]));
  } catch (_) {
    scenarios = new Map(); // the links still work, by id
  }
}

async function main() {
  setupLang(render);
  const list = document.getElementById("exercise-list");
  try {
    const user = await requireUser();
    if (!user) return;
    [items] = await Promise.all([api("/api/exercises"), loadScenarios()]);
  } catch (e) {
    loadError = `${t("ex.list.error")}: ${errorMessage(e)}`;
  }
  list.setAttribute("aria-busy", "false");
  render();
}

main();
