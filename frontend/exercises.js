// Exercise list grouped by chapter, with the student's best score (exercises.html).
import { t, tr, has } from "./i18n.js";
import { h, setupLang } from "./common.js";
import { api, errorMessage, renderUserBox, requireUser } from "./auth.js";
import { exerciseLabel, fmtScore, mathEl, messageBox } from "./exercises-common.js";

let items = null;
let loadError = null;

function chapterTitle(n) {
  return has(`chapter.${n}`) ? t(`chapter.${n}`) : t("chapter.n", { n });
}

function scoreCell(ex) {
  const done = ex.best_score !== null && ex.best_score !== undefined;
  const full = done && ex.best_score >= ex.max_score - 1e-9;
  return h("span", { class: `ex-score${full ? " full" : done ? " some" : ""}`, "data-testid": `best-${ex.id}`,
    title: t("ex.best") }, done ? `${fmtScore(ex.best_score)} / ${fmtScore(ex.max_score)}` : `— / ${fmtScore(ex.max_score)}`);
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
  const chapters = [...byChapter.keys()].sort((a, b) => a - b);
  list.append(h("nav", { class: "chapter-nav", "aria-label": t("index.chapters") },
    ...chapters.map((ch) => h("a", { href: `#chapter-${ch}`, class: "chapter-chip", title: chapterTitle(ch) },
      t("chapter.n", { n: ch }), h("span", { class: "chip-count" }, String(byChapter.get(ch).length))))));
  for (const ch of chapters) {
    const exs = byChapter.get(ch);
    const sec = h("section", { class: "chapter", id: `chapter-${ch}`, "data-testid": `chapter-${ch}` },
      h("h2", {}, chapterTitle(ch), h("span", { class: "chapter-count muted" }, t("index.count", { n: exs.length }))));
    const ul = h("ul", { class: "scenario-items" });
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
}

async function main() {
  setupLang(render);
  const list = document.getElementById("exercise-list");
  try {
    const user = await requireUser();
    if (!user) return;
    items = await api("/api/exercises");
  } catch (e) {
    loadError = `${t("ex.list.error")}: ${errorMessage(e)}`;
  }
  list.setAttribute("aria-busy", "false");
  render();
}

main();
