// Scenario list grouped by chapter.
import { t, tr, has } from "./i18n.js";
import { h, fetchJSON, setupLang } from "./common.js";

let scenarios = null;
let loadError = null;

function chapterTitle(n) {
  return has(`chapter.${n}`) ? t(`chapter.${n}`) : t("chapter.n", { n });
}

function matches(sc, q) {
  if (!q) return true;
  q = q.toLowerCase();
  const hay = [sc.id, ...(sc.figures || []), sc.title?.ja, sc.title?.en, sc.method, sc.plant]
    .filter(Boolean).join(" ").toLowerCase();
  return hay.includes(q);
}

function render() {
  const list = document.getElementById("scenario-list");
  list.replaceChildren();
  if (loadError) {
    list.append(h("p", { class: "error-box", role: "alert" }, `${t("index.error")}: ${loadError}`));
    return;
  }
  if (!scenarios) return;
  const q = document.getElementById("filter").value.trim();
  const shown = scenarios.filter((sc) => matches(sc, q));
  document.getElementById("count").textContent = t("index.count", { n: shown.length });
  if (!shown.length) {
    list.append(h("p", { class: "muted" }, t("index.empty")));
    return;
  }
  const byChapter = new Map();
  for (const sc of shown) {
    const key = sc.chapter ?? "other";
    if (!byChapter.has(key)) byChapter.set(key, []);
    byChapter.get(key).push(sc);
  }
  for (const [ch, items] of byChapter) {
    const sec = h("section", { class: "chapter", "data-testid": `chapter-${ch}` },
      h("h2", {}, typeof ch === "number" ? chapterTitle(ch) : String(ch)));
    const ul = h("ul", { class: "scenario-items" });
    for (const sc of items) {
      const figs = (sc.figures && sc.figures.length ? sc.figures : [sc.id]).map((f) => t("figure", { id: f })).join(", ");
      ul.append(h("li", {},
        h("a", { href: `scenario.html?id=${encodeURIComponent(sc.id)}`, "data-testid": `scenario-link-${sc.id}`, class: "scenario-link" },
          h("span", { class: "fig-id" }, figs),
          h("span", { class: "fig-title" }, tr(sc.title)),
          h("span", { class: "tags" },
            sc.method ? h("span", { class: "tag", title: t("method") }, sc.method.replace(/_/g, " ")) : null,
            sc.kind === "frequency" ? h("span", { class: "tag tag-freq" }, "Bode") : null))));
    }
    sec.append(ul);
    list.append(sec);
  }
}

async function main() {
  setupLang(render);
  document.getElementById("filter").addEventListener("input", render);
  const list = document.getElementById("scenario-list");
  try {
    scenarios = await fetchJSON("/api/scenarios");
  } catch (e) {
    loadError = e.message;
  }
  list.setAttribute("aria-busy", "false");
  render();
}

main();
