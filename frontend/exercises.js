// Exercise list grouped by chapter, then a group per paper, with the student's best score
// (exercises.html). exercises.html?chapter=N (the link of a scenario page) opens at
// chapter N and marks it (?paper=smc: the paper's group); &from=fig3.4 adds a link back to
// that scenario.
import { t, tr } from "./i18n.js";
import { h, setupLang } from "./common.js";
import { api, errorMessage, renderUserBox, requireUser } from "./auth.js";
import { exerciseGroup, exerciseLabel, fmtScore, groupName, mathEl, messageBox, scenarioLink } from "./exercises-common.js";

const params = new URLSearchParams(location.search);
/** The group to open at: "chapter-N" or "paper-<id>" (from ?chapter=, ?paper= or the hash). */
const focusGroup = (() => {
  const paper = params.get("paper") || (/^#paper-([a-z]+)$/.exec(location.hash) || [])[1];
  if (paper && /^[a-z]+$/.test(paper)) return `paper-${paper}`;
  const raw = params.get("chapter") || (/^#chapter-(\d+)$/.exec(location.hash) || [])[1];
  const n = Number(raw);
  return Number.isInteger(n) && n > 0 ? `chapter-${n}` : null;
})();
const fromScenario = /^fig\d+\.\d+$/.test(params.get("from") || "") ? params.get("from") : null;

let items = null;
let scenarios = new Map(); // id → summary (figures, title); empty if /api/scenarios failed
let loadError = null;
let scrolled = false;

function scoreCell(ex) {
  const done = ex.best_score !== null && ex.best_score !== undefined;
  const full = done && ex.best_score >= ex.max_score - 1e-9;
  return h("span", { class: `ex-score${full ? " full" : done ? " some" : ""}`, "data-testid": `best-${ex.id}`,
    title: t("ex.best") }, done ? `${fmtScore(ex.best_score)} / ${fmtScore(ex.max_score)}` : `— / ${fmtScore(ex.max_score)}`);
}

/** The scenarios the group's exercises link to, in the order of /api/scenarios. */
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
  // groups in the server's order: the chapters by number, then the papers
  const byGroup = new Map();
  for (const ex of items) {
    const g = exerciseGroup(ex);
    if (!byGroup.has(g)) byGroup.set(g, []);
    byGroup.get(g).push(ex);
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
  const groups = [...byGroup.keys()];
  list.append(h("nav", { class: "chapter-nav", "aria-label": t("index.chapters") },
    ...groups.map((g) => h("a", { href: `#${g}`, class: `chapter-chip${g === focusGroup ? " current" : ""}`,
      title: groupName(byGroup.get(g)[0], true), "aria-current": g === focusGroup ? "true" : null },
    groupName(byGroup.get(g)[0]), h("span", { class: "chip-count" }, String(byGroup.get(g).length))))));
  for (const g of groups) {
    const exs = byGroup.get(g);
    const paper = exs[0].paper;
    const current = g === focusGroup;
    const sec = h("section", { class: `chapter${current ? " chapter-current" : ""}`, id: g, "data-testid": g,
      "aria-current": current ? "true" : null },
      h("h2", {}, groupName(exs[0], true), h("span", { class: "chapter-count muted" }, t("ex.list.count", { n: exs.length }))));
    const scs = chapterScenarios(exs);
    if (scs.length) {
      // data-testid chapter-scenarios-7 / paper-scenarios-smc
      const [kind, id] = [g.slice(0, g.indexOf("-")), g.slice(g.indexOf("-") + 1)];
      sec.append(h("div", { class: "chapter-scenarios", "data-testid": `${kind}-scenarios-${id}` },
        h("span", { class: "muted small" }, t(paper ? "ex.scenarios.paper" : "ex.scenarios.chapter")),
        ...scs.map((sc) => scenarioLink(sc, { "data-testid": `chapter-scenario-${sc.id}` }, true))));
    }
    const ul = h("ul", { class: "scenario-items exercise-items" });
    for (const ex of exs) {
      ul.append(h("li", {},
        h("a", { href: `exercise.html?id=${encodeURIComponent(ex.id)}`, class: "exercise-link", "data-testid": `exercise-link-${ex.id}` },
          h("span", { class: "fig-id" }, exerciseLabel(ex, true)),
          mathEl("span", { class: "fig-title" }, tr(ex.title)),
          h("span", { class: "tag", title: t("ex.parts.title") }, t(ex.parts === 1 ? "ex.parts1" : "ex.parts", { n: ex.parts })),
          h("span", { class: "ex-attempts muted" }, ex.attempts ? t("ex.attemptsN", { n: ex.attempts }) : ""),
          scoreCell(ex))));
    }
    sec.append(ul);
    list.append(sec);
  }
  if (focusGroup && !scrolled) {
    scrolled = true;
    const target = document.getElementById(focusGroup);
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
